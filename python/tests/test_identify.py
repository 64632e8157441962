# identify() is the command's reaction-curve experiment: on the default simulated Pioneer it gives
# back the paper's models, with the tolerances of tests/physics/physics_identify_test.cpp
# (k within 5 %, tau and t0 within 15 %).
import pytest

import tracklab


def test_identify_recovers_the_profile(tmp_path):
    ident = tracklab.identify(out=tmp_path / "models.yaml")
    for channel in ("linear", "angular"):
        got, paper = getattr(ident, channel), ident.profile[channel]
        assert got.k == pytest.approx(1.0, rel=0.05)
        assert got.k == pytest.approx(paper["k"], rel=0.05), channel
        assert got.tau == pytest.approx(paper["tau"], rel=0.15), channel
        assert got.t0 == pytest.approx(paper["t0"], rel=0.15), channel
        assert len(got.t) == len(got.response) == len(got.command) > 10
    assert (tmp_path / "models.yaml").read_text() == ident.models_yaml
    assert (tmp_path / "models-steps.csv").exists()


def test_identify_rejects_a_bad_method():
    with pytest.raises(ValueError, match="method"):
        tracklab.identify(method="guess")
