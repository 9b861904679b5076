"""`sv-planning benchmark --scheduler / --workers`: problems as tasks on a Dask LocalCluster.

Needs the `dask` extra. Worker processes are real processes, so a test changes what they
run with a worker plugin (installed on every worker present or started later, after a
crash, until it is unregistered): our planners stopping at an iteration count instead of
the time limit, or a problem that kills its worker or always fails.
"""

import json
import os
import socket
import sqlite3
from contextlib import contextmanager

import pytest
from distributed import Client, LocalCluster, WorkerPlugin
from ompl import base as ob

import sv_planning.benchmarking as bm
import sv_planning.benchmarking.runner as runner_mod
import sv_planning.benchmarking.task as task_mod
from sv_planning.cli import main
from sv_planning.errors import PlanningError, SVPlanningError

#: iterations after which our planners stop, on the workers as in this process
ITERATIONS = 3000

QUICK = bm.BenchmarkSettings(scenes=("window",), planners=("rrtconnect",),
                             metrics=("euclidean",), time_limit=1.0, runs=2, references=(),
                             problems=3)  # fmt: skip


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


@pytest.fixture
def client(cluster):
    with Client(cluster, set_as_default=False) as c:
        c.wait_for_workers(2, timeout=120)
        yield c
        if _Patch.name in c.run_on_scheduler(_worker_plugin_names):
            c.unregister_worker_plugin(_Patch.name)


# ---- what the workers run instead, installed with a worker plugin ----------------------------


class _Patch(WorkerPlugin):
    """Runs `install(*args)` on each worker; undoes every patch on teardown."""

    name = "sv-planning-benchmark-test-patch"

    def __init__(self, install, *args):
        self.install, self.args = install, args

    def setup(self, worker):
        self.install(*self.args)

    def teardown(self, worker):
        _restore()


def _worker_plugin_names(dask_scheduler=None):
    return list(dask_scheduler.worker_plugins)


def _restore():
    from sv_planning.planning.planner import MetricPlanner

    solve = getattr(MetricPlanner.solve, "real", None)
    if solve is not None:
        MetricPlanner.solve = solve
    problem = getattr(task_mod.benchmark_problem, "real", None)
    if problem is not None:
        task_mod.benchmark_problem = problem


def _stop_by_count():
    """Our planners stop after ITERATIONS iterations: the outcome cannot depend on time."""
    from sv_planning.planning.planner import MetricPlanner

    _restore()
    real = MetricPlanner.solve

    def solve_by_count(self, ptc):
        stop = ob.PlannerTerminationCondition(lambda: self.counters["iterations"] >= ITERATIONS)
        return real(self, stop)

    solve_by_count.real = real
    MetricPlanner.solve = solve_by_count


def _crash_once_on(name, marker):
    """The first worker to run problem `name` dies when its log is written; the retry runs."""
    _restore()
    real = task_mod.benchmark_problem

    def crashing(item, *args):
        real(item, *args)
        if item.name == name and not os.path.exists(marker):
            open(marker, "w").close()
            os._exit(1)  # the log is on the worker's disk; its text never leaves

    crashing.real = real
    task_mod.benchmark_problem = crashing


def _always_fail_on(name):
    _restore()
    real = task_mod.benchmark_problem

    def failing(item, *args):
        if item.name == name:
            raise RuntimeError(f"test failure on {item.name}")
        return real(item, *args)

    failing.real = real
    task_mod.benchmark_problem = failing


@contextmanager
def _here(install, *args):
    """`install` in this process (the serial benchmark's), undone on exit."""
    install(*args)
    try:
        yield
    finally:
        _restore()


def _runs(db):
    """{(problem, planner): [(sampler seed, solved, collision checks) of each run]}."""
    con = sqlite3.connect(db)
    query = (
        "select e.name, p.name, r.sampler_seed, r.solved, r.collision_checks from runs r"
        " join experiments e on r.experimentid = e.id"
        " join plannerConfigs p on r.plannerid = p.id order by r.id"
    )
    runs: dict = {}
    for problem, planner, *run in con.execute(query):
        runs.setdefault((problem, planner), []).append(tuple(run))
    con.close()
    return runs


def _experiments(db):
    con = sqlite3.connect(db)
    rows = con.execute("select name, workers, host from experiments order by id").fetchall()
    con.close()
    return rows


# ---- tests -----------------------------------------------------------------------------------


def test_the_cluster_runs_the_serial_runs(client, tmp_path):
    # common random numbers and a count termination: every run is a function of its seed
    settings = bm.BenchmarkSettings(scenes=("window",), planners=("rrtconnect", "rrt"),
                                    metrics=("euclidean", "sv"), runs=2, time_limit=60.0,
                                    problems=3, references=())  # fmt: skip
    with _here(_stop_by_count):
        serial = bm.run_benchmark("lshape", settings, out=tmp_path / "serial", progress=False)
    client.register_plugin(_Patch(_stop_by_count))
    on_cluster = bm.run_benchmark(
        "lshape", settings, out=tmp_path / "cluster", scheduler=client, progress=False
    )
    assert on_cluster.workers == 2 and serial.workers == 1 and not on_cluster.failed
    expected, got = _runs(serial.database), _runs(on_cluster.database)
    assert len(expected) == 3 * 4 and all(len(r) == 2 for r in expected.values())
    assert got == expected
    assert {r[1] for runs in got.values() for r in runs} == {1}  # solved, within the count
    # the database's experiments come in the problems' order, whichever finished first
    assert [e[0] for e in _experiments(on_cluster.database)] == [
        f"lshape-window-{k}" for k in range(3)
    ]
    assert {e[1:] for e in _experiments(on_cluster.database)} == {(2, socket.gethostname())}
    assert {e[1] for e in _experiments(serial.database)} == {1}


def test_a_worker_killed_mid_problem_is_rerun_and_counted_once(client, tmp_path):
    marker = tmp_path / "crashed"
    client.register_plugin(_Patch(_crash_once_on, "window-1", str(marker)))
    out = tmp_path / "bench"
    run = bm.run_benchmark("lshape", QUICK, out=out, scheduler=client, progress=False)
    assert marker.exists(), "no worker died: the test did not test anything"
    assert not run.failed and run.resumed == []
    assert sorted(p.name for p in out.glob("*.log")) == [f"lshape-window-{k}.log" for k in range(3)]
    assert not list(out.glob("*.partial"))
    runs = _runs(run.database)
    assert sorted(runs) == [(f"lshape-window-{k}", "geometric_RRTConnect[euclidean]")
                            for k in range(3)]  # fmt: skip
    assert all(len(r) == 2 for r in runs.values())  # the dead worker's runs are not there
    assert runs[("lshape-window-1", "geometric_RRTConnect[euclidean]")][0][0] == bm.run_seed(
        "window-1", 0
    )

    # resume: a log deleted is run again, the complete ones are not
    client.unregister_worker_plugin(_Patch.name)
    (out / "lshape-window-2.log").unlink()
    first = (out / "lshape-window-0.log").read_bytes()
    again = bm.run_benchmark("lshape", QUICK, out=out, scheduler=client, progress=False)
    assert again.resumed == ["window-0", "window-1"] and not again.failed
    assert (out / "lshape-window-0.log").read_bytes() == first
    assert sorted(_runs(again.database)) == sorted(runs)
    assert all(len(r) == 2 for r in _runs(again.database).values())


def test_a_problem_failing_for_good_is_reported_and_the_rest_finish(cluster, client, tmp_path,
                                                                    capsys):  # fmt: skip
    client.register_plugin(_Patch(_always_fail_on, "window-1"))
    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--problems", "3",
            "--planners", "rrtconnect", "--metrics", "euclidean", "--runs", "1", "--time", "1",
            "--no-reference", "--out", str(out), "--quiet", "--json",
            "--scheduler", cluster.scheduler_address]  # fmt: skip
    assert main(args) == 1
    captured = capsys.readouterr()
    assert "failed: 1 problem(s) failed on every attempt" in captured.err
    assert "window seed 1: it raised RuntimeError: test failure on window-1 on all 3" in (
        captured.err
    )
    result = json.loads(captured.out.strip().splitlines()[-1])
    assert result["failed"] == [
        {"problem": "window seed 1", "reason": result["failed"][0]["reason"]}
    ]
    assert result["workers"] == 2
    assert [r["runs"] for r in result["summary"]] == [2]  # the other two problems
    listed = json.loads((out / "failed.json").read_text())
    assert [(f["source"], f["name"]) for f in listed] == [("window seed 1", "window-1")]
    assert [e[0] for e in _experiments(out / "lshape.db")] == ["lshape-window-0",
                                                                "lshape-window-2"]  # fmt: skip

    client.unregister_worker_plugin(_Patch.name)
    assert main(args) == 0  # the same command runs what failed, and only that
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["resumed"] == ["window-0", "window-2"] and result["failed"] == []
    assert not (out / "failed.json").exists()
    assert [e[0] for e in _experiments(out / "lshape.db")] == [
        f"lshape-window-{k}" for k in range(3)
    ]


def test_workers_starts_a_local_cluster_of_that_many(client, tmp_path, monkeypatch, capsys):
    # a stand-in for the LocalCluster --workers starts: the module's, already running
    asked = []

    @contextmanager
    def local_cluster(workers, what, error):
        asked.append(workers)
        yield client

    monkeypatch.setattr(runner_mod, "local_cluster", local_cluster)
    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--planners", "rrtconnect",
            "--metrics", "euclidean", "--runs", "1", "--time", "1", "--no-reference",
            "--out", str(out), "--quiet", "--workers", "2"]  # fmt: skip
    assert main(args) == 0
    assert asked == [2]
    assert "2 Dask worker(s)" in capsys.readouterr().out
    assert _experiments(out / "lshape.db") == [("lshape-window", 2, socket.gethostname())]
    assert main(args[:-1] + ["1"]) == 0  # one worker: this process, no cluster
    assert asked == [2]


def test_workers_that_share_cores_are_warned_about():
    from sv_planning.benchmarking import check_workers

    class Cluster:  # three one-thread workers on a 2-core host, one of 4 threads elsewhere
        def wait_for_workers(self, n, timeout):
            pass

        def nthreads(self):
            return {"tcp://a:1": 1, "tcp://a:2": 1, "tcp://a:3": 1, "tls://b:1": 4}

        def run(self, function, on_error):
            return {"tcp://a:1": 2, "tcp://a:2": 2, "tcp://a:3": 2, "tls://b:1": 8}

    with pytest.warns(RuntimeWarning) as warned:
        assert check_workers(Cluster()) == 4
    messages = [str(w.message) for w in warned]
    assert any("3 Dask workers share the 2 cores of a" in m for m in messages)
    assert any("tls://b:1 have several threads" in m for m in messages)
    assert not any("of b" in m for m in messages)


def test_bad_cluster_arguments(tmp_path, capsys):
    with pytest.raises(PlanningError, match="pass one of the two"):
        bm.run_benchmark("lshape", QUICK, out=tmp_path / "b", workers=2,
                         scheduler="tcp://127.0.0.1:8786", progress=False)  # fmt: skip
    for bad in (0, -1, 1.5):
        with pytest.raises(PlanningError, match="workers must be a positive integer"):
            bm.run_benchmark("lshape", QUICK, out=tmp_path / "b", workers=bad, progress=False)
    with pytest.raises(PlanningError, match="cannot reach a Dask scheduler") as raised:
        bm.run_benchmark("lshape", QUICK, out=tmp_path / "b", scheduler="no-port-here",
                         scheduler_timeout=1, progress=False)  # fmt: skip
    assert isinstance(raised.value, SVPlanningError)
    assert not (tmp_path / "b").exists()
    args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--out", str(tmp_path / "b")]
    assert main(args + ["--scheduler", "no-port-here", "--quiet"]) == 2
    assert "cannot reach a Dask scheduler at 'no-port-here'" in capsys.readouterr().err


def test_a_problem_runs_on_one_thread_and_the_limits_are_restored(tmp_path, monkeypatch):
    import torch
    from threadpoolctl import threadpool_info

    seen = []

    def record(*args):
        seen.append((torch.get_num_threads(), {p["num_threads"] for p in threadpool_info()}))

    monkeypatch.setattr(task_mod, "_benchmark_problem_now", record)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        task_mod.benchmark_problem(None, tmp_path / "log", None, None, None, False, 1)
        assert seen == [(1, {1})]  # torch's pool, and every BLAS and OpenMP pool
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)
