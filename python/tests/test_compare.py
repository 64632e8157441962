# A comparison from Python: plugins and a Python controller side by side, the same tables as the
# command's.
import subprocess

import pytest

import tracklab


def test_python_controller_beside_lacr(square, PurePursuit, tmp_path):
    s = tracklab.Scenario.load(square).set(duration=4)
    c = tracklab.compare(s, ["lacr", PurePursuit], out=tmp_path / "cmp")
    assert c.complete
    assert list(c.runs) == ["lacr", "pure-pursuit"]
    for name, r in c.runs.items():
        assert r.complete and len(r.log["t"]) == r.metrics["samples"]
        # The table holds each run's own ISE.
        assert c.ise["controllers"][name]["truth"]["e_x"] == r.metrics["ise"]["truth"]["e_x"]
        assert (tmp_path / "cmp" / name / "log.csv").exists()
    assert "pure-pursuit" in c.table(truth=True)
    # The page `tracklab compare` writes, naming both.
    page = (tmp_path / "cmp" / "index.html").read_text()
    assert "lacr,pure-pursuit" in page and str(tmp_path / "cmp" / "index.html") in c.files
    # Parameters go to the controller that declares them; nobody declares 'nope'.
    with pytest.raises(ValueError, match="controller.nope: no controller of the comparison"):
        tracklab.compare(s.set({"controller.nope": 1}), ["lacr", PurePursuit])


def test_compare_matches_the_command(exe, square, tmp_path):
    subprocess.run([exe, "compare", "--config", str(square), "--controllers", "lacr,pi",
                    "--duration", "3", "--no-plots", "--out", str(tmp_path / "cli")],
                   check=True, capture_output=True)
    c = tracklab.compare(tracklab.Scenario.load(square).set(duration=3), ["lacr", "pi"])
    c.save(tmp_path / "py")
    for f in ("ise.csv", "ise.json", "lacr/log.csv", "pi/metrics.json", "pi/run.yaml"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f


def test_controllers_lists_the_plugins_with_their_parameters():
    found = {c["name"]: c for c in tracklab.controllers()}
    assert {"lacr", "lacr-kinematic", "pi"} <= set(found)
    lacr = found["lacr"]
    assert lacr["error"] == "" and lacr["path"].endswith("libtracklab_lacr.so")
    params = {p["name"]: p for p in lacr["params"]}
    # The paper's gains: the fraction of each error kept per period, inside (0, 1).
    assert params["k_x"]["default"] == 0.9 and params["k_x"]["range"] == "(0, 1)"
    assert params["ref_estimate"]["choices"] == ["16", "17", "18"]
    # The FOPDT model it is designed on (filled from the robot profile at run time).
    assert {"k_v", "tau_v", "t0_v", "k_w", "tau_w", "t0_w"} <= set(params)
