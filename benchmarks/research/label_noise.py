"""How noisy are the labels? SV under sub-voxel shifts and small perturbations.

    python -m benchmarks.research.label_noise [--pairs 300] [--quick] [--json]

The L-shape's SV does not depend on where a motion happens, except through where the grid
cuts it: shifting both ends by a common sub-voxel offset (8 random offsets in [0, Δ)³)
measures that aliasing, the floor of what any network can learn. Perturbing both
configurations by Gaussian noise of σ = 10⁻³, 10⁻² and 3·10⁻² measures how smooth SV is.
"""

from __future__ import annotations

import numpy as np

import sv_planning as sv
from benchmarks.common import argument_parser, print_json
from sv_planning.learn.dataset import sample_pairs


def main():
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--pairs", type=int, default=300)
    args = p.parse_args()
    pairs = 30 if args.quick else args.pairs
    robot = sv.load_robot("lshape")
    lab = sv.SweptVolumeLabeler(robot)
    rng = np.random.default_rng(5)
    shrink = np.array([0.9] * 3 + [0.95] * 3)  # room for the shifts inside the bounds
    report = {}
    for kind, local in (("uniform", 0.0), ("short", 1.0)):
        q1, q2, _ = sample_pairs(robot, pairs, rng, local)
        q1, q2 = q1 * shrink, q2 * shrink
        shifted = []
        for _ in range(8):
            d = np.zeros(6)
            d[:3] = rng.uniform(0, lab.resolution, 3)
            shifted.append(lab.volumes(q1 + d, q2 + d))
        v = np.array(shifted)
        report[f"shift_{kind}"] = float((np.abs(v - v.mean(0)) / v.mean(0)).mean())
        base = lab.volumes(q1, q2)
        for sigma in (1e-3, 1e-2, 3e-2):
            w = lab.volumes(
                q1 + rng.normal(0, sigma, q1.shape), q2 + rng.normal(0, sigma, q1.shape)
            )
            report[f"perturb_{kind}_{sigma:g}"] = float((np.abs(w - base) / base).mean())
    print(
        f"L-shape, Δ = {lab.resolution} m, N = {lab.steps}, {pairs} motions per kind; "
        "mean relative change of SV"
    )
    for key, value in report.items():
        print(f"  {key:24} {100 * value:6.2f} %")
    print_json(args, report)


if __name__ == "__main__":
    main()
