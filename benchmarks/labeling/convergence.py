"""Convergence of the voxel swept volume to the continuous one as Δ shrinks.

    python -m benchmarks.labeling.convergence [--quick] [--json]

A sphere of radius r translating by L sweeps a capsule of volume (4/3)πr³ + πr²L; the
L-shaped body at rest occupies 0.009 m³. The table gives the labeler's value and its
relative excess for a decreasing sequence of Δ (N = 100).
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

import sv_planning as sv
from benchmarks.common import argument_parser, print_json
from sv_planning.robots.lshape import rigid_body


def main():
    parser = argument_parser(__doc__, quick="three resolutions only")
    args = parser.parse_args()
    deltas = (0.04, 0.02, 0.01) if args.quick else (0.04, 0.02, 0.01, 0.005, 0.0025)

    r, length = 0.1, 0.3
    ball = rigid_body("ball", [("ball", coal.Sphere(r), pin.SE3.Identity())])
    capsule = 4 / 3 * np.pi * r**3 + np.pi * r**2 * length
    q1 = np.array([0.0123, 0.0456, 0.0789, 0, 0, 0])
    q2 = q1 + [length, 0, 0, 0, 0, 0]
    lshape = sv.load_robot("lshape")
    q = np.array([0.01, 0.02, 0.03, 0.4, 0.3, 0.2])

    rows = []
    for d in deltas:
        v_ball = sv.SweptVolumeLabeler(ball, resolution=d).volume(q1, q2)
        v_l = sv.SweptVolumeLabeler(lshape, resolution=d).pose_volume(q)
        rows.append(
            {
                "resolution": d,
                "sphere_sweep_m3": v_ball,
                "sphere_excess": v_ball / capsule - 1,
                "lshape_pose_m3": v_l,
                "lshape_excess": v_l / 0.009 - 1,
            }
        )
    print(
        f"sphere r = {r} m translating {length} m (capsule {capsule:.6f} m³); "
        "L-shape at rest (0.009 m³); N = 100"
    )
    print(f"{'Δ m':>8} {'sphere SV m³':>13} {'excess':>8} {'L-shape m³':>11} {'excess':>8}")
    for row in rows:
        print(
            f"{row['resolution']:8.4f} {row['sphere_sweep_m3']:13.6f} "
            f"{100 * row['sphere_excess']:7.1f}% {row['lshape_pose_m3']:11.6f} "
            f"{100 * row['lshape_excess']:7.1f}%"
        )
    print_json(args, {"capsule_m3": capsule, "rows": rows})


if __name__ == "__main__":
    main()
