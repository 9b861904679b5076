"""Why the eager PRM does not turn SV′ into fewer collision checks: neighbour choices compared.

    python -m benchmarks.research.prm_neighbours [--robot lshape] [--scenes window,windows]
        [--problems 10] [--time 5] [--workspace-resolution M] [--variants A,B] [--quick]
        [--json]

Our PRM (k = 10) on generated problems (seeds 5, 6, ...; one run each, the PRM's seed is
the problem's), with each way of choosing the neighbours a new node is joined to:

- ``euclidean``: the 10 nearest by Euclidean distance;
- ``sv``: the 10 nearest by SV′ (the small pretrained network) among all nodes;
- ``prefilter``: by SV′ among the 64 nearest by the fitted weighted Euclidean distance;
- ``sv-in-15``, ``sv-in-20``: by SV′ among the 15 or 20 nearest by Euclidean distance;
- the first three again with ``skip_same_component=True`` (no edge into the new node's own
  component), with ``connection="components"`` (the ``--candidates`` nearest looked
  at, nodes of the new node's component skipped, at most 10 motions), and with our Lazy
  PRM (edges checked only on candidate paths), which checks a path's edges from the start
  (``path``, as OMPL's) or heaviest first (``heaviest``).

Per variant: runs solved, collision checks per solved run, checks per local-planner
attempt, the share of attempts that failed, and the roadmap's nodes when solved. OMPL's
motion validator places its checks by C-space length, so an edge's cost is its length; a
metric whose edges succeed more often but are longer can cost more checks.
``--workspace-resolution M`` checks motions instead at states between which no point of
the robot moves more than M metres (:class:`~sv_planning.planning.WorkspaceMotionValidator`),
so an edge costs what it moves the robot. ``--variants`` runs only the named rows (e.g.
``"PRM euclidean,PRM sv"``): any of the four planners with any of the five metrics.

For the L-shape the script first labels how much a translation and a rotation of the same
C-space length (0.5) sweep beyond the body (300 random orientations each, the labeler at
Δ = 0.025 m, N = 100).
"""

from __future__ import annotations

import numpy as np
from ompl import base as ob
from ompl import util as ou

from benchmarks.common import argument_parser, print_json
from sv_planning import load_robot
from sv_planning.learn.checkpoint import load_pretrained
from sv_planning.planning import (
    PRM,
    EuclideanDistance,
    LazyPRM,
    PrefilterDistance,
    SVDistance,
    generate_problem,
    make_setup,
)


def _metrics(robot, model) -> dict:
    ones = np.ones(robot.dof)
    return {
        "euclidean": lambda: EuclideanDistance(robot.dof),
        "sv": lambda: SVDistance(model, robot),
        "prefilter": lambda: PrefilterDistance(model, robot=robot),
        "sv-in-15": lambda: PrefilterDistance(model, width=15, weights=ones, robot=robot),
        "sv-in-20": lambda: PrefilterDistance(model, width=20, weights=ones, robot=robot),
    }


def _rotation_against_translation(robot, rng) -> dict:
    """Mean m³ swept beyond the body by translations and rotations of C-space length 0.5."""
    from sv_planning import SweptVolumeLabeler

    labeler = SweptVolumeLabeler(robot)
    q = robot.sample_uniform(300, rng)
    q[:, :3] = 0.0
    q[:, 3:] *= 0.8  # room for the rotation inside the angle bounds
    body = labeler.volumes(q, q).mean()
    out = {"body_m3": float(body)}
    for name, dims in (("translation", [0, 1, 2]), ("rotation", [3, 4, 5])):
        d = rng.normal(size=(len(q), 3))
        q2 = q.copy()
        q2[:, dims] += 0.5 * d / np.linalg.norm(d, axis=1, keepdims=True)
        out[f"{name}_m3"] = float(labeler.volumes(q, q2).mean() - body)
    return out


def main() -> None:
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robot", default="lshape")
    p.add_argument("--scenes", default="window,windows")
    p.add_argument("--problems", type=int, default=10)
    p.add_argument("--time", type=float, default=5.0)
    p.add_argument(
        "--workspace-resolution",
        type=float,
        default=None,
        help="check motions every M metres of robot displacement (default: C-space spacing)",
    )
    p.add_argument(
        "--candidates",
        type=int,
        default=60,
        help="nearest nodes the components PRM looks at per new node (60)",
    )
    p.add_argument("--variants", default=None, help="comma-separated rows to run (default: all)")
    args = p.parse_args()
    if args.quick:
        args.problems, args.time = 2, 1.0
    ou.setLogLevel(ou.LOG_ERROR)
    robot = load_robot(args.robot)
    model = load_pretrained(robot, "fast")
    metrics = _metrics(robot, model)
    sweep = None
    if robot.name == "lshape":
        sweep = _rotation_against_translation(robot, np.random.default_rng(0))
        print(
            f"beyond the body's {sweep['body_m3']:.4f} m³, a motion of C-space length 0.5 sweeps "
            f"{sweep['translation_m3']:.4f} m³ as a translation, {sweep['rotation_m3']:.4f} m³ "
            "as a rotation"
        )
    variants = [("PRM", m) for m in metrics] + [
        (planner, m)
        for planner in ("PRM skip", "PRM components", "LazyPRM path", "LazyPRM heaviest")
        for m in ("euclidean", "sv", "prefilter")
    ]
    if args.variants:
        known = {
            f"{planner} {m}": (planner, m)
            for planner in ("PRM", "PRM skip", "PRM components", "LazyPRM path", "LazyPRM heaviest")
            for m in metrics
        }
        wanted = [v.strip() for v in args.variants.split(",")]
        unknown = [v for v in wanted if v not in known]
        if unknown:
            p.error(f"unknown variants {unknown}; expected some of {list(known)}")
        variants = [known[v] for v in wanted]
    rows = {f"{planner} {m}": [] for planner, m in variants}
    for scene in args.scenes.split(","):
        for seed in range(5, 5 + args.problems):
            problem = generate_problem(robot, scene, seed=seed)
            for planner, m in variants:
                ss = make_setup(
                    robot,
                    problem.scene,
                    start=problem.start,
                    goal=problem.goal,
                    workspace_resolution=args.workspace_resolution,
                )
                si = ss.getSpaceInformation()
                if planner.startswith("LazyPRM"):
                    order = planner.split()[1]
                    plan = LazyPRM(si, metrics[m](), seed=seed, check_order=order)
                elif planner == "PRM components":
                    plan = PRM(
                        si,
                        metrics[m](),
                        seed=seed,
                        connection="components",
                        candidates=args.candidates,
                    )
                else:
                    plan = PRM(si, metrics[m](), seed=seed, skip_same_component=planner != "PRM")
                ss.setPlanner(plan)
                solved = ss.solve(args.time).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
                c = plan.counters
                rows[f"{planner} {m}"].append(
                    (
                        solved,
                        c["collision_checks"],
                        c["local_attempts"],
                        c["local_failures"],
                        plan.roadmap.n,
                    )
                )
    out = {}
    print(
        f"{robot.name}, {args.scenes}: {args.problems} problems each, one run of at most "
        f"{args.time} s, k = 10; "
        + (
            f"motions checked every {args.workspace_resolution} m of displacement"
            if args.workspace_resolution
            else "motions checked at C-space steps"
        )
    )
    print(
        f"{'variant':28} {'solved':>8} {'checks/solved':>14} {'checks/attempt':>15} "
        f"{'fail %':>7} {'nodes/solved':>13}"
    )
    for name, runs in rows.items():
        r = np.array(runs, dtype=float)
        ok = r[:, 0] > 0
        entry = {
            "solved": int(ok.sum()),
            "runs": len(r),
            "checks_per_solved": float(r[ok, 1].mean()) if ok.any() else None,
            "checks_per_attempt": float(r[:, 1].sum() / max(r[:, 2].sum(), 1)),
            "failure_fraction": float(r[:, 3].sum() / max(r[:, 2].sum(), 1)),
            "nodes_per_solved": float(r[ok, 4].mean()) if ok.any() else None,
        }
        out[name] = entry
        per_solved = f"{entry['checks_per_solved']:14.0f}" if ok.any() else f"{'-':>14}"
        nodes = f"{entry['nodes_per_solved']:13.0f}" if ok.any() else f"{'-':>13}"
        print(
            f"{name:28} {entry['solved']:4d}/{entry['runs']:<3d} {per_solved} "
            f"{entry['checks_per_attempt']:15.1f} {100 * entry['failure_fraction']:7.1f} {nodes}"
        )
    print_json(args, {"robot": robot.name, "settings": vars(args), "sweep": sweep, "variants": out})


if __name__ == "__main__":
    main()
