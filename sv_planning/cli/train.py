"""``sv-planning train``: fit an SVNet or the swept-volume embedding, save a checkpoint.

``--recipe embed`` trains the embedding (:mod:`sv_planning.learn.embed_train`) on a dataset,
on rows distilled from a pretrained pairwise network, or on both.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..errors import SVPlanningError
from ..robots import load_robot
from ._common import add_allow_changed_robot, add_output_args, add_robot_args, load


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``train`` and its options to the subparsers ``sub``."""
    p = sub.add_parser("train", help="train an SVNet on a dataset and save a checkpoint")
    p.add_argument(
        "--data",
        help="dataset folder (from `sv-planning label`); with --recipe embed it may be left "
        "out when --distil and --robot are given",
    )
    p.add_argument("--out", required=True, help="checkpoint folder to write")
    p.add_argument(
        "--recipe",
        choices=["default", "paper", "fast", "fast1", "embed"],
        default="default",
        help="fast1: the fast network in one order of the pair, trained on both (half the "
        "cost); embed: the swept-volume embedding (per-state vectors, Euclidean-cost queries)",
    )
    p.add_argument(
        "--distil",
        type=int,
        default=0,
        metavar="ROWS",
        help="embed: also train on ROWS motions labeled by the pretrained pairwise network",
    )
    p.add_argument(
        "--distil-local",
        type=float,
        default=0.5,
        help="embed: share of short motions among the distilled rows (0.5)",
    )
    p.add_argument(
        "--teacher",
        default="default",
        help="embed: the pairwise network that labels the distilled rows: a pretrained variant "
        "(default) or a checkpoint folder of a network trained for the robot",
    )
    p.add_argument("--dim", type=int, help="embed: length of the metric's vector e (24)")
    p.add_argument(
        "--quad", type=int, help="embed: length of u, whose squared distance joins SV′ (8; 0: none)"
    )
    p.add_argument(
        "--fourier",
        type=int,
        help="embed: waves whose phases follow a free-flying body's position (16; 0: none; "
        "robots without shift-invariant coordinates have none)",
    )
    p.add_argument(
        "--coupling",
        type=int,
        help="embed: rows of G(q), whose (G(q1) - G(q2)) dx joins the metric (8; 0: none)",
    )
    p.add_argument(
        "--frame",
        type=int,
        help="embed: rows of H(q), the translation seen from each end, for a free-flying "
        "body (3; 0: none; robots without shift-invariant coordinates have none)",
    )
    p.add_argument(
        "--distil-groups",
        type=int,
        default=0,
        metavar="G",
        help="embed with --rank-weight: the ranking set is G groups of 100 motions from one "
        "start (half uniform, half short) labeled by the teacher",
    )
    p.add_argument("--init", help="embed: an embedding checkpoint to fine-tune")
    p.add_argument("--lr", type=float, help="embed: peak learning rate (2e-3)")
    p.add_argument("--hidden", help="hidden widths, e.g. 1024,512,256 (overrides the recipe)")
    p.add_argument("--epochs", type=int, help="epochs (overrides the recipe)")
    p.add_argument(
        "--features",
        choices=["pair", "midpoint", "trig", "path"],
        help="input features (overrides the recipe)",
    )
    p.add_argument("--rows", type=int, help="use only the first ROWS rows")
    p.add_argument(
        "--rank-data",
        help="a dataset of groups of short motions sharing their start (label --group-size)",
    )
    p.add_argument(
        "--rank-weight",
        type=float,
        default=0.0,
        help="weight of the ranking term on --rank-data (0: none)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", help="cpu or cuda (default: cuda when present)")
    p.add_argument("--log-every", type=int, default=1, help="print every Nth epoch's losses")
    add_robot_args(
        p,
        required=False,
        robot_help="the dataset's robot, where its files are now (default: as the dataset's "
        "manifest records it); a built-in name or a URDF path; for --recipe embed without "
        "--data, the built-in robot whose pretrained network labels the --distil rows",
    )
    add_allow_changed_robot(p)
    add_output_args(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``sv-planning train`` with the parsed ``args``; returns the exit status."""
    from dataclasses import replace

    from ..learn.checkpoint import label_section, robot_section, save_trained
    from ..learn.dataset import load_dataset
    from ..learn.train import RECIPES, train

    if args.recipe == "embed":
        return _run_embed(args)
    if not args.data:
        raise SVPlanningError(f"--recipe {args.recipe} needs --data (a labeled dataset)")
    embed_only = args.distil or args.dim or args.init or args.distil_groups or args.lr
    shapes = (args.quad, args.fourier, args.coupling, args.frame)
    if embed_only or any(v is not None for v in shapes):
        raise SVPlanningError(
            "--distil, --distil-groups, --dim, --quad, --fourier, --coupling, --frame, --init "
            "and --lr belong to --recipe embed"
        )
    ds = load_dataset(args.data)
    config = RECIPES[args.recipe]
    changes = {"seed": args.seed}
    if args.hidden:
        changes["hidden"] = tuple(int(h) for h in args.hidden.split(","))
    if args.epochs:
        changes["epochs"] = args.epochs
    if args.rows:
        ds_rows = slice(0, args.rows)
    else:
        ds_rows = slice(None)
    if args.features:
        changes["features"] = args.features
    ranking = None
    if args.rank_data:
        from ..learn.ranking import RankingSet

        rank_ds = load_dataset(args.rank_data)
        if rank_ds.manifest["robot"]["name"] != ds.manifest["robot"]["name"]:
            raise SVPlanningError(
                f"the ranking set {args.rank_data} is for {rank_ds.manifest['robot']['name']}, "
                f"the training set for {ds.manifest['robot']['name']}"
            )
        ranking = RankingSet.from_dataset(rank_ds)
        changes["rank_weight"] = args.rank_weight
    elif args.rank_weight:
        raise SVPlanningError("--rank-weight needs --rank-data (groups of short motions)")
    config = replace(config, **changes)
    robot = ds.manifest["robot"]
    described, robot_spec = _robot_of(args, ds)
    # the state after every epoch: the same command, rerun after an interruption, resumes
    from pathlib import Path

    state_dir = Path(args.out) / "train-state"
    result = train(
        ds.q1[ds_rows],
        ds.q2[ds_rows],
        ds.sv[ds_rows],
        np.array(robot["lower"]),
        np.array(robot["upper"]),
        config,
        device=args.device,
        progress=not args.quiet,
        log=_epoch_logger(args),
        periodic=described.revolute_coordinates,
        invariant=described.shift_invariant,
        state_dir=state_dir,
        ranking=ranking,
    )
    dataset = {"digest": ds.digest, "rows": len(ds.sv[ds_rows]), "spec": ds.manifest["spec"]}
    if ranking is not None:
        dataset["ranking"] = {"digest": rank_ds.digest, "spec": rank_ds.manifest["spec"]}
    path = save_trained(
        args.out,
        result,
        robot_section(robot, robot_spec),
        label_section(ds.manifest),
        dataset,
        args.recipe,
        config,
        device=str(args.device or "auto"),
    )
    import shutil

    shutil.rmtree(state_dir, ignore_errors=True)
    return _report(args, path, result)


def _robot_of(args, ds):
    """The dataset's robot (to read its joint kinds) and the spec the checkpoint records.

    The spec keeps the hash of the files the labels were made from. Without ``--robot`` the
    robot is rebuilt as the manifest describes it, whatever its files hold now; with it, the
    given robot must be the dataset's (name, joints and, unless ``--allow-changed-robot``,
    the files' hash): the way to train where the files lie elsewhere than at labeling.
    """
    from dataclasses import replace

    from ..learn.dataset import DatasetError

    labeled = ds.robot_spec
    if args.robot is None:
        for flag, dest in (("--srdf", "srdf"), ("--package-dir", "package_dirs")):
            if getattr(args, dest):
                raise SVPlanningError(f"{flag} describes a URDF robot given by --robot")
        if args.locked_joints:
            raise SVPlanningError("--lock-joint describes a URDF robot given by --robot")
        return load_robot(labeled.without_hash()), labeled
    robot = load(args)
    record = ds.manifest["robot"]
    if robot.name != record["name"] or list(robot.joint_names) != list(record["joint_names"]):
        raise DatasetError(
            f"{args.data} holds motions of {record['name']!r} (joints "
            f"{', '.join(record['joint_names'])}), not of {robot.name!r} (joints "
            f"{', '.join(robot.joint_names)})"
        )
    if labeled.sha256 is None:
        return robot, robot.spec
    if robot.spec.sha256 != labeled.sha256 and not args.allow_changed_robot:
        raise DatasetError(
            f"{args.data} was labeled for files of {robot.name!r} that hashed to "
            f"{labeled.sha256[:12]}...; {robot.spec} hashes to {robot.spec.sha256[:12]}...: "
            "the robot changed since (--allow-changed-robot trains anyway)"
        )
    return robot, replace(robot.spec, sha256=labeled.sha256)


def _run_embed(args) -> int:
    """``train --recipe embed``: the embedding on a dataset and/or distilled rows."""
    from dataclasses import replace

    from ..learn.checkpoint import label_section
    from ..learn.dataset import load_dataset
    from ..learn.embed_train import EMBED, fit_dataset, save_result

    if args.features or args.rank_weight and not (args.rank_data or args.distil_groups):
        raise SVPlanningError(
            "--recipe embed takes no --features; --rank-weight needs --rank-data or --distil-groups"
        )
    if args.distil < 0:
        raise SVPlanningError(f"--distil must be >= 0, got {args.distil}")
    ds = load_dataset(args.data) if args.data else None
    if ds is None and not (args.robot and args.distil):
        raise SVPlanningError("--recipe embed needs --data, or --robot with --distil ROWS")
    changes = {"seed": args.seed}
    if args.hidden:
        changes["hidden"] = tuple(int(h) for h in args.hidden.split(","))
    if args.epochs:
        changes["epochs"] = args.epochs
    if args.dim:
        changes["dim"] = args.dim
    if args.quad is not None:
        if args.quad < 0:
            raise SVPlanningError(f"--quad must be >= 0, got {args.quad}")
        changes["quad"] = args.quad
    if args.fourier is not None:
        if args.fourier < 0:
            raise SVPlanningError(f"--fourier must be >= 0, got {args.fourier}")
        changes["fourier"] = args.fourier
    for name in ("coupling", "frame"):
        value = getattr(args, name)
        if value is not None:
            if value < 0:
                raise SVPlanningError(f"--{name} must be >= 0, got {value}")
            changes[name] = value
    if args.lr:
        changes["lr"] = args.lr
    init = None
    if args.init:
        from ..learn.embed_model import EmbedModel

        base = EmbedModel.load(args.init)
        init = base.net
        init.origin = str(args.init)
        arch = init.arch
        changes.setdefault("hidden", arch.hidden)
        changes.setdefault("dim", arch.dim)
        changes.setdefault("quad", arch.quad)
        changes.setdefault("fourier", arch.fourier)
        changes.setdefault("coupling", arch.coupling)
        changes.setdefault("frame", arch.frame)
    if args.rank_weight:
        changes["rank_weight"] = args.rank_weight
    ranking = None
    if args.rank_data:
        from ..learn.ranking import RankingSet

        ranking = RankingSet.from_dataset(load_dataset(args.rank_data))
    config = replace(EMBED, **changes)
    robot = _robot_of(args, ds)[0] if ds is not None else load(args)
    result, record = fit_dataset(
        ds,
        config,
        distil_rows=args.distil,
        distil_local_fraction=args.distil_local,
        teacher=args.teacher,
        rows=args.rows,
        robot=robot,
        ranking=ranking,
        device=args.device,
        progress=not args.quiet,
        log=_epoch_logger(args),
        distil_groups=args.distil_groups,
        init=init,
    )
    label = label_section(ds.manifest) if ds is not None else None
    path = save_result(args.out, result, robot, record, config, label)
    return _report(args, path, result)


def _epoch_logger(args):
    """What prints every ``--log-every``-th epoch's record (nothing with ``--quiet``)."""

    def log(record):
        if not args.quiet and args.log_every and record["epoch"] % args.log_every == 0:
            from tqdm import tqdm

            tqdm.write(" ".join(f"{k} {v:.5g}" if isinstance(v, float) else f"{k} {v}"
                                for k, v in record.items()))  # fmt: skip

    return log


def _report(args, path, result) -> int:
    """Print what training made (and, with ``--json``, its last epoch as JSON)."""
    last = result.history[result.best_epoch - 1]
    print(
        f"{path}: {result.net.parameter_count()} parameters, best epoch {result.best_epoch} "
        f"of {len(result.history)}, {result.seconds:.0f} s; "
        + " ".join(f"{k} {v:.4g}" for k, v in last.items() if k != "epoch")
    )
    if args.json:
        print(json.dumps({"checkpoint": str(path), "seconds": result.seconds, **last}))
    return 0
