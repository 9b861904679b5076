import numpy as np
import pytest

import sv_planning as sv


@pytest.mark.parametrize("resolution", [0, -0.01, np.nan, np.inf, "fine"])
def test_bad_resolution(lshape, resolution):
    with pytest.raises(sv.LabelerSettingsError, match="resolution"):
        sv.SweptVolumeLabeler(lshape, resolution=resolution)


@pytest.mark.parametrize("steps", [0, -3, 2.5, True, "100"])
def test_bad_steps(lshape, steps):
    with pytest.raises(sv.LabelerSettingsError, match="steps"):
        sv.SweptVolumeLabeler(lshape, steps=steps)


def test_not_a_robot():
    with pytest.raises(sv.LabelerSettingsError, match="load_robot"):
        sv.SweptVolumeLabeler("lshape")


def test_bad_motions(lshape):
    lab = sv.SweptVolumeLabeler(lshape, resolution=0.05, steps=5)
    with pytest.raises(sv.ConfigurationError, match="q1"):
        lab.volume(np.zeros(3), np.zeros(6))
    with pytest.raises(sv.ConfigurationError, match="q2.*outside"):
        lab.volume(np.zeros(6), [0, 0, 0, 4, 0, 0])
    with pytest.raises(sv.ConfigurationError, match="not finite"):
        lab.volumes(np.zeros((2, 6)), np.full((2, 6), np.nan))
    with pytest.raises(sv.LabelerSettingsError, match="same number"):
        lab.volumes(np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(sv.LabelerSettingsError, match=r"volume\(\) takes one motion; use volumes"):
        lab.volume(np.zeros((2, 6)), np.zeros((2, 6)))


def test_unsupported_shape_is_named(tmp_path):
    import coal
    import pinocchio as pin

    from sv_planning.robots.lshape import rigid_body

    robot = rigid_body("cone", [("tip", coal.Cone(0.1, 0.2), pin.SE3.Identity())])
    with pytest.raises(sv.RobotDescriptionError, match="'tip' is a Cone"):
        sv.SweptVolumeLabeler(robot)


def test_non_convex_mesh_warns_and_reports_hull_excess():
    import coal
    import pinocchio as pin

    from sv_planning.robots.lshape import rigid_body

    # An L-shaped prism (0.009 m³) as a closed triangle mesh; its hull is 0.0165 m³.
    outline = [(0, 0), (0.4, 0), (0.4, 0.1), (0.1, 0.1), (0.1, 0.6), (0, 0.6)]
    verts = np.array([(x, y, z) for z in (-0.05, 0.05) for x, y in outline], dtype=float)
    n = len(outline)
    tris = []
    for i in range(n):  # side walls, outward
        j = (i + 1) % n
        tris += [(i, j, n + j), (i, n + j, n + i)]
    for i in range(1, n - 1):  # the L is star-shaped from vertex 0: fan caps
        tris += [(0, i + 1, i), (n, n + i, n + i + 1)]
    mesh = coal.BVHModelOBBRSS()
    mesh.beginModel(len(tris), len(verts))
    for a, b, c in tris:
        mesh.addTriangle(verts[a], verts[b], verts[c])
    mesh.endModel()
    robot = rigid_body("lmesh", [("l", mesh, pin.SE3.Identity())])
    with pytest.warns(UserWarning, match="'l' is not convex"):
        lab = sv.SweptVolumeLabeler(robot)
    assert lab.parts.hull_excess["l"] == pytest.approx(0.0165 / 0.009 - 1, rel=1e-6)


def test_a_grid_that_would_not_fit_in_memory_is_refused_before_it_is_allocated():
    robot = sv.load_robot("lshape")
    labeler = sv.SweptVolumeLabeler(robot, resolution=1e-5, steps=10)
    q1, q2 = np.zeros(6), np.full(6, 0.5)
    with pytest.raises(sv.LabelerSettingsError, match=r"resolution=1e-05 m: the grid of motion 0"):
        labeler.volume(q1, q2)
    with pytest.raises(sv.LabelerSettingsError, match="use a coarser resolution"):
        labeler.cells(q1, q2)


def test_steps_whose_placements_would_not_fit_in_memory_are_refused():
    with pytest.raises(sv.LabelerSettingsError, match=r"steps=10000000000: .* use fewer steps"):
        sv.SweptVolumeLabeler(sv.load_robot("lshape"), steps=10**10)


@pytest.mark.parametrize("name", ["lshape", "panda"])
def test_the_grid_bound_covers_the_kernels_bitmap(name):
    from sv_planning.sweep.labeler import _voxel

    robot = sv.load_robot(name)
    labeler = sv.SweptVolumeLabeler(robot, resolution=0.05, steps=10)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q1, q2 = robot.lower + (robot.upper - robot.lower) * rng.random((2, robot.dof))
        place = labeler._motion_placements(q1[None], q2[None], labeler.steps)
        bound = labeler.grid_bytes(place)[0]
        _, (ni, nj, nk), words, raw, _ = _voxel.sweep_grid(
            labeler.parts.buffers, np.ascontiguousarray(place[0]), labeler.steps + 1, 0.05
        )
        assert len(raw) == ni * nj * words * 8 <= bound <= 8 * len(raw) + 64 * 1024
