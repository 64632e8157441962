# serve() and the arcos backend from Python: the simulated robot over ARCOS on a free TCP port,
# driven by a run whose backend is arcos.
import math
import time

import numpy as np

import tracklab


def test_run_on_a_served_robot(square):
    with tracklab.serve("127.0.0.1:0", speed=2.0, quiet=True) as srv:
        assert srv.ports[0] > 0
        s = tracklab.Scenario.load(square).set(backend="arcos", duration=3)
        r = tracklab.run(s, connect=srv.address())
    assert r.complete
    # No ground truth over ARCOS: those columns are empty (NaN); odometry is there.
    assert np.all(np.isnan(r.log["x_true"]))
    assert "truth" not in r.metrics["ise"] or r.metrics["ise"]["truth"] is None
    # The reference moves 0.3 m/s x 3 s = 0.9 m along +x; the robot follows (its drive lags by
    # t0 + tau ~ 0.7 s, so at least half of that).
    assert r.log["x"][-1] > 0.45


def test_serve_for_a_duration_returns():
    start = time.monotonic()
    assert tracklab.serve("127.0.0.1:0", duration=0.3, quiet=True, physics="firmware") is None
    assert 0.3 <= time.monotonic() - start < 5



def _served_run(PurePursuit, square, lockstep, pause):
    # A controller that thinks for `pause` wall-clock seconds each period: at speed 4 the server
    # simulates 0.1 s in 25 ms, so a 60 ms pause lets a free-running world run ahead of it.
    class Slow(PurePursuit):
        name = "slow-pursuit"

        def compute(self, inp):
            time.sleep(pause)
            return super().compute(inp)

    with tracklab.serve("127.0.0.1:0", speed=4.0, quiet=True, lockstep=lockstep) as srv:
        s = tracklab.Scenario.load(square).set(backend="arcos", duration=2)
        return tracklab.run(s, Slow, connect=srv.address(), lockstep=lockstep)


def test_lockstep_holds_the_served_world_for_a_slow_client(square, PurePursuit):
    # In lockstep the world waits at each report for the client's STEP, so how long the
    # controller thinks cannot change what the robot does: the slow and the quick run are the
    # same run, bit for bit. Without lockstep the world runs on during the pauses and the
    # slow run's odometry differs.
    quick = _served_run(PurePursuit, square, True, 0.0)
    slow = _served_run(PurePursuit, square, True, 0.06)
    assert quick.complete and slow.complete
    t = np.asarray(slow.log["t"])
    assert len(t) >= 20 and np.allclose(np.diff(t), 0.1, atol=1e-9)
    assert np.array_equal(np.asarray(quick.log["x"]), np.asarray(slow.log["x"]))
    assert np.array_equal(np.asarray(quick.log["theta"]), np.asarray(slow.log["theta"]))
    assert quick.log["x"][-1] > 0.2  # it moved: 0.3 m/s for 2 s less the drive's 0.7 s lag
