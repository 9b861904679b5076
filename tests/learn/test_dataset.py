import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import sv_planning as sv
from sv_planning.learn.dataset import (
    DatasetError,
    DatasetSpec,
    build_dataset,
    load_dataset,
    sample_pairs,
)

SPEC = dict(robot="lshape", pairs=230, seed=7, resolution=0.05, steps=10, shard_size=50)


def _rows(ds):
    return np.hstack([ds.q1, ds.q2, ds.sv[:, None], ds.local[:, None]])


def test_build_and_load(tmp_path):
    spec = DatasetSpec(**SPEC, local_fraction=0.4)
    manifest = build_dataset(spec, tmp_path / "d", workers=1, progress=False)
    assert manifest["complete"] and manifest["rows"] == 230 and len(manifest["shards"]) == 5
    assert manifest["spec"]["resolution"] == 0.05 and manifest["labeler_version"]
    ds = load_dataset(tmp_path / "d")
    assert ds.q1.shape == ds.q2.shape == (230, 6) and ds.sv.shape == (230,)
    lab = sv.SweptVolumeLabeler(sv.load_robot("lshape"), resolution=0.05, steps=10)
    np.testing.assert_array_equal(ds.sv[:20], lab.volumes(ds.q1[:20], ds.q2[:20]))
    assert 0.3 < ds.local.mean() < 0.5
    short = np.abs(ds.q2 - ds.q1)[ds.local] / (ds.manifest["robot"]["upper"][0] * 2)
    assert short[:, :3].max() <= 0.1 + 1e-12


def test_same_rows_whatever_the_workers(tmp_path):
    spec = DatasetSpec(**SPEC)
    build_dataset(spec, tmp_path / "one", workers=1, progress=False)
    build_dataset(spec, tmp_path / "two", workers=2, progress=False)
    np.testing.assert_array_equal(
        _rows(load_dataset(tmp_path / "one")), _rows(load_dataset(tmp_path / "two"))
    )


# the `label` command, stopped for good at a chosen moment of writing shard 3: it says so on
# stdout, then waits to be killed
STOP_AT = """
import sys, threading
import sv_planning.learn.dataset as dataset
from sv_planning.cli import main

hook, calls = sys.argv[1], []
real = getattr(dataset, hook)

def stop_at_the_fourth(*args):
    out = real(*args)
    calls.append(1)
    if len(calls) == 4:
        print("stopped", flush=True)
        threading.Event().wait()
    return out

setattr(dataset, hook, stop_at_the_fourth)
main(sys.argv[2:])
"""


# _save_npz: shard 3's temporary file written, not yet renamed; _checksum: shard 3 in place,
# not yet in the manifest
@pytest.mark.parametrize("hook", ["_save_npz", "_checksum"])
def test_resume_after_kill_loses_and_duplicates_nothing(tmp_path, hook):
    spec = DatasetSpec(robot="lshape", pairs=800, seed=3, resolution=0.05, steps=20, shard_size=100)
    clean = tmp_path / "clean"
    build_dataset(spec, clean, workers=1, progress=False)
    out = tmp_path / "killed"
    args = ["label", "--robot", "lshape", "--pairs", "800", "--seed", "3", "--resolution",
            "0.05", "--steps", "20", "--shard-size", "100", "--workers", "1", "--quiet",
            "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-c", STOP_AT, hook, *args], stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout.readline() == "stopped\n"  # waits for the child, not for a time
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    partial = json.loads((out / "manifest.json").read_text())
    assert not partial["complete"] and sorted(partial["shards"]) == [
        f"shard-{k:05d}.npz" for k in range(3)
    ]
    debris = list(out.glob(".*.tmp"))
    assert bool(debris) == (hook == "_save_npz")
    assert (out / "shard-00003.npz").exists() == (hook == "_checksum")
    with pytest.raises(DatasetError, match="incomplete"):
        load_dataset(out)
    subprocess.run([sys.executable, "-m", "sv_planning", *args], check=True)
    resumed = load_dataset(out)
    assert len(resumed) == 800
    np.testing.assert_array_equal(_rows(resumed), _rows(load_dataset(clean)))
    assert not list(out.glob(".*.tmp"))


def test_interrupted_in_process_then_resumed(tmp_path, monkeypatch):
    import sv_planning.learn.dataset as mod

    spec = DatasetSpec(**SPEC)
    calls = {"n": 0}
    real = mod.label_shard

    def flaky(spec_, k, labeler=None):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(spec_, k, labeler)

    monkeypatch.setattr(mod, "label_shard", flaky)
    with pytest.raises(KeyboardInterrupt):
        build_dataset(spec, tmp_path / "d", workers=1, progress=False)
    monkeypatch.setattr(mod, "label_shard", real)
    manifest = build_dataset(spec, tmp_path / "d", workers=1, progress=False)
    assert manifest["complete"]
    build_dataset(spec, tmp_path / "ref", workers=1, progress=False)
    np.testing.assert_array_equal(
        _rows(load_dataset(tmp_path / "d")), _rows(load_dataset(tmp_path / "ref"))
    )


def test_other_settings_in_same_folder_refused(tmp_path):
    build_dataset(DatasetSpec(**SPEC), tmp_path / "d", workers=1, progress=False)
    before = (tmp_path / "d" / "manifest.json").read_text()
    with pytest.raises(DatasetError, match="seed: 7 there, 8 asked"):
        build_dataset(DatasetSpec(**{**SPEC, "seed": 8}), tmp_path / "d", workers=1, progress=False)
    assert (tmp_path / "d" / "manifest.json").read_text() == before


def test_corrupt_shard_detected(tmp_path):
    build_dataset(DatasetSpec(**SPEC), tmp_path / "d", workers=1, progress=False)
    shard = tmp_path / "d" / "shard-00002.npz"
    data = bytearray(shard.read_bytes())
    data[-40] ^= 0xFF
    shard.write_bytes(bytes(data))
    with pytest.raises(DatasetError, match="shard-00002.npz does not match its checksum"):
        load_dataset(tmp_path / "d")


def test_missing_or_malformed_manifest(tmp_path):
    with pytest.raises(DatasetError, match="no manifest.json"):
        load_dataset(tmp_path)
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(DatasetError, match="not a readable manifest"):
        load_dataset(tmp_path)


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"pairs": 0}, "pairs"),
        ({"local_fraction": 1.5}, "local_fraction"),
        ({"shard_size": 0}, "shard_size"),
        ({"local_scale": 0}, "local_scale"),
    ],
)
def test_bad_spec(bad, match):
    with pytest.raises(DatasetError, match=match):
        DatasetSpec(**{**SPEC, **bad})


def test_short_motions_stay_in_bounds(panda, rng):
    q1, q2, local = sample_pairs(panda, 500, rng, local_fraction=1.0, local_scale=0.3)
    assert local.all()
    assert np.all(q2 >= panda.lower) and np.all(q2 <= panda.upper)
    assert np.all(np.abs(q2 - q1) <= 0.3 * (panda.upper - panda.lower) + 1e-12)


def test_corrupt_shard_relabeled_on_resume(tmp_path):
    spec = DatasetSpec(**SPEC)
    build_dataset(spec, tmp_path / "d", workers=1, progress=False)
    clean = _rows(load_dataset(tmp_path / "d"))
    shard = tmp_path / "d" / "shard-00001.npz"
    shard.write_bytes(b"garbage")
    (tmp_path / "d" / "shard-00003.npz").unlink()
    with pytest.warns(UserWarning, match="labeling it again"):
        build_dataset(spec, tmp_path / "d", workers=1, progress=False)
    np.testing.assert_array_equal(_rows(load_dataset(tmp_path / "d")), clean)


def test_two_runs_on_one_folder_refused(tmp_path):
    from sv_planning.learn.dataset import _lock

    (tmp_path / "d").mkdir()
    held = _lock(tmp_path / "d")
    try:
        with pytest.raises(DatasetError, match="another run is labeling"):
            build_dataset(DatasetSpec(**SPEC), tmp_path / "d", workers=1, progress=False)
    finally:
        held.close()


def test_folder_that_cannot_be_created(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(DatasetError, match="cannot create dataset folder"):
        build_dataset(DatasetSpec(**SPEC), blocker / "d", workers=1, progress=False)
