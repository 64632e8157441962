# Errors cross as Python exceptions with the library's messages: ValueError for bad input
# (nothing runs), RuntimeError (RunError) for a run that failed.
import pytest

import tracklab


def test_a_missing_scenario_file(tmp_path):
    with pytest.raises(ValueError, match="nope.yaml"):
        tracklab.Scenario.load(tmp_path / "nope.yaml")


def test_an_unknown_key_names_it(square):
    with pytest.raises(ValueError, match=r"--set wheels=3: .*unknown key"):
        tracklab.Scenario.load(square).set(wheels=3)


def test_a_bad_value_names_the_key(square):
    with pytest.raises(ValueError, match="T"):
        tracklab.Scenario.load(square).set(T="fast")


def test_an_unknown_controller(square):
    with pytest.raises(ValueError, match="controller 'nope' not found: no libtracklab_nope.so"):
        tracklab.run(tracklab.Scenario.load(square).set({"controller.name": "nope"}))


def test_a_plugin_parameter_out_of_range(square):
    # lacr's gains are fractions of the error kept per period: strictly inside (0, 1).
    with pytest.raises(ValueError, match=r"controller 'lacr': parameter 'k_x' = 1.5 is outside "
                                         r"\(0, 1\)"):
        tracklab.run(tracklab.Scenario.load(square).set({"controller.k_x": 1.5, "duration": 1}))


def test_recording_needs_the_simulation(square, tmp_path):
    s = tracklab.Scenario.load(square).set(backend="arcos", duration=1)
    with pytest.raises(ValueError, match="recording needs the simulated backend"):
        tracklab.run(s, video=tmp_path / "x.mp4")
    assert not (tmp_path / "x.mp4").exists()


def test_a_refused_connection_is_a_runtime_error(square):
    # Port 1 on localhost: nobody listens there, so the backend cannot connect.
    s = tracklab.Scenario.load(square).set(backend="arcos", duration=1)
    with pytest.raises(RuntimeError):
        tracklab.run(s, connect="127.0.0.1:1")


def test_wrong_types():
    with pytest.raises(TypeError):
        tracklab.run(42)
    with pytest.raises(TypeError):
        tracklab.run(tracklab.Scenario(), controller=3.5)
