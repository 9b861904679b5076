"""``sv-planning label``: a resumable dataset of labeled random motions."""

from __future__ import annotations

import argparse
import json
import time

from ._common import (
    add_label_settings,
    add_output_args,
    add_robot_args,
    decomposition_of,
    label_resolution,
    robot_spec_of,
)


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``label`` and its options to the subparsers ``sub``."""
    p = sub.add_parser("label", help="label a dataset of random motions (resumable)")
    add_robot_args(p)
    p.add_argument("--pairs", type=int, required=True, help="number of motions")
    p.add_argument("--out", required=True, help="dataset folder (created; resumed if present)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None, help="processes (default: all CPUs)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="label on this dask.distributed scheduler (tcp://host:8786) instead of local "
        "processes; needs sv-planning[dask]",
    )
    p.add_argument(
        "--device",
        help="label in this process with the torch backend on this device (cuda, cuda:1, cpu); "
        "the same labels as the default C kernel",
    )
    p.add_argument(
        "--local-fraction", type=float, default=0.0, help="share of short motions (c2 near c1)"
    )
    p.add_argument(
        "--local-scale",
        type=float,
        default=0.1,
        help="short motions move each coordinate by at most this share of its range",
    )
    p.add_argument("--shard-size", type=int, default=1000, help="rows per shard (1000)")
    p.add_argument(
        "--group-size",
        type=int,
        default=1,
        help="rows per shared c1: a query and its candidates (for recall@10)",
    )
    add_label_settings(p)
    add_output_args(p, "no progress bar")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``sv-planning label`` with the parsed ``args``; returns the exit status."""
    from ..learn.dataset import DatasetSpec, build_dataset

    robot = robot_spec_of(args)
    spec = DatasetSpec(
        robot=robot,
        pairs=args.pairs,
        seed=args.seed,
        resolution=label_resolution(args, robot),
        steps=args.steps,
        local_fraction=args.local_fraction,
        local_scale=args.local_scale,
        shard_size=args.shard_size,
        group_size=args.group_size,
        decompose=decomposition_of(args),
    )
    start = time.perf_counter()
    manifest = build_dataset(
        spec, args.out, workers=args.workers, progress=not args.quiet, scheduler=args.scheduler,
        device=args.device,
    )  # fmt: skip
    elapsed = time.perf_counter() - start
    robot = manifest["robot"]
    print(
        f"{args.out}: {manifest['rows']} rows in {len(manifest['shards'])} shards "
        f"({elapsed:.1f} s this run) of {robot['name']} ({robot['dof']} DOF"
        + (f", files sha256 {robot['sha256'][:12]}...)" if robot.get("sha256") else ")")
    )
    if args.json:
        print(
            json.dumps(
                {
                    "out": str(args.out),
                    "rows": manifest["rows"],
                    "shards": len(manifest["shards"]),
                    "seconds": elapsed,
                    "robot": manifest["spec"]["robot"],
                }
            )
        )
    return 0
