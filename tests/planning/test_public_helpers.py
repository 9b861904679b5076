"""Public planning names that no other test reaches: each checked by what it does."""

import dataclasses
import warnings

import numpy as np
import pytest
from ompl import base as ob
from planning_helpers import anisotropic_model, toy_setup

from sv_planning.errors import ConfigurationError, PlanningError
from sv_planning.planning import (
    PRM,
    RRT,
    Box,
    CollisionChecker,
    EuclideanDistance,
    LazyPRM,
    LazyPRMOptions,
    Pose,
    PrefilterDistance,
    PRMOptions,
    RRTConnect,
    RRTConnectOptions,
    RRTOptions,
    Scene,
    StateConverter,
    SVDistance,
    Tree,
    make_setup,
)
from sv_planning.robots.robot import BoundsWarning


def stop_after(planner, iterations):
    """Stop after a number of the planner's iterations, not a time: the same on any machine."""
    return ob.PlannerTerminationCondition(lambda: planner.counters["iterations"] >= iterations)


def _blocked():
    """The toy problem with a wall and no way round: planners run until told to stop."""
    ss = toy_setup()
    ss.setStateValidityChecker(lambda s: abs(s[0]) >= 0.2)
    return ss


def _edge_lengths(states, edges):
    return np.linalg.norm(states[edges[:, 1]] - states[edges[:, 0]], axis=1)


# ---------------------------------------------------------------- options= and overrides


def test_rrt_options_and_keyword_overrides_merge():
    ss = _blocked()
    si = ss.getSpaceInformation()
    options = RRTOptions(range=0.05, goal_bias=0.0, seed=4)
    planner = RRT(si, options=options, seed=9)  # the keyword wins, the rest stays
    assert planner.options == dataclasses.replace(options, seed=9)
    assert options.seed == 4  # the caller's options are not changed
    ss.setPlanner(planner)
    ss.solve(stop_after(planner, 300))
    tree = planner.tree
    child = np.flatnonzero(tree.parents >= 0)
    lengths = np.linalg.norm(tree.states[child] - tree.states[tree.parents[child]], axis=1)
    assert len(child) > 20 and lengths.max() <= 0.05 + 1e-12  # every step at most the range
    assert planner.sampler_seed == 9
    # the same options given as keywords make the same tree
    twin = RRT(si, range=0.05, goal_bias=0.0, seed=9)
    ss.setPlanner(twin)
    ss.solve(stop_after(twin, 300))
    np.testing.assert_array_equal(twin.tree.states, tree.states)
    with pytest.raises(PlanningError, match="unknown RRT option"):
        RRT(si, options=options, rnage=0.1)


def test_rrt_connect_options_set_its_step():
    ss = _blocked()
    options = RRTConnectOptions(range=0.04, seed=2)
    planner = RRTConnect(ss.getSpaceInformation(), options=options, backoff=0.5)
    assert planner.options == dataclasses.replace(options, backoff=0.5)
    assert planner.range() == 0.04 and planner.getName() == "RRTConnectBackoff[euclidean]"
    ss.setPlanner(planner)
    ss.solve(stop_after(planner, 300))
    for tree in (planner.start_tree, planner.goal_tree):
        child = np.flatnonzero(tree.parents >= 0)
        assert len(child) > 5
        steps = np.linalg.norm(tree.states[child] - tree.states[tree.parents[child]], axis=1)
        assert steps.max() <= 0.04 + 1e-12


def test_prm_options_bound_the_motions_per_node():
    ss = _blocked()
    options = PRMOptions(k=2, seed=1)
    planner = PRM(ss.getSpaceInformation(), options=options, seed=3)
    assert planner.options == dataclasses.replace(options, seed=3)
    ss.setPlanner(planner)
    ss.solve(stop_after(planner, 200))
    c = planner.counters
    # each new milestone tries at most k = 2 motions to earlier ones
    assert 0 < c["local_attempts"] <= 2 * planner.roadmap.n
    wide = PRM(ss.getSpaceInformation(), options=dataclasses.replace(options, k=8), seed=3)
    ss.setPlanner(wide)
    ss.solve(stop_after(wide, 200))
    assert wide.counters["local_attempts"] > 2 * planner.roadmap.n


def test_lazy_prm_options_bound_the_edges_per_node():
    ss = _blocked()
    options = LazyPRMOptions(k=3, seed=1)
    planner = LazyPRM(ss.getSpaceInformation(), options=options, check_order="heaviest")
    assert planner.options == dataclasses.replace(options, check_order="heaviest")
    assert planner.getName() == "LazyPRMheaviest[euclidean]"
    ss.setPlanner(planner)
    ss.solve(stop_after(planner, 100))
    rm = planner.roadmap
    assert rm.n > 50 and 0 < len(rm.edges) <= 3 * rm.n  # k = 3 neighbours per new node
    with pytest.raises(PlanningError, match="k must be >= 1"):
        LazyPRM(ss.getSpaceInformation(), options=options, k=0)


# ---------------------------------------------------------------- graphs and states


def test_tree_branches_lead_back_to_the_root():
    tree = Tree(2, capacity=2)  # grows past its capacity
    root = tree.add([0.0, 0.0])
    a = tree.add([1.0, 0.0], root)
    b = tree.add([1.0, 1.0], a)
    c = tree.add([0.0, 1.0], root)
    assert (root, a, b, c) == (0, 1, 2, 3) and tree.n == 4
    assert tree.parent(root) == -1 and tree.parent(b) == a
    np.testing.assert_array_equal(tree.parents, [-1, 0, 1, 0])
    np.testing.assert_array_equal(tree.branch(b), [[0, 0], [1, 0], [1, 1]])
    np.testing.assert_array_equal(tree.branch(c), [[0, 0], [0, 1]])
    np.testing.assert_array_equal(tree[b], [1.0, 1.0])
    tree.clear()
    assert tree.n == 0 and len(tree.states) == 0


def test_array_to_path_holds_the_waypoints():
    ss = toy_setup()
    si = ss.getSpaceInformation()
    convert = StateConverter(si.getStateSpace())
    waypoints = np.array([[-0.5, 0.0], [-0.5, 0.9], [0.5, 0.9], [0.5, 0.0]])
    path = convert.array_to_path(si, waypoints)
    assert path.getStateCount() == 4
    np.testing.assert_array_equal(convert.path_to_array(path), waypoints)
    assert path.length() == pytest.approx(0.9 + 1.0 + 0.9)
    assert path.check()  # round the wall
    assert not convert.array_to_path(si, waypoints[[0, 3]]).check()  # through it


def test_metric_reset_counters():
    metric = EuclideanDistance(2)
    d = metric.distances(np.zeros(2), np.array([[3.0, 4.0], [0.0, 1.0]]))
    np.testing.assert_allclose(d, [5.0, 1.0])
    metric.distances(np.zeros(2), np.ones((1, 2)))
    assert metric.calls == 2 and metric.seconds > 0
    metric.reset_counters()
    assert metric.calls == 0 and metric.seconds == 0.0
    metric.distances(np.zeros(2), np.ones((1, 2)))
    assert metric.calls == 1


def test_prefilter_candidates_are_the_nearest_by_its_weights():
    model = anisotropic_model([4.0, 1.0])
    metric = PrefilterDistance(model, width=5, weights=[2.0, 0.5])
    rng = np.random.default_rng(3)
    q, Q = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, (40, 2))
    # brute force: the 5 smallest weighted distances sqrt(Σ w_i d_i²)
    weighted = np.sqrt(((Q - q) ** 2 * [2.0, 0.5]).sum(axis=1))
    keep = metric.candidates(q, Q)
    assert sorted(keep) == sorted(np.argsort(weighted)[:5])
    d = metric.distances(q, Q)
    assert np.isinf(np.delete(d, keep)).all()
    np.testing.assert_allclose(d[keep], SVDistance(model).distances(q, Q[keep]), rtol=1e-6)
    np.testing.assert_array_equal(np.sort(metric.candidates(q, Q[:4])), np.arange(4))


# ---------------------------------------------------------------- scenes, checks, setups


def test_pose_from_rpy_is_rz_ry_rx():
    roll, pitch, yaw = 0.3, -0.5, 1.2
    pose = Pose.from_rpy((1.0, 2.0, 3.0), roll=roll, pitch=pitch, yaw=yaw)
    c, s = np.cos, np.sin
    rz = np.array([[c(yaw), -s(yaw), 0], [s(yaw), c(yaw), 0], [0, 0, 1]])
    ry = np.array([[c(pitch), 0, s(pitch)], [0, 1, 0], [-s(pitch), 0, c(pitch)]])
    rx = np.array([[1, 0, 0], [0, c(roll), -s(roll)], [0, s(roll), c(roll)]])
    x, y, z, w = pose.orientation
    # the rotation matrix of the unit quaternion (x, y, z, w)
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    np.testing.assert_allclose(r, rz @ ry @ rx, atol=1e-12)
    assert pose.position == (1.0, 2.0, 3.0)
    assert Pose.from_rpy((0, 0, 0)).orientation == pytest.approx((0, 0, 0, 1))


WALL = Scene((Box("wall", Pose((0.0, 0.0, 0.0)), size=(0.1, 3.0, 3.0)),), name="wall")


def test_motion_valid_checks_states_a_resolution_apart(lshape):
    checker = CollisionChecker(lshape, WALL)
    a, b = np.array([-1.0, 0, 0, 0, 0, 0]), np.array([1.0, 0, 0, 0, 0, 0])
    assert checker.is_valid(a) and checker.is_valid(b)
    assert not checker.motion_valid(a, b, 0.05)
    free = CollisionChecker(lshape)  # no obstacle: ceil(2 / 0.05) + 1 = 41 states checked
    assert free.motion_valid(a, b, 0.05) and free.checks == 41
    assert free.motion_valid(a, b, 0.3) and free.checks == 41 + 8  # ceil(2 / 0.3) + 1
    # steps wider than the wall and the body jump it, as the promise of a resolution says
    assert checker.motion_valid(a, b, 2.0)


def _solved_ends(ss):
    """The first and last waypoints of a path our RRT-Connect finds (the query's ends).

    Read from a solution, not from ``ProblemDefinition.getStartState``, whose state the
    bindings free twice (see sv_planning/planning/states.py).
    """
    planner = RRTConnect(ss.getSpaceInformation(), seed=0)
    ss.setPlanner(planner)
    assert ss.solve(stop_after(planner, 2000))
    path = ss.solution()
    ss.clear()
    return path[0], path[-1]


def test_set_start_and_goal_clamps_a_little_and_refuses_more(lshape):
    ss = make_setup(lshape)
    start, goal = np.zeros(6), np.array([0.5, 0.2, 0, 0.3, 0, 0])
    ss.set_start_and_goal(start, goal)
    assert ss.getProblemDefinition().getStartStateCount() == 1
    ends = _solved_ends(ss)
    np.testing.assert_allclose(ends, [start, goal], atol=1e-12)
    just_out = goal.copy()
    just_out[0] = lshape.upper[0] + 1e-9
    with pytest.warns(BoundsWarning):
        ss.set_start_and_goal(start, just_out)
    assert _solved_ends(ss)[1][0] == lshape.upper[0]  # moved onto the limit
    far = goal.copy()
    far[0] = lshape.upper[0] + 0.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ConfigurationError, match="goal"):
            ss.set_start_and_goal(start, far)
