# tracklab.Env / VectorEnv: the run loop stepped from Python. Driven with the actions a plugin
# computes, it is that plugin's run bit for bit; N robots stepped together are N single runs.
import numpy as np
import pytest

import tracklab


@pytest.fixture(scope="module")
def base(square):
    return tracklab.Scenario.load(square).set({"controller.name": "lacr", "duration": 3})


def test_the_actions_of_a_plugin_give_its_run_bit_for_bit(base):
    ref = tracklab.run(base)
    with tracklab.Env(base) as env:
        obs, info = env.reset()
        assert obs.shape == (len(tracklab.OBS_FIELDS),) and info["status"] == "running"
        lacr = tracklab._core.HostedController(
            "lacr", {}, base.T, env.action_space.high[0], env.action_space.high[1])
        steps = 0
        while True:
            obs, reward, terminated, truncated, info = env.step(lacr.compute(info["n"], obs))
            steps += 1
            if terminated or truncated:
                break
        # round(duration / T) + 1 periods, ended by the duration: truncated, not terminated.
        assert steps == 31 and truncated and not terminated and info["status"] == "complete"
        r = env.result()
    assert r._raw["log.csv"] == ref._raw["log.csv"] and r.metrics == ref.metrics


def test_robots_stepped_together_are_the_single_runs(base):
    scenarios = [base, base.set({"initial_offset.y": 0.2})]
    actions = np.array([[0.3, 0.0], [0.2, 0.4]])
    with tracklab.VectorEnv(scenarios) as venv:
        obs, _ = venv.reset()
        assert obs.shape == (2, len(tracklab.OBS_FIELDS))
        for _ in range(10):
            obs, reward, terminated, truncated, infos = venv.step(actions)
        assert not terminated.any() and not truncated.any()
    for i, s in enumerate(scenarios):
        with tracklab.Env(s) as env:
            one, _ = env.reset()
            for _ in range(10):
                one, r, *_ = env.step(actions[i])
        assert np.array_equal(one, obs[i]) and r == reward[i]
    # The reward is minus the squared position error to the reference at t.
    y = tracklab.OBS_FIELDS.index("y")
    x_ref, y_ref = tracklab.OBS_FIELDS.index("x_ref0"), tracklab.OBS_FIELDS.index("y_ref0")
    assert reward[1] == -((obs[1, x_ref] - obs[1, 1]) ** 2 + (obs[1, y_ref] - obs[1, y]) ** 2)


def test_closing_mid_episode_stops_the_run(base, tmp_path):
    env = tracklab.Env(base, out=tmp_path / "e")
    env.reset()
    for _ in range(3):
        env.step((0.2, 0.0))
    env.close()
    r = env.result()
    assert r.status == "interrupted" and r.metrics["interrupted"]
    assert (tmp_path / "e" / "log.csv").exists()


def test_a_bad_action_shape_is_refused(base):
    with tracklab.Env(base) as env:
        env.reset()
        with pytest.raises(ValueError, match=r"expected shape \(1, 2\) or \(1, 4\)"):
            env.step((0.1, 0.0, 0.0))
