# Controllers written in Python: hosted by the same loop and through the same checks as plugins.
import math

import numpy as np
import pytest

import tracklab


def test_pure_pursuit_converges_on_a_side_of_the_square(square, PurePursuit):
    # Start 0.1 m to the left of the first side (4 m at 0.3 m/s) and run 8 s along it. Pure
    # pursuit on a line closes a lateral offset with time constant about L / v = 0.5 / 0.3 =
    # 1.7 s; the drive's lag (tau + t0 ~ 0.7 s) slows that. Allowing only 2 time constants of
    # the 8 s to count leaves 0.1 * e^-2 = 14 mm at the end, and the carrot is on the reference
    # line, so the robot ends up on it rather than cutting across.
    s = tracklab.Scenario.load(square).set({"initial_offset.y": 0.1, "duration": 8,
                                            "pose_source": "truth"})
    r = tracklab.run(s, PurePursuit)
    assert r.complete and r.controller == "pure-pursuit"
    L = r.log
    err = np.hypot(L["x_true"] - L["x_ref"], L["y_true"] - L["y_ref"])
    assert err[0] == pytest.approx(0.1, abs=1e-3)  # the offset it starts with
    assert err[-1] < 0.1 * math.exp(-2)
    assert np.all(np.abs(L["v_cmd"]) <= 0.75 + 1e-12)  # saturated at the robot's v_max


def test_parameters_are_checked_by_the_host(square, PurePursuit):
    s = tracklab.Scenario.load(square).set(duration=1)
    with pytest.raises(ValueError, match=r"'lookahead' = 100 is outside \[0.05, 5\] m"):
        tracklab.run(s.set({"controller.lookahead": 100}), PurePursuit)
    with pytest.raises(ValueError, match="unknown parameter 'nope'; its parameters are "
                                         "lookahead, k_s"):
        tracklab.run(s.set({"controller.nope": 1}), PurePursuit)


class Recorder(tracklab.Controller):
    name = "recorder"
    params = {"gain": tracklab.Param(2.0, 0, 10, "1", "a gain"),
              "mode": tracklab.Param("b", choices=["a", "b"])}

    def __init__(self):
        self.resets = 0
        self.calls = []

    def reset(self):
        self.resets += 1
        self.calls.clear()

    def compute(self, inp):
        self.calls.append((inp.n, inp.t))
        return 0.1 * self.gain, 0.0


def test_the_host_configures_resets_and_calls_it(square):
    c = Recorder()
    r = tracklab.run(tracklab.Scenario.load(square).set({"duration": 1, "controller.gain": 3}), c)
    assert r.complete
    assert c.T == 0.1 and c.v_max > 0 and c.w_max > 0
    assert c.gain == 3 and c.mode == "b"
    assert c.resets >= 1
    # One call per period, n from 0, t = n T.
    assert [n for n, _ in c.calls] == list(range(len(c.calls)))
    assert all(t == pytest.approx(n * 0.1) for n, t in c.calls)
    np.testing.assert_allclose(r.log["v_cmd"], 0.3)
    # run.yaml records the resolved parameters, as for a plugin.
    assert "gain: 3" in r.scenario and "mode: b" in r.scenario


def test_runs_repeat_bit_for_bit(square, PurePursuit):
    s = tracklab.Scenario.load(square).set(duration=3)
    a, b = tracklab.run(s, PurePursuit), tracklab.run(s, PurePursuit)
    assert a._raw == b._raw


class Bad(tracklab.Controller):
    name = "bad"
    what = "nan"

    def compute(self, inp):
        if inp.n < 3:
            return 0.1, 0.0
        if self.what == "nan":
            return float("nan"), 0.0
        if self.what == "raise":
            raise ZeroDivisionError("no way")
        if self.what == "number":
            return 1.0
        return (1.0,)


@pytest.mark.parametrize("what,message", [
    ("nan", r"controller 'bad' \(python:.*Bad\): compute returned v_cmd = nan at n = 3"),
    ("raise", r"compute failed at n = 3: ZeroDivisionError: no way"),
    ("shape", r"compute\(\) must return \(v_cmd, w_cmd\)"),
    ("number", r"controller 'bad' .*: compute failed at n = 3: compute\(\) must return "
               r"\(v_cmd, w_cmd\) or \(v_cmd, w_cmd, v_ref, w_ref\), got 1.0"),
])
def test_a_failing_controller_fails_the_run(square, what, message):
    c = Bad()
    c.what = what
    with pytest.raises(tracklab.RunError, match=message) as e:
        tracklab.run(tracklab.Scenario.load(square).set(duration=2), c)
    assert isinstance(e.value, RuntimeError)
    r = e.value.result
    assert r.status == "failed" and len(r.log["t"]) == 3  # the periods before it


class Looker(tracklab.Controller):
    """Records what it was given each period; drives straight."""
    name = "looker"

    def reset(self):
        self.seen = []

    def compute(self, inp):
        self.seen.append(inp)
        return 0.1, 0.0


def test_the_reference_horizon_carries_heading_speed_and_curvature(square):
    # The circle of radius R = 4 m at 0.3 m/s: at time s the reference is at
    # (R sin(vs/R), R (1 - cos(vs/R))), heading vs/R, speed v, turn rate v/R, curvature 1/R.
    c = Looker()
    s = tracklab.Scenario.load(square).set({"trajectory.name": "circle", "duration": 1,
                                            "controller.horizon": 10})
    tracklab.run(s, c)
    R, v, T = 4.0, 0.3, s.T
    inp = c.seen[5]
    assert inp.horizon == 10 and len(inp.x_ref) == 10
    for k in range(10):
        a = v * (inp.t + k * T) / R
        assert inp.x_ref[k] == pytest.approx(R * math.sin(a), abs=1e-12)
        assert inp.y_ref[k] == pytest.approx(R * (1 - math.cos(a)), abs=1e-12)
        assert inp.heading_ref[k] == pytest.approx(a, abs=1e-9)
        assert inp.speed_ref[k] == pytest.approx(v, rel=1e-12)
        assert inp.turn_rate_ref[k] == pytest.approx(v / R, rel=1e-6)
        assert inp.curvature_ref[k] == pytest.approx(1 / R, rel=1e-6)
    # The paper's 4 by default; a horizon that is not a whole number from 1 is refused.
    tracklab.run(s.set({"controller.horizon": 4}), c)
    assert c.seen[0].horizon == 4
    with pytest.raises(ValueError, match="controller.horizon.*whole number from 1 to 1000"):
        tracklab.run(s.set({"controller.horizon": 0}), c)
