"""tracklab.Env and tracklab.VectorEnv: a run stepped from Python one control period at a time,
in the shapes of the Gymnasium API (reset/step, observation and action spaces as numpy bounds)
without depending on it. The run loop is the one `tracklab run` uses, on a C++ thread of its own
per robot: the caps, the fence, the log and the outputs are the run's."""

import math as _math
import os as _os
import tempfile as _tempfile

from . import _core

# The observation vector, what a controller's compute() sees: OBS_FIELDS in this order.
OBS_FIELDS = (["t", "x", "y", "theta", "v", "w"]
              + [f"x_ref{k}" for k in range(_core.REF_HORIZON)]
              + [f"y_ref{k}" for k in range(_core.REF_HORIZON)])
_ENDED = {"complete": (False, True), "running": (False, False)}  # (terminated, truncated)


class Box:
    """A box of R^n as Gymnasium's spaces.Box holds it: low, high (numpy arrays), shape, dtype;
    gymnasium.spaces.Box(b.low, b.high, dtype=b.dtype) is the same space."""

    def __init__(self, low, high):
        import numpy as np
        self.low, self.high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        self.shape, self.dtype = self.low.shape, self.low.dtype

    def contains(self, x):
        import numpy as np
        x = np.asarray(x, dtype=float)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def sample(self, rng=None):
        """Uniform over the box (its bounds must be finite)."""
        import numpy as np
        rng = rng if rng is not None else np.random.default_rng()
        return rng.uniform(self.low, self.high)

    def __repr__(self):
        return f"Box(low={self.low.tolist()}, high={self.high.tolist()})"


def _reward(obs):
    # Minus the squared position error against the reference at t, m^2 (the ISE's integrand).
    h = _core.REF_HORIZON
    return -((obs[..., 6] - obs[..., 1]) ** 2 + (obs[..., 6 + h] - obs[..., 2]) ** 2)


def _ended(status):
    # complete: the run's duration is up (truncated); fenced, failed, overrun, interrupted: the
    # episode ended in a state of its own (terminated).
    return _ENDED.get(status, (True, False))


class VectorEnv:
    """N robots stepped together, each on its own C++ thread, each from its own scenario (domain
    randomisation: a list of Scenario objects or files).

        env = tracklab.VectorEnv([s.set({"robot.mass": m}) for m in masses])
        obs, info = env.reset()              # obs: (N, len(OBS_FIELDS))
        obs, reward, terminated, truncated, info = env.step(actions)   # actions: (N, 2)

    actions are (v_cmd, w_cmd) per robot, m/s and rad/s, or (v_cmd, w_cmd, v_ref, w_ref) as a
    compute() returns them; the run's caps apply. A robot whose episode has ended keeps its last
    observation and ignores its actions until reset(). reward: minus the squared position error
    against the reference at t. info: a list of dicts (n, status, error, truth: the simulated
    ground truth x, y, theta, v, w, or None). Each episode writes the run's files (log.csv,
    metrics.json, run.yaml) into out/<i>/ (default: a temporary folder): result(i).
    """

    def __init__(self, scenarios, *, out=None, _dirs=None):
        from . import _scenario
        import numpy as np
        self._runs = None
        self._scenarios = [_scenario(s) for s in scenarios]
        if not self._scenarios:
            raise ValueError("VectorEnv: no scenarios")
        self._tmp = None
        if out is None and _dirs is None:
            self._tmp = _tempfile.TemporaryDirectory(prefix="tracklab-env-")
            out = self._tmp.name
        self._dirs = _dirs or [_os.path.join(_os.fspath(out), str(i))
                               for i in range(len(self._scenarios))]
        self._runs = _core.StepRuns([s._data for s in self._scenarios], self._dirs)
        self.num_envs = len(self._scenarios)
        self.observation_space = Box(np.full(_core.OBS_SIZE, -_math.inf),
                                     np.full(_core.OBS_SIZE, _math.inf))
        self.action_space = None  # known once reset() has built the robots: their caps
        self._status = ["running"] * self.num_envs

    def reset(self, *, seed=None, options=None):
        """Starts every robot's episode again (ending any running one, robot stopped). seed: the
        model backend's noise seed (model.seed), robot i getting seed + i; the simulation is
        deterministic. Returns (obs, infos)."""
        import numpy as np
        scenarios = self._scenarios
        if seed is not None:
            scenarios = [s.set({"model.seed": int(seed) + i}) if s.backend == "model" else s
                         for i, s in enumerate(scenarios)]
        self._runs.reset([s._data for s in scenarios])
        caps = np.array([self._runs.limits(i) for i in range(self.num_envs)])
        self.action_space = Box(-caps, caps)
        obs, infos = self._runs.observe()
        self._status = [i["status"] for i in infos]
        return obs, infos

    def step(self, actions):
        """One control period of every robot: (obs, reward, terminated, truncated, infos)."""
        import numpy as np
        self._runs.step(np.asarray(actions, dtype=float))
        obs, infos = self._runs.observe()
        self._status = [i["status"] for i in infos]
        ended = np.array([_ended(s) for s in self._status], dtype=bool).reshape(-1, 2)
        return obs, _reward(obs), ended[:, 0], ended[:, 1], infos

    def result(self, i=0):
        """Robot i's run once its episode has ended (or after close()): a tracklab.RunResult."""
        from . import RunResult
        if self._status[i] == "running":
            raise RuntimeError(f"robot {i}: its episode is still running")
        return RunResult._from_dir(self._dirs[i], {"status": self._status[i]})

    def close(self):
        """Ends every episode (robots stopped, the runs' files written as interrupted)."""
        if self._runs is not None and self._runs.started:
            self._runs.close()
            self._status = [i["status"] for i in self._runs.observe()[1]]

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass


class Env:
    """One robot stepped from Python, one control period per step(), Gymnasium-shaped:

        env = tracklab.Env(scenario)
        obs, info = env.reset()
        while True:
            obs, reward, terminated, truncated, info = env.step((v, w))
            if terminated or truncated:
                break
        env.result()      # the run's RunResult: log, metrics, files
        env.close()

    obs: numpy vector of OBS_FIELDS (t, x, y, theta, v, w, x_ref[k], y_ref[k]): what compute()
    sees. action: (v_cmd, w_cmd) or (v_cmd, w_cmd, v_ref, w_ref); action_space: the caps.
    truncated: the scenario's duration is up; terminated: the run ended otherwise (fenced,
    failed, ...), info["status"] says which and info["error"] why. info["truth"]: the simulated
    ground truth at obs (None on hardware). See VectorEnv for reward and out.
    """

    def __init__(self, scenario, *, out=None):
        # The run's files straight into `out`, not out/0.
        self._v = VectorEnv([scenario], _dirs=[_os.fspath(out)] if out is not None else None)
        self.observation_space = self._v.observation_space
        self.action_space = None

    def reset(self, *, seed=None, options=None):
        obs, infos = self._v.reset(seed=seed, options=options)
        space = self._v.action_space
        self.action_space = Box(space.low[0], space.high[0])
        return obs[0], infos[0]

    def step(self, action):
        import numpy as np
        obs, reward, terminated, truncated, infos = self._v.step(
            np.asarray(action, dtype=float).reshape(1, -1))
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), infos[0]

    def result(self):
        return self._v.result(0)

    def close(self):
        self._v.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
