# Python controllers named by import path: in the command, in sweeps (worker processes, each
# importing the class once) with their parameters gridded and range-checked like a plugin's.
import os
import subprocess

import pytest

import pyctl
import tracklab


@pytest.fixture(scope="module")
def base(square):
    return tracklab.Scenario.load(square).set(duration=2)


def test_a_sweep_runs_python_controllers_in_worker_processes(base, tmp_path, monkeypatch):
    imports = tmp_path / "imports"
    monkeypatch.setenv("PYCTL_IMPORTS", str(imports))
    grid = {"controller.speed": [0.1, 0.2, 0.3, 0.4], "controller.turn": [0.0, 0.5]}
    one = tracklab.sweep(base, controllers=[pyctl.Creep], grid=grid, jobs=1,
                         out=tmp_path / "j1", frame=False)
    imports.write_text("")
    two = tracklab.sweep(base, controllers=["python:pyctl:Creep"], grid=grid, jobs=2,
                         out=tmp_path / "j2", frame=False)
    assert (tmp_path / "j1" / "runs.csv").read_bytes() == (tmp_path / "j2" / "runs.csv").read_bytes()
    assert all(r["status"] == "complete" for r in two) and len(two) == 8
    # Not on this process's threads: in at most two workers, each importing the module once.
    workers = [int(p) for p in imports.read_text().split() if int(p) != os.getpid()]
    assert 1 <= len(workers) <= 2 and len(set(workers)) == len(workers)
    # A worker's row is the run this process makes of the same point.
    r = tracklab.run(base.set({"controller.speed": 0.3, "controller.turn": 0.5}), pyctl.Creep)
    row = [x for x in two if x["controller.speed"] == "0.3" and x["controller.turn"] == "0.5"][0]
    assert row["ise.truth.e_x"] == r.metrics["ise"]["truth"]["e_x"]


def test_a_parameter_out_of_range_is_refused_before_any_run(base, tmp_path):
    with pytest.raises(ValueError, match=r"parameter 'speed' = 2 is outside \[0, 0.75\] m/s"):
        tracklab.sweep(base, controllers=[pyctl.Creep], grid={"controller.speed": [0.1, 2]},
                       out=tmp_path / "s")
    assert not (tmp_path / "s" / "runs.csv").exists()


def test_the_grid_wins_over_a_key_the_scenario_sets(base):
    s = base.set({"controller.name": "lacr", "controller.k_x": 0.8})
    rows = tracklab.sweep(s, grid={"controller.k_x": [0.6, 0.9]}, frame=False)
    assert [r["controller.k_x"] for r in rows] == ["0.6", "0.9"]
    alone = tracklab.run(s.set({"controller.k_x": 0.6}))
    assert rows[0]["ise.truth.e_x"] == alone.metrics["ise"]["truth"]["e_x"]


def test_the_command_runs_a_python_controller(exe, base, square, tmp_path):
    env = dict(os.environ, PYTHONPATH=os.path.dirname(pyctl.__file__))
    subprocess.run([exe, "run", "--config", str(square), "--controller", "python:pyctl:Creep",
                    "--duration", "2", "--set", "controller.speed=0.2", "--no-plots", "--out",
                    str(tmp_path / "cli")], check=True, capture_output=True, env=env)
    r = tracklab.run(base.set({"controller.speed": 0.2}), "python:pyctl:Creep")
    assert (tmp_path / "cli" / "log.csv").read_bytes() == r._raw["log.csv"]
    bad = subprocess.run([exe, "run", "--config", str(square), "--controller",
                          "python:pyctl:Nope", "--out", str(tmp_path / "bad")],
                         capture_output=True, text=True, env=env)
    assert bad.returncode != 0
    assert "controller python:pyctl:Nope" in bad.stderr and "Nope" in bad.stderr
