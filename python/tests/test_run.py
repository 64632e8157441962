# A run from Python is the command's run: the same files byte for byte, the log as numpy arrays,
# and the interpreter free while it runs.
import subprocess
import threading

import numpy as np
import pytest

import tracklab


def read(path):
    with open(path, "rb") as f:
        return f.read()


def test_run_is_bit_identical_to_the_command(exe, square, tmp_path):
    cli = tmp_path / "cli"
    subprocess.run([exe, "run", "--config", str(square), "--controller", "lacr", "--duration", "4",
                    "--set", "controller.k_x=0.8", "--no-plots", "--out", str(cli)],
                   check=True, capture_output=True)
    s = tracklab.Scenario.load(square).set({"controller.name": "lacr", "controller.k_x": 0.8,
                                            "duration": 4})
    r = tracklab.run(s)
    r.save(tmp_path / "py")
    for f in ("log.csv", "metrics.json", "run.yaml"):
        assert read(tmp_path / "py" / f) == read(cli / f), f
    # Written straight into a folder, the same again.
    tracklab.run(s, out=tmp_path / "direct")
    for f in ("log.csv", "metrics.json", "run.yaml"):
        assert read(tmp_path / "direct" / f) == read(cli / f), f


def test_log_columns_are_numpy_arrays(square):
    s = tracklab.Scenario.load(square).set(duration=2)
    r = tracklab.run(s)
    assert r.complete
    header = "t,x_ref,y_ref,x,y,theta,v,w,v_ref,w_ref,v_cmd,w_cmd,x_true,y_true,theta_true," \
             "v_true,w_true,contact,v_ctl,w_ctl".split(",")
    assert list(r.log) == header
    t = r.log["t"]
    assert isinstance(t, np.ndarray) and isinstance(r.log["x"], np.ndarray)
    # One row per period of T = 0.1 s from t = 0 to the duration.
    assert len(t) == r.metrics["samples"]
    np.testing.assert_allclose(np.diff(t), 0.1, atol=1e-9)
    assert t[0] == 0 and abs(t[-1] - 2.0) <= 0.1 + 1e-9
    # The square starts at the origin heading +x at 0.3 m/s: x_ref = 0.3 t on the first side.
    np.testing.assert_allclose(r.log["x_ref"], 0.3 * t, atol=1e-9)
    assert r.metrics["ise"]["truth"]["e_x"] >= 0
    assert r.metrics["interrupted"] is False


def test_relative_scenario_resolves_against_the_data_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    s = tracklab.Scenario.load("worlds/paper-square.yaml")
    assert s.trajectory == "square" and s.trajectory_params["size"] == 4
    assert s.set({"controller.k_x": 0.8}).controller_params["k_x"] == "0.8"


def test_the_gil_is_released_during_a_run(square):
    # A Python thread counting while the run goes on gets to count only if the run lets go of
    # the interpreter; with the GIL held it would stay at its first few increments.
    count = [0]
    stop = threading.Event()

    def counter():
        while not stop.is_set():
            count[0] += 1

    th = threading.Thread(target=counter)
    th.start()
    try:
        before = count[0]
        tracklab.run(tracklab.Scenario.load(square).set(duration=8))
        during = count[0] - before
    finally:
        stop.set()
        th.join()
    assert during > 10000


def test_help_says_something_useful():
    doc = tracklab.run.__doc__
    for word in ("Scenario", "ValueError", "KeyboardInterrupt", "video", "controller"):
        assert word in doc
    for f in (tracklab.compare, tracklab.identify, tracklab.controllers, tracklab.serve,
              tracklab.sweep, tracklab.Scenario.load, tracklab.RunResult.save):
        assert f.__doc__ and len(f.__doc__) > 40, f


def test_video(square, tmp_path):
    r = tracklab.run(tracklab.Scenario.load(square).set(duration=1), video=tmp_path / "x.mp4",
                     resolution="320x240", fps=10)
    assert r.complete
    data = read(tmp_path / "x.mp4")
    assert data[4:8] == b"ftyp" and len(data) > 1000  # an MP4 container with frames in it
    assert str(tmp_path / "x.mp4") in r.files
