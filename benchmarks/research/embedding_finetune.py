"""How hard to fine-tune an embedding with the ranking term: chosen on validation groups.

    python -m benchmarks.research.embedding_finetune --robot panda --init data/ckpt/q/panda-base
        [--configs 4:2:2000,8:2:2000,16:2:2000,8:4:4000,16:4:4000] [--rows 200000]
        [--test] [--data data] [--out DIR] [--quick] [--json]
    python -m benchmarks.research.embedding_finetune --robot lshape --score CKPT[,CKPT...] [--json]

Each config ``W:E:G`` fine-tunes ``--init`` (a first training run, ``sv-planning train
--recipe embed``) as ``sv-planning train --recipe embed --init INIT --distil ROWS
--distil-groups G --rank-weight W --lr 5e-4 --epochs E --seed 1`` does (the same
distilled rows and ranking groups, :func:`sv_planning.learn.embed_train.fit_dataset`), then scores
it on **validation groups**: 1 000 uniform and 500 short groups of one start and 200
candidates, drawn with their own seed and labeled by the teacher (``models/ROBOT/default``),
the recall@10 of the network's ranking against the teacher's. The labeler's held-out
groups stay out of the choice. ``--test`` adds, for the config with the best validation
recall on uniform groups (ties: the later config), its recall@10 on the held-out group sets
of ``benchmarks.embedding.metric`` beside the pairwise ``fast`` network's, with the
paired difference and its 95 % interval; ``--out`` writes every fine-tuned network as a
checkpoint folder (``DIR/ROBOT-wW-eE-gG``). ``--score`` scores embedding checkpoints
trained otherwise (first runs of other recipes, say) on the same validation groups, with
or without ``--init``.

On the project's 2-core VM a config takes 1–4 minutes on one core. ``--quick`` fine-tunes
on 2 000 rows and 20 groups for one epoch and scores 20 and 10 validation groups (a smoke
run).
"""

from __future__ import annotations

import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import torch

import sv_planning.learn.embed_train as embed
from benchmarks.common import argument_parser, group_sets, held_out, markdown_head, print_json
from benchmarks.embedding.metric import accuracy, torch_predict
from sv_planning.errors import SVPlanningError
from sv_planning.learn.checkpoint import load_pretrained
from sv_planning.learn.embed_model import EmbedModel
from sv_planning.learn.metrics import neighbour_recall
from sv_planning.robots import load_robot

#: the validation groups' seed (the labeler's sets use 1–15, the distilled rows [seed, 7|8])
VALIDATION_SEED = (2026, 12, 18)
GROUP = 200


def parse_configs(text: str) -> list[tuple[float, int, int]]:
    """``"W:E:G,..."`` as (rank weight, epochs, groups) triples."""
    out = []
    for item in (t for t in text.split(",") if t):
        parts = item.split(":")
        try:
            w, e, g = float(parts[0]), int(parts[1]), int(parts[2])
        except (ValueError, IndexError):
            raise SVPlanningError(f"bad config {item!r}: expected WEIGHT:EPOCHS:GROUPS") from None
        if len(parts) != 3 or w <= 0 or e < 1 or g < 2:
            raise SVPlanningError(f"bad config {item!r}: weight > 0, epochs >= 1, groups >= 2")
        out.append((w, e, g))
    if not out:
        raise SVPlanningError("no configs given")
    return out


def validation_groups(robot: str, uniform: int, short: int) -> dict:
    """Groups of one start and :data:`GROUP` candidates, labeled by the teacher."""
    teacher = load_pretrained(robot, "default")
    rng = np.random.default_rng(VALIDATION_SEED)
    return {
        "uniform": embed.distil(teacher, uniform * GROUP, rng, local_fraction=0.0,
                                group_size=GROUP),
        "short": embed.distil(teacher, short * GROUP, rng, local_fraction=1.0,
                              group_size=GROUP),
    }  # fmt: skip


def score(predict, groups: dict) -> dict:
    """Recall@10 of ``predict``'s ranking against the labels of each kind of group."""
    return {k: neighbour_recall(sv, predict(q1, q2), GROUP) for k, (q1, q2, sv) in groups.items()}


def fine_tune(init: EmbedModel, robot: str, weight: float, epochs: int, groups: int,
              rows: int) -> tuple:  # fmt: skip
    """``(result, dataset record, config)`` of ``sv-planning train --init``'s fine-tuning."""
    arch = init.net.arch
    config = replace(embed.EMBED, hidden=arch.hidden, dim=arch.dim, quad=arch.quad,
                     fourier=arch.fourier, coupling=arch.coupling, frame=arch.frame,
                     rank_weight=weight, epochs=epochs, lr=5e-4,
                     seed=1)  # fmt: skip
    net = init.net
    net.origin = str(init.path)
    result, record = embed.fit_dataset(None, config, distil_rows=rows, robot=robot,
                                       progress=False, distil_groups=groups, init=net)  # fmt: skip
    return result, record, config


def main() -> None:
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robot", default="panda")
    p.add_argument("--init", default=None, help="the first run's embedding checkpoint")
    p.add_argument("--score", default=None, metavar="CKPT,...",
                   help="score these embedding checkpoints on the validation groups")  # fmt: skip
    p.add_argument("--configs", default="4:2:2000,8:2:2000,16:2:2000,8:4:4000,16:4:4000",
                   help="WEIGHT:EPOCHS:GROUPS,...")  # fmt: skip
    p.add_argument("--rows", type=int, default=200_000, help="distilled rows")
    p.add_argument("--test", action="store_true", help="the chosen config on the test sets")
    p.add_argument("--data", default="data", help="folder of the held-out sets (--test)")
    p.add_argument("--out", default=None, help="write each network here")
    args = p.parse_args()
    if args.init is None and args.score is None:
        p.error("give --init (fine-tune it) or --score (score checkpoints), or both")
    try:
        configs = parse_configs(args.configs) if args.init else []
        init = EmbedModel.load(args.init) if args.init else None
        scored = [EmbedModel.load(c) for c in (args.score or "").split(",") if c]
    except SVPlanningError as e:
        p.error(str(e))
    for m in ([init] if init else []) + scored:
        if m.robot_name != args.robot:
            p.error(f"{m.path} is an embedding of {m.robot_name!r}, not {args.robot!r}")
    held_out_sets = None
    if args.test and not args.quick:  # read before any fine-tuning: a bad set fails at once
        try:
            held_out_sets = held_out(args.robot, args.data)
        except SVPlanningError as e:
            p.error(str(e))
    torch.set_num_threads(1)
    rows, n_uniform, n_short = (2000, 20, 10) if args.quick else (args.rows, 1000, 500)
    groups = validation_groups(args.robot, n_uniform, n_short)
    fast = load_pretrained(args.robot, "fast")
    report = {"robot": args.robot, "init": args.init, "rows": rows,
              "validation_groups": {"uniform": n_uniform, "short": n_short},
              "validation": {"fast": score(fast.predict, groups)},
              "scored": {str(m.path): score(m.predict, groups) for m in scored},
              "configs": {}}  # fmt: skip
    if init is not None:
        report["validation"]["init"] = score(init.predict, groups)
    nets = {}
    robot = load_robot(args.robot)
    for w, e, g in configs:
        name = f"w{w:g}-e{e}-g{g}"
        start = time.perf_counter()
        result, record, config = fine_tune(init, args.robot, w, e, 20 if args.quick else g, rows)
        nets[name] = result.net
        report["configs"][name] = {"weight": w, "epochs": e, "groups": g,
                                   "seconds": round(result.seconds, 1),
                                   **score(torch_predict(result.net), groups)}  # fmt: skip
        if args.out:
            embed.save_result(Path(args.out) / f"{args.robot}-{name}", result, robot, record,
                              config)  # fmt: skip
        print(f"{name}: {report['configs'][name]} ({time.perf_counter() - start:.0f} s)",
              file=sys.stderr, flush=True)  # fmt: skip
    names = list(report["configs"])
    if names:
        best = max(reversed(names), key=lambda n: report["configs"][n]["uniform"])
        report["chosen"] = best
        if args.test:
            report["test"] = test(args, nets[best], fast, held_out_sets)
    _print(report)
    print_json(args, report)


def test(args, net, fast, data: dict | None = None) -> dict:
    """The chosen network against ``fast`` on the held-out group sets.

    ``data``: the sets as :func:`benchmarks.common.held_out` loads them; None (``--quick``)
    labels small ones here.
    """
    with tempfile.TemporaryDirectory() as tmp:
        if data is None:
            data = held_out(args.robot, tmp, label=True, quick=True)
        groups = group_sets(data)
        models = {"embed": SimpleNamespace(predict=torch_predict(net)),
                  "fast": fast}  # fmt: skip
        acc = accuracy(args.robot, groups, models)
    return {name: {"embed": r["embed"]["recall@10"], "fast": r["fast"]["recall@10"],
                   "embed - fast": r["embed - fast"]} for name, r in acc.items()}  # fmt: skip


def _print(report: dict) -> None:
    v = report["validation"]
    vg = report["validation_groups"]
    what = ""
    if report["init"]:
        what = f"fine-tuning {report['init']} on {report['rows']} distilled rows; "
    print(
        f"\n{report['robot']}: {what}validation: {vg['uniform']} uniform and {vg['short']} "
        f"short groups of {GROUP}, teacher-labeled"
    )
    print(markdown_head("network", "weight", "epochs", "groups", "recall@10 uniform",
                        "recall@10 short", "train s"))  # fmt: skip
    print(f"| `fast` (pairwise) | | | | {v['fast']['uniform']:.4f} | {v['fast']['short']:.4f} | |")
    for name, r in report["scored"].items():
        print(f"| {name} | | | | {r['uniform']:.4f} | {r['short']:.4f} | |")
    if "init" in v:
        print(f"| first run (init) | | | | {v['init']['uniform']:.4f} | {v['init']['short']:.4f} "
              "| |")  # fmt: skip
    for name, r in report["configs"].items():
        mark = " (chosen)" if name == report["chosen"] else ""
        print(f"| {name}{mark} | {r['weight']:g} | {r['epochs']} | {r['groups']} "
              f"| {r['uniform']:.4f} | {r['short']:.4f} | {r['seconds']:.0f} |")  # fmt: skip
    if "test" in report:
        print(f"\n{report['chosen']} on the held-out groups (labeler), beside `fast`")
        print(markdown_head("set", "queries", "embed", "fast", "embed − fast", "95 % interval"))
        for name, r in report["test"].items():
            d = r["embed - fast"]
            print(f"| {name} | {d['queries']} | {r['embed']:.3f} | {r['fast']:.3f} "
                  f"| {d['difference']:+.3f} | [{d['low']:+.3f}, {d['high']:+.3f}] |")  # fmt: skip


if __name__ == "__main__":
    main()
