"""How far swept volumes are from a metric: the triangle inequality on labeled triples.

    python benchmarks/embedding_triangle.py [--robots lshape,iiwa14,panda] [--triples 300]
        [--spreads 0,0.05,0.1,0.2] [--json]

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
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sv_planning import SweptVolumeLabeler, load_robot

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


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default="lshape,iiwa14,panda")
    p.add_argument("--triples", type=int, default=300)
    p.add_argument("--spreads", default="0,0.05,0.1,0.2")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    spreads = [float(s) for s in args.spreads.split(",")]
    report = {r: triangle(r, args.triples, spreads, args.seed) for r in args.robots.split(",")}
    print("| robot | spread | ratio > 1 | > 1.05 | > 1.1 | > 1.2 | median | max |")
    print("|---|---|---|---|---|---|---|---|")
    for r, res in report.items():
        for spread, row in res["spreads"].items():
            shares = " | ".join(f"{row[f'above {t}']:.3f}" for t in THRESHOLDS)
            print(f"| {r} | {spread} | {shares} | {row['median']:.3f} | {row['max']:.3f} |")
    if args.json:
        print(json.dumps(report))


if __name__ == "__main__":
    main()
