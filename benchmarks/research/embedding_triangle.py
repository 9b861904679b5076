"""How far swept volumes are from a metric: the triangle inequality on labeled triples.

    python -m benchmarks.research.embedding_triangle [--robots lshape,iiwa14,panda] [--triples 300]
        [--spreads 0,0.05,0.1,0.2] [--json]
    python -m benchmarks.research.embedding_triangle --turns [--robots lshape] [--triples 300]
        [--lengths 0.5,1,2] [--spreads 0.03,0.1,0.2] [--resolution 0.025] [--json]

Any SV′ of the form a(q1) + a(q2) + m(φ(q1), φ(q2)) with m a metric obeys

    SV′(q1, q3) + SV′(q2, q2) ≤ SV′(q1, q2) + SV′(q2, q3)

(SV′(q2, q2) = 2 a(q2)). Swept volumes of straight-line motions obey it with q2 on the
segment from q1 to q3 (the two halves sweep the whole motion and share the robot at q2);
off the segment they need not. For uniform q1 and q3 and q2 their midpoint moved by a
normal step of the given spread (a share of each coordinate's range), the labeler labels
the three motions and the robot's own volume at q2, and the script reports the share of
triples whose ratio (SV13 + V2) / (SV12 + SV23) exceeds 1, 1.05, 1.1 and 1.2: what no
metric-form SV′ can follow, however it is trained. Spread 0 is the check of the labeler
(the ratio is at most 1 up to the grid's rounding).

``--turns`` (a free body: coordinates along which SV is shift invariant, the L-shape's
position) tests what the inequality, applied twice, asks of a translation's sweep and the
orientation. For a shift-invariant metric part m of such an SV′, the same translation Δp
at two orientations R and R' differs by at most twice the distance between the
orientations:

    |m((p1, R), (p2, R)) − m((p1, R'), (p2, R'))| ≤ m((p1, R), (p1, R')) + m((p2, R), (p2, R'))

In swept volumes (m = SV′ − a1 − a2, a the robot's own volume over two): |SV(translation
at R) − SV(translation at R')| ≤ SV(turn at p1) + SV(turn at p2) − 2 V. For translations of
each length (a uniform direction, centred in the workspace), R uniform and R' = R moved by
a normal step of the spread given (a share of each angle's range), the script reports the
share of quadruples whose ratio of the left side to the right exceeds 1 and 2: how often a
translation's sweep changes with the orientation by more than any metric-form SV′ lets it.
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks.common import argument_parser, markdown_head, print_json
from sv_planning import SweptVolumeLabeler, load_robot
from sv_planning.errors import SVPlanningError

THRESHOLDS = (1.0, 1.05, 1.1, 1.2)


def triangle(robot_name: str, triples: int, spreads, seed: int = 0) -> dict:
    """The ratio's shares above :data:`THRESHOLDS` for each spread, on one robot."""
    robot = load_robot(robot_name)
    labeler = SweptVolumeLabeler(robot)
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower, robot.upper
    q1 = rng.uniform(lo, hi, (triples, robot.dof))
    q3 = rng.uniform(lo, hi, (triples, robot.dof))
    start = time.perf_counter()
    sv13 = labeler.volumes(q1, q3)
    out = {}
    for spread in spreads:
        q2 = np.clip((q1 + q3) / 2 + rng.normal(0, spread, q1.shape) * (hi - lo), lo, hi)
        sv12, sv23 = labeler.volumes(q1, q2), labeler.volumes(q2, q3)
        v2 = labeler.volumes(q2, q2)
        ratio = (sv13 + v2) / (sv12 + sv23)
        out[str(spread)] = {
            **{f"above {t}": float(np.mean(ratio > t)) for t in THRESHOLDS},
            "median": float(np.median(ratio)),
            "max": float(ratio.max()),
        }
    return {"triples": triples, "seconds": time.perf_counter() - start, "spreads": out}


TURN_THRESHOLDS = (1.0, 2.0)


def turns(
    robot_name: str, quadruples: int, lengths, spreads, seed: int = 0, resolution: float = 0.025
) -> dict:
    """The translation–turn ratio's shares above :data:`TURN_THRESHOLDS`, per length and spread.

    ``resolution``: the labeler's grid (a finer one than the labels' shows the shares are not
    its rounding).
    """
    robot = load_robot(robot_name)
    inv = list(robot.shift_invariant)
    if not inv:
        raise SVPlanningError(
            f"--turns needs shift-invariant coordinates (a free body's position); {robot.name} "
            "has none"
        )
    rest = [i for i in range(robot.dof) if i not in inv]
    labeler = SweptVolumeLabeler(robot, resolution=resolution)
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower[rest], robot.upper[rest]
    start = time.perf_counter()
    out = {}
    for length in lengths:
        for spread in spreads:
            pose = rng.uniform(lo, hi, (quadruples, len(rest)))
            turned = np.clip(pose + rng.normal(0, spread, pose.shape) * (hi - lo), lo, hi)
            way = rng.normal(size=(quadruples, len(inv)))
            way *= length / 2 / np.linalg.norm(way, axis=1, keepdims=True)
            q = np.zeros((4, quadruples, robot.dof))  # (p1, R), (p2, R), (p1, R'), (p2, R')
            for k, (sign, orientation) in enumerate(
                ((-1, pose), (1, pose), (-1, turned), (1, turned))
            ):
                q[k][:, inv], q[k][:, rest] = sign * way, orientation
            v = labeler.volumes(q[0], q[0])
            moves = np.abs(labeler.volumes(q[0], q[1]) - labeler.volumes(q[2], q[3]))
            bound = labeler.volumes(q[0], q[2]) + labeler.volumes(q[1], q[3]) - 2 * v
            ratio = moves / np.maximum(bound, 1e-12)
            out[f"{length} m, spread {spread}"] = {
                **{f"above {t}": float(np.mean(ratio > t)) for t in TURN_THRESHOLDS},
                "median": float(np.median(ratio)),
            }
    return {"quadruples": quadruples, "seconds": time.perf_counter() - start, "sets": out}


def main() -> None:
    p = argument_parser(__doc__)
    p.add_argument("--robots", default="lshape,iiwa14,panda")
    p.add_argument("--triples", type=int, default=300)
    p.add_argument(
        "--spreads", default=None, help="default 0,0.05,0.1,0.2; 0.01,0.03,0.1 with --turns"
    )
    p.add_argument("--turns", action="store_true", help="translations at two orientations")
    p.add_argument("--lengths", default="0.5,1,2", help="--turns: translation lengths, m")
    p.add_argument("--resolution", type=float, default=0.025, help="--turns: the grid, m")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    if args.spreads is None:
        args.spreads = "0.03,0.1,0.2" if args.turns else "0,0.05,0.1,0.2"
    spreads = [float(s) for s in args.spreads.split(",")]
    if args.turns:
        robots = args.robots if args.robots != "lshape,iiwa14,panda" else "lshape"
        lengths = [float(x) for x in args.lengths.split(",")]
        report = {r: turns(r, args.triples, lengths, spreads, args.seed, args.resolution)
                  for r in robots.split(",")}  # fmt: skip
        print(markdown_head("robot", "translation, turn spread", "ratio > 1", "> 2", "median"))
        for r, res in report.items():
            for key, row in res["sets"].items():
                print(f"| {r} | {key} | {row['above 1.0']:.3f} | {row['above 2.0']:.3f} | "
                      f"{row['median']:.2f} |")  # fmt: skip
        print_json(args, report)
        return
    report = {r: triangle(r, args.triples, spreads, args.seed) for r in args.robots.split(",")}
    shares = (f"> {t}" for t in THRESHOLDS[1:])
    print(markdown_head("robot", "spread", "ratio > 1", *shares, "median", "max"))
    for r, res in report.items():
        for spread, row in res["spreads"].items():
            shares = " | ".join(f"{row[f'above {t}']:.3f}" for t in THRESHOLDS)
            print(f"| {r} | {spread} | {shares} | {row['median']:.3f} | {row['max']:.3f} |")
    print_json(args, report)


if __name__ == "__main__":
    main()
