"""tracklab from Python: the same runs as the ``tracklab`` command, in-process.

    import tracklab
    s = tracklab.Scenario.load("worlds/paper-square.yaml").set({"controller.k_x": 0.8})
    r = tracklab.run(s)            # the GIL is released while it runs
    r.log["x"], r.log["t"]         # numpy arrays, one per log.csv column
    r.metrics["ise"]["truth"]["e_x"]
    r.save("runs/sq")              # log.csv, metrics.json, run.yaml, as `tracklab run` writes them

Also: compare() (controllers side by side, plugins and Python ones), identify() (the FOPDT
reaction-curve experiment), controllers() (the plugins and their parameters), serve() (the
simulated robot over ARCOS), sweep() (batch experiments) and Controller (write one in Python).
SI units throughout. Bad input raises ValueError, a failed run RunError (a RuntimeError), and
Ctrl-C during a run stops the robot and raises KeyboardInterrupt.
"""

import io as _io
import json as _json
import math as _math
import os as _os
import tempfile as _tempfile
import time as _time

from . import _paths


def _prepend_env(var, value):
    # The caller's setting wins; this package's folder is searched after it.
    current = _os.environ.get(var, "")
    parts = [p for p in current.split(":") if p]
    if value not in parts:
        parts.append(value)
    _os.environ[var] = ":".join(parts)


# The library looks next to the running executable, which is the Python interpreter here: point it
# at this build's (or this install's) data and plugins instead.
if not _os.environ.get("TRACKLAB_DATA_PATH"):
    _os.environ["TRACKLAB_DATA_PATH"] = _paths.DATA_DIR
_prepend_env("TRACKLAB_PLUGIN_PATH", _paths.PLUGIN_DIR)

from . import _core  # noqa: E402  (after the environment above: the library reads it)

Input = _core.Input

__all__ = [
    "Scenario", "Controller", "Param", "Input", "RunResult", "RunError", "Comparison",
    "Identification", "Server", "run", "compare", "identify", "controllers", "serve", "sweep",
    "data_root", "Env", "VectorEnv", "Box", "OBS_FIELDS",
]


def data_root():
    """The folder holding robots/ and worlds/ (TRACKLAB_DATA_PATH, set by this package if unset)."""
    return _core.data_root()


# ---------------------------------------------------------------------------------------------
# Scenarios


def _format_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)  # shortest round-trip digits: the same double on the C++ side
    if isinstance(v, _os.PathLike):
        return _os.fspath(v)
    return str(v)


class Scenario:
    """A run's scenario: robot, world, trajectory, controller and its parameters, timing, backend.

    Immutable: set() returns a new scenario. Load one with Scenario.load(path) (a worlds/*.yaml or
    a run.yaml); Scenario() is the defaults. Keys are those of the YAML file in dotted form, as
    the command's --set takes them ("controller.k_x", "trajectory.size", "duration", "T",
    "backend", "pose_source", "initial_offset.y", ...). Invalid values raise ValueError naming
    the file, line and key.
    """

    def __init__(self, file=None, overrides=()):
        self._file = _os.fspath(file) if file else ""
        self._overrides = tuple(overrides)
        self._data = _core.load_scenario(self._file, list(self._overrides))

    @classmethod
    def load(cls, path=None):
        """Loads a scenario file; a relative path is tried against the working folder first,
        then the data folder (data_root()), so "worlds/paper-square.yaml" works anywhere."""
        if path is None:
            return cls()
        path = _os.fspath(path)
        if not _os.path.isabs(path) and not _os.path.exists(path):
            for root in _os.environ.get("TRACKLAB_DATA_PATH", "").split(":"):
                candidate = _os.path.join(root, path)
                if root and _os.path.exists(candidate):
                    path = candidate
                    break
        return cls(_os.path.abspath(path) if _os.path.exists(path) else path)

    def set(self, values=None, **keys):
        """A copy with keys overridden: set({"controller.k_x": 0.8}) or set(duration=5).
        Numbers keep their exact value; booleans become true/false."""
        items = list((values or {}).items()) + list(keys.items())
        overrides = [f"{k}={_format_value(v)}" for k, v in items]
        return Scenario(self._file or None, self._overrides + tuple(overrides))

    @property
    def file(self):
        """The file it was loaded from ("" for the defaults)."""
        return self._file

    @property
    def overrides(self):
        """The "key=value" overrides applied to the file, in order."""
        return self._overrides

    controller = property(lambda self: self._data.controller, doc="controller name or path")
    controller_params = property(lambda self: dict(self._data.controller_params),
                                 doc="controller.<param> values as written")
    trajectory = property(lambda self: self._data.trajectory, doc="trajectory name")
    trajectory_params = property(lambda self: dict(self._data.trajectory_params),
                                 doc="trajectory parameters, defaults filled in")
    T = property(lambda self: self._data.T, doc="control period, s")
    duration = property(lambda self: self._data.duration, doc="run length, s")
    backend = property(lambda self: self._data.backend, doc="sim (Bullet), model (the FOPDT plant) or arcos (a robot or serve)")
    pose_source = property(lambda self: self._data.pose_source, doc="odometry or truth")

    def to_yaml(self):
        """The fully resolved scenario as the run.yaml a run writes."""
        return self._data.to_yaml()

    def __getstate__(self):
        return {"file": self._file, "overrides": self._overrides}

    def __setstate__(self, state):
        self.__init__(state["file"] or None, state["overrides"])

    def __eq__(self, other):
        return isinstance(other, Scenario) and self.to_yaml() == other.to_yaml()

    def __repr__(self):
        return (f"Scenario({self._file!r}, controller={self.controller!r}, "
                f"trajectory={self.trajectory!r}, duration={self.duration!r}, "
                f"overrides={list(self._overrides)!r})")


def _scenario(s):
    if isinstance(s, Scenario):
        return s
    if s is None or isinstance(s, (str, _os.PathLike)):
        return Scenario.load(s)
    raise TypeError(f"expected a tracklab.Scenario or a scenario file, got {type(s).__name__}")


# ---------------------------------------------------------------------------------------------
# Controllers written in Python


class Param:
    """One parameter a Python controller declares, checked by the host like a plugin's.

    default: its value when the scenario does not set controller.<name>; min, max: the range
    (inclusive unless min_open / max_open); unit and help: shown by tracklab; choices: names,
    in which case the value is one of them (the scenario writes the name).
    """

    def __init__(self, default, min=-_math.inf, max=_math.inf, unit="1", help="", *,
                 choices=None, min_open=False, max_open=False):
        self.choices = list(choices) if choices else None
        if self.choices and isinstance(default, str):
            default = self.choices.index(default)
        self.default, self.min, self.max = float(default), float(min), float(max)
        self.unit, self.help = unit, help
        self.min_open, self.max_open = min_open, max_open

    @classmethod
    def of(cls, spec):
        """A Param from a declaration: a Param, a number, or (default[, min, max[, unit[, help]]])."""
        if isinstance(spec, Param):
            return spec
        if isinstance(spec, (int, float)):
            return cls(spec)
        return cls(*spec)

    def __repr__(self):
        return (f"Param({self.default!r}, {self.min!r}, {self.max!r}, {self.unit!r}, "
                f"{self.help!r})")


class Controller:
    """Base class of a tracking controller written in Python, hosted by the same run loop as the
    plugins (through the plugin table, so parameters and outputs get the same checks).

    Class attributes:
      name     what scenarios and tables call it (default: the class name)
      summary  one line
      params   {name: Param or (default, min, max, unit, help)}: controller.<name> in a scenario

    Before reset() the host sets, on the instance: T (control period, s), v_max (m/s), w_max
    (rad/s), and one attribute per declared parameter with its value; then calls configure().

    Implement:
      reset()          back to the state after configure (runs must repeat exactly)
      compute(inp)     inp is a tracklab.Input (n, t, x, y, theta, v, w, and over the
                       reference horizon, inp.horizon long (controller.horizon, default 4):
                       x_ref, y_ref, heading_ref, speed_ref, turn_rate_ref, curvature_ref);
                       return (v_cmd, w_cmd) or (v_cmd, w_cmd, v_ref, w_ref), m/s and rad/s.
                       An exception fails the run (RunError); a NaN is rejected by the host.
    """

    name = None
    summary = ""
    params = {}

    @classmethod
    def controller_name(cls):
        """The name the host and the outputs use."""
        return cls.name or cls.__name__

    def configure(self):
        """Called after the parameters, T, v_max and w_max are set; before reset()."""

    def reset(self):
        """Returns the controller to its state after configure()."""

    def compute(self, inp):
        """One control period: returns (v_cmd, w_cmd[, v_ref, w_ref])."""
        raise NotImplementedError(f"{type(self).__name__}.compute()")

    # The host's side (python/python_controller.cpp).
    def _tl_param_table(self):
        rows = []
        for pname, spec in dict(type(self).params).items():
            if hasattr(Controller, pname) or pname in ("T", "v_max", "w_max"):
                raise ValueError(f"parameter {pname!r} clashes with a tracklab.Controller attribute")
            p = Param.of(spec)
            flags = (1 if p.min_open else 0) | (2 if p.max_open else 0)
            choices = "|".join(p.choices) if p.choices else None
            rows.append((pname, p.default, p.min, p.max, p.unit, p.help, choices, flags))
        return rows

    def _tl_configure(self, values, T, v_max, w_max):
        self.T, self.v_max, self.w_max = T, v_max, w_max
        for (pname, spec), value in zip(dict(type(self).params).items(), values):
            p = Param.of(spec)
            setattr(self, pname, p.choices[int(value)] if p.choices else value)
        self.configure()


def _controller_entry(c):
    """(name, instance or None) of a controller given as a name, a class or an instance."""
    if isinstance(c, str):
        return c, None
    if isinstance(c, type) and issubclass(c, Controller):
        c = c()
    if isinstance(c, Controller):
        name = type(c).controller_name()
        if "/" in name or name.endswith(".so") or not name:
            raise ValueError(f"controller name {name!r}: must be a plain name, not a path")
        return name, c
    raise TypeError(f"expected a controller name, a tracklab.Controller subclass or instance, "
                    f"got {c!r}")


def _importable_name(c, what):
    """A controller's name for work that may run in another process: a plugin's name, or
    "python:module:Class" of a tracklab.Controller class (not an instance: each run makes its
    own), which must be importable by that name."""
    if isinstance(c, str):
        return c
    if isinstance(c, type) and issubclass(c, Controller):
        module, qualname = c.__module__, c.__qualname__
        if module == "__main__" or "<locals>" in qualname:
            raise ValueError(f"{what}: controller class {qualname!r} must be defined at the top "
                             f"level of an importable module (not in {module!r}): its runs "
                             "import it in worker processes")
        return f"python:{module}:{qualname}"
    raise TypeError(f"{what}: expected a controller name or a tracklab.Controller subclass, "
                    f"got {c!r}")


def controllers():
    """The controller plugins found (TRACKLAB_PLUGIN_PATH, then the build's or install's), each a
    dict: name, summary, path, params (name, default, min, max, unit, help, choices, range) and
    error (non-empty if the file failed to load)."""
    return _core.list_controllers()


# ---------------------------------------------------------------------------------------------
# Runs


def _read_log(data):
    import numpy as np
    text = data.decode()
    header, _, body = text.partition("\n")
    names = header.split(",")
    if not body.strip():
        return {n: np.empty(0) for n in names}
    # Empty fields are quantities the backend lacks (no ground truth on hardware): NaN.
    table = np.genfromtxt(_io.StringIO(body), delimiter=",", dtype=float, ndmin=2)
    return {n: table[:, i].copy() for i, n in enumerate(names)}


_RUN_FILES = ("log.csv", "metrics.json", "run.yaml")


class RunResult:
    """One run: its status, log and metrics, and the files it wrote.

    status      "complete", "interrupted" or "failed"
    log         {column: numpy array} of log.csv (t, x_ref, y_ref, x, y, theta, v, w, v_ref,
                w_ref, v_cmd, w_cmd, x_true, ..., SI units)
    metrics     metrics.json as a dict (ise/iae per source, interrupted, samples, ...)
    scenario    the run.yaml text (the fully resolved scenario)
    files       extra files written (video, snapshots, figures)
    """

    def __init__(self, raw, info):
        self._raw = raw  # file name -> bytes, exactly as written
        self.status = info.get("status", "unknown")
        self.error = info.get("error", "")
        self.controller = info.get("controller", "")
        self.files = list(info.get("files", []))
        self._log = None
        self.metrics = _json.loads(raw["metrics.json"]) if "metrics.json" in raw else {}
        self.scenario = raw.get("run.yaml", b"").decode()

    @classmethod
    def _from_dir(cls, d, info):
        raw = {}
        for f in _RUN_FILES:
            p = _os.path.join(d, f)
            if _os.path.exists(p):
                with open(p, "rb") as fh:
                    raw[f] = fh.read()
        return cls(raw, info)

    @property
    def log(self):
        """{column: numpy array}, one per log.csv column."""
        if self._log is None:
            self._log = _read_log(self._raw.get("log.csv", b""))
        return self._log

    @property
    def complete(self):
        return self.status == "complete"

    def save(self, out):
        """Writes log.csv, metrics.json and run.yaml into folder `out` (created), byte for byte
        what `tracklab run --out` writes for the same scenario. Returns the folder."""
        _os.makedirs(out, exist_ok=True)
        for f, data in self._raw.items():
            tmp = _os.path.join(out, f + ".tmp")
            with open(tmp, "wb") as fh:
                fh.write(data)
            _os.replace(tmp, _os.path.join(out, f))
        return out

    def __repr__(self):
        n = len(self.log.get("t", ())) if "log.csv" in self._raw else 0
        return f"<RunResult {self.controller} {self.status}, {n} periods>"


class RunError(RuntimeError):
    """A run that failed (controller or backend error): the robot was stopped; .result holds the
    log up to that point."""

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


def _recording(video, snapshots, camera, resolution, fps, plots):
    return _core.RecordingOptions(video=_os.fspath(video) if video else "",
                                  snapshots=list(snapshots or []), camera=camera,
                                  resolution=resolution, fps=int(fps), plots=bool(plots))


class _OutDir:
    # The caller's folder, or a temporary one whose files are read back and then removed.
    def __init__(self, out):
        self.out = _os.fspath(out) if out else None
        self._tmp = None

    def __enter__(self):
        if self.out:
            return self.out
        self._tmp = _tempfile.TemporaryDirectory(prefix="tracklab-")
        return self._tmp.name

    def __exit__(self, *exc):
        if self._tmp:
            self._tmp.cleanup()


def run(scenario, controller=None, *, out=None, models=None, video=None, snapshots=(),
        camera="top-down", resolution="1280x720", fps=30, plots=False, connect=None, serial=None,
        dry_run=False, lockstep=False):
    """Runs one scenario to its end and returns a RunResult; the GIL is released meanwhile.

    scenario    a Scenario (or a scenario file)
    controller  None (the scenario's controller.name), a plugin name or path, or a
                tracklab.Controller subclass or instance (parameters from controller.<name>)
    out         folder for log.csv, metrics.json, run.yaml (default: kept in memory only;
                RunResult.save() writes them later)
    models      a `tracklab identify` YAML for the controller's FOPDT parameters
    video, snapshots, camera, resolution, fps: record the run (simulation only), as
                `tracklab run --video FILE.mp4 --snapshot T:FILE.png ...`
    plots       also draw the command's figures into `out`
    connect, serial, dry_run: for backend "arcos": HOST:PORT, a serial device, or print only
    lockstep    for backend "arcos" against `tracklab serve --lockstep`: the server steps its
                physics only when told, as `tracklab run --lockstep`

    Raises ValueError for a bad scenario, parameter or option (nothing is run), RunError
    (RuntimeError) for a run that failed, and KeyboardInterrupt on Ctrl-C, after stopping the
    robot and writing the outputs (the exception's .result holds them).
    """
    s = _scenario(scenario)
    pyc = {}
    if controller is not None:
        name, instance = _controller_entry(controller)
        s = s.set({"controller.name": name})
        if instance is not None:
            pyc[name] = instance
    backend = _core.BackendOptions(serial=serial or "", connect=connect or "",
                                   dry_run=bool(dry_run), lockstep=bool(lockstep))
    rec = _recording(video, snapshots, camera, resolution, fps, plots)
    with _OutDir(out) as d:
        try:
            info = _core.run(s._data, d, _os.fspath(models) if models else "", backend, rec, pyc)
        except KeyboardInterrupt as e:
            if _os.path.exists(_os.path.join(d, "metrics.json")):
                e.result = RunResult._from_dir(d, {"status": "interrupted",
                                                   "controller": s.controller})
            raise
        result = RunResult._from_dir(d, info)
    if result.status == "interrupted":
        err = KeyboardInterrupt("run interrupted")
        err.result = result
        raise err
    if result.status == "failed":
        where = f"; the log up to this point is in {out}" if out else ""
        raise RunError(f"{result.error} (the robot was stopped{where})", result)
    return result


class Comparison:
    """Controllers run side by side on one scenario (tracklab compare).

    runs      {controller: RunResult}
    ise       ise.json as a dict (per controller, odometry and truth: e_x, e_y, e_v, e_w)
    complete  every run ran to its end
    files     video and figures written
    """

    def __init__(self, d, info):
        self.runs = {}
        for col in info["columns"]:
            self.runs[col["controller"]] = RunResult._from_dir(col["dir"], col)
        self._raw = {}
        for f in ("ise.csv", "ise.json"):
            with open(_os.path.join(d, f), "rb") as fh:
                self._raw[f] = fh.read()
        self.ise = _json.loads(self._raw["ise.json"])
        self.complete = info["complete"]
        self.files = list(info["files"])
        self._tables = {False: info["table_odometry"], True: info["table_truth"]}

    def table(self, truth=True):
        """The ISE table as `tracklab compare` prints it (ground truth or odometry)."""
        return self._tables[bool(truth)]

    def save(self, out):
        """Writes ise.csv, ise.json and each run's files into out/<controller>/."""
        _os.makedirs(out, exist_ok=True)
        for f, data in self._raw.items():
            with open(_os.path.join(out, f), "wb") as fh:
                fh.write(data)
        for name, r in self.runs.items():
            r.save(_os.path.join(out, _os.path.splitext(_os.path.basename(name))[0]))
        return out

    def __repr__(self):
        return f"<Comparison {list(self.runs)} {'complete' if self.complete else 'incomplete'}>"


def compare(scenario, controllers, *, out=None, title=None, models=None, video=None,
            snapshots=(), camera="top-down", resolution="1280x720", fps=30, plots=False):
    """Runs the scenario once per controller, side by side in one simulated world, and returns a
    Comparison (ISE table, each run's log and metrics).

    controllers  a list of plugin names or paths and tracklab.Controller subclasses or
                 instances, e.g. ["lacr", MyPurePursuit]; controller.<param> keys of the
                 scenario go to every controller that declares them
    out          folder for ise.csv, ise.json and <controller>/ (default: in memory only)
    video, ...   one video with every robot, as `tracklab compare --video`

    Raises ValueError for bad input, KeyboardInterrupt on Ctrl-C (robots stopped). A failed run
    does not raise: its RunResult says "failed" and Comparison.complete is False.
    """
    s = _scenario(scenario)
    names, pyc = [], {}
    for c in controllers:
        name, instance = _controller_entry(c)
        names.append(name)
        if instance is not None:
            pyc[name] = instance
    rec = _recording(video, snapshots, camera, resolution, fps, plots)
    with _OutDir(out) as d:
        info = _core.compare(title or s.trajectory, s._data, names,
                             _os.fspath(models) if models else "", d, rec, pyc)
        return Comparison(d, info)


# ---------------------------------------------------------------------------------------------
# Identification


class FopdtStep:
    """One channel's step experiment: the model chosen (k, tau, t0), both estimates, and the
    recorded t (s), command and response (m/s or rad/s) as numpy arrays."""

    def __init__(self, d):
        self.k, self.tau, self.t0 = d["k"], d["tau"], d["t0"]
        self.two_point, self.least_squares = d["two_point"], d["least_squares"]
        self.rms_residual = d["rms_residual"]
        self.t, self.command, self.response = d["t"], d["command"], d["response"]

    def __repr__(self):
        return f"FopdtStep(k={self.k:.4g}, tau={self.tau:.4g} s, t0={self.t0:.4g} s)"


class Identification:
    """identify()'s result: .linear and .angular (FopdtStep), .profile (the profile's models),
    .models_yaml (the file `tracklab identify --out` writes)."""

    def __init__(self, d):
        self.linear, self.angular = FopdtStep(d["linear"]), FopdtStep(d["angular"])
        self.profile = d["profile"]
        self.models_yaml = d["models_yaml"]

    def __repr__(self):
        return f"Identification(linear={self.linear!r}, angular={self.angular!r})"


def identify(profile=None, *, v_step=_core.IDENTIFY_DEFAULTS["v_step"],
             w_step=_core.IDENTIFY_DEFAULTS["w_step"], settle=_core.IDENTIFY_DEFAULTS["settle"],
             record=_core.IDENTIFY_DEFAULTS["record"], method="two-point", floor_friction=0.9,
             out=None):
    """The reaction-curve FOPDT identification of the simulated robot (paper, section 4.1): a step
    in v (v_step m/s), then in w (w_step rad/s), each after `settle` s at rest and recorded for
    `record` s, fitted as k e^(-t0 s) / (tau s + 1).

    profile  robot profile YAML (default: the Pioneer 3-DX's)
    method   "two-point" (the paper's reading) or "least-squares"
    out      write the models there (FILE.yaml) and the raw steps to FILE-steps.csv
    Returns an Identification; raises ValueError for bad options.
    """
    steps = ""
    if out:
        out = _os.fspath(out)
        steps = _os.path.splitext(out)[0] + "-steps.csv"
    return Identification(_core.identify(_os.fspath(profile) if profile else "", float(v_step),
                                         float(w_step), float(settle), float(record), method,
                                         float(floor_friction), out or "", steps))


# ---------------------------------------------------------------------------------------------
# Serving the simulation over ARCOS


class Server:
    """The simulated robot(s) served over the ARCOS protocol on TCP, in a background thread until
    stop() (or the end of a with block). ports: one per robot; address(i): "HOST:PORT" for
    run(..., connect=...)."""

    def __init__(self, listen="127.0.0.1:8101", *, robots=1, speed=1.0, profile=None,
                 physics="bullet", name="tracklab", quiet=False, lockstep=False):
        self._s = _core.ServedSimulation(listen, int(robots), float(speed),
                                         _os.fspath(profile) if profile else "", physics, name,
                                         bool(quiet), bool(lockstep))

    ports = property(lambda self: list(self._s.ports), doc="bound TCP port of each robot")
    host = property(lambda self: self._s.host, doc="listening address")

    def address(self, robot=0):
        """HOST:PORT of robot i, for run(..., connect=...)."""
        return f"{self.host}:{self.ports[robot]}"

    def stop(self):
        """Stops serving and waits for the server thread; raises RuntimeError if it failed."""
        self._s.stop()
        if self._s.error:
            raise RuntimeError(f"serve: {self._s.error}")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()

    def __repr__(self):
        return f"<tracklab.Server {self.host} ports {self.ports}>"


def serve(listen="127.0.0.1:8101", *, duration=None, robots=1, speed=1.0, profile=None,
          physics="bullet", name="tracklab", quiet=False, lockstep=False):
    """Serves the simulated robot(s) over ARCOS, as `tracklab serve`.

    listen   ADDR:PORT of the first robot (port 0: any free one); more robots on the next ports
    physics  "bullet" (full simulation) or "firmware" (drive train only)
    speed    simulated seconds per wall-clock second (with lockstep: at most)
    lockstep as `serve --lockstep`: a client that asks for it (run(..., lockstep=True)) holds
             the simulation at each report until it has answered, so a slow client loses nothing
    duration None: returns a running Server (use it in a with block, or call stop());
             a number: serves that many wall-clock seconds (Ctrl-C ends it early), then returns
    """
    server = Server(listen, robots=robots, speed=speed, profile=profile, physics=physics,
                    name=name, quiet=quiet, lockstep=lockstep)
    if duration is None:
        return server
    try:
        _time.sleep(float(duration))
    finally:
        server.stop()
    return None


from ._sweep import sweep  # noqa: E402
from ._env import Env, VectorEnv, Box, OBS_FIELDS  # noqa: E402
