"""The main job: learned swept volume against labels, then planning with it against Euclidean.

``sv-planning demo`` (the README's first command) runs both parts on a 2-core CPU in a
few minutes:

1. for each built-in robot, a few random motions labeled by the voxel labeler beside the
   pretrained network's prediction;
2. PRM and RRT-Connect with SV′ (the pretrained small networks) and with Euclidean
   distance on the shipped Panda table problem, generated Panda pick problems (bookshelf,
   box_pick) and L-shape window problems, a few seeds each, with a comparison table and a
   PNG of time to solution and collision checks.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .learn.checkpoint import CheckpointError, load_pretrained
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


def planning_comparison(seeds: int, budget: float, quiet: bool) -> list[dict]:
    """Our PRM and RRT-Connect, SV′ against Euclidean, on Panda and L-shape problems."""
    from ompl import util as ou

    from .planning import (
        EuclideanDistance,
        SVDistance,
        generate_problem,
        make_setup,
        path_sv,
        read_request,
        read_scene,
        register_metric,
    )

    ou.setLogLevel(ou.LOG_NONE)
    panda, lshape = load_robot("panda"), load_robot("lshape")
    models = {"panda": load_pretrained(panda, "fast"), "lshape": load_pretrained(lshape, "fast")}
    problems = [
        (
            "panda",
            "table (shipped)",
            read_scene(DATA / "panda_table_scene.yaml"),
            *read_request(DATA / "panda_table_request.yaml", panda),
        )
    ]
    for robot, scenes in ((panda, ("bookshelf", "box_pick")), (lshape, ("window",))):
        for scene in scenes:
            for seed in range(seeds):
                p = generate_problem(robot, scene, seed=seed)
                problems.append((robot.name, scene, p.scene, p.start, p.goal))
    robots = {"panda": panda, "lshape": lshape}
    bar = None
    total = 4 * sum(seeds if label.endswith("(shipped)") else 1 for _, label, *_ in problems)
    if not quiet:
        from tqdm import tqdm

        bar = tqdm(total=total, unit="run", desc="plan")
    runs = []
    for name, label, scene, start, goal in problems:
        robot, model = robots[name], models[name]
        for planner in ("prm", "rrtconnect"):
            for metric_name in ("sv", "euclidean"):
                reps = seeds if label.endswith("(shipped)") else 1
                for rep in range(reps):
                    ou.RNG.setSeed(1000 + rep)
                    metric = (
                        SVDistance(model, robot)
                        if metric_name == "sv"
                        else EuclideanDistance(robot.dof)
                    )
                    ss = make_setup(robot, scene, start=start, goal=goal)
                    algo = register_metric(ss, metric, planner, seed=rep)
                    t0 = time.perf_counter()
                    ss.solve(budget)
                    elapsed = time.perf_counter() - t0
                    solved = bool(ss.haveExactSolutionPath())
                    w = ss.solution()
                    c = algo.counters
                    runs.append(
                        {
                            "robot": name,
                            "problem": label.split()[0],
                            "planner": planner,
                            "metric": metric_name,
                            "solved": solved,
                            "time": elapsed,
                            "collision_checks": c["collision_checks"],
                            "local_failures": c["local_failures"],
                            "local_attempts": c["local_attempts"],
                            "path_length": float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum())
                            if solved
                            else None,
                            "path_sv": path_sv(model, w) if solved else None,
                        }
                    )
                    if bar is not None:
                        bar.update(1)
    if bar is not None:
        bar.close()
    return runs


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
    fig, axes = plt.subplots(1, 2, figsize=(15, 4.8))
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
