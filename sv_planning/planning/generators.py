"""Built-in seeded scenes, each with a collision-free start and goal.

For the arms (obstacles in front of the base, along +x, turned by a random yaw about the
base): ``table`` (a table top with a few objects on it), ``shelf`` (a bookshelf), ``cage``
(posts and bars around the robot) and ``box`` (an open box to reach into), the kinds of
MotionBenchMaker. For free-flying bodies (``lshape``): ``room`` (a room cluttered with
boxes) and ``window`` (a wall with one window; start and goal on either side).

The same robot, name and seed always give the same problem. The start and goal are drawn
uniformly among valid configurations, preferring a pair whose straight line is blocked.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import SceneError
from ..robots import Robot
from .collision import CollisionChecker
from .scene import Box, Cylinder, Obstacle, PlanningProblem, Pose, Scene, Sphere

ARM_SCENES = ("table", "shelf", "cage", "box")
BODY_SCENES = ("room", "window")


def _is_body(robot: Robot) -> bool:
    return bool(robot.shift_invariant)


def available_scenes(robot: Robot) -> tuple[str, ...]:
    """Names of the built-in scenes for ``robot``."""
    return BODY_SCENES if _is_body(robot) else ARM_SCENES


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


def _window(rng: np.random.Generator) -> tuple[list[Obstacle], float]:
    x, t, extent = rng.uniform(-0.2, 0.2), 0.1, 1.6
    y0, z0 = rng.uniform(-0.5, 0.5, 2)
    half = rng.uniform(0.35, 0.45)
    lo_y, hi_y, lo_z, hi_z = y0 - half, y0 + half, z0 - half, z0 + half
    obs = [
        _box("above", (x, 0, (hi_z + extent) / 2), (t, 2 * extent, extent - hi_z)),
        _box("below", (x, 0, (lo_z - extent) / 2), (t, 2 * extent, lo_z + extent)),
        _box("left", (x, (hi_y + extent) / 2, z0), (t, extent - hi_y, 2 * half)),
        _box("right", (x, (lo_y - extent) / 2, z0), (t, lo_y + extent, 2 * half)),
    ]
    return obs, x


def generate_scene(robot: Robot, name: str, seed: int = 0) -> tuple[Scene, dict]:
    """The obstacles of a built-in scene, and hints for sampling its start and goal."""
    if name not in available_scenes(robot):
        raise SceneError(
            f"unknown scene {name!r} for {robot.name}; "
            f"built-in scenes: {', '.join(available_scenes(robot))}"
        )
    rng = np.random.default_rng([seed, list(ARM_SCENES + BODY_SCENES).index(name)])
    hints: dict = {}
    if name == "window":
        obs, x = _window(rng)
        hints = {"split_x": x}
    elif name == "room":
        obs = _room(rng)
    else:
        build = {"table": _table, "shelf": _shelf, "cage": _cage, "box": _open_box}[name]
        obs = build(rng)
        if name != "cage":
            obs = _turn(obs, rng.uniform(-0.6, 0.6))
    return Scene(tuple(obs), name=f"{name}-{seed}", frame="world"), hints


def generate_problem(
    robot: Robot, name: str, seed: int = 0, attempts: int = 2000
) -> PlanningProblem:
    """A built-in scene with a valid start and goal, seeded.

    Args:
        robot: the robot (arms and free-flying bodies have different scenes).
        name: one of :func:`available_scenes`.
        seed: the seed of the obstacles and of the start and goal.
        attempts: configurations drawn at most when looking for valid ones.

    Raises:
        SceneError: an unknown name, or no valid start and goal within ``attempts``.
    """
    scene, hints = generate_scene(robot, name, seed)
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
        for _ in range(attempts):
            q = rng.uniform(lo, hi)
            if checker.is_valid(q):
                return q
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
        raise SceneError(f"no valid start and goal for {robot.name} in {scene.name}")
    return PlanningProblem(scene, start, goal, robot.name)
