"""The torch backend of the labeler against the C kernel: the same cubes, bit for bit.

Run here on torch's CPU device; on a machine with CUDA the same comparisons also run on
the GPU (``DEVICES``).
"""

import coal
import numpy as np
import pinocchio as pin
import pytest
import torch

import sv_planning as sv
from sv_planning.robots.lshape import rigid_body

DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


@pytest.fixture(autouse=True)
def _one_thread():
    # torch's CPU threads spin against each other on a small, busy machine: one is steadier
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _motions(robot, rng, n, short=0.05):
    """``n`` uniform pairs, ``n`` short ones, and standing still at structured configurations."""
    span = robot.upper - robot.lower
    q1 = robot.sample_uniform(2 * n, rng)
    q2 = robot.sample_uniform(2 * n, rng)
    step = rng.uniform(-short, short, (n, robot.dof)) * span
    q2[n:] = np.clip(q1[n:] + step, robot.lower, robot.upper)
    still = np.stack(
        [robot.lower, robot.upper, np.clip(np.zeros(robot.dof), robot.lower, robot.upper)]
    )
    return np.vstack([q1, still, q1[:2]]), np.vstack([q2, still, q1[:2]])


def _assert_same(robot, q1, q2, resolution, steps, device, **kw):
    ref = sv.SweptVolumeLabeler(robot, resolution=resolution, steps=steps).stats(q1, q2)
    ours = sv.SweptVolumeLabeler(
        robot, resolution=resolution, steps=steps, device=device, **kw
    ).stats(q1, q2)
    assert ours.cells.dtype == np.int64
    np.testing.assert_array_equal(ours.cells, ref.cells, err_msg=f"Δ={resolution}, N={steps}")
    np.testing.assert_array_equal(ours.cells_touched, ref.cells_touched)
    assert (ref.cells > 0).all()


CASES = {
    # robot: [(Δ, N, pairs of each kind)]
    "lshape": [(0.1, 3, 24), (0.05, 10, 24), (0.025, 25, 24), (0.0125, 2, 12), (0.025, 100, 6)],
    "iiwa14": [(0.1, 20, 24), (0.05, 10, 24), (0.025, 3, 12), (0.025, 100, 2)],
    "panda": [(0.1, 20, 24), (0.05, 10, 24), (0.025, 3, 12), (0.025, 100, 2)],
}


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("name", sorted(CASES))
def test_counts_identical_to_c_kernel(name, device, rng):
    robot = sv.load_robot(name)
    for resolution, steps, n in CASES[name]:
        q1, q2 = _motions(robot, rng, n)
        _assert_same(robot, q1, q2, resolution, steps, device)


def _primitives(bound):
    """Every shape the kernel handles: box, sphere, capsule (prism + spheres), cylinder."""
    rot = pin.rpy.rpyToMatrix(0.4, -0.3, 0.2)
    shapes = [
        ("box", coal.Box(0.31, 0.12, 0.07), pin.SE3(rot, np.array([0.2, 0.0, 0.0]))),
        ("ball", coal.Sphere(0.11), pin.SE3(np.eye(3), np.array([-0.2, 0.1, 0.0]))),
        ("capsule", coal.Capsule(0.05, 0.3), pin.SE3(rot.T, np.array([0.0, -0.2, 0.1]))),
        ("cylinder", coal.Cylinder(0.06, 0.35), pin.SE3(rot, np.array([0.0, 0.2, -0.1]))),
    ]
    return rigid_body("primitives", shapes, position_bound=bound)


@pytest.mark.parametrize("device", DEVICES)
def test_spheres_capsules_cylinders_far_from_the_origin(device, rng):
    # There is no fixed grid to leave: each motion's grid is its own bounding box. Motions
    # that cross the origin, and short motions up to 40 m out (cube indices in the
    # thousands, of either sign), check the index arithmetic.
    robot = _primitives(0.5)
    q1, q2 = _motions(robot, rng, 10)
    for resolution, steps in ((0.05, 12), (0.02, 3)):
        _assert_same(robot, q1, q2, resolution, steps, device)
    far = _primitives(40.0)
    q1, q2 = _motions(far, rng, 10, short=0.005)
    keep = np.r_[10:20, 21:23]  # the short motions and two standing still at the bounds
    for resolution, steps in ((0.05, 12), (0.02, 3)):
        _assert_same(far, q1[keep], q2[keep], resolution, steps, device)


@pytest.mark.parametrize("device", DEVICES)
def test_cells_identical(any_robot, device, rng):
    c = sv.SweptVolumeLabeler(any_robot, resolution=0.05, steps=5)
    t = sv.SweptVolumeLabeler(any_robot, resolution=0.05, steps=5, device=device)
    a, b = any_robot.sample_uniform(2, rng)
    for q1, q2 in ((a, b), (a, a)):
        ours = t.cells(q1, q2)
        np.testing.assert_array_equal(ours, c.cells(q1, q2))
        assert len(ours) == t.counts(q1, q2)[0]
    assert t.volume(a, b) == c.volume(a, b)
    assert t.pose_volume(a) == c.pose_volume(a)
    np.testing.assert_array_equal(t.volumes(a[None], b[None]), c.volumes(a[None], b[None]))


@pytest.mark.parametrize("device", DEVICES)
def test_placements_are_the_same_bits(any_robot, device, rng):
    lab = sv.SweptVolumeLabeler(any_robot, resolution=0.05, steps=4, device=device)
    q = any_robot.sample_uniform(50, rng)
    ref = lab.part_placements(q)
    rot, pos = lab._torch.placements(q)
    ours = torch.cat([rot, pos], dim=-1).cpu().numpy()
    np.testing.assert_array_equal(ours.view(np.int64), ref.view(np.int64))


@pytest.mark.parametrize("device", DEVICES)
def test_small_memory_budget_chunks_without_changing_counts(lshape, panda, device, rng):
    # 1 MiB: one motion per chunk and grid, a few poses per step
    q1, q2 = _motions(lshape, rng, 3)
    _assert_same(lshape, q1, q2, 0.025, 20, device, batch_memory=1 << 20)
    q1, q2 = panda.sample_uniform(3, rng), panda.sample_uniform(3, rng)
    _assert_same(panda, q1, q2, 0.05, 4, device, batch_memory=16 << 20)


def test_repr_and_default_backend(lshape):
    assert sv.SweptVolumeLabeler(lshape).device is None
    lab = sv.SweptVolumeLabeler(lshape, device="cpu")
    assert lab.device == torch.device("cpu")
    assert "device='cpu'" in repr(lab)


@pytest.mark.parametrize("device", ["gpu", "cuda:x", "meta", 0, 1.5])
def test_bad_device(lshape, device):
    with pytest.raises(sv.LabelerSettingsError, match="device must be"):
        sv.SweptVolumeLabeler(lshape, device=device)


def test_cuda_without_cuda(lshape, monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(sv.LabelerSettingsError, match="asks for a CUDA GPU.*device='cpu'"):
        sv.SweptVolumeLabeler(lshape, device="cuda")


def test_cuda_index_out_of_range(lshape, monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 1)
    with pytest.raises(sv.LabelerSettingsError, match="1 CUDA GPUs, numbered 0 to 0"):
        sv.SweptVolumeLabeler(lshape, device="cuda:3")


def test_torch_missing(lshape, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "torch", None)
    with pytest.raises(sv.LabelerSettingsError, match="torch is not installed"):
        sv.SweptVolumeLabeler(lshape, device="cpu")


@pytest.mark.parametrize("memory", [0, -1, 1000, 2.5e9, True, "8G"])
def test_bad_batch_memory(lshape, memory):
    with pytest.raises(sv.LabelerSettingsError, match="batch_memory"):
        sv.SweptVolumeLabeler(lshape, device="cpu", batch_memory=memory)


def test_batch_memory_needs_the_torch_backend(lshape):
    with pytest.raises(sv.LabelerSettingsError, match="batch_memory applies to the torch backend"):
        sv.SweptVolumeLabeler(lshape, batch_memory=1 << 30)


def test_label_command_on_torch_writes_the_same_shards(tmp_path, capsys):
    from sv_planning.cli import main

    common = ["label", "--robot", "panda", "--pairs", "6", "--shard-size", "3", "--steps", "4"]
    common += ["--resolution", "0.05", "--local-fraction", "0.5", "--quiet"]
    assert main(common + ["--out", str(tmp_path / "c"), "--workers", "1"]) == 0
    assert main(common + ["--out", str(tmp_path / "t"), "--device", "cpu"]) == 0
    for k in range(2):
        name = f"shard-{k:05d}.npz"
        with np.load(tmp_path / "c" / name) as a, np.load(tmp_path / "t" / name) as b:
            for key in ("q1", "q2", "sv", "cells", "local"):
                np.testing.assert_array_equal(a[key], b[key])
    assert main(common + ["--out", str(tmp_path / "x"), "--device", "tpu"]) == 2
    assert "device must be" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    assert main(common + ["--out", str(tmp_path / "y"), "--device", "cpu", "--workers", "2"]) == 2
    assert "does not combine" in capsys.readouterr().err
