# Ctrl-C in Python interrupts a run: the robot is stopped, the outputs are written (metrics say
# interrupted) and KeyboardInterrupt is raised, whether it lands in the C++ loop or in a Python
# controller's compute().
import json
import os
import signal
import threading

import pytest

import tracklab


def interrupt_after(seconds):
    t = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t.start()
    return t


@pytest.mark.parametrize("controller", ["lacr", "python"])
def test_sigint_interrupts_the_run(square, tmp_path, PurePursuit, controller):
    # 600 simulated seconds take far longer than the 0.5 s before the signal.
    s = tracklab.Scenario.load(square).set(duration=600)
    c = PurePursuit if controller == "python" else None
    timer = interrupt_after(0.5)
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            tracklab.run(s, c, out=tmp_path / "out")
    finally:
        timer.cancel()
    r = e.value.result
    assert r.status == "interrupted"
    assert r.metrics["interrupted"] is True
    with open(tmp_path / "out" / "metrics.json") as f:
        assert json.load(f)["interrupted"] is True
    t = r.log["t"]
    assert 0 < t[-1] < 600
    # Stopped: no command after the last period is logged as anything but what the loop sent;
    # the run.yaml is there too, so the interrupted run can be replayed.
    assert (tmp_path / "out" / "run.yaml").exists()
    assert not (tmp_path / "out" / "log.csv.tmp").exists()
