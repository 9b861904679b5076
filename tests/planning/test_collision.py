"""The broad-phase collision check against the exact one (one computeCollisions over every pair)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from sv_planning.errors import PlanningError
from sv_planning.planning import CollisionChecker, generate_scene
from sv_planning.planning.broadphase import BroadPhase
from sv_planning.robots import load_robot


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def iiwa():
    return load_robot("iiwa14")


def motion_ends(exact, robot, motions, rng):
    """The last free and first colliding state of colliding motions, at 0.005 of the extent."""
    step = 0.005 * float(np.linalg.norm(robot.upper - robot.lower))
    out = []
    for a, u in zip(robot.sample_uniform(motions, rng), robot.sample_uniform(motions, rng)):
        if not exact.is_valid(a):
            continue
        b = a + 0.5 * (u - a)
        steps = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        for k in range(1, steps + 1):
            if not exact.is_valid(a + k / steps * (b - a)):
                out += [a + (k - 1) / steps * (b - a), a + k / steps * (b - a)]
                break
    return np.array(out)


@pytest.mark.parametrize("robot_name", ["panda", "iiwa14"])
@pytest.mark.parametrize("scene_name", ["bookshelf", "cage", "table"])
def test_the_broad_phase_keeps_every_pair_that_collides(robot_name, scene_name, panda, iiwa):
    robot = panda if robot_name == "panda" else iiwa
    scene = generate_scene(robot, scene_name, 1)[0]
    exact = CollisionChecker(robot, scene, exact=True)
    gm = exact.geometry_model
    broad = BroadPhase(robot, gm)
    rng = np.random.default_rng(5)
    q = np.vstack([robot.sample_uniform(600, rng), motion_ends(exact, robot, 150, rng)])
    flags = broad.candidates(q)
    data, gd = robot.model.createData(), pin.GeometryData(gm)
    colliding = 0
    for i, row in enumerate(q):
        pin.computeCollisions(robot.model, data, gm, gd, row, False)
        hits = np.array([r.isCollision() for r in gd.collisionResults])
        colliding += hits.sum()
        assert not (hits & ~flags[i]).any(), f"state {i}: a colliding pair was dropped"
        np.testing.assert_array_equal(np.flatnonzero(flags[i]), broad.first(row))
    assert colliding > 50  # the scenes are hit often enough for the check to mean something
    # and the broad phase drops most pairs: it is not keeping everything
    assert flags.mean() < 0.05


@pytest.mark.parametrize("robot_name", ["panda", "iiwa14"])
@pytest.mark.parametrize("scene_name", ["bookshelf", "box_pick", "table_under_pick", "cage"])
def test_never_valid_where_the_exact_check_collides(robot_name, scene_name, panda, iiwa):
    robot = panda if robot_name == "panda" else iiwa
    scene = generate_scene(robot, scene_name, 0)[0]
    exact, fast = CollisionChecker(robot, scene, exact=True), CollisionChecker(robot, scene)
    rng = np.random.default_rng(11)
    uniform = robot.sample_uniform(1500, rng)
    ends = motion_ends(exact, robot, 300, rng)
    assert len(ends) >= 20
    for states in (uniform, ends):
        ref = exact.valid(states)
        new = fast.valid(states)
        one_by_one = np.array([fast.is_valid(q) for q in states])
        np.testing.assert_array_equal(new, one_by_one)
        false_valid = np.flatnonzero(new & ~ref)
        assert not len(false_valid), f"valid where the exact check collides: {states[false_valid]}"
        false_colliding = np.flatnonzero(~new & ref)
        # a free state is called colliding only within the 3 µm margin: at most 0.1 %
        # of uniform states; the motions' end states are a few mm from contact
        assert len(false_colliding) <= max(1, 0.001 * len(states) if states is uniform else 1)
        assert 0.05 < ref.mean() < 0.99 or states is ends


def test_the_margin_calls_a_near_touch_colliding(panda):
    """A state bisected to contact that the exact check calls free: the 3 µm margin collides."""
    scene = generate_scene(panda, "table", 0)[0]
    exact, fast = CollisionChecker(panda, scene, exact=True), CollisionChecker(panda, scene)
    rng = np.random.default_rng(2)
    found = 0
    for a, u in zip(panda.sample_uniform(300, rng), panda.sample_uniform(300, rng)):
        b = a + 0.5 * (u - a)
        if not exact.is_valid(a) or exact.is_valid(b):
            continue
        lo, hi = 0.0, 1.0
        while hi - lo > 1e-9:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if exact.is_valid(a + mid * (b - a)) else (lo, mid)
        free = a + lo * (b - a)
        # a fresh pair of checkers: no cached GJK guess from the bisection
        assert CollisionChecker(panda, scene).is_valid(free) is False
        assert fast.is_valid(free) is False
        found += 1
        if found == 3:
            break
    assert found == 3


def test_a_motion_stops_at_its_first_collision_and_counts_as_a_loop_would(panda):
    scene = generate_scene(panda, "bookshelf", 0)[0]
    exact, fast = CollisionChecker(panda, scene, exact=True), CollisionChecker(panda, scene)
    rng = np.random.default_rng(3)
    free = panda.sample_uniform(400, rng)
    free = free[exact.valid(free)]
    exact.checks = 0
    blocked = 0
    for a, b in zip(free[:60], free[60:120]):
        states = panda.interpolate(a, b, 40)[0]
        before_exact, before_fast = exact.checks, fast.checks
        i_exact, i_fast = exact.first_collision(states), fast.first_collision(states)
        assert i_exact == i_fast
        assert exact.checks - before_exact == fast.checks - before_fast
        assert fast.checks - before_fast == (len(states) if i_fast < 0 else i_fast + 1)
        blocked += i_fast >= 0
        assert exact.motion_valid(a, b, 0.05) == fast.motion_valid(a, b, 0.05)
    assert 5 < blocked < 55


def test_the_kernel_refuses_malformed_buffers(panda):
    checker = CollisionChecker(panda, generate_scene(panda, "table", 0)[0])
    broad = checker.broad_phase
    with pytest.raises(PlanningError, match=r"\(n, 7\)"):
        broad.candidates(np.zeros((3, 6)))
    with pytest.raises(ValueError, match="malformed"):
        broad._ints = broad._ints[:-1]
        broad.candidates(np.zeros((1, 7)))
    with pytest.raises(PlanningError, match="non-negative"):
        BroadPhase(panda, checker.geometry_model, margin=-1.0)


def test_is_valid_takes_any_array_like(panda):
    checker = CollisionChecker(panda)
    q = 0.5 * (panda.lower + panda.upper)
    strided = np.repeat(q, 2)[::2]
    assert checker.is_valid(strided) == checker.is_valid(list(q)) == checker.is_valid(q)


def _ompls_own(robot, scene, resolution):
    """A SimpleSetup with OMPL's DiscreteMotionValidator over an exact checker, state by state."""
    from ompl import geometric as og

    from sv_planning.planning import RobotValidityChecker
    from sv_planning.planning.setup import robot_space

    ss = og.SimpleSetup(robot_space(robot))
    exact = CollisionChecker(robot, scene, exact=True)
    ss.setStateValidityChecker(RobotValidityChecker(ss.getSpaceInformation(), exact))
    ss.getSpaceInformation().setStateValidityCheckingResolution(resolution)
    ss.getSpaceInformation().setup()
    return ss, exact


@pytest.mark.parametrize("robot_name", ["panda", "iiwa14"])
def test_the_cspace_validator_checks_omplss_states_in_one_call(robot_name, panda, iiwa):
    from sv_planning.planning import StateConverter, make_setup

    robot = panda if robot_name == "panda" else iiwa
    scene = generate_scene(robot, "bookshelf", 2)[0]
    ss = make_setup(robot, scene, resolution=0.01)
    si = ss.getSpaceInformation()
    si.setup()
    assert si.getMotionValidator() is ss.cspace_validator
    theirs, exact = _ompls_own(robot, scene, 0.01)
    convert, their_si = StateConverter(si.getStateSpace()), theirs.getSpaceInformation()
    rng = np.random.default_rng(4)
    free = robot.sample_uniform(300, rng)
    free = free[exact.valid(free)]
    exact.checks = ss.checker.checks = 0
    calls = []
    first = ss.checker.first_collision
    ss.checker.first_collision = lambda q: calls.append(len(q)) or first(q)
    answers = []
    for a, b in zip(free[:40], free[40:80]):
        b = a + 0.3 * (b - a)
        ours = si.checkMotion(convert.to_state(a), convert.to_state(b))
        omplss = their_si.checkMotion(convert.to_state(a), convert.to_state(b))
        assert ours == omplss
        assert ss.checker.checks == exact.checks  # the same states, up to the same one
        answers.append(ours)
    assert len(calls) == 40  # one call a motion
    assert 3 < sum(answers) < 37
    assert ss.cspace_validator.checked == 40
    assert ss.cspace_validator.invalid == 40 - sum(answers)


def test_another_validity_checker_decides_state_by_state(panda):
    from sv_planning.planning import StateConverter, make_setup

    ss = make_setup(panda, generate_scene(panda, "table", 0)[0])
    si = ss.getSpaceInformation()
    convert = StateConverter(si.getStateSpace())
    seen = []
    ss.setStateValidityChecker(lambda s: seen.append(1) or True)
    si.setup()
    a, b = panda.lower + 0.1, panda.upper - 0.1
    assert si.checkMotion(convert.to_state(a), convert.to_state(b))
    assert ss.cspace_validator.per_state is not None and len(seen) > 10
    assert ss.checker.checks == 0


def test_the_workspace_validator_stops_where_a_loop_would(panda):
    from sv_planning.planning import make_setup
    from sv_planning.planning.motion import _check_order

    scene = generate_scene(panda, "cage", 0)[0]
    ss = make_setup(panda, scene, workspace_resolution=0.02)
    mv, exact = ss.motion_validator, CollisionChecker(panda, scene, exact=True)
    rng = np.random.default_rng(8)
    free = panda.sample_uniform(200, rng)
    free = free[exact.valid(free)]
    exact.checks = ss.checker.checks = 0
    blocked = 0
    for a, b in zip(free[:30], free[30:60]):
        n = mv.segment_count(a, b)
        expected = exact.is_valid(b) and all(
            exact.is_valid(a + t * (b - a)) for t in _check_order(n)
        )
        assert mv.motion_valid(a, b) == expected
        assert ss.checker.checks == exact.checks
        blocked += not expected
    assert 3 < blocked < 27


def test_the_panda_of_spheres_and_cylinders_is_checked_as_its_exact_check_does():
    from sv_planning.errors import RobotDescriptionError

    robot = load_robot("panda", collision="spheres")
    assert robot.name == "panda_spheres" and load_robot(robot.spec).name == "panda_spheres"
    kinds = {type(g.geometry).__name__ for g in robot.collision_model.geometryObjects}
    assert kinds == {"Sphere", "Cylinder"}
    with pytest.raises(RobotDescriptionError, match="meshes, spheres"):
        load_robot("panda", collision="boxes")
    with pytest.raises(RobotDescriptionError, match="built-in robots"):
        load_robot("/tmp/arm.urdf", collision="spheres")
    scene = generate_scene(robot, "bookshelf", 0)[0]
    exact, fast = CollisionChecker(robot, scene, exact=True), CollisionChecker(robot, scene)
    q = robot.sample_uniform(1500, np.random.default_rng(9))
    ref, new = exact.valid(q), fast.valid(q)
    assert not (new & ~ref).any() and (~new & ref).sum() <= 1
    # the same kinematics as the Panda of meshes: the tool is in the same place
    panda = load_robot("panda")
    np.testing.assert_allclose(
        robot.joint_placements(q[:5])[1], panda.joint_placements(q[:5])[1], atol=1e-12
    )


def test_the_hull_stage_answers_as_the_meshes_alone(panda):
    """A Panda mesh is tested as its hull first; the answers are the meshes' own."""
    import coal

    scene = generate_scene(panda, "bookshelf", 3)[0]
    hulls, meshes = CollisionChecker(panda, scene), CollisionChecker(panda, scene)
    meshes._hull_model = None  # the mesh stage alone
    kinds = {type(g.geometry) for g in hulls._hull_model.geometryObjects}
    assert coal.Convex in kinds and not any(issubclass(k, coal.BVHModelBase) for k in kinds)
    # the robot's own model keeps its meshes
    assert isinstance(panda.collision_model.geometryObjects[3].geometry, coal.BVHModelBase)
    rng = np.random.default_rng(6)
    exact = CollisionChecker(panda, scene, exact=True)
    q = np.vstack([panda.sample_uniform(1500, rng), motion_ends(exact, panda, 300, rng)])
    np.testing.assert_array_equal(hulls.valid(q), meshes.valid(q))
    # the hull stage ran: a touching hull is tested again as its mesh, counted twice
    assert hulls.narrow_pairs > meshes.narrow_pairs


def test_the_answer_is_the_states_alone_not_the_order(iiwa):
    """No cached GJK guess: the same states in another order get the same answers."""
    scene = generate_scene(iiwa, "cage", 0)[0]
    rng = np.random.default_rng([0, 1])
    q = iiwa.sample_uniform(2000, rng)
    ends = motion_ends(CollisionChecker(iiwa, scene, exact=True), iiwa, 200, rng)
    q = np.vstack([q, ends])
    forward = CollisionChecker(iiwa, scene).valid(q)
    backward = CollisionChecker(iiwa, scene).valid(q[::-1])[::-1]
    np.testing.assert_array_equal(forward, backward)
    # one state each of them was seen to matter for: the exact check, run through the
    # uniform states in order, let a cylinder 3.75 cm deep in a post pass (Coal's GJK from
    # a cached guess); a fresh exact check of it, and the new check, find the collision
    fresh = CollisionChecker(iiwa, scene, exact=True).is_valid(q[1597])
    assert forward[1597] == fresh is False


def test_two_threads_share_a_checker(panda):
    """OMPL's PRM checks states from two threads: their answers must not mix."""
    import sys
    import threading

    scene = generate_scene(panda, "cage", 0)[0]
    checker = CollisionChecker(panda, scene)
    rng = np.random.default_rng(12)
    batches = [panda.sample_uniform(1500, rng) for _ in range(2)]
    expected = [CollisionChecker(panda, scene).valid(b) for b in batches]
    got = [None, None]

    def work(k):
        got[k] = np.array([checker.is_valid(q) for q in batches[k]])

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as the interpreter can
    try:
        threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    for k in range(2):
        np.testing.assert_array_equal(got[k], expected[k])


def test_a_validity_checker_object_sees_each_state_of_the_motion(panda):
    """An ``ob.StateValidityChecker`` set on the setup gets every state OMPL's validator
    would send, with its values: a motion crossing q0 = 0 is refused by a checker that
    refuses q0 > 0, one staying below is not."""
    from ompl import base as ob

    from sv_planning.planning import StateConverter, make_setup

    ss = make_setup(panda, generate_scene(panda, "table", 0)[0])
    si = ss.getSpaceInformation()
    convert = StateConverter(si.getStateSpace())
    seen = []

    class BelowZero(ob.StateValidityChecker):
        def isValid(self, state):  # noqa: N802 (OMPL's name)
            seen.append(state[0])
            return state[0] <= 0.0

    checker = BelowZero(si)
    ss.setStateValidityChecker(checker)
    si.setup()
    a = panda.lower + 0.1
    b = a.copy()
    b[0] = -0.2  # stays below zero
    assert si.checkMotion(convert.to_state(a), convert.to_state(b))
    assert len(seen) > 10 and max(seen) <= -0.2 + 1e-9 and min(seen) >= a[0] - 1e-9
    c = a.copy()
    c[0] = 0.5  # crosses zero
    assert not si.checkMotion(convert.to_state(a), convert.to_state(c))
    assert ss.checker.checks == 0  # the robot's checker was not asked


def test_the_cspace_validator_refuses_a_space_of_another_dimension(panda):
    from ompl import base as ob

    from sv_planning.planning import CSpaceMotionValidator
    from sv_planning.planning.setup import robot_space

    si = ob.SpaceInformation(robot_space(load_robot("lshape")))
    with pytest.raises(PlanningError, match="6 dimensions, panda has 7 degrees of freedom"):
        CSpaceMotionValidator(si, CollisionChecker(panda))
