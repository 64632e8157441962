#!/usr/bin/env python3
"""Steps per second of tracklab.VectorEnv with N robots (each on its C++ thread) against the same
N robots stepped as N single tracklab.Env runs one after another, same actions, same periods,
measured in the same run (ratio = VectorEnv robot-steps/s over single-run robot-steps/s).

    PYTHONPATH=build/python /usr/bin/python3 bench/python/bench_vector_env.py --robots 16
"""

import argparse
import time

import numpy as np

import tracklab


def vector(scenarios, periods):
    with tracklab.VectorEnv(scenarios) as env:
        env.reset()
        actions = np.tile([0.3, 0.2], (len(scenarios), 1))
        start = time.perf_counter()
        for _ in range(periods):
            env.step(actions)
        return time.perf_counter() - start


def singles(scenarios, periods):
    total = 0.0
    for s in scenarios:
        with tracklab.Env(s) as env:
            env.reset()
            start = time.perf_counter()
            for _ in range(periods):
                env.step((0.3, 0.2))
            total += time.perf_counter() - start
    return total


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=16)
    ap.add_argument("--periods", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    base = tracklab.Scenario.load("worlds/paper-square.yaml").set(duration=a.periods * 0.1 + 1)
    # Domain randomisation: each robot starts a little off the reference.
    scenarios = [base.set({"initial_offset.y": 0.01 * i}) for i in range(a.robots)]
    steps = a.robots * a.periods
    v = min(vector(scenarios, a.periods) for _ in range(a.repeats))
    s = min(singles(scenarios, a.periods) for _ in range(a.repeats))
    print(f"{a.robots} robots x {a.periods} periods, best of {a.repeats}")
    print(f"VectorEnv:    {steps / v:9.0f} robot-steps/s")
    print(f"single Envs:  {steps / s:9.0f} robot-steps/s")
    print(f"ratio:        {s / v:9.2f}")


if __name__ == "__main__":
    main()
