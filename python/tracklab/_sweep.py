"""tracklab.sweep: batch experiments over a grid of values and random draws, on threads or any
concurrent.futures.Executor (a process pool, a Dask distributed client)."""

import concurrent.futures as _futures
import json as _json
import os as _os
import pickle as _pickle
import signal as _signal
import sys as _sys
import tempfile as _tempfile

from . import _core, _paths


def _text(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _spec_yaml(scenario, controllers, grid, random, samples, seed, set, keep):
    from . import Scenario, _importable_name
    spec = {"samples": int(samples), "seed": int(seed), "keep": keep}
    overrides = []
    varied = {*(grid or {}), *(random or {}), *(["controller.name"] if controllers else [])}
    if scenario is not None:
        if not isinstance(scenario, Scenario):
            scenario = Scenario.load(scenario)
        if scenario.file:
            spec["config"] = _os.path.abspath(scenario.file)
        # The scenario is where the runs start: a key it sets and the grid or the draws vary
        # takes the varied values (and controller.name the listed controllers).
        overrides += [o for o in scenario.overrides if o.partition("=")[0].strip() not in varied]
    overrides += list(set or [])
    if overrides:
        spec["set"] = overrides
    if controllers:
        spec["controllers"] = [_importable_name(c, "sweep") for c in controllers]
    if grid:
        spec["grid"] = {k: (v if isinstance(v, str) else [_text(x) for x in v])
                        for k, v in dict(grid).items()}
    if random:
        rnd = {}
        for k, v in dict(random).items():
            if isinstance(v, str):
                rnd[k] = v
            else:
                dist, a, b = v
                rnd[k] = f"{dist}({_text(float(a))},{_text(float(b))})"
        spec["random"] = rnd
    # JSON is YAML: the spec parser reads it as it reads a sweep file.
    return _json.dumps(spec)


class _worker_path:
    # Python controllers run in worker processes (the tracklab program with its own
    # interpreter): they import the classes from this process's sys.path, given as PYTHONPATH.
    def __enter__(self):
        self._saved = _os.environ.get("PYTHONPATH")
        _os.environ["PYTHONPATH"] = ":".join(p for p in [*_sys.path] if p)
        return self

    def __exit__(self, *exc):
        if self._saved is None:
            del _os.environ["PYTHONPATH"]
        else:
            _os.environ["PYTHONPATH"] = self._saved


def _signal_text(sig):
    try:
        name = _signal.Signals(sig).name
    except ValueError:
        return f"signal {sig}"
    return f"signal {sig} ({name}: {_signal.strsignal(sig)})"


def run_point_task(spec_yaml, index, models, runs_dir, keep, diverged):
    """One sweep point in a worker (process or machine): everything it needs comes as plain,
    picklable values; the point is rebuilt from the spec.

    The point runs in a child process of the worker (fork, where there is one): a plugin that
    crashes, exits or aborts ends that child, and the point is a failed row naming the signal or
    exit code, instead of the worker dying and the executor (a ProcessPoolExecutor's
    BrokenProcessPool) losing every row."""
    if not hasattr(_os, "fork"):
        return _core.sweep_run_point(spec_yaml, index, models, runs_dir, keep, diverged)
    read_end, write_end = _os.pipe()
    pid = _os.fork()
    if pid == 0:  # the child: run the point, send its row, and end without cleanup
        code = 0
        try:
            _os.close(read_end)
            import faulthandler  # a crash here is the row's to report, not a traceback's
            faulthandler.disable()
            row = _core.sweep_run_point(spec_yaml, index, models, runs_dir, keep, diverged)
            data = _pickle.dumps(row)
            with _os.fdopen(write_end, "wb") as out:
                out.write(data)
        except BaseException as e:  # a bad point's ValueError: it reaches the caller as such
            code = 3
            try:
                _os.write(write_end, _pickle.dumps(("raise", e)))
            except BaseException:
                pass
        finally:
            _os._exit(code)
    _os.close(write_end)
    with _os.fdopen(read_end, "rb") as inp:
        data = inp.read()
    _, status = _os.waitpid(pid, 0)
    if data:
        row = _pickle.loads(data)
        if isinstance(row, tuple) and row[0] == "raise":
            raise row[1]
        return row
    if _os.WIFSIGNALED(status):
        sig = _os.WTERMSIG(status)
        error = "the run's process was killed by " + _signal_text(sig)
        if sig == _signal.SIGKILL:
            error += " (out of memory, or killed from outside)"
    else:
        error = (f"the run's process exited with code {_os.waitstatus_to_exitcode(status)} "
                 "before reporting its result")
    return {"status": "failed", "error": error, "metrics": {}}


def map_points(executor, spec_yaml, indices, models, runs_dir, keep, diverged):
    """Yields (index, row) as the executor finishes each point (called by the C++ runner)."""
    if hasattr(executor, "get_executor") and not isinstance(executor, _futures.Executor):
        executor = executor.get_executor()  # a distributed.Client
    futures = {executor.submit(run_point_task, spec_yaml, i, models, runs_dir, keep, diverged): i
               for i in indices}
    try:
        for f in _futures.as_completed(futures):
            yield futures[f], f.result()
    finally:
        for f in futures:
            f.cancel()


def sweep(scenario=None, *, controllers=None, grid=None, random=None, samples=1, seed=1,
          set=(), keep="none", spec=None, out=None, models=None, executor=None, jobs=0,
          plots=False, frame=None):
    """Runs a batch experiment (as `tracklab sweep`) and returns its rows.

    scenario     the Scenario (or file) every run starts from (its overrides included)
    controllers  controllers compared on the same points (default: the scenario's): plugin
                 names, "python:package.module:Class" names, or tracklab.Controller classes
                 defined in an importable module (they run in worker processes, which import
                 them from this process's sys.path)
    grid         {key: [values] or "LO:HI:N"}: every combination, first key slowest; a key the
                 scenario sets takes the grid's values (as for random)
    random       {key: "uniform(a,b)" | "normal(mu,sd)" | "lognormal(mu,sd)" or (dist, a, b)},
                 drawn `samples` times per grid point from `seed` only
    set          fixed "KEY=VALUE" overrides; keep: which runs keep their folder (all|failed|none)
    spec         a sweep spec file (YAML) instead of the arguments above
    out          folder for runs.csv, summary.csv, sweep.yaml and figures (default: temporary)
    executor     None: `jobs` threads here (0: one per core); else any
                 concurrent.futures.Executor (e.g. ProcessPoolExecutor) or a distributed.Client:
                 each point is submitted as (spec, index), so it pickles to other processes
    frame        return a pandas DataFrame (default: when pandas is installed) or a list of dicts

    Rows are sorted by index: index, controller, grid_point, sample, seed, the varied keys,
    status ("complete" | "failed"), error, and every metric flattened ("ise.truth.e_x", ...).
    The results are identical whatever the executor or job count. Raises ValueError for a bad
    spec (before any run) and KeyboardInterrupt on Ctrl-C (finished rows are kept in out).
    """
    if spec is not None:
        with open(spec) as fh:
            text = fh.read()
        yaml = _core.sweep_spec_yaml(text, _os.fspath(spec),
                                     _os.path.dirname(_os.path.abspath(spec)))
    else:
        yaml = _core.sweep_spec_yaml(
            _spec_yaml(scenario, controllers, grid, random, samples, seed, set, keep), "sweep()",
            _os.getcwd())
    tmp = None
    if out is None:
        tmp = _tempfile.TemporaryDirectory(prefix="tracklab-sweep-")
        out = _os.path.join(tmp.name, "sweep")
    try:
        with _worker_path():
            result = _core.run_sweep(yaml, _os.fspath(out), _os.fspath(models) if models else "",
                                     bool(plots), int(jobs), executor, _paths.EXE)
    finally:
        if tmp:
            tmp.cleanup()
    rows = result["rows"]
    if frame is None or frame:
        try:
            import pandas
        except ImportError:
            if frame:
                raise
            return rows
        return pandas.DataFrame(rows)
    return rows
