"""The Dask backend of build_dataset / `sv-planning label --scheduler` on a LocalCluster.

Needs the `dask` extra (CI installs `.[dev,dask]`). Worker processes are real processes, so
a test changes what they run with a worker plugin that replaces `label_shard` in the
worker's module, on every worker present or started later (after a crash), until the
plugin is unregistered.
"""

import json
import os
import sys

import numpy as np
import pytest
from distributed import Client, LocalCluster, WorkerPlugin

import sv_planning.learn.dataset as dataset_mod
from sv_planning import SVPlanningError
from sv_planning.cli import main
from sv_planning.learn.dataset import DatasetError, DatasetSpec, build_dataset, load_dataset

SPEC = DatasetSpec(robot="lshape", pairs=230, seed=7, resolution=0.05, steps=10, shard_size=20)


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


@pytest.fixture
def client(cluster):
    with Client(cluster, set_as_default=False) as c:
        c.wait_for_workers(2, timeout=60)
        yield c
        if _Patch.name in c.run_on_scheduler(_worker_plugin_names):
            c.unregister_worker_plugin(_Patch.name)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "d"
    build_dataset(SPEC, out, workers=1, progress=False)
    return out


def _rows(path):
    ds = load_dataset(path)
    return np.hstack([ds.q1, ds.q2, ds.sv[:, None], ds.local[:, None]])


def _manifest(path):
    return json.loads((path / "manifest.json").read_text())


# ---- what the workers run instead of label_shard, installed with a worker plugin -------------


class _Patch(WorkerPlugin):
    """Replaces label_shard on each worker by `install(*args)`; restores it on teardown."""

    name = "sv-planning-test-patch"

    def __init__(self, install, *args):
        self.install, self.args = install, args

    def setup(self, worker):
        self.install(*self.args)

    def teardown(self, worker):
        _restore_label_shard()


def _worker_plugin_names(dask_scheduler=None):
    return list(dask_scheduler.worker_plugins)


def _restore_label_shard():
    real = getattr(dataset_mod.label_shard, "real", None)
    if real is not None:
        dataset_mod.label_shard = real


def _crash_once_on(shard, marker):
    """The first worker to label `shard` dies half-way through it; the retry succeeds."""
    _restore_label_shard()
    real = dataset_mod.label_shard

    def crashing(spec, k, labeler=None):
        if k == shard and not os.path.exists(marker):
            real(spec, k, labeler)  # the work is done, the result never leaves the worker
            open(marker, "w").close()
            os._exit(1)
        return real(spec, k, labeler)

    crashing.real = real
    dataset_mod.label_shard = crashing


def _always_fail_on(shard):
    _restore_label_shard()
    real = dataset_mod.label_shard

    def failing(spec, k, labeler=None):
        if k == shard:
            raise RuntimeError(f"test failure on shard {k}")
        return real(spec, k, labeler)

    failing.real = real
    dataset_mod.label_shard = failing


# ---- tests -----------------------------------------------------------------------------------


def test_same_rows_and_manifest_as_local_backend(cluster, reference, tmp_path):
    out = tmp_path / "d"
    manifest = build_dataset(SPEC, out, scheduler=cluster.scheduler_address, progress=False)
    assert manifest["complete"] and manifest["rows"] == SPEC.pairs
    assert _manifest(out) == _manifest(reference)  # shard checksums included
    np.testing.assert_array_equal(_rows(out), _rows(reference))
    assert not list(out.glob(".*.tmp"))


@pytest.mark.filterwarnings("ignore:mesh .* is not convex")
def test_a_urdf_robot_is_rebuilt_on_the_workers_from_its_spec(client, tmp_path):
    # the UR5 with an SRDF and package folder: nothing a worker could find by name alone
    from sv_planning.robots import RobotSpec, example_robot_data_share

    share = example_robot_data_share()
    ur = share / "example-robot-data" / "robots" / "ur_description"
    robot = RobotSpec(
        urdf=str(ur / "urdf" / "ur5_robot.urdf"),
        srdf=str(ur / "srdf" / "ur5.srdf"),
        package_dirs=(str(share),),
        locked_joints={"wrist_3_joint": 0.0},
    )
    spec = DatasetSpec(robot=robot, pairs=40, resolution=0.1, steps=4, shard_size=10)
    on_cluster = build_dataset(spec, tmp_path / "cluster", scheduler=client, progress=False)
    local = build_dataset(spec, tmp_path / "local", workers=1, progress=False)
    assert on_cluster["shards"] == local["shards"]
    assert on_cluster["spec"]["robot"]["sha256"] == local["robot"]["sha256"]
    # a worker whose files hash otherwise refuses the shard
    stale = DatasetSpec(**{**on_cluster["spec"], "robot": {**on_cluster["spec"]["robot"],
                                                           "sha256": "0" * 64}})  # fmt: skip
    from sv_planning.learn.dataset import label_task
    from sv_planning.robots.spec import RobotChangedError
    from sv_planning.sweep import LABELER_VERSION

    with pytest.raises(RobotChangedError, match="changed since it was described"):
        client.submit(label_task, stale, 0, LABELER_VERSION, pure=False).result()


def test_started_locally_resumed_on_cluster_and_back(client, reference, tmp_path, monkeypatch):
    out = tmp_path / "d"
    real = dataset_mod.label_shard
    calls = {"n": 0}

    def interrupted(spec, k, labeler=None):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return real(spec, k, labeler)

    monkeypatch.setattr(dataset_mod, "label_shard", interrupted)
    with pytest.raises(KeyboardInterrupt):
        build_dataset(SPEC, out, workers=1, progress=False)
    monkeypatch.setattr(dataset_mod, "label_shard", real)
    assert len(_manifest(out)["shards"]) == 3

    # the cluster finishes it, then a shard deleted is relabeled by the local backend
    assert build_dataset(SPEC, out, scheduler=client, progress=False)["complete"]
    (out / "shard-00005.npz").unlink()
    with pytest.warns(UserWarning, match="labeling it again"):
        build_dataset(SPEC, out, workers=1, progress=False)
    assert _manifest(out) == _manifest(reference)
    np.testing.assert_array_equal(_rows(out), _rows(reference))


def test_worker_killed_mid_shard_leaves_nothing_and_retries(client, reference, tmp_path):
    marker = tmp_path / "crashed"
    client.register_plugin(_Patch(_crash_once_on, 4, str(marker)))
    out = tmp_path / "d"
    manifest = build_dataset(SPEC, out, scheduler=client, progress=False)
    assert marker.exists(), "no worker died: the test did not test anything"
    assert manifest["complete"]
    assert sorted(p.name for p in out.iterdir() if p.name.startswith("shard-")) == [
        f"shard-{k:05d}.npz" for k in range(SPEC.shards)
    ]
    assert not list(out.glob(".*.tmp"))
    rows = _rows(out)
    assert len(rows) == SPEC.pairs and len(np.unique(rows, axis=0)) == SPEC.pairs
    np.testing.assert_array_equal(rows, _rows(reference))
    assert _manifest(out) == _manifest(reference)


def test_shard_failing_for_good_keeps_completed_shards(client, reference, tmp_path):
    client.register_plugin(_Patch(_always_fail_on, 2))
    out = tmp_path / "d"
    with pytest.raises(DatasetError, match=r"shard 2 \(shard-00002.npz\) failed.*RuntimeError"):
        build_dataset(SPEC, out, scheduler=client, progress=False)
    partial = _manifest(out)
    assert not partial["complete"] and "shard-00002.npz" not in partial["shards"]
    assert not (out / "shard-00002.npz").exists()
    for name, entry in partial["shards"].items():  # what was recorded is whole
        assert dataset_mod._checksum(out / name) == entry["sha256"]
    client.unregister_worker_plugin(_Patch.name)
    assert build_dataset(SPEC, out, scheduler=client, progress=False)["complete"]
    np.testing.assert_array_equal(_rows(out), _rows(reference))


def test_cli_scheduler(cluster, reference, tmp_path, capsys):
    out = tmp_path / "d"
    args = ["label", "--robot", "lshape", "--pairs", "230", "--seed", "7", "--resolution"]
    args += ["0.05", "--steps", "10", "--shard-size", "20", "--quiet", "--json"]
    assert main([*args, "--out", str(out), "--scheduler", cluster.scheduler_address]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["rows"] == 230
    assert _manifest(out) == _manifest(reference)


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:9", "no-port-here"])
def test_unreachable_scheduler_fails_fast(address, tmp_path):
    with pytest.raises(DatasetError, match="cannot reach a Dask scheduler") as raised:
        build_dataset(SPEC, tmp_path / "d", scheduler=address, scheduler_timeout=1)
    assert isinstance(raised.value, SVPlanningError)  # what the CLI turns into exit status 2
    assert not (tmp_path / "d").exists()


def test_cli_unreachable_scheduler_exit_2(tmp_path, capsys):
    code = main(
        ["label", "--robot", "lshape", "--pairs", "10", "--out", str(tmp_path / "d")]
        + ["--scheduler", "no-port-here"]
    )
    assert code == 2
    assert "cannot reach a Dask scheduler at 'no-port-here'" in capsys.readouterr().err


def test_bad_scheduler_arguments(tmp_path):
    with pytest.raises(DatasetError, match="scheduler must be an address"):
        build_dataset(SPEC, tmp_path / "d", scheduler=8786)
    with pytest.raises(DatasetError, match="pass one of the two"):
        build_dataset(SPEC, tmp_path / "d", workers=2, scheduler="tcp://127.0.0.1:8786")


def test_without_dask_installed(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    with pytest.raises(DatasetError, match=r"pip install 'sv-planning\[dask\]'"):
        build_dataset(SPEC, tmp_path / "d", scheduler="tcp://127.0.0.1:8786")
