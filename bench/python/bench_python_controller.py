#!/usr/bin/env python3
"""Per-period overhead of a controller written in Python (goal: under 20 us a call), as a ratio
to the empty C plugin measured in the same run:

  1. compute() through the host, n calls: the host's guards and checks, plus for Python the GIL
     and the call into the interpreter, with a controller that does nothing;
  2. the whole run loop (simulation included) with each of them, wall time per period.

    PYTHONPATH=build/python /usr/bin/python3 bench/python/bench_python_controller.py \\
        --empty build/bench/controllers/libtracklab_bench_empty.so
Without --empty the baseline is the built-in `pi` plugin (a little more than nothing).
"""

import argparse
import statistics
import time

import tracklab
from tracklab import _core


class Trivial(tracklab.Controller):
    """Does nothing, as the empty C plugin: returns its measured speed as the command."""
    name = "trivial"

    def compute(self, inp):
        return inp.v, 0.0


def best_of(f, repeats):
    return min(f() for _ in range(repeats))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--empty", default="", help="path of libtracklab_bench_empty.so")
    ap.add_argument("--calls", type=int, default=200000)
    ap.add_argument("--duration", type=float, default=300.0, help="simulated s per loop run")
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    base = a.empty or "pi"

    c_call = best_of(lambda: _core.bench_compute(base, None, a.calls)[0], a.repeats)
    py_call = best_of(lambda: _core.bench_compute("trivial", Trivial(), a.calls)[0], a.repeats)
    print(f"compute() through the host, best of {a.repeats} x {a.calls} calls:")
    print(f"  C plugin ({base}): {c_call * 1e6:8.3f} us/call")
    print(f"  Python trivial:    {py_call * 1e6:8.3f} us/call  "
          f"(ratio {py_call / c_call:.1f}, overhead {(py_call - c_call) * 1e6:.2f} us/call; "
          f"goal < 20 us)")

    s = tracklab.Scenario.load("worlds/paper-square.yaml").set(duration=a.duration)
    periods = round(a.duration / s.T) + 1

    def loop(controller):
        def once():
            t0 = time.perf_counter()
            tracklab.run(s, controller)
            return time.perf_counter() - t0
        return best_of(once, a.repeats)

    c_loop, py_loop = loop(base), loop(Trivial)
    print(f"run loop, {periods} periods of simulation, best of {a.repeats}:")
    print(f"  C plugin ({base}): {c_loop / periods * 1e6:8.2f} us/period")
    print(f"  Python trivial:    {py_loop / periods * 1e6:8.2f} us/period  "
          f"(ratio {py_loop / c_loop:.3f}, overhead "
          f"{(py_loop - c_loop) / periods * 1e6:.2f} us/period)")


if __name__ == "__main__":
    main()
