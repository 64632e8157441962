# A Python controller the tests name by import path ("python:pyctl:Creep"): importable from the
# tests' folder, in the test process and in the worker processes it starts. Each import appends
# this process's id to $PYCTL_IMPORTS, so a test can count the imports per process.
import os

import tracklab

if os.environ.get("PYCTL_IMPORTS"):
    with open(os.environ["PYCTL_IMPORTS"], "a") as fh:
        fh.write(f"{os.getpid()}\n")


class Creep(tracklab.Controller):
    """Straight ahead at `speed`, turning at `turn`: the reference is ignored."""
    params = {"speed": (0.3, 0.0, 0.75, "m/s", "forward speed"),
              "turn": (0.0, -1.0, 1.0, "rad/s", "turn rate")}

    def compute(self, inp):
        return self.speed, self.turn
