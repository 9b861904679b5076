"""The paper's Table I on this machine: label time per sample, training time, inference time.

    python -m benchmarks.learning.table1 [--pairs 100] [--quick] [--json]

Label time: seconds per SV label at Δ = 0.025 m, N = 100, one core, uniform pairs (as
``benchmarks.labeling.speed``). Training time: the seconds recorded in each pretrained
checkpoint (models/ROBOT/default/checkpoint.json), with its epochs and rows. Inference:
median single-pair latency of SVModel.predict for the paper-size checkpoint, a new pair
on every call, with its spread (median absolute deviation), as the paper reports mean ±
deviation.
"""

from __future__ import annotations

import time

import numpy as np

import sv_planning as sv
from benchmarks.common import argument_parser, print_json
from sv_planning.learn.checkpoint import CheckpointError, load_pretrained

PAPER = {
    "lshape": {"label_s": 0.46, "train_s": 3751.03, "infer_us": "297.33 ± 6.67"},
    "iiwa14": {"label_s": 4.06, "train_s": 4023.35, "infer_us": "276.97 ± 8.15"},
}


def main():
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--pairs", type=int, default=100)
    p.add_argument("--robots", default="lshape,iiwa14,panda")
    args = p.parse_args()
    pairs = 10 if args.quick else args.pairs
    rows = {}
    for name in args.robots.split(","):
        robot = sv.load_robot(name)
        rng = np.random.default_rng(0)
        lab = sv.SweptVolumeLabeler(robot)
        q1, q2 = robot.sample_uniform(pairs, rng), robot.sample_uniform(pairs, rng)
        t0 = time.perf_counter()
        lab.volumes(q1, q2)
        label_s = (time.perf_counter() - t0) / pairs
        row = {"label_s": label_s}
        try:
            model = load_pretrained(name, "default")
        except CheckpointError:
            model = None
        if model is not None:
            tr = model.meta.get("training", {})
            row.update(
                train_s=tr.get("seconds"),
                epochs=tr.get("epochs_run"),
                train_rows=tr.get("train_rows"),
            )
            # a new pair on every call, as a planner asks (the same pair over and over lets
            # the branch predictor learn the network's zero activations and reads too fast)
            calls = 200 if args.quick else 2000
            a, b = robot.sample_uniform(calls, rng), robot.sample_uniform(calls, rng)
            for i in range(50):
                model.predict(a[i], b[i])
            times = []
            for i in range(calls):
                t0 = time.perf_counter()
                model.predict(a[i], b[i])
                times.append(time.perf_counter() - t0)
            times = np.array(times) * 1e6
            med = float(np.median(times))
            row.update(infer_us=med, infer_mad_us=float(np.median(np.abs(times - med))))
        rows[name] = row
    print("Table I on this machine (paper's figures in brackets)")
    print(f"{'robot':8} {'label / sample':>22} {'training':>28} {'SV′ per query':>26}")
    for name, r in rows.items():
        pp = PAPER.get(name, {})
        lab = f"{r['label_s'] * 1e3:.2f} ms [{pp.get('label_s', '-')} s]"
        if "train_s" in r and r["train_s"] is not None:
            tr = f"{r['train_s']:.0f} s, {r['epochs']} ep [{pp.get('train_s', '-')} s]"
            inf = f"{r['infer_us']:.1f} ± {r['infer_mad_us']:.1f} µs [{pp.get('infer_us', '-')}]"
        else:
            tr, inf = "no checkpoint", "-"
        print(f"{name:8} {lab:>22} {tr:>28} {inf:>26}")
    print_json(args, rows)


if __name__ == "__main__":
    main()
