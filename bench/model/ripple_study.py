#!/usr/bin/python3
"""The lacr / lacr-kinematic e_v, e_w study: which plant feature makes lacr ripple, and
which lacr option removes it. Runs the paper's square with `tracklab run` on

  * the FOPDT model plant with each of its switches on alone, then all together
    (model.accel_limits, model.report, model.quantise), lacr and lacr-kinematic each;
  * the Bullet robot with lacr's options (accel_estimate filter / model, rate_limit on, and
    the combinations), lacr-kinematic beside them,

and prints for each run the ISE of e_v and e_w (odometry, eq. 43), the amplitude of the commanded
speeds' 1.5-2.5 Hz band (the ~2 Hz ripple) on the first straight, 3-13 s, and lacr's e_v / e_w over lacr-kinematic's on the same
plant. Usage: bench/model/ripple_study.py BUILD_DIR OUT_DIR [--quick]
"""
import json
import os
import subprocess
import sys

import numpy as np

BAND = (1.5, 2.5)  # Hz, around the ~2 Hz ripple; the control rate is 10 Hz (Nyquist 5 Hz)
# The first side of the square after the start-up transient and before the first corner (13.3 s):
# the ripple on a straight, where the reference itself has nothing at 2 Hz.
STRAIGHT = (3.0, 13.0)

MODEL_PLANTS = [
    ("ideal", []),
    ("accel_limits", ["model.accel_limits=true"]),
    ("report", ["model.report=true"]),
    ("quantise", ["model.quantise=true"]),
    ("all three", ["model.accel_limits=true", "model.report=true", "model.quantise=true"]),
]
LACR_OPTIONS = [
    ("paper (backward)", []),
    ("filter 0.2 s", ["controller.accel_estimate=filter"]),
    ("model estimate", ["controller.accel_estimate=model"]),
    ("rate_limit", ["controller.rate_limit=on"]),
    ("rate_limit+filter", ["controller.rate_limit=on", "controller.accel_estimate=filter"]),
    ("rate_limit+model", ["controller.rate_limit=on", "controller.accel_estimate=model"]),
    # Not an option but the finding: the ripple is the linear inner loop's own (k1 = 0.5 keeps
    # half the speed error per period, too eager against the true dead time).
    ("k1 0.9", ["controller.k1=0.9"]),
    ("k1 0.9+rate_limit+model", ["controller.k1=0.9", "controller.rate_limit=on",
                                 "controller.accel_estimate=model"]),
]


def band_amplitude(x, dt):
    """Amplitude of the sinusoid with the RMS of x's BAND component (one-sided spectrum)."""
    x = np.asarray(x, float) - np.mean(x)
    spectrum = np.fft.rfft(x)
    freq = np.fft.rfftfreq(len(x), dt)
    sel = (freq >= BAND[0]) & (freq <= BAND[1])
    rms = np.sqrt(2 * np.sum(np.abs(spectrum[sel]) ** 2)) / len(x)
    return np.sqrt(2) * rms


def run(tracklab, out, controller, backend, sets):
    cmd = [tracklab, "run", "--config", "worlds/paper-square.yaml", "--controller", controller,
           "--backend", backend, "--no-plots", "--out", out]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "metrics.json")) as f:
        ise = json.load(f)["ise"]["odometry"]
    log = np.genfromtxt(os.path.join(out, "log.csv"), delimiter=",", names=True)
    dt = log["t"][1] - log["t"][0]
    straight = (log["t"] >= STRAIGHT[0]) & (log["t"] < STRAIGHT[1])
    return {"e_v": ise["e_v"], "e_w": ise["e_w"],
            "v_band": band_amplitude(log["v_cmd"][straight], dt),
            "w_band": band_amplitude(log["w_cmd"][straight], dt)}


def row(label, r, ref=None):
    ratio = ""
    if ref is not None:
        ratio = "  %5.2f  %5.2f" % (r["e_v"] / ref["e_v"], r["e_w"] / ref["e_w"])
    print("%-28s %9.5f %9.5f %9.4f %9.4f%s" % (label, r["e_v"], r["e_w"], 1000 * r["v_band"],
                                              1000 * r["w_band"], ratio))


def header(title):
    print("\n" + title)
    print("%-28s %9s %9s %9s %9s  %s" % ("", "ISE e_v", "ISE e_w", "v 2Hz", "w 2Hz",
                                        "lacr/kinematic e_v e_w"))
    print("%-28s %9s %9s %9s %9s" % ("", "m2/s2", "rad2/s2", "mm/s", "mrad/s"))


def model_gain_rows(tracklab, out):
    """The same finding on the model plant: k1 = 0.9 with the report switch and all three."""
    for name, sets in [("report", ["model.report=true"]), ("all three", MODEL_PLANTS[-1][1])]:
        d = os.path.join(out, "model", "k1_0.9_" + name.replace(" ", "_"))
        k = run(tracklab, d + "-kinematic", "lacr-kinematic", "model", sets)
        row("lacr k1 0.9, " + name, run(tracklab, d, "lacr", "model", sets + ["controller.k1=0.9"]),
            k)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    tracklab = os.path.join(os.path.abspath(sys.argv[1]), "tracklab")
    out = os.path.abspath(sys.argv[2])
    quick = "--quick" in sys.argv
    header("FOPDT model plant, the paper's lacr (backward difference)")
    for name, sets in MODEL_PLANTS:
        d = os.path.join(out, "model", name.replace(" ", "_"))
        k = run(tracklab, d + "-kinematic", "lacr-kinematic", "model", sets)
        lacr = run(tracklab, d + "-lacr", "lacr", "model", sets)
        row("lacr, " + name, lacr, k)
        row("lacr-kinematic, " + name, k)
    model_gain_rows(tracklab, out)
    header("Bullet robot, lacr's options")
    k = run(tracklab, os.path.join(out, "sim", "kinematic"), "lacr-kinematic", "sim", [])
    row("lacr-kinematic", k)
    for name, sets in LACR_OPTIONS[: 2 if quick else None]:
        d = os.path.join(out, "sim", name.replace(" ", "_").replace("(", "").replace(")", ""))
        row("lacr, " + name, run(tracklab, d, "lacr", "sim", sets), k)


if __name__ == "__main__":
    main()
