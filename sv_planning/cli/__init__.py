"""The ``sv-planning`` command.

Subcommands, one module each (its parser beside its command):
    sweep   the swept volume of one motion: ``sv-planning sweep --robot lshape --q1 ... --q2 ...``
    label   a dataset of labeled motions (shards + manifest), resumable
    train   fit an SVNet to a dataset and save a checkpoint
    evaluate  score a checkpoint on held-out datasets, draw Figures 3 and 4
    benchmark  planners x metrics through ompl.tools.Benchmark
    demo    the main job: labels against the network, then planning with SV′ and Euclidean
    plan    plan one problem with our planners and a metric

Options that several subcommands share (the robot, the label grid, motion checking) are
defined once, in ``_common``.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import SVPlanningError
from . import benchmark, demo, evaluate, label, plan, sweep, train

__all__ = ["build_parser", "main"]

# the order of ``sv-planning --help``
_COMMANDS = (sweep, label, train, evaluate, benchmark, demo, plan)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``sv-planning``."""
    parser = argparse.ArgumentParser(
        prog="sv-planning", description="Swept volume as a distance metric for motion planning."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for command in _COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for bad input)."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except SVPlanningError as exc:
        print(f"sv-planning: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
