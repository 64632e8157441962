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
