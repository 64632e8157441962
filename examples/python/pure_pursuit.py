#!/usr/bin/env python3
"""A pure-pursuit controller written in Python, raced against the paper's lacr on the square.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/pure_pursuit.py --out runs/pp

Writes out/{ise.csv,ise.json,<controller>/...} (as `tracklab compare`) and two matplotlib
figures: paths.png (both robots and the reference) and errors.png (position error over time).
"""

import argparse
import math
import os
import sys

import tracklab


class PurePursuit(tracklab.Controller):
    """Pure pursuit on a timed reference: steer along the arc through a carrot `lookahead`
    metres ahead of the current reference point, along the reference's direction of travel;
    drive at the reference's speed plus `k_s` times the along-track distance to it."""

    name = "pure-pursuit"
    summary = "pure pursuit of a carrot ahead of the reference point (Python)"
    params = {
        "lookahead": (0.5, 0.05, 5.0, "m", "carrot distance ahead of the reference point"),
        "k_s": (1.0, 0.0, 10.0, "1/s", "gain on the along-track distance to the reference"),
    }

    def reset(self):
        self.heading = None  # reference direction, kept through the stops at the corners

    def compute(self, inp):
        xr, yr = inp.x_ref, inp.y_ref
        dx, dy = xr[3] - xr[0], yr[3] - yr[0]
        step = math.hypot(dx, dy)
        if step > 1e-9:
            self.heading = math.atan2(dy, dx)
        elif self.heading is None:
            self.heading = inp.theta
        v_ref = step / (3 * self.T)
        # The reference point and the carrot, in the robot's frame.
        c, s = math.cos(inp.theta), math.sin(inp.theta)
        ex, ey = xr[0] - inp.x, yr[0] - inp.y
        along = c * ex + s * ey
        gx = xr[0] + self.lookahead * math.cos(self.heading) - inp.x
        gy = yr[0] + self.lookahead * math.sin(self.heading) - inp.y
        lx, ly = c * gx + s * gy, -s * gx + c * gy
        v = max(-self.v_max, min(self.v_max, v_ref + self.k_s * along))
        # The arc through the carrot has curvature 2 ly / L^2; at low speed keep turning towards
        # it (the corners of the square, where the reference stops turning in place).
        L2 = max(lx * lx + ly * ly, 1e-12)
        w = max(abs(v), 0.1) * 2.0 * ly / L2
        w = max(-self.w_max, min(self.w_max, w))
        return v, w, v_ref, 0.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/pure-pursuit", help="output folder")
    ap.add_argument("--scenario", default="worlds/paper-square.yaml", help="scenario file")
    ap.add_argument("--duration", type=float, default=0, help="seconds (0: one lap)")
    ap.add_argument("--lookahead", type=float, default=0.5, help="pure pursuit look-ahead, m")
    a = ap.parse_args(argv)

    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt

    s = tracklab.Scenario.load(a.scenario).set({"controller.lookahead": a.lookahead})
    if a.duration > 0:
        s = s.set(duration=a.duration)
    c = tracklab.compare(s, ["lacr", PurePursuit], out=a.out, title="pure pursuit vs lacr")
    print(c.table(truth=True), end="")

    fig, ax = plt.subplots(figsize=(6, 6))
    first = next(iter(c.runs.values())).log
    ax.plot(first["x_ref"], first["y_ref"], "k--", lw=1, label="reference")
    for name, r in c.runs.items():
        ax.plot(r.log["x_true"], r.log["y_true"], lw=1.5, label=name)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.legend()
    ax.set_title(f"{s.trajectory}: paths (ground truth)")
    fig.tight_layout()
    paths = os.path.join(a.out, "paths.png")
    fig.savefig(paths, dpi=120)

    fig, ax = plt.subplots(figsize=(7, 4))
    for name, r in c.runs.items():
        L = r.log
        ax.plot(L["t"], ((L["x_true"] - L["x_ref"]) ** 2 + (L["y_true"] - L["y_ref"]) ** 2) ** 0.5,
                label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("position error [m]")
    ax.legend()
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    errors = os.path.join(a.out, "errors.png")
    fig.savefig(errors, dpi=120)
    print(f"figures: {paths}, {errors}")
    return 0 if c.complete else 1


if __name__ == "__main__":
    sys.exit(main())
