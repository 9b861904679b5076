import numpy as np
import pytest
from ompl import base as ob
from ompl import tools as ot
from planning_helpers import anisotropic_model, exact_path_collisions, toy_setup, toy_wall_hits

from sv_planning.errors import MetricError, PlanningError
from sv_planning.planning import (
    PRM,
    RRT,
    EuclideanDistance,
    LazyPRM,
    PropertyRecorder,
    RRTConnect,
    SVDistance,
    generate_problem,
    make_planner,
    make_setup,
    path_sv,
    register_metric,
    solution_path,
)


def stop_after(planner, iterations):
    """Stop after a number of the planner's iterations, not a time: the same on any machine."""
    return ob.PlannerTerminationCondition(lambda: planner.counters["iterations"] >= iterations)


def lightest(n, edges, weights, sources, targets):
    """The least total weight from ``sources`` to ``targets`` (a plain Dijkstra, for reference)."""
    import heapq

    adjacent = [[] for _ in range(n)]
    for (i, j), w in zip(edges.tolist(), weights.tolist()):
        adjacent[i].append((j, w))
        adjacent[j].append((i, w))
    best = {s: 0.0 for s in sources}
    heap = [(0.0, s) for s in sources]
    while heap:
        d, i = heapq.heappop(heap)
        if i in targets:
            return d
        if d > best[i]:
            continue
        for j, w in adjacent[i]:
            if d + w < best.get(j, np.inf):
                best[j] = d + w
                heapq.heappush(heap, (d + w, j))
    return np.inf


def path_weight(roadmap, nodes):
    """The sum of the roadmap's weights of the edges between consecutive ``nodes``."""
    index = {tuple(sorted(e)): k for k, e in enumerate(roadmap.edges.tolist())}
    return sum(roadmap.weights[index[tuple(sorted(e))]] for e in zip(nodes[:-1], nodes[1:]))


PLANNERS = {
    "prm": lambda si, m: PRM(si, m, seed=1),
    "prmradius": lambda si, m: PRM(si, m, connection="radius", radius=0.6, seed=1),
    "prmcomponents": lambda si, m: PRM(si, m, connection="components", seed=1),
    "lazyprm": lambda si, m: LazyPRM(si, m, seed=1),
    "rrt": lambda si, m: RRT(si, m, seed=1, goal_bias=0.2),
    "rrtconnect": lambda si, m: RRTConnect(si, m, seed=1),
    "rrtconnectbackoff": lambda si, m: RRTConnect(si, m, seed=1, backoff=0.25),
}


@pytest.mark.parametrize("name", PLANNERS)
def test_solves_around_the_wall(name):
    ss = toy_setup()
    planner = PLANNERS[name](ss.getSpaceInformation(), None)
    ss.setPlanner(planner)
    status = ss.solve(stop_after(planner, 5000))
    assert status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    path = solution_path(ss, 2)
    assert path[0] == pytest.approx([-0.5, 0]) and path[-1] == pytest.approx([0.5, 0])
    assert ss.getSolutionPath().check() and toy_wall_hits(path) == 0
    c = planner.counters
    assert c["collision_checks"] > 0 and c["local_attempts"] >= c["local_failures"] > 0
    assert c["metric_calls"] > 0 and c["graph_states"] >= 2
    props = planner.properties()
    assert props["metric calls INTEGER"] == str(c["metric_calls"])
    data = planner.planner_data()
    assert data.numVertices() == c["graph_states"] and data.numEdges() == c["graph_motions"]
    assert data.numStartVertices() == 1
    planner.clear()
    assert planner.counters["graph_states"] == 0


@pytest.mark.parametrize("name", PLANNERS)
def test_invalid_start_and_goal_give_ompl_statuses(name):
    ss = toy_setup(start=(0.0, 0.0))
    ss.setPlanner(PLANNERS[name](ss.getSpaceInformation(), None))
    assert ss.solve(0.5).getStatus() == ob.PlannerStatus.INVALID_START
    ss = toy_setup(goal=(0.0, 0.5))
    ss.setPlanner(PLANNERS[name](ss.getSpaceInformation(), None))
    assert ss.solve(0.5).getStatus() == ob.PlannerStatus.INVALID_GOAL


@pytest.mark.parametrize("name", ["prm", "lazyprm", "rrtconnect", "rrtconnectbackoff"])
def test_respects_the_termination_condition(name):
    ss = toy_setup(goal=(0.5, 0.0))
    wall = ss.getSpaceInformation()
    ss.setStateValidityChecker(lambda s: abs(s[0]) >= 0.2)  # a wall with no way round
    planner = PLANNERS[name](wall, None)
    ss.setPlanner(planner)
    assert ss.solve(stop_after(planner, 150)).getStatus() == ob.PlannerStatus.TIMEOUT
    assert planner.counters["iterations"] == 150  # it asks before every iteration
    assert ss.solve(0.05).getStatus() == ob.PlannerStatus.TIMEOUT  # and a timed condition


def test_rrt_returns_an_approximate_solution_when_blocked():
    ss = toy_setup()
    ss.setStateValidityChecker(lambda s: abs(s[0]) >= 0.2)
    planner = RRT(ss.getSpaceInformation(), seed=0)
    ss.setPlanner(planner)
    assert ss.solve(stop_after(planner, 200)).getStatus() == ob.PlannerStatus.APPROXIMATE_SOLUTION


class MotionLog(RRT):
    """An RRT that keeps every motion it tests."""

    def check_motion(self, q1, q2):
        self.motions.append((tuple(q1), tuple(q2)))
        return super().check_motion(q1, q2)


@pytest.mark.parametrize("retry", [False, True])
def test_rrt_steps_from_each_node_towards_the_goal_once(retry):
    ss = toy_setup()
    ss.setStateValidityChecker(lambda s: abs(s[0]) >= 0.2)  # the goal is out of reach
    si = ss.getSpaceInformation()
    # range 5: every step reaches its sample
    planner = MotionLog(si, seed=0, goal_bias=0.5, range=5.0, retry_goal=retry)
    planner.motions = []
    ss.setPlanner(planner)
    ss.solve(stop_after(planner, 300))
    to_goal = [m for m in planner.motions if m[1] == (0.5, 0.0)]
    repeated = len(to_goal) - len(set(to_goal))
    assert len(to_goal) > 20
    assert (repeated > 0) == retry  # OMPL's RRT tests the nearest node's failed step again


class TwoNearest(EuclideanDistance):
    """Euclidean distance to the two nearest rows, +inf beyond (a prefilter of width 2)."""

    def _distances(self, q, Q):
        d = super()._distances(q, Q)
        d[np.argsort(d)[2:]] = np.inf
        return d


def test_rrt_ranks_only_untried_nodes_towards_the_goal():
    ss = toy_setup()
    ss.setStateValidityChecker(lambda s: abs(s[0]) >= 0.2)
    si = ss.getSpaceInformation()
    planner = MotionLog(si, TwoNearest(2), seed=0, goal_bias=0.5, range=5.0)
    planner.motions = []
    ss.setPlanner(planner)
    ss.solve(stop_after(planner, 300))
    to_goal = [m for m in planner.motions if m[1] == (0.5, 0.0)]
    # a prefiltered metric's candidates come from the untried nodes, so every goal sample
    # steps from a new node, not only the first time a node enters the two nearest
    assert len(to_goal) == len(set(to_goal)) > 0.1 * planner.counters["iterations"]


@pytest.mark.parametrize("retry", [False, True])
def test_rrt_samples_uniformly_once_every_node_tried_the_goal(retry):
    ss = toy_setup()
    ss.setStateValidityChecker(lambda s: abs(s[0]) >= 0.2)
    planner = RRT(ss.getSpaceInformation(), seed=0, goal_bias=1.0, retry_goal=retry)
    ss.setPlanner(planner)
    ss.solve(stop_after(planner, 200))
    assert (planner.tree.n > 10) != retry  # retrying, the start steps at the goal forever


def test_a_failing_metric_gives_crash_not_an_abort():
    class Broken(EuclideanDistance):
        def _distances(self, q, Q):
            raise RuntimeError("metric exploded")

    ss = toy_setup()
    planner = RRTConnect(ss.getSpaceInformation(), Broken(2))
    ss.setPlanner(planner)
    assert ss.solve(1.0).getStatus() == ob.PlannerStatus.CRASH
    assert "exploded" in str(planner.last_error)


@pytest.mark.parametrize("name", ["prm", "lazyprm", "rrt", "rrtconnect"])
def test_planners_take_the_sv_metric(name):
    model = anisotropic_model([10.0, 0.1])
    ss = toy_setup()
    planner = register_metric(ss, SVDistance(model), name, seed=3)
    assert planner.getName().endswith("[sv]")
    assert ss.solve(stop_after(planner, 5000))
    assert planner.metric.calls == planner.counters["metric_calls"] > 0

    def sv(a, b):  # the model's closed form: 0.01 + 10 |Δx| + 0.1 |Δy| (half-ranges 1)
        return 0.01 + np.abs(b - a) @ [10.0, 0.1]

    path = solution_path(ss, 2)
    exact = sum(sv(a, b) for a, b in zip(path[:-1], path[1:]))
    assert path_sv(model, path) == pytest.approx(exact, rel=1e-5)
    assert SVDistance(model).path_length(path) == pytest.approx(exact, rel=1e-5)
    if name in ("prm", "lazyprm"):  # edges are weighted by SV′, the path is the lightest one
        rm = planner.roadmap
        e = rm.edges
        assert rm.weights == pytest.approx(sv(rm.states[e[:, 0]], rm.states[e[:, 1]]), abs=1e-4)
        nodes = [int(np.flatnonzero((rm.states == q).all(axis=1))[0]) for q in path]
        usable = planner.edge_state != -1 if name == "lazyprm" else slice(None)
        least = lightest(rm.n, e[usable], rm.weights[usable], planner._start_ids,
                         set(planner._goal_ids))  # fmt: skip
        assert path_weight(rm, nodes) == pytest.approx(least, rel=1e-9)


def test_planner_options_are_checked():
    si = toy_setup().getSpaceInformation()
    with pytest.raises(PlanningError, match="needs a positive radius"):
        PRM(si, connection="radius")
    with pytest.raises(PlanningError, match="unknown planner 'rrt-star'"):
        make_planner("rrt-star", si)
    with pytest.raises(PlanningError, match="unknown RRT option"):
        RRT(si, gaol_bias=0.1)
    with pytest.raises(MetricError, match="3-dimensional"):
        RRT(si, EuclideanDistance(3))


def test_benchmark_records_our_counters(tmp_path, by_count):
    ss = toy_setup()
    si = ss.getSpaceInformation()
    bench = ot.Benchmark(ss, "toy")
    bench.addPlanner(RRTConnect(si, seed=1))
    bench.addPlanner(PRM(si, seed=1))
    recorder = PropertyRecorder(bench)
    request = ot.Request(0.5, 256.0, 2)
    request.displayProgress = False
    request.saveConsoleOutput = False  # else a .console file lands in the working directory
    bench.benchmark(request)
    log = tmp_path / "toy.log"
    bench.saveResultsToFile(str(log))
    recorder.merge(log)
    text = log.read_text()
    assert "metric calls INTEGER" in text and "collision checks INTEGER" in text
    assert len(recorder.runs["PRM[euclidean]"]) == 2
    import sqlite3

    from ompl import _benchmark_statistics as stats

    db = tmp_path / "toy.db"
    stats.readBenchmarkLog(str(db), [str(log)], moveitformat=False)
    rows = sqlite3.connect(db).execute("select metric_calls from runs").fetchall()
    assert len(rows) == 4 and all(r[0] and r[0] > 0 for r in rows)


class _Renamed(EuclideanDistance):
    """Euclidean distance under another name: a second metric that ranks alike."""

    name = "renamed"


def test_planners_reseeded_alike_draw_the_same_samples():
    ss = toy_setup()
    si = ss.getSpaceInformation()
    a, b = RRT(si, EuclideanDistance(2), seed=1), RRT(si, _Renamed(2), seed=2)
    a.reseed(7)
    b.reseed(7)
    trees = []
    for planner in (a, b, a):  # a again: the seed outlives clear()
        planner.clear()
        ss.setPlanner(planner)
        assert ss.solve(stop_after(planner, 5000))
        assert planner.sampler_seed == 7 and planner.properties()["sampler seed INTEGER"] == "7"
        trees.append(planner.tree.states.copy())
    np.testing.assert_array_equal(trees[0], trees[1])
    np.testing.assert_array_equal(trees[0], trees[2])
    a.reseed(None)  # back to options.seed
    a.clear()
    a.sample()
    assert a.sampler_seed == 1
    with pytest.raises(PlanningError, match="non-negative integer"):
        a.reseed(-3)


def test_merged_log_keeps_a_property_that_only_later_runs_have(tmp_path, by_count):
    ss = toy_setup()
    bench = ot.Benchmark(ss, "toy")
    planner = PRM(ss.getSpaceInformation(), seed=1)
    bench.addPlanner(planner)

    seen = []

    def later_runs_only(p, run):  # like a path's SV, which only solved runs record
        seen.append(run)
        if len(seen) > 1:
            recorder.runs[p.getName()][-1]["path sv REAL"] = f"{len(seen)}.5"

    recorder = PropertyRecorder(bench, then=later_runs_only)
    request = ot.Request(0.5, 256.0, 3)
    request.displayProgress = False
    request.saveConsoleOutput = False
    bench.benchmark(request)
    log = tmp_path / "toy.log"
    bench.saveResultsToFile(str(log))
    recorder.merge(log)
    import sqlite3

    from ompl import _benchmark_statistics as stats

    db = tmp_path / "toy.db"
    stats.readBenchmarkLog(str(db), [str(log)], moveitformat=False)
    rows = sqlite3.connect(db).execute("select path_sv from runs order by id").fetchall()
    assert [r[0] for r in rows] == [None, 2.5, 3.5]


def test_robot_setup_plans_through_the_window(lshape):
    problem = generate_problem(lshape, "window", seed=0)
    ss = make_setup(lshape, problem, resolution=0.01)
    planner = register_metric(ss, EuclideanDistance(lshape), "rrtconnect", seed=0)
    assert ss.solve(stop_after(planner, 20000)).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    path = ss.solution()
    assert all(ss.is_valid(q) for q in path)
    si = ss.getSpaceInformation()
    spacing = si.getStateValidityCheckingResolution() * si.getMaximumExtent()
    assert exact_path_collisions(lshape, problem.scene, path, spacing) == 0


class _BlasThreadsSeen(EuclideanDistance):
    """Euclidean distance that records how many BLAS threads each query could use."""

    def __init__(self, dof):
        super().__init__(dof)
        self.seen = set()

    def _distances(self, q, Q):
        from threadpoolctl import threadpool_info

        self.seen.update(p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas")
        return super()._distances(q, Q)


@pytest.mark.parametrize("name", PLANNERS)
def test_blas_runs_on_one_thread_while_solving(name):
    from threadpoolctl import threadpool_info, threadpool_limits

    from sv_planning.planning import planner as planner_module

    ss = toy_setup()
    metric = _BlasThreadsSeen(2)
    planner = PLANNERS[name](ss.getSpaceInformation(), metric)
    ss.setPlanner(planner)
    with threadpool_limits(2, user_api="blas"):  # what numpy gets on a 2-core machine
        assert ss.solve(stop_after(planner, 5000)).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
        after = {p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"}
    assert planner_module.BLAS_THREADS == 1
    assert metric.seen == {1}
    assert after == {2}  # the limit ends with solve


def test_lazy_prm_checks_only_the_edges_of_candidate_paths():
    ss = toy_setup()
    planner = LazyPRM(ss.getSpaceInformation(), seed=2)
    ss.setPlanner(planner)
    assert ss.solve(stop_after(planner, 5000)).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    state = planner.edge_state
    c = planner.counters
    # every edge was made unchecked; only those on some lightest path were checked, once each
    assert (state == 0).any() and (state != 0).sum() == c["local_attempts"]
    assert (state == -1).sum() == c["local_failures"] > 0
    path = solution_path(ss, 2)
    assert ss.getSolutionPath().check() and toy_wall_hits(path) == 0
    rm = planner.roadmap
    valid = {tuple(sorted(e)) for e in rm.edges[state == 1].tolist()}
    nodes = [int(np.flatnonzero((rm.states == q).all(axis=1))[0]) for q in path]
    assert all(tuple(sorted(e)) in valid for e in zip(nodes[:-1], nodes[1:]))
    # the lightest path over the edges not found invalid is the one returned; the weights
    # are the Euclidean lengths of the edges
    usable = state != -1
    e = rm.edges
    length = np.linalg.norm(rm.states[e[:, 1]] - rm.states[e[:, 0]], axis=1)
    assert rm.weights == pytest.approx(length)
    least = lightest(rm.n, e[usable], length[usable], planner._start_ids, set(planner._goal_ids))
    assert path_weight(rm, nodes) == pytest.approx(least, rel=1e-9)
    # its planner data holds no invalid edge
    assert planner.planner_data().numEdges() == 2 * (state != -1).sum()


def test_lazy_prm_finds_an_edge_invalid_once():
    ss = toy_setup()
    planner = LazyPRM(ss.getSpaceInformation(), seed=5)
    ss.setPlanner(planner)
    ss.solve(stop_after(planner, 5000))
    checked = planner.counters["local_attempts"]
    # solving again from the same roadmap checks no edge twice
    ss.getProblemDefinition().clearSolutionPaths()
    assert ss.solve(stop_after(planner, 5000)).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    assert planner.counters["local_attempts"] == checked
    with pytest.raises(PlanningError, match="k must be >= 1"):
        LazyPRM(ss.getSpaceInformation(), k=0)


def test_lazy_prm_checks_the_heaviest_edge_first():
    checked = []

    class Recording(LazyPRM):
        def check_motion(self, q1, q2):
            rm = self.roadmap
            i = int(np.flatnonzero((rm.states == q1).all(axis=1))[0])
            j = int(np.flatnonzero((rm.states == q2).all(axis=1))[0])
            checked.append(self._edge[(min(i, j), max(i, j))])
            return super().check_motion(q1, q2)

    ss = toy_setup()
    planner = Recording(ss.getSpaceInformation(), seed=2, check_order="heaviest")
    ss.setPlanner(planner)
    assert ss.solve(stop_after(planner, 5000)).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    assert len(checked) == planner.counters["local_attempts"] > 1
    # within each candidate path, unchecked edges go heaviest first: every failure is the
    # heaviest edge its path had left, so the weights checked before it are not lighter
    w = planner.roadmap.weights
    state = planner.edge_state
    fails = [n for n, k in enumerate(checked) if state[k] == -1]
    start = 0
    for f in fails:
        assert all(w[checked[n]] >= w[checked[f]] for n in range(start, f))
        start = f + 1
    with pytest.raises(PlanningError, match="check_order must be one of"):
        LazyPRM(ss.getSpaceInformation(), check_order="random")


def test_make_planner_names_the_heaviest_first_lazy_prm():
    si = toy_setup().getSpaceInformation()
    p = make_planner("lazyprm-heaviest", si, EuclideanDistance(2))
    assert isinstance(p, LazyPRM) and p.options.check_order == "heaviest"
    assert p.getName() == "LazyPRMheaviest[euclidean]"
    assert make_planner("lazyprm", si).getName() == "LazyPRM[euclidean]"


def test_make_planner_names_the_retrying_rrt():
    si = toy_setup().getSpaceInformation()
    p = make_planner("rrt-retry", si, EuclideanDistance(2))
    assert isinstance(p, RRT) and p.options.retry_goal and p.getName() == "RRTretry[euclidean]"
    assert not make_planner("rrt", si).options.retry_goal


def test_make_planner_names_the_backing_off_rrt_connect():
    si = toy_setup().getSpaceInformation()
    p = make_planner("rrtconnect-backoff", si, EuclideanDistance(2), range=0.3)
    assert isinstance(p, RRTConnect) and p.options.backoff == 0.25 and p.options.range == 0.3
    assert p.getName() == "RRTConnectBackoff[euclidean]"
    assert make_planner("rrtconnect", si).options.backoff is None
    for bad in (0.0, 1.0, -0.5, float("nan"), "0.25", True):
        with pytest.raises(PlanningError, match="backoff must be in"):
            RRTConnect(si, backoff=bad)


class ConnectLog(RRTConnect):
    """An RRT-Connect that keeps every motion it tests and its outcome."""

    def check_motion(self, q1, q2):
        ok = super().check_motion(q1, q2)
        self.motions.append((np.array(q1), np.array(q2), ok))
        return ok


@pytest.mark.parametrize("backoff", [None, 0.25])
def test_rrt_connect_backs_off_to_a_shorter_step_when_a_step_collides(backoff):
    ss = toy_setup()
    planner = ConnectLog(ss.getSpaceInformation(), seed=0, backoff=backoff)
    planner.motions = []
    ss.setPlanner(planner)
    assert ss.solve(stop_after(planner, 5000)).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    assert ss.getSolutionPath().check() and toy_wall_hits(solution_path(ss, 2)) == 0
    step = planner.range()
    log = planner.motions
    length = [float(np.linalg.norm(b - a)) for a, b, _ in log]
    short = [i for i, n in enumerate(length) if n == pytest.approx(0.25 * step, rel=1e-9)]
    if backoff is None:
        assert not short  # a step is a whole range or reaches its target
        return
    assert len(short) > 5
    for i in short:  # each follows a longer colliding step from the same node, same direction
        a, b, ok = log[i - 1]
        assert not ok and length[i - 1] > 0.25 * step * 1.001
        assert np.allclose(log[i][0], a)
        assert np.allclose((log[i][1] - a) / length[i], (b - a) / length[i - 1])
    # every collision of a step longer than the short one was followed by a short step
    longer = [i for i, (_, _, ok) in enumerate(log) if not ok and length[i] > 0.25 * step * 1.001]
    assert longer and all(i + 1 in short for i in longer[:-1])
    # and a short step that succeeded is a node of a tree
    nodes = np.concatenate([planner.start_tree.states, planner.goal_tree.states])
    added = [log[i][1] for i in short if log[i][2]]
    assert added and all(np.min(np.linalg.norm(nodes - q, axis=1)) < 1e-12 for q in added)


def test_components_prm_spends_its_k_motions_on_other_components():
    tried = []

    class Recording(PRM):
        def check_motion(self, q1, q2):
            rm = self.roadmap
            i = rm.n - 1  # the new node, already added
            j = int(np.flatnonzero((rm.states[:i] == q1).all(axis=1))[0])
            d = np.linalg.norm(rm.states[:i] - rm.states[i], axis=1)
            rank = int((d < d[j]).sum())  # 0: the nearest earlier node
            tried.append((i, rank, rm.component(j) == rm.component(i)))
            return super().check_motion(q1, q2)

    ss = toy_setup()
    planner = Recording(ss.getSpaceInformation(), seed=2, connection="components", k=3,
                        candidates=12)  # fmt: skip
    ss.setPlanner(planner)
    assert ss.solve(stop_after(planner, 5000)).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    assert planner.getName() == "PRMcomponents[euclidean]"
    rng = np.random.default_rng(0)
    grown = 0
    while grown < 150:  # grow the roadmap on, so that most near nodes share a component
        q = rng.uniform(-1, 1, 2)
        if planner.is_valid(q):
            planner.add_milestone(q)
            grown += 1
    assert len(tried) == planner.counters["local_attempts"] > 0
    assert not any(same for _, _, same in tried)  # never into its own component
    nodes, per_node = np.unique([i for i, _, _ in tried], return_counts=True)
    assert per_node.max() <= 3  # at most k motions per new node
    ranks = [r for _, r, _ in tried]
    assert max(ranks) < 12 and max(ranks) >= 3  # it looks past the 3 nearest, not past 12
    p = make_planner("prm-components", ss.getSpaceInformation(), candidates=5)
    assert p.options.connection == "components" and p.options.candidates == 5
    with pytest.raises(PlanningError, match="candidates must be >= 1"):
        PRM(ss.getSpaceInformation(), connection="components", candidates=0)
    with pytest.raises(PlanningError, match="'k', 'radius' or 'components'"):
        PRM(ss.getSpaceInformation(), connection="nearest")


def test_make_planner_takes_every_name_it_lists():
    from sv_planning.planning.factories import NAMES

    # what each name promises (the docstring of make_planner): the class, the name OMPL
    # reports, and the option that sets it apart
    promised = {
        "prm": (PRM, "PRM", "connection", "k"),
        "prmradius": (PRM, "PRMradius", "connection", "radius"),
        "prmcomponents": (PRM, "PRMcomponents", "connection", "components"),
        "lazyprm": (LazyPRM, "LazyPRM", "check_order", "path"),
        "lazyprmheaviest": (LazyPRM, "LazyPRMheaviest", "check_order", "heaviest"),
        "rrt": (RRT, "RRT", "retry_goal", False),
        "rrtretry": (RRT, "RRTretry", "retry_goal", True),
        "rrtconnect": (RRTConnect, "RRTConnect", "backoff", None),
        "rrtconnectbackoff": (RRTConnect, "RRTConnectBackoff", "backoff", 0.25),
    }
    assert set(NAMES) == set(promised)
    si = toy_setup().getSpaceInformation()
    for name, (cls, ompl_name, option, value) in promised.items():
        options = {"radius": 0.5} if name == "prmradius" else {}
        for spelling in (name, name.upper()):
            p = make_planner(spelling, si, **options)
            assert type(p) is cls and p.getName() == f"{ompl_name}[euclidean]", spelling
            assert getattr(p.options, option) == value, (name, option)
    with pytest.raises(PlanningError, match="expected one of prm, prmradius"):
        make_planner("rrt-star", si)
