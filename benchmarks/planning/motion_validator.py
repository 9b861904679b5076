"""What the workspace-resolution motion validator costs and how tight its bound is.

    python -m benchmarks.planning.motion_validator [--robots lshape,iiwa14,panda] [--pairs 200]
        [--resolutions 0.02,0.05,0.07,0.1] [--quick] [--json]

Per robot, on random motions (start uniform in the bounds, end a tenth of the way to
another uniform configuration, clipped to the bounds):

- the tightness of :class:`~sv_planning.planning.DisplacementBound`: the largest
  displacement of any corner of any collision geometry's bounding box (so of any point of
  the geometry; the motion followed at 100 steps) divided by the bound, as 10th, 50th and
  90th percentiles (1 would be exact; it never exceeds 1);
- the states checked per motion by OMPL's discrete validator at its default resolution
  (0.005 of the space's extent) and by :class:`~sv_planning.planning.WorkspaceMotionValidator`
  at each δ, if the motion is free (every state checked);
- the same for a pure rotation and a pure translation of the L-shape, C-space length 0.5.

Only kinematics: no scene, no planning, a few seconds.
"""

from __future__ import annotations

import numpy as np

from benchmarks.common import argument_parser, print_json
from sv_planning import load_robot
from sv_planning.planning import DisplacementBound, make_setup


def measure(robot, pairs: int, resolutions: list[float], rng) -> dict:
    bound = DisplacementBound(robot)
    q1 = robot.sample_uniform(pairs, rng)
    q2 = np.clip(q1 + 0.1 * (robot.sample_uniform(pairs, rng) - q1), robot.lower, robot.upper)
    limits = bound(q1, q2)
    ratio = []
    for a, b, limit in zip(q1, q2, limits):
        pts = bound.corner_positions(robot.interpolate(a, b, 100)[0])
        ratio.append(np.linalg.norm(pts - pts[:1], axis=-1).max() / limit)
    ss = make_setup(robot)
    si = ss.getSpaceInformation()
    step = si.getStateValidityCheckingResolution() * si.getMaximumExtent()
    cspace = np.maximum(1, np.ceil(np.linalg.norm(q2 - q1, axis=1) / step))
    out = {
        "bound_tightness_p10_p50_p90": np.percentile(ratio, [10, 50, 90]).tolist(),
        "largest_weight_per_joint": bound.weights.max(axis=0).tolist(),
        "cspace_checks_mean": float(cspace.mean()),
        "workspace_checks_mean": {
            str(r): float(np.maximum(1, np.ceil(limits / r)).mean()) for r in resolutions
        },
    }
    if robot.name == "lshape":
        q = np.array([0.0, 0.0, 0.0, 0.3, 0.2, 0.1])
        turn, shift = np.array([0, 0, 0, 0.5, 0, 0]), np.array([0.5, 0, 0, 0, 0, 0])
        for kind, move in (("rotation_0.5", turn), ("translation_0.5", shift)):
            out[kind] = {
                "cspace": int(np.ceil(0.5 / step)),
                **{str(r): int(np.ceil(bound(q, q + move) / r)) for r in resolutions},
            }
    return out


def main() -> None:
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robots", default="lshape,iiwa14,panda")
    p.add_argument("--pairs", type=int, default=200)
    p.add_argument("--resolutions", default="0.02,0.05,0.07,0.1")
    args = p.parse_args()
    if args.quick:
        args.pairs = 20
    resolutions = [float(r) for r in args.resolutions.split(",")]
    rng = np.random.default_rng(0)
    results = {}
    for name in args.robots.split(","):
        results[name] = r = measure(load_robot(name), args.pairs, resolutions, rng)
        p10, p50, p90 = r["bound_tightness_p10_p50_p90"]
        print(
            f"{name}: largest displacement / bound {p10:.2f} {p50:.2f} {p90:.2f} "
            f"(10th, 50th, 90th percentile of {args.pairs} motions)"
        )
        print("  metres per unit of each joint, largest over geometries: "
              + " ".join(f"{w:.3f}" for w in r["largest_weight_per_joint"]))  # fmt: skip
        cells = "  ".join(f"δ={k} m: {v:.1f}" for k, v in r["workspace_checks_mean"].items())
        print(f"  states checked per free motion: C-space {r['cspace_checks_mean']:.1f}  {cells}")
        for kind in ("rotation_0.5", "translation_0.5"):
            if kind in r:
                cells = "  ".join(f"{k}: {v}" for k, v in r[kind].items())
                print(f"  a {kind.replace('_', ' of C-space length ')}: {cells}")
    print_json(args, {"settings": vars(args), "robots": results})


if __name__ == "__main__":
    main()
