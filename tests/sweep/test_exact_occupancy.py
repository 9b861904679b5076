"""The labeler's cubes against brute-force references written independently in exact.py."""

import coal
import numpy as np
import pinocchio as pin
import pytest
from exact import box_cells, coal_cells, sphere_cells

import sv_planning as sv
from sv_planning.robots.lshape import rigid_body

DELTA = 0.025


def _reference(robot, path, delta, cell_fn):
    place = robot.geometry_placements(path)
    cells = set()
    for n in range(len(path)):
        for g, obj in enumerate(robot.collision_model.geometryObjects):
            cells |= cell_fn(obj.geometry, place[n, g, :, :3], place[n, g, :, 3], delta)
    return cells


def _box(shape, rot, pos, delta):
    return box_cells(rot, pos, shape.halfSide, delta)


def _sphere(shape, rot, pos, delta):
    return sphere_cells(pos, shape.radius, delta)


def _coal(shape, rot, pos, delta):
    reach = {
        coal.Cylinder: lambda s: np.hypot(s.radius, s.halfLength),
        coal.Capsule: lambda s: s.radius + s.halfLength,
    }[type(shape)](shape)
    return coal_cells(shape, rot, pos, delta, reach + delta)


PRIMITIVES = {
    "box": (coal.Box(0.31, 0.12, 0.07), _box),
    "sphere": (coal.Sphere(0.11), _sphere),
    "cylinder": (coal.Cylinder(0.06, 0.35), _coal),
    "capsule": (coal.Capsule(0.05, 0.3), _coal),
}


def _motions(robot, rng, count):
    for _ in range(count):
        a = robot.sample_uniform(1, rng)[0] * np.array([0.3] * 3 + [1] * 3)
        b = np.clip(a + rng.uniform(-0.3, 0.3, robot.dof), robot.lower, robot.upper)
        yield a, b


@pytest.mark.parametrize("kind", sorted(PRIMITIVES))
def test_single_pose_and_motion_match_exact_count(kind, rng):
    shape, cell_fn = PRIMITIVES[kind]
    offset = pin.SE3(pin.rpy.rpyToMatrix(0.4, -0.3, 0.2), np.array([0.03, -0.02, 0.05]))
    robot = rigid_body(kind, [(kind, shape, offset)])
    steps = 12
    labeler = sv.SweptVolumeLabeler(robot, resolution=DELTA, steps=steps)
    for a, b in _motions(robot, rng, 2):
        for q1, q2 in ((a, a), (a, b)):
            ref = _reference(robot, robot.interpolate(q1, q2, steps)[0], DELTA, cell_fn)
            ours = {tuple(c) for c in labeler.cells(q1, q2)}
            assert len(ours) == labeler.counts(q1, q2)[0]
            mismatch = len(ours ^ ref)
            assert mismatch <= 0.01 * len(ref), (kind, len(ours), len(ref), mismatch)
            if kind in ("box", "sphere"):
                assert ours == ref  # exact shapes: identical cubes
            else:
                assert ref <= ours  # the prism contains the cylinder: conservative


def test_lshape_cells_equal_separating_axis_reference(lshape, rng):
    labeler = sv.SweptVolumeLabeler(lshape, resolution=DELTA, steps=100)
    for _ in range(2):
        a, b = lshape.sample_uniform(2, rng)
        for q1, q2 in ((a, a), (a, b)):
            ref = _reference(lshape, lshape.interpolate(q1, q2, 100)[0], DELTA, _box)
            ours = {tuple(c) for c in labeler.cells(q1, q2)}
            assert ours == ref
            assert labeler.volume(q1, q2) == pytest.approx(len(ref) * DELTA**3, rel=1e-12)


def test_panda_meshes_are_convex_so_the_hull_is_exact(panda):
    labeler = sv.SweptVolumeLabeler(panda)
    meshes = [
        g.name
        for g in panda.collision_model.geometryObjects
        if "link" in g.name or "hand" in g.name
    ]
    assert len(meshes) == 9
    # The convex hull adds less than 0.05 % of volume to every Panda mesh.
    assert max(labeler.parts.hull_excess.values()) < 5e-4


def test_mesh_polytope_cells_match_coal_convex_narrow_phase(panda, rng):
    """Hundreds of facets and edges through the kernel, checked cube by cube against Coal."""
    labeler = sv.SweptVolumeLabeler(panda, resolution=0.03, steps=3)
    q1, q2 = panda.sample_uniform(2, rng)
    path = panda.interpolate(q1, q2, 3)[0]
    objs = panda.collision_model.geometryObjects
    names = [o.name for o in objs]
    for g in (names.index("panda_link3_0"), names.index("panda_hand_0")):
        part = next(p for p in labeler.parts.parts if p.geometry == g)
        hull = part.polytope
        assert len(hull.faces) >= 100 and len(hull.edges) >= 150  # hundreds, as promised
        points = coal.StdVec_Vec3s()
        for v in hull.vertices:
            points.append(v)
        convex = coal.Convex.convexHull(points, False, "")
        reach = np.linalg.norm(hull.vertices, axis=1).max() + 0.03
        place = panda.geometry_placements(path)[:, g]
        ref = set()
        for n in range(len(path)):
            ref |= coal_cells(convex, place[n, :, :3], place[n, :, 3], 0.03, reach)
        single = _single_geometry_labeler(labeler, g)
        ours = {tuple(c) for c in single.cells(q1, q2)}
        assert len(ref) > 100  # the motion sweeps many cubes, so 1% is a few of them
        assert len(ours ^ ref) <= 0.01 * len(ref), (objs[g].name, len(ours), len(ref))


def _single_geometry_labeler(labeler, g):
    """A copy of ``labeler`` that rasterises only the parts on robot geometry ``g``."""
    from sv_planning.sweep.shapes import pack_parts

    clone = object.__new__(type(labeler))
    clone.__dict__.update(labeler.__dict__)
    clone.parts = pack_parts([p for p in labeler.parts.parts if p.geometry == g])
    return clone
