"""Collision checks on OMPL.app's 3D problems: µs per state, default against exact check.

    python -m benchmarks.planning.omplapp_collision --omplapp DIR [--problems A,B]
        [--states 1000] [--seed 0] [--json]

``DIR`` is the ``resources/3D`` folder of the ompl/omplapp repository. For every ``.cfg``
there (or those of ``--problems``, by stem) whose meshes are all present (a missing world
is listed with its reason), the mesh robot among the world mesh
(:func:`~sv_planning.planning.omplapp.read_cfg`), checked on ``--states`` uniform states
of the robot (positions in the cfg's volume, angles in ±π, seed ``--seed``):

- µs per state of ``CollisionChecker(robot, scene).is_valid`` (the default: broad phase,
  the robot mesh's convex hull against the world's BVH, then the meshes themselves where
  the hull touches), each call timed alone: median and mean; and of the exact check
  (``exact=True``, one ``computeCollisions`` on the meshes) beside it;
- the share of the states valid; states the default check calls valid that the exact one
  calls colliding (must be none) and the other way round (the 3 µm margin).

``--json`` prints one JSON object as the last line.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from benchmarks.common import argument_parser, print_json
from sv_planning.errors import SVPlanningError
from sv_planning.planning import CollisionChecker
from sv_planning.planning.omplapp import read_cfg


def _timed(check, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(answers, µs per call) of ``check`` on each state, one call timed at a time."""
    answers = np.empty(len(states), dtype=bool)
    micros = np.empty(len(states))
    clock = time.perf_counter
    for i, q in enumerate(states):
        t0 = clock()
        answers[i] = check(q)
        micros[i] = (clock() - t0) * 1e6
    return answers, micros


def measure(cfg_path: Path, states: int, seed: int) -> dict:
    """One problem's row of the table."""
    cfg = read_cfg(cfg_path)
    robot, scene = cfg.robot, cfg.problem.scene
    q = np.ascontiguousarray(robot.sample_uniform(states, np.random.default_rng(seed)))
    default = CollisionChecker(robot, scene)
    exact = CollisionChecker(robot, scene, exact=True)
    default.is_valid(q[0])  # the hulls are built on the first checker of a robot
    ok, micros = _timed(default.is_valid, q)
    ok_exact, micros_exact = _timed(exact.is_valid, q)
    world = scene.obstacles[0] if len(scene) else None
    return {
        "problem": cfg_path.stem,
        "robot_triangles": int(sum(getattr(g.geometry, "num_tris", 0)
                                   for g in robot.collision_model.geometryObjects)),  # fmt: skip
        "world_triangles": int(len(world.triangles)) if world is not None else 0,
        "states": int(states),
        "valid_share": float(ok.mean()),
        "default_us_median": float(np.median(micros)),
        "default_us_mean": float(micros.mean()),
        "exact_us_median": float(np.median(micros_exact)),
        "exact_us_mean": float(micros_exact.mean()),
        "valid_where_exact_collides": int((ok & ~ok_exact).sum()),
        "colliding_where_exact_free": int((~ok & ok_exact).sum()),
        "narrow_pairs_per_state": default.narrow_pairs / default.checks,
    }


def main() -> None:
    p = argument_parser(__doc__)
    p.add_argument("--omplapp", required=True, help="OMPL.app's resources/3D folder")
    p.add_argument("--problems", help="comma-separated cfg stems (default: every .cfg)")
    p.add_argument("--states", type=int, default=1000, help="uniform states a problem (1000)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    folder = Path(args.omplapp)
    if not folder.is_dir():
        p.error(f"--omplapp {folder}: no such folder")
    if args.problems:
        cfgs = [folder / f"{stem}.cfg" for stem in args.problems.split(",")]
    else:
        cfgs = sorted(folder.glob("*.cfg"))
    rows, refused = [], []
    print(
        f"{'problem':16} {'tris robot/world':>17} {'valid':>6} {'default µs med/mean':>20} "
        f"{'exact µs med/mean':>18} {'valid&exact-colliding':>22} {'conservative':>12}"
    )
    for cfg in cfgs:
        try:
            row = measure(cfg, args.states, args.seed)
        except SVPlanningError as exc:
            refused.append({"problem": cfg.stem, "reason": str(exc)})
            print(f"{cfg.stem:16} refused: {exc}")
            continue
        rows.append(row)
        print(
            f"{row['problem']:16} {row['robot_triangles']:>7}/{row['world_triangles']:<9} "
            f"{row['valid_share']:6.2f} "
            f"{row['default_us_median']:9.1f}/{row['default_us_mean']:<10.1f} "
            f"{row['exact_us_median']:8.1f}/{row['exact_us_mean']:<9.1f} "
            f"{row['valid_where_exact_collides']:>22} {row['colliding_where_exact_free']:>12}",
            flush=True,
        )
    print_json(args, {"settings": vars(args), "problems": rows, "refused": refused})


if __name__ == "__main__":
    main()
