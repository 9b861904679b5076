"""The main job: learned swept volume against labels, then planning with it against Euclidean.

``sv-planning demo`` (the README's first command) runs both parts on a 2-core CPU in a
few minutes:

1. for each built-in robot, a few random motions labeled by the voxel labeler beside the
   pretrained network's prediction;
2. Lazy PRM (heaviest edge first), RRT and RRT-Connect (backing off from a collision) with
   SV′ and with Euclidean distance on the same samples, in the configuration the benchmarks
   favour (the pretrained swept-volume embeddings, the workspace motion validator at
   0.07 m; ``--paper``: exact SV′ from the paper-size networks, OMPL's validator), on the
   shipped Panda table problem and generated bookshelf (Panda, iiwa) and window (L-shape)
   problems: the README's "What SV′ buys" table on a few problems, and a PNG of time to
   solution and collision checks.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .learn import CheckpointError, load_pretrained
from .robots import available_robots, load_robot
from .sweep import SweptVolumeLabeler

DATA = Path(__file__).parent / "planning" / "data"


def label_versus_network(pairs: int, rng: np.random.Generator, quiet: bool) -> list[dict]:
    """Labeled SV and SV′ of ``pairs`` uniform motions per robot."""
    rows = []
    for name in available_robots():
        robot = load_robot(name)
        labeler = SweptVolumeLabeler(robot)
        q1, q2 = robot.sample_uniform(pairs, rng), robot.sample_uniform(pairs, rng)
        start = time.perf_counter()
        sv = labeler.volumes(q1, q2, progress=not quiet)
        label_s = (time.perf_counter() - start) / pairs
        row = {"robot": name, "pairs": pairs, "sv_mean": float(sv.mean()), "label_s": label_s}
        try:
            model = load_pretrained(name)
        except CheckpointError:
            model = None
        if model is not None:
            pred = model.predict(q1, q2)
            row["mre"] = float(np.mean(np.abs(pred - sv) / sv))
        rows.append(row)
    return rows


#: The planners whose results the README's "What SV′ buys" table reports.
PLANNERS = ("lazyprmheaviest", "rrt", "rrtconnectbackoff")


def planning_comparison(
    seeds: int,
    budget: float,
    quiet: bool,
    metric: str = "embedding",
    model: str = "fast1",
    workspace_resolution: float | None = 0.07,
) -> list[dict]:
    """Our planners with SV′ and with Euclidean distance on the same samples.

    Problems: the shipped Panda table problem (``seeds`` runs), and ``seeds`` generated
    problems each of the Panda's and the iiwa's ``bookshelf`` and the L-shape's ``window``.
    ``metric`` (``"embedding"``, ``"prefilter"`` or ``"sv"``), ``model`` (a pretrained
    variant: the network of ``"prefilter"`` and ``"sv"``, and of every path's SV′) and
    ``workspace_resolution`` (None: OMPL's validator) are the SV′ side's configuration;
    run ``rep`` of a problem draws the same samples with either metric.
    """
    from ompl import util as ou

    from .planning import (
        generate_problem,
        make_setup,
        path_sv,
        read_request,
        read_scene,
        register_metric,
    )
    from .planning.factories import make_metric

    ou.setLogLevel(ou.LOG_NONE)
    robots = {name: load_robot(name) for name in ("panda", "iiwa14", "lshape")}
    models = {name: load_pretrained(robot, model) for name, robot in robots.items()}
    embeddings = (
        {name: load_pretrained(robot, "embed") for name, robot in robots.items()}
        if metric == "embedding"
        else {}
    )
    panda = robots["panda"]
    problems = [
        ("panda", "table", 0, read_scene(DATA / "panda_table_scene.yaml"),
         *read_request(DATA / "panda_table_request.yaml", panda))
    ]  # fmt: skip
    for name, scene in (("panda", "bookshelf"), ("iiwa14", "bookshelf"), ("lshape", "window")):
        for seed in range(seeds):
            p = generate_problem(robots[name], scene, seed=seed)
            problems.append((name, scene, seed, p.scene, p.start, p.goal))
    reps = {k: seeds if k == 0 else 1 for k in range(len(problems))}
    bar = None
    if not quiet:
        from tqdm import tqdm

        total = 2 * len(PLANNERS) * sum(reps.values())
        bar = tqdm(total=total, unit="run", desc="plan")
    runs = []
    for k, (name, scene_name, seed, scene, start, goal) in enumerate(problems):
        robot, net = robots[name], models[name]
        for planner in PLANNERS:
            for metric_name in (metric, "euclidean"):
                for rep in range(reps[k]):
                    ou.RNG.setSeed(1000 + rep)
                    model = embeddings[name] if metric_name == "embedding" else net
                    dist = make_metric(metric_name, robot, model, seed=rep)
                    ss = make_setup(robot, scene, start=start, goal=goal,
                                    workspace_resolution=workspace_resolution)  # fmt: skip
                    algo = register_metric(ss, dist, planner, seed=rep)
                    t0 = time.perf_counter()
                    ss.solve(budget)
                    elapsed = time.perf_counter() - t0
                    solved = bool(ss.haveExactSolutionPath())
                    w = ss.solution()
                    c = algo.counters
                    length = float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum())
                    runs.append(
                        {
                            "robot": name,
                            "problem": f"{scene_name}-{seed}",
                            "rep": rep,
                            "planner": planner,
                            "metric": "sv" if metric_name != "euclidean" else "euclidean",
                            "solved": solved,
                            "time": elapsed,
                            "collision_checks": c["collision_checks"],
                            "local_failures": c["local_failures"],
                            "local_attempts": c["local_attempts"],
                            "path_length": length if solved else None,
                            "path_sv": path_sv(net, w) if solved else None,
                        }
                    )
                    if bar is not None:
                        bar.update(1)
    if bar is not None:
        bar.close()
    return runs


def paired(runs: list[dict]) -> list[dict]:
    """Per robot and planner, SV′ beside Euclidean distance as the README's table reads.

    ``solved_sv`` and ``solved_euclidean`` of ``runs``; ``checks_ratio``: the geometric mean,
    over the runs both metrics solved (same problem, same samples), of SV′'s collision checks
    over Euclidean distance's (None where no run was solved by both); ``goal``: SV′ solved
    at least as many with fewer checks.
    """
    out = []
    for robot, planner in sorted({(r["robot"], r["planner"]) for r in runs}):
        mine = [r for r in runs if (r["robot"], r["planner"]) == (robot, planner)]
        by = {m: {(r["problem"], r["rep"]): r for r in mine if r["metric"] == m}
              for m in ("sv", "euclidean")}  # fmt: skip
        both = [k for k in by["sv"] if by["sv"][k]["solved"] and by["euclidean"][k]["solved"]]
        logs = [
            np.log(max(by["sv"][k]["collision_checks"], 1))
            - np.log(max(by["euclidean"][k]["collision_checks"], 1))
            for k in both
        ]
        ratio = float(np.exp(np.mean(logs))) if logs else None
        solved = {m: sum(r["solved"] for r in by[m].values()) for m in by}
        out.append(
            {
                "robot": robot,
                "planner": planner,
                "runs": len(by["sv"]),
                "solved_sv": solved["sv"],
                "solved_euclidean": solved["euclidean"],
                "both_solved": len(both),
                "checks_ratio": ratio,
                "goal": ratio is not None and ratio < 1 and solved["sv"] >= solved["euclidean"],
            }
        )
    return out


def summarize(runs: list[dict]) -> list[dict]:
    """Per robot, planner and metric: success, median time, checks, failures, path size."""

    def median(rows, key):
        return float(np.median([r[key] for r in rows])) if rows else None

    out = []
    for key in sorted({(r["robot"], r["planner"], r["metric"]) for r in runs}):
        rs = [r for r in runs if (r["robot"], r["planner"], r["metric"]) == key]
        ok = [r for r in rs if r["solved"]]
        attempts = sum(r["local_attempts"] for r in rs)
        failures = sum(r["local_failures"] for r in rs)
        out.append(
            {
                "robot": key[0],
                "planner": key[1],
                "metric": key[2],
                "runs": len(rs),
                "solved": len(ok),
                "median_time": median(ok, "time"),
                "median_checks": median(ok, "collision_checks"),
                "local_failure_share": failures / attempts if attempts else None,
                "median_path_length": median(ok, "path_length"),
                "median_path_sv": median(ok, "path_sv"),
            }
        )
    return out


def plot(runs: list[dict], path: Path) -> Path:
    """Box plots of time to solution and collision checks per robot, planner and metric."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted({(r["robot"], r["planner"], r["metric"]) for r in runs})
    fig, axes = plt.subplots(2, 1, figsize=(16, 9))
    for ax, field, title in (
        (axes[0], "time", "time to solution (s)"),
        (axes[1], "collision_checks", "collision checks"),
    ):
        data = [
            [r[field] for r in runs if (r["robot"], r["planner"], r["metric"]) == k and r["solved"]]
            for k in keys
        ]
        labels = [f"{robot}\n{planner}\n{metric}" for robot, planner, metric in keys]
        ax.boxplot([d or [np.nan] for d in data], tick_labels=labels)
        ax.set_title(title)
        ax.set_yscale("log")
    fig.suptitle("Our planners with SV′ and with Euclidean distance (solved runs)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
