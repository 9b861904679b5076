"""What the benchmark scripts share: their command line, the held-out sets, their output.

Every script is run from the checkout root as ``python -m benchmarks.TOPIC.NAME``; its
``--help`` is described by its docstring's first line, ``--quick`` (where it has one) is a
smoke run, and ``--json`` prints the whole report as one JSON object on the last line, after
the tables, so that a caller reads ``stdout.splitlines()[-1]``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sv_planning.learn.dataset import DatasetSpec

#: The held-out sets that scripts/make_datasets.sh labels into DATA/ROBOT/, with its seeds
#: and sizes: name: (folder, pairs, seed, local fraction, group size)
HELD_OUT = {
    "uniform": ("test-uniform", 10_000, 2, 0.0, 1),
    "short": ("test-short", 5_000, 3, 1.0, 1),
    "recall-uniform": ("recall-uniform", 10_000, 4, 0.0, 200),
    "recall-short": ("recall-short", 10_000, 5, 1.0, 200),
    "recall-uniform-large": ("recall-uniform-large", 100_000, 14, 0.0, 200),  # arms: 50 000
    "recall-short-large": ("recall-short-large", 100_000, 15, 1.0, 200),
}
#: The pairs of each set in a ``--quick`` run: sets of the same kinds, small enough to label
#: in seconds (their figures are noisier than the full sets')
QUICK_PAIRS = {
    "uniform": 200,
    "short": 200,
    "recall-uniform": 1000,
    "recall-short": 1000,
    "recall-uniform-large": 1000,
    "recall-short-large": 1000,
}


def held_out_spec(robot: str, name: str, quick: bool = False) -> DatasetSpec:
    """How the held-out set ``name`` of ``robot`` is labeled (``quick``: its small twin)."""
    # imported here, not above: sv_planning.learn loads torch, which a script that reads no
    # data set (a timing of BLAS threads, say) must not pay for or be changed by
    from sv_planning.learn.dataset import DatasetSpec

    _folder, pairs, seed, local, group = HELD_OUT[name]
    pairs = QUICK_PAIRS[name] if quick else pairs
    return DatasetSpec(robot=robot, pairs=pairs, seed=seed, local_fraction=local, group_size=group)


def held_out(
    robot: str,
    root: str | Path,
    names=tuple(HELD_OUT),
    *,
    label: bool = False,
    quick: bool = False,
    progress: bool = False,
) -> dict:
    """``{name: Dataset}`` of the held-out sets found under ``root``/``robot``/.

    ``label``: label what is missing first (resumable: a finished set is only read), at the
    small sizes with ``quick``. Without it a set that is not there is left out, so a script
    reports whichever rows have been labeled.
    """
    from sv_planning.learn.dataset import build_dataset, load_dataset

    out = {}
    for name in names:
        path = Path(root) / robot / HELD_OUT[name][0]
        if label:
            build_dataset(held_out_spec(robot, name, quick), path, progress=progress)
        if (path / "manifest.json").exists():
            out[name] = load_dataset(path)
    return out


def group_size(dataset) -> int:
    """The candidates per query of a held-out set; 1 for a set of single motions."""
    return int(dataset.manifest["spec"].get("group_size", 1))


def group_sets(data: dict) -> dict:
    """The sets of ``data`` made of groups (queries with their candidates): recall's sets."""
    return {name: ds for name, ds in data.items() if group_size(ds) > 1}


def argument_parser(doc: str, quick: str | None = None) -> argparse.ArgumentParser:
    """A script's parser: described by ``doc``'s first line, with ``--json`` and, given its
    help, ``--quick``."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    if quick is not None:
        p.add_argument("--quick", action="store_true", help=quick)
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    return p


def print_json(args: argparse.Namespace, report, **dumps) -> None:
    """With ``--json``, ``report`` as one line of JSON: the last line a script prints."""
    if args.json:
        print(json.dumps(report, **dumps))


def markdown_head(*columns: str) -> str:
    """A Markdown table's header and rule lines for ``columns``."""
    return "| " + " | ".join(columns) + " |\n" + "|---" * len(columns) + "|"
