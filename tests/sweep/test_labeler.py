"""SweptVolumeLabeler's public methods against each other, Pinocchio and closed forms."""

import io
import re

import numpy as np
import pytest

import sv_planning as sv
import sv_planning.sweep.labeler as labeler_mod
from sv_planning.sweep.labeler import (
    SweptVolumeLabeler,
    _chunks,
    _gib,
    _part_radii,
    check_device,
    memory_budget,
)


def _motions(robot, n, seed=0, scale=0.3):
    rng = np.random.default_rng(seed)
    q1 = robot.sample_uniform(n, rng)
    q2 = np.clip(q1 + scale * (robot.sample_uniform(n, rng) - q1), robot.lower, robot.upper)
    return q1, q2


def _body(*shapes):
    import pinocchio as pin

    from sv_planning.robots.lshape import rigid_body

    return rigid_body("body", [(f"s{i}", s, pin.SE3.Identity()) for i, s in enumerate(shapes)])


def test_repr_cell_volume_and_settings(lshape):
    lab = SweptVolumeLabeler(lshape, resolution=0.05, steps=5)
    assert repr(lab) == "SweptVolumeLabeler('lshape', resolution=0.05, steps=5)"
    assert lab.cell_volume == pytest.approx(0.05**3, rel=1e-15)
    assert (lab.robot, lab.device) == (lshape, None)
    cpu = SweptVolumeLabeler(lshape, resolution=0.05, steps=5, device="cpu")
    assert repr(cpu) == "SweptVolumeLabeler('lshape', resolution=0.05, steps=5, device='cpu')"
    # numbers of other types are taken as they are
    other = SweptVolumeLabeler(lshape, resolution=1, steps=np.int64(1))
    assert (other.resolution, other.steps) == (1.0, 1)
    assert type(other.resolution) is float and type(other.steps) is int
    default = SweptVolumeLabeler(lshape)
    assert (default.resolution, default.steps) == (0.025, 100)  # the paper's


def test_batch_memory_needs_the_torch_backend(lshape):
    with pytest.raises(
        sv.LabelerSettingsError,
        match=r"^batch_memory applies to the torch backend only; pass device='cuda' or 'cpu'$",
    ):
        SweptVolumeLabeler(lshape, batch_memory=1 << 30)


def test_counts_volumes_and_cells_agree(any_robot):
    robot = any_robot
    lab = SweptVolumeLabeler(robot, resolution=0.08, steps=6)
    q1, q2 = _motions(robot, 3)
    stats = lab.stats(q1, q2)
    assert stats.cells.dtype == np.int64 and stats.cells.shape == (3,)
    assert (stats.cells_touched >= stats.cells).all()
    np.testing.assert_array_equal(lab.counts(q1, q2), stats.cells)
    np.testing.assert_allclose(lab.volumes(q1, q2), stats.cells * 0.08**3, rtol=1e-15)
    for i in range(3):
        cells = lab.cells(q1[i], q2[i])
        assert cells.shape == (stats.cells[i], 3)
        assert len(np.unique(cells, axis=0)) == len(cells)
        assert (np.lexsort(cells.T[::-1]) == np.arange(len(cells))).all()  # rows sorted
        v = lab.volume(q1[i], q2[i])
        assert type(v) is float and v == pytest.approx(stats.cells[i] * 0.08**3, rel=1e-15)
    # a pose: one configuration, SV(q, q)
    assert lab.pose_volume(q1[0]) == lab.volume(q1[0], q1[0])
    np.testing.assert_array_equal(lab.cells(q1[0]), lab.cells(q1[0], q1[0]))
    assert lab.pose_volume(q1[0]) == pytest.approx(len(lab.cells(q1[0])) * 0.08**3, rel=1e-15)
    with pytest.raises(sv.LabelerSettingsError, match=r"cells\(\) takes one motion, got 2"):
        lab.cells(q1[:2], q2[:2])


def test_steps_set_the_poses_of_a_motion(lshape):
    # the N + 1 poses of a motion along x: N = 1 is both ends only, N = 4 adds three between
    q1, q2 = np.zeros(6), np.array([0.6, 0, 0, 0, 0, 0])
    ends = SweptVolumeLabeler(lshape, resolution=0.05, steps=1)
    many = SweptVolumeLabeler(lshape, resolution=0.05, steps=4)
    both = {tuple(c) for c in ends.cells(q1)} | {tuple(c) for c in ends.cells(q2)}
    assert {tuple(c) for c in ends.cells(q1, q2)} == both
    poses = set()
    for t in np.linspace(0, 1, 5):
        poses |= {tuple(c) for c in many.cells(q1 + t * (q2 - q1))}
    assert {tuple(c) for c in many.cells(q1, q2)} == poses
    assert len(poses) > len(both)


def test_part_placements_are_pinocchios_geometry_placements(any_robot):
    import pinocchio as pin

    robot = any_robot
    lab = SweptVolumeLabeler(robot, resolution=0.08, steps=2)
    q = robot.sample_uniform(3, np.random.default_rng(4))
    place = lab.part_placements(q)
    assert place.shape == (3, len(lab.parts), 12)
    data, gdata = robot.model.createData(), pin.GeometryData(robot.collision_model)
    for n in range(3):
        pin.updateGeometryPlacements(
            robot.model, data, robot.collision_model, gdata, robot.to_pinocchio(q[n])
        )
        for p, g in enumerate(lab.parts.geometry_index):
            m = gdata.oMg[int(g)]
            off = lab.parts.offsets[p]
            np.testing.assert_allclose(
                place[n, p, :9].reshape(3, 3), m.rotation @ off[:, :3], atol=1e-12
            )
            np.testing.assert_allclose(
                place[n, p, 9:], m.rotation @ off[:, 3] + m.translation, atol=1e-12
            )


def test_small_chunks_give_the_same_counts(lshape, monkeypatch):
    q1, q2 = _motions(lshape, 5, seed=2)
    whole = SweptVolumeLabeler(lshape, resolution=0.05, steps=4).counts(q1, q2)
    monkeypatch.setattr(labeler_mod, "CHUNK", 2)
    lab = SweptVolumeLabeler(lshape, resolution=0.05, steps=4)
    assert lab._chunk == 2
    np.testing.assert_array_equal(lab.counts(q1, q2), whole)
    one_by_one = [
        SweptVolumeLabeler(lshape, resolution=0.05, steps=4).volume(a, b) for a, b in zip(q1, q2)
    ]
    np.testing.assert_allclose(lab.volumes(q1, q2), one_by_one, rtol=1e-15)


def test_progress_bar_counts_labels(lshape, capsys):
    q1, q2 = _motions(lshape, 3)
    lab = SweptVolumeLabeler(lshape, resolution=0.1, steps=2)
    quiet = lab.volumes(q1, q2)
    assert capsys.readouterr().err == ""
    np.testing.assert_array_equal(lab.volumes(q1, q2, progress=True), quiet)
    err = capsys.readouterr().err
    assert "SV lshape" in err and "3/3" in err and "label" in err


def test_memory_budget_reads_memavailable(monkeypatch):
    import builtins

    real_open = builtins.open

    def fake(text):
        def opener(path, *a, **k):
            if path == "/proc/meminfo":
                if text is None:
                    raise OSError("no /proc")
                return io.StringIO(text)
            return real_open(path, *a, **k)

        return opener

    monkeypatch.setattr(
        builtins, "open", fake("MemTotal: 9000 kB\nMemFree: 5 kB\nMemAvailable:  1000 kB\n")
    )
    assert memory_budget() == 1000 * 1024
    import os

    monkeypatch.setattr(builtins, "open", fake(None))
    assert memory_budget() == os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    monkeypatch.setattr(builtins, "open", fake("MemTotal: 9000 kB\n"))  # no MemAvailable line
    assert memory_budget() == os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")

    def no_sysconf(name):
        raise ValueError(f"unrecognized configuration name {name!r}")

    monkeypatch.setattr(labeler_mod.os, "sysconf", no_sysconf)
    assert memory_budget() == 8 * 2**30  # neither: a guess of 8 GiB


def test_a_step_count_at_the_memory_limit(lshape, monkeypatch):
    parts = len(SweptVolumeLabeler(lshape, resolution=0.05, steps=1).parts)
    per_pose = (12 * parts + lshape.dof) * 8
    # one motion's placements may take a quarter of the memory available, not more
    monkeypatch.setattr(labeler_mod, "memory_budget", lambda: 4 * 11 * per_pose)
    lab = SweptVolumeLabeler(lshape, resolution=0.05, steps=10)
    assert lab._chunk == 1  # a sixteenth of the memory, at least one motion
    with pytest.raises(
        sv.LabelerSettingsError, match=r"steps=11: one motion's 12 placements would take"
    ):
        SweptVolumeLabeler(lshape, resolution=0.05, steps=11)
    monkeypatch.setattr(labeler_mod, "memory_budget", lambda: 16 * 3 * 11 * per_pose + 5)
    assert SweptVolumeLabeler(lshape, resolution=0.05, steps=10)._chunk == 3


def test_the_grid_of_a_sphere_by_hand(monkeypatch):
    import coal

    robot = _body(coal.Sphere(0.2))
    lab = SweptVolumeLabeler(robot, resolution=0.05, steps=1)
    q = np.zeros(robot.dof)
    place = lab._motion_placements(q[None], q[None], 1)
    # the ball's box is [-0.2, 0.2]^3: 8 cubes a side, and the kernel's margin of 4
    assert lab.grid_bytes(place)[0] == 12 * 12 * 1 * 8
    far = q.copy()
    far[0] = 1.0  # the box grows to 1.4 m along x: 28 + 4 cubes
    assert lab.grid_bytes(lab._motion_placements(q[None], far[None], 1))[0] == 32 * 12 * 1 * 8
    # the budget: a grid over half the memory is refused, and the message names its motion
    monkeypatch.setattr(labeler_mod, "memory_budget", lambda: 2 * 12 * 12 * 8)
    lab.volume(q, q)  # exactly half: fits
    qs = np.stack([q, q])
    with pytest.raises(
        sv.LabelerSettingsError,
        match=r"the grid of motion 1 would take .* available; use a coarser resolution$",
    ):
        lab.volumes(qs, np.stack([q, far]))
    with pytest.raises(sv.LabelerSettingsError, match="the grid of motion 0 would take"):
        lab.cells(q, far)


def test_part_radii_of_a_ball_and_a_box():
    import coal

    lab = SweptVolumeLabeler(
        _body(coal.Sphere(0.25), coal.Box(0.2, 0.4, 0.6)), resolution=0.05, steps=1
    )
    np.testing.assert_allclose(_part_radii(lab.parts), [0.25, np.sqrt(0.01 + 0.04 + 0.09)])


def test_helpers():
    assert _gib(2**30) == "1 GiB" and _gib(1.5 * 2**30) == "1.5 GiB" and _gib(2**29) == "0.5 GiB"
    assert list(_chunks(5, 2)) == [(0, 2), (2, 4), (4, 5)]
    assert list(_chunks(4, 4)) == [(0, 4)] and list(_chunks(0, 3)) == []
    import torch

    assert check_device("cpu") == torch.device("cpu")
    with pytest.raises(sv.LabelerSettingsError):
        check_device("tpu")
    assert labeler_mod.LABELER_VERSION == "1"


def test_counts_and_stats_are_quiet_by_default(lshape, capsys):
    q1, q2 = _motions(lshape, 2)
    lab = SweptVolumeLabeler(lshape, resolution=0.1, steps=2)
    lab.counts(q1, q2)
    lab.stats(q1, q2)
    assert capsys.readouterr().err == ""


def test_volume_names_the_argument_that_is_not_one_motion(lshape):
    lab = SweptVolumeLabeler(lshape, resolution=0.1, steps=2)
    with pytest.raises(sv.LabelerSettingsError, match=r"use volumes\(\) for q2 of shape \(2, 6\)"):
        lab.volume(np.zeros(6), np.zeros((2, 6)))
    with pytest.raises(sv.LabelerSettingsError, match=r"use volumes\(\) for q1 of shape \(1, 6\)"):
        lab.volume(np.zeros((1, 6)), np.zeros(6))
    with pytest.raises(sv.ConfigurationError, match="q2"):
        lab.volume(np.zeros(6), np.zeros((2, 5)))


def test_progress_bar_of_the_torch_backend(lshape, capsys):
    q1, q2 = _motions(lshape, 3)
    lab = SweptVolumeLabeler(lshape, resolution=0.1, steps=2, device="cpu")
    lab.volumes(q1, q2, progress=True)
    err = capsys.readouterr().err
    assert "SV lshape" in err and "3/3" in err


def test_the_grid_box_is_taken_per_axis():
    import coal

    robot = _body(coal.Sphere(0.25))
    lab = SweptVolumeLabeler(robot, resolution=1 / 32, steps=1)  # sizes exact in binary
    q = np.zeros(robot.dof)

    def grid(**move):
        b = q.copy()
        for axis, d in move.items():
            b["xyz".index(axis)] = d
        return lab.grid_bytes(lab._motion_placements(q[None], b[None], 1))[0]

    assert grid() == 20 * 20 * 1 * 8  # 16 cubes a side and the margin of 4
    assert grid(x=-1.0) == 52 * 20 * 1 * 8  # the box reaches back along x only
    # 61 + 4 = 65 cubes along z: two words of 64 a column
    assert grid(z=1.40625) == 20 * 20 * 2 * 8
    assert grid(z=1.375) == 20 * 20 * 1 * 8  # 64 cubes: one word


def test_the_progress_bar_counts_each_motion_once_in_labels(lshape, capsys):
    # more motions than one chunk, so that the bar advances by chunks of lo..hi
    lab = SweptVolumeLabeler(lshape, resolution=0.1, steps=2)
    n = lab._chunk + 7
    q1, q2 = _motions(lshape, n)
    lab.stats(q1, q2, progress=True)
    err = capsys.readouterr().err
    final = err.replace("\r", "\n").strip().splitlines()[-1]
    assert f"{n}/{n}" in final and ("label/s" in final or "s/label" in final)


def test_a_bad_start_or_end_is_named_as_q1_or_q2(lshape):
    lab = SweptVolumeLabeler(lshape, resolution=0.1, steps=2)
    q1, q2 = _motions(lshape, 3)
    bad = q1.copy()
    bad[1, 0] = np.nan
    for args, name in (((bad, q2), "q1"), ((q1, bad), "q2")):
        with pytest.raises(sv.errors.ConfigurationError) as info:
            lab.volumes(*args)
        assert re.match(rf"{name}\b", str(info.value)), str(info.value)


def test_the_torch_backend_is_built_on_the_labelers_device(lshape, monkeypatch):
    import sv_planning.sweep._torch as torch_backend

    seen = []

    class Recorder(torch_backend.TorchSweep):
        def __init__(self, robot, parts, resolution, steps, device, memory):
            seen.append(device)
            super().__init__(robot, parts, resolution, steps, device, memory)

    monkeypatch.setattr(torch_backend, "TorchSweep", Recorder)
    lab = SweptVolumeLabeler(lshape, resolution=0.1, steps=2, device="cpu")
    assert seen == [lab.device] and seen[0] is not None and str(seen[0]) == "cpu"
