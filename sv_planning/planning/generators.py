"""Built-in seeded scenes, each with a collision-free start and goal.

For the arms (obstacles in front of the base, along +x, turned by a random yaw about the
base): ``table`` (a table top with a few objects on it), ``shelf`` (a bookshelf), ``cage``
(posts and bars around the robot) and ``box`` (an open box to reach into), the kinds of
MotionBenchMaker, with start and goal drawn uniformly among valid configurations: easy
problems, most of them solved in a few hundred collision checks.

The pick problems put the robot's tool (the origin of its last collision geometry) where
MotionBenchMaker's do, which makes them hard: ``bookshelf`` (from one bin of a shelf with
a divider to another bin), ``box_pick`` (from above the box to deep inside it) and
``table_under_pick`` (from above a table to under its top, between its legs).

For free-flying bodies (``lshape``): ``room`` (a room cluttered with boxes), ``window``
(a wall with one window; start and goal on either side), ``windows`` (two walls whose
windows do not line up; start before the first, goal behind the second) and ``narrow``
(a wall whose square window, 0.46-0.52 m wide, lets the L-shape's 0.4 x 0.6 m through
only with its long bar along the passage and its short bar in the window's plane: a
narrow passage in orientation as much as in position).

The same robot, name and seed always give the same problem. Among the valid
configurations that meet a problem's start and goal regions, a pair whose straight line
is blocked is preferred.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import SceneError
from ..robots import Robot
from .collision import CollisionChecker
from .scene import Box, Cylinder, Obstacle, PlanningProblem, Pose, Scene, Sphere

ARM_SCENES = ("table", "shelf", "cage", "box")
PICK_SCENES = ("bookshelf", "box_pick", "table_under_pick")
BODY_SCENES = ("room", "window", "windows", "narrow")
_ALL = ARM_SCENES + ("room", "window") + PICK_SCENES + ("windows", "narrow")  # seed streams


def _is_body(robot: Robot) -> bool:
    return bool(robot.shift_invariant)


def available_scenes(robot: Robot) -> tuple[str, ...]:
    """Names of the built-in scenes for ``robot``."""
    return BODY_SCENES if _is_body(robot) else ARM_SCENES + PICK_SCENES


def _box(name, centre, size, yaw=0.0) -> Box:
    return Box(name, Pose.from_rpy(centre, yaw=yaw), size=tuple(size))


def _turn(obstacles: list[Obstacle], yaw: float) -> list[Obstacle]:
    """Rotate every obstacle about the base's z axis by ``yaw``."""
    turn = Pose.from_rpy((0, 0, 0), yaw=yaw)
    return [replace(ob, pose=turn.compose(ob.pose)) for ob in obstacles]


def _table(rng: np.random.Generator) -> list[Obstacle]:
    depth, width, height = rng.uniform(0.5, 0.7), rng.uniform(0.9, 1.2), rng.uniform(0.0, 0.25)
    near = rng.uniform(0.3, 0.4)
    obs: list[Obstacle] = [
        _box("table", (near + depth / 2, 0, height - 0.02), (depth, width, 0.04))
    ]
    for k in range(int(rng.integers(3, 6))):
        x, y = rng.uniform(near + 0.05, near + min(depth, 0.45)), rng.uniform(-0.35, 0.35)
        kind = rng.integers(3)
        if kind == 0:
            size = rng.uniform(0.04, 0.12, 3)
            obs.append(
                _box(f"object{k}", (x, y, height + size[2] / 2), size, rng.uniform(-np.pi, np.pi))
            )
        elif kind == 1:
            r, h = rng.uniform(0.02, 0.05), rng.uniform(0.08, 0.25)
            obs.append(Cylinder(f"object{k}", Pose((x, y, height + h / 2)), radius=r, height=h))
        else:
            r = rng.uniform(0.03, 0.06)
            obs.append(Sphere(f"object{k}", Pose((x, y, height + r)), radius=r))
    return obs


def _shelf(rng: np.random.Generator) -> list[Obstacle]:
    x0, width, depth = rng.uniform(0.55, 0.7), rng.uniform(0.7, 0.9), rng.uniform(0.25, 0.35)
    top, t = rng.uniform(1.1, 1.4), 0.02
    xc = x0 + depth / 2
    obs: list[Obstacle] = [
        _box("back", (x0 + depth + t / 2, 0, top / 2), (t, width, top)),
        _box("left", (xc, width / 2, top / 2), (depth, t, top)),
        _box("right", (xc, -width / 2, top / 2), (depth, t, top)),
    ]
    levels = np.sort(rng.uniform(0.15, top - 0.1, int(rng.integers(3, 5))))
    for k, z in enumerate(np.append(levels, top)):
        obs.append(_box(f"board{k}", (xc, 0, z), (depth, width, t)))
    return obs


def _cage(rng: np.random.Generator) -> list[Obstacle]:
    half, height, r = rng.uniform(0.5, 0.65), rng.uniform(0.9, 1.1), 0.02
    obs: list[Obstacle] = []
    corners = [(sx * half, sy * half) for sx in (1, -1) for sy in (1, -1)]
    for k, (x, y) in enumerate(corners):
        obs.append(Cylinder(f"post{k}", Pose((x, y, height / 2)), radius=r, height=height))
    sides = [
        ((half, 0), (0.04, 2 * half, 0.04)),
        ((-half, 0), (0.04, 2 * half, 0.04)),
        ((0, half), (2 * half, 0.04, 0.04)),
        ((0, -half), (2 * half, 0.04, 0.04)),
    ]
    for k, ((x, y), size) in enumerate(sides):
        obs.append(_box(f"top{k}", (x, y, height), size))
    for k in rng.choice(4, size=2, replace=False):
        (x, y), size = sides[int(k)]
        obs.append(_box(f"rail{k}", (x, y, rng.uniform(0.35, 0.6)), size))
    return obs


def _open_box(rng: np.random.Generator) -> list[Obstacle]:
    x0, length, width = rng.uniform(0.4, 0.5), rng.uniform(0.3, 0.4), rng.uniform(0.35, 0.5)
    height, floor, t = rng.uniform(0.15, 0.3), rng.uniform(0.0, 0.2), 0.02
    xc, zc = x0 + length / 2, floor + height / 2
    return [
        _box("bottom", (xc, 0, floor), (length, width, t)),
        _box("near", (x0, 0, zc), (t, width, height)),
        _box("far", (x0 + length, 0, zc), (t, width, height)),
        _box("left", (xc, width / 2, zc), (length, t, height)),
        _box("right", (xc, -width / 2, zc), (length, t, height)),
    ]


def _room(rng: np.random.Generator) -> list[Obstacle]:
    return [
        _box(
            f"box{k}",
            rng.uniform(-1.3, 1.3, 3),
            rng.uniform(0.15, 0.5, 3),
            rng.uniform(-np.pi, np.pi),
        )
        for k in range(int(rng.integers(8, 15)))
    ]


def _wall(x: float, y0: float, z0: float, half: float, tag: str = "") -> list[Obstacle]:
    """A 10 cm wall at ``x`` with a square window of half-width ``half`` around (y0, z0)."""
    t, extent = 0.1, 1.6
    lo_y, hi_y, lo_z, hi_z = y0 - half, y0 + half, z0 - half, z0 + half
    return [
        _box(f"above{tag}", (x, 0, (hi_z + extent) / 2), (t, 2 * extent, extent - hi_z)),
        _box(f"below{tag}", (x, 0, (lo_z - extent) / 2), (t, 2 * extent, lo_z + extent)),
        _box(f"left{tag}", (x, (hi_y + extent) / 2, z0), (t, extent - hi_y, 2 * half)),
        _box(f"right{tag}", (x, (lo_y - extent) / 2, z0), (t, lo_y + extent, 2 * half)),
    ]


def _window(rng: np.random.Generator) -> tuple[list[Obstacle], float]:
    x = rng.uniform(-0.2, 0.2)
    y0, z0 = rng.uniform(-0.5, 0.5, 2)
    return _wall(x, y0, z0, rng.uniform(0.35, 0.45)), x


def _narrow(rng: np.random.Generator) -> tuple[list[Obstacle], float]:
    """A wall with a window a little wider than the L-shape's short bar is long."""
    x = rng.uniform(-0.2, 0.2)
    y0, z0 = rng.uniform(-0.4, 0.4, 2)
    return _wall(x, y0, z0, rng.uniform(0.23, 0.26)), x


def _windows(rng: np.random.Generator) -> tuple[list[Obstacle], float, float]:
    """Two walls 0.8-0.9 m apart whose windows are at least 0.4 m out of line."""
    x1 = rng.uniform(-0.5, -0.35)
    x2 = x1 + rng.uniform(0.8, 0.9)
    first = rng.uniform(-0.5, 0.5, 2)
    while True:
        second = rng.uniform(-0.5, 0.5, 2)
        if np.abs(second - first).max() >= 0.4:
            break
    obs = _wall(x1, *first, rng.uniform(0.35, 0.42)) + _wall(
        x2, *second, rng.uniform(0.35, 0.42), "2"
    )
    return obs, x1 - 0.45, x2 + 0.45


def _bookshelf(rng: np.random.Generator):
    """A shelf with a divider; start and goal with the tool in two different bins."""
    x0, width, depth = rng.uniform(0.45, 0.55), rng.uniform(0.7, 0.8), rng.uniform(0.3, 0.35)
    t, xc = 0.02, x0 + depth / 2
    boards = np.cumsum(np.r_[rng.uniform(0.15, 0.3), rng.uniform(0.28, 0.34, 3)])
    top = boards[-1]
    obs: list[Obstacle] = [
        _box("back", (x0 + depth + t / 2, 0, top / 2), (t, width, top)),
        _box("left", (xc, width / 2, top / 2), (depth, t, top)),
        _box("right", (xc, -width / 2, top / 2), (depth, t, top)),
        _box("divider", (xc, 0, (boards[0] + top) / 2), (depth, t, top - boards[0])),
    ]
    for k, z in enumerate(boards):
        obs.append(_box(f"board{k}", (xc, 0, z), (depth, width, t)))
    bins = [(lo, hi, side) for lo, hi in zip(boards[:-1], boards[1:]) for side in (-1, 1)]
    a, b = rng.choice(len(bins), size=2, replace=False)

    def inside(k):
        lo, hi, side = bins[k]

        def region(p):
            y = side * p[:, 1]
            return (
                (p[:, 0] > x0 + 0.08) & (p[:, 0] < x0 + depth - 0.04)
                & (y > 0.04) & (y < width / 2 - 0.04)
                & (p[:, 2] > lo + 0.05) & (p[:, 2] < hi - 0.05)
            )  # fmt: skip

        return region

    return obs, inside(int(a)), inside(int(b))


def _box_pick(rng: np.random.Generator):
    """A deep, narrow open box; start with the tool above it, goal deep inside."""
    x0, length, width = rng.uniform(0.4, 0.5), rng.uniform(0.3, 0.36), rng.uniform(0.32, 0.38)
    height, floor, t = rng.uniform(0.3, 0.36), rng.uniform(0.0, 0.1), 0.02
    xc, zc, rim = x0 + length / 2, floor + height / 2, floor + height
    obs = [
        _box("bottom", (xc, 0, floor), (length, width, t)),
        _box("near", (x0, 0, zc), (t, width, height)),
        _box("far", (x0 + length, 0, zc), (t, width, height)),
        _box("left", (xc, width / 2, zc), (length, t, height)),
        _box("right", (xc, -width / 2, zc), (length, t, height)),
    ]

    def above(p):
        return (np.abs(p[:, 0] - xc) < length) & (np.abs(p[:, 1]) < width) & (p[:, 2] > rim + 0.15)

    def deep(p):
        return (
            (np.abs(p[:, 0] - xc) < length / 2 - 0.05) & (np.abs(p[:, 1]) < width / 2 - 0.05)
            & (p[:, 2] > floor + 0.05) & (p[:, 2] < rim - 0.1)
        )  # fmt: skip

    return obs, above, deep


def _table_under(rng: np.random.Generator):
    """A table with legs; start with the tool above the top, goal under it."""
    near, depth, width = rng.uniform(0.3, 0.35), rng.uniform(0.5, 0.6), rng.uniform(0.8, 1.0)
    height, t = rng.uniform(0.4, 0.5), 0.04
    xc = near + depth / 2
    obs: list[Obstacle] = [_box("top", (xc, 0, height - t / 2), (depth, width, t))]
    for k, (sx, sy) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]):
        x, y = xc + sx * (depth / 2 - 0.03), sy * (width / 2 - 0.03)
        obs.append(_box(f"leg{k}", (x, y, (height - t) / 2), (0.04, 0.04, height - t)))
    obs.append(_box("bar", (xc + depth / 2 - 0.03, 0, 0.12), (0.04, width, 0.04)))

    def over(p):
        return (
            (np.abs(p[:, 0] - xc) < depth / 2) & (np.abs(p[:, 1]) < width / 2)
            & (p[:, 2] > height + 0.1)
        )  # fmt: skip

    def under(p):
        return (
            (np.abs(p[:, 0] - xc) < depth / 2 - 0.1) & (np.abs(p[:, 1]) < width / 2 - 0.1)
            & (p[:, 2] < height - 0.12) & (p[:, 2] > 0.05)
        )  # fmt: skip

    return obs, over, under


def generate_scene(robot: Robot, name: str, seed: int = 0, redraw: int = 0) -> tuple[Scene, dict]:
    """The obstacles of a built-in scene, and hints for sampling its start and goal.

    ``redraw`` > 0 draws another scene from the same seed (``generate_problem`` does when
    a scene admits no start or goal).
    """
    if name not in available_scenes(robot):
        raise SceneError(
            f"unknown scene {name!r} for {robot.name}; "
            f"built-in scenes: {', '.join(available_scenes(robot))}"
        )
    rng = np.random.default_rng([seed, _ALL.index(name)] + ([redraw] if redraw else []))
    hints: dict = {}
    if name in ("window", "narrow"):
        obs, x = (_window if name == "window" else _narrow)(rng)
        hints = {"split_x": x}
    elif name == "windows":
        obs, before, behind = _windows(rng)
        hints = {"before_x": before, "behind_x": behind}
    elif name == "room":
        obs = _room(rng)
    elif name in PICK_SCENES:
        build = {"bookshelf": _bookshelf, "box_pick": _box_pick, "table_under_pick": _table_under}
        obs, start_region, goal_region = build[name](rng)
        yaw = rng.uniform(-0.6, 0.6)
        obs = _turn(obs, yaw)
        hints = {
            "start_region": _turned(start_region, yaw),
            "goal_region": _turned(goal_region, yaw),
        }
    else:
        build = {"table": _table, "shelf": _shelf, "cage": _cage, "box": _open_box}[name]
        obs = build(rng)
        if name != "cage":
            obs = _turn(obs, rng.uniform(-0.6, 0.6))
    return Scene(tuple(obs), name=f"{name}-{seed}", frame="world"), hints


def _turned(region, yaw: float):
    """``region`` (a test on points (n, 3) in the scene's frame) after turning by ``yaw``."""
    c, s = np.cos(yaw), np.sin(yaw)

    def test(p):
        x, y = c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1]
        return region(np.stack([x, y, p[:, 2]], axis=1))

    return test


def tool_points(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Where the robot's tool is, (n, 3): the origin of its last collision geometry."""
    return robot.geometry_placements(q, [-1])[:, 0, :, 3]


def generate_problem(
    robot: Robot, name: str, seed: int = 0, attempts: int = 2000
) -> PlanningProblem:
    """A built-in scene with a valid start and goal, seeded.

    Args:
        robot: the robot (arms and free-flying bodies have different scenes).
        name: one of :func:`available_scenes`.
        seed: the seed of the obstacles and of the start and goal.
        attempts: valid-looking configurations tried at most for each of start and goal,
            in each of up to 8 scenes drawn from the seed.

    Raises:
        SceneError: an unknown name, or no valid start and goal within ``attempts``.
    """
    for redraw in range(8):
        scene, hints = generate_scene(robot, name, seed, redraw)
        problem = _problem(robot, scene, hints, seed, attempts)
        if problem is not None:
            return problem
    raise SceneError(f"no valid start and goal for {robot.name} in {name}-{seed}")


def _problem(robot: Robot, scene: Scene, hints: dict, seed: int, attempts: int):
    """A start and goal in ``scene`` as ``hints`` ask, or None if none was found."""
    checker = CollisionChecker(robot, scene)
    rng = np.random.default_rng([seed, 7919])
    lower, upper = robot.lower.copy(), robot.upper.copy()

    def draw(side: int) -> np.ndarray | None:
        lo, hi = lower.copy(), upper.copy()
        if "split_x" in hints:  # start before the wall, goal behind it
            x = hints["split_x"]
            if side < 0:
                hi[0] = x - 0.45
            else:
                lo[0] = x + 0.45
        if "before_x" in hints:
            if side < 0:
                hi[0] = hints["before_x"]
            else:
                lo[0] = hints["behind_x"]
        region = hints.get("start_region" if side < 0 else "goal_region")
        if region is None:
            for _ in range(attempts):
                q = rng.uniform(lo, hi)
                if checker.is_valid(q):
                    return q
            return None
        # the tool in a region: draw in batches, test the tool point, then collisions
        tried = 0
        for _ in range(200):
            qs = rng.uniform(lo, hi, size=(4096, robot.dof))
            for q in qs[region(tool_points(robot, qs))]:
                if checker.is_valid(q):
                    return q
                tried += 1
                if tried >= attempts:
                    return None
        return None

    step = 0.02 * float(np.linalg.norm(upper - lower))
    fallback = None
    for _ in range(20):
        start, goal = draw(-1), draw(+1)
        if start is None or goal is None:
            break
        fallback = fallback or (start, goal)
        if not checker.motion_valid(start, goal, step):
            break
    else:
        start, goal = fallback if fallback else (None, None)
    if start is None or goal is None:
        return None
    return PlanningProblem(scene, start, goal, robot.name)
