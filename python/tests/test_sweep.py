# tracklab.sweep: the same rows whatever runs the points: threads here, a process pool, or a
# local Dask cluster of two worker processes (each point pickled as spec + index).
import concurrent.futures
import os

import pytest

import tracklab

GRID = {"controller.k_x": [0.6, 0.9]}


def rows_of(square, **kw):
    s = tracklab.Scenario.load(square).set(duration=2)
    return tracklab.sweep(s, grid=GRID, frame=False, **kw)


def comparable(rows):
    return [{k: v for k, v in r.items()} for r in rows]


@pytest.fixture(scope="module")
def threaded(square):
    return rows_of(square, jobs=2)


def test_rows_on_threads(threaded):
    assert [r["index"] for r in threaded] == [0, 1]
    assert [r["controller.k_x"] for r in threaded] == ["0.6", "0.9"]
    assert all(r["status"] == "complete" for r in threaded)
    # Different gains, different runs: the rows are not copies of one.
    assert threaded[0]["ise.truth.e_x"] != threaded[1]["ise.truth.e_x"]


def test_a_dataframe_when_pandas_is_there(square):
    pd = pytest.importorskip("pandas")
    df = tracklab.sweep(tracklab.Scenario.load(square).set(duration=1), grid=GRID)
    assert isinstance(df, pd.DataFrame) and list(df["index"]) == [0, 1]


def test_a_process_pool_gives_the_same_rows(square, threaded):
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        assert comparable(rows_of(square, executor=pool)) == comparable(threaded)


def test_a_crashing_run_in_a_process_pool_is_a_failed_row(square):
    # Each point runs in a child of the pool's worker: a segfault or an _exit(0) in the plugin
    # ends that child, not the worker, so the pool is not broken and every row comes back.
    faulty = os.environ.get("TRACKLAB_FAULTY_PLUGIN")
    if not faulty:
        pytest.skip("TRACKLAB_FAULTY_PLUGIN not set (run through ctest)")
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        rows = tracklab.sweep(tracklab.Scenario.load(square).set(duration=1),
                              controllers=[faulty], set=["controller.x=0.2"],
                              grid={"controller.mode": ["ok", "segv", "exit0"]},
                              executor=pool, frame=False)
    assert [r["status"] for r in rows] == ["complete", "failed", "failed"]
    assert "the run's process was killed by signal 11 (SIGSEGV" in rows[1]["error"]
    assert "the run's process exited with code 0 before reporting its result" in rows[2]["error"]


def test_a_dask_cluster_gives_the_same_rows(square, threaded):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert comparable(rows_of(square, executor=client)) == comparable(threaded)


def test_a_bad_spec_is_refused_before_any_run(square):
    with pytest.raises(ValueError):
        tracklab.sweep(tracklab.Scenario.load(square), grid={"controller.k_x": []})
    class Local(tracklab.Controller):  # its runs could not import it by name
        pass

    with pytest.raises(ValueError, match="top level of an importable module"):
        tracklab.sweep(tracklab.Scenario.load(square), controllers=[Local])
