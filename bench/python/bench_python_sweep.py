#!/usr/bin/env python3
"""A sweep of N runs of a trivial Python controller (python:bench_python_sweep:Trivial, in
worker processes) against the same sweep of the `pi` plugin, with --jobs 2, and the Python
sweep's --jobs 2 over --jobs 1; all measured in the same run.

    PYTHONPATH=build/python:bench/python /usr/bin/python3 bench/python/bench_python_sweep.py
"""

import argparse
import tempfile
import time

import tracklab


class Trivial(tracklab.Controller):
    """Does nothing: returns its measured speed as the command."""
    params = {"gain": (1.0, 0.0, 10.0, "1", "unused: what the sweep varies")}

    def compute(self, inp):
        return inp.v, 0.0


def timed(scenario, controller, key, runs, jobs):
    grid = {key: [str(1 + 0.01 * i) for i in range(runs)]}
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        rows = tracklab.sweep(scenario, controllers=[controller], grid=grid, jobs=jobs,
                              out=f"{out}/s", frame=False)
        seconds = time.perf_counter() - start
    assert all(r["status"] == "complete" for r in rows), rows[0]["error"]
    return seconds


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=2)
    a = ap.parse_args()
    s = tracklab.Scenario.load("worlds/paper-square.yaml").set(duration=a.duration)
    py = "python:bench_python_sweep:Trivial"
    best = {}
    for label, c, key, jobs in (("pi, jobs 2", "pi", "controller.kp_v", 2),
                                ("python, jobs 2", py, "controller.gain", 2),
                                ("python, jobs 1", py, "controller.gain", 1)):
        best[label] = min(timed(s, c, key, a.runs, jobs) for _ in range(a.repeats))
        print(f"{label:16s} {best[label]:7.2f} s")
    print(f"python/pi at jobs 2:        {best['python, jobs 2'] / best['pi, jobs 2']:.2f}")
    print(f"python jobs 1/jobs 2:       {best['python, jobs 1'] / best['python, jobs 2']:.2f}")


if __name__ == "__main__":
    main()
