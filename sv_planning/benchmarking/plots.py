"""Plots of a benchmark's database: time to solution, and success over time."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np

from .analysis import read_runs, success_curves


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot(db: str | Path, path: str | Path) -> Path:
    """Box plots of the time to solution of each planner, one panel per scene."""
    plt = pyplot()
    con = sqlite3.connect(str(db))
    rows = read_runs(con, [])
    scenes = sorted({r[0] for r in rows})
    fig, axes = plt.subplots(1, len(scenes), figsize=(6 * len(scenes), 4.5), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        names = sorted({r[1] for r in rows if r[0] == scene})
        data = [
            [r[3] for r in rows if r[0] == scene and r[1] == n and r[2]] or [np.nan] for n in names
        ]
        ax.boxplot(data, tick_labels=names)
        ax.set_yscale("log")
        ax.set_title(f"{scene}: time to solution (s)")
        ax.tick_params(axis="x", rotation=60)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


#: One colour per planner in every success plot; the metric picks the line style.
PLANNER_COLOURS = {
    "PRM": "tab:blue",
    "PRMcomponents": "tab:purple",
    "LazyPRM": "tab:gray",
    "LazyPRMheaviest": "tab:brown",
    "RRT": "tab:orange",
    "RRTretry": "tab:red",
    "RRTConnect": "tab:green",
    "RRTConnectBackoff": "tab:olive",
}


#: The line style of each metric of our planners in every success plot (matplotlib's
#: linestyles); each must differ from :data:`REFERENCE_STYLE` and from the others.
METRIC_STYLES = {
    "sv": "-",
    "euclidean": "--",
    "se3": (0, (8, 2, 1, 2)),  # long dash, dot: the other metric without a network
    "prefilter": "-.",
    "embedding": (0, (5, 1, 1, 1, 1, 1)),  # dash-dot-dot
    "prefilter-embedding": (0, (3, 1, 1, 1)),  # densely dash-dotted: prefiltered too
}
#: OMPL's C++ planners (the reference, without a metric in their name): dotted.
REFERENCE_STYLE = ":"


def line_style(planner: str):
    """The line style of ``planner``, a database's name such as ``"RRT[embedding]"``.

    Its metric's :data:`METRIC_STYLES` entry; :data:`REFERENCE_STYLE` for OMPL's planners;
    solid for a metric the table lacks.
    """
    base, bracket, metric = planner.partition("[")
    if not bracket:
        return REFERENCE_STYLE
    return METRIC_STYLES.get(metric.removesuffix("]"), "-")


def draw_success(ax, curves: dict[str, tuple[np.ndarray, np.ndarray]], title: str) -> None:
    """Draw ``{planner: (times, shares)}`` as step curves on ``ax``.

    Each planner keeps its colour and each metric its line style (:func:`line_style`):
    SV′ solid, Euclidean dashed, prefiltered SV′ dash-dot, the embedding dash-dot-dot, SV′
    prefiltered by the embedding densely dash-dotted, OMPL's C++ planners dotted.
    """
    for planner, (t, share) in curves.items():
        base, bracket, _ = planner.partition("[")
        ax.step(
            t, share, where="post", linestyle=line_style(planner),
            color=PLANNER_COLOURS.get(base, "tab:gray"),
            label=planner if bracket else f"{planner} (OMPL)",
        )  # fmt: skip
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("share of runs solved")
    ax.set_title(title)
    ax.grid(alpha=0.3)


def plot_success(db: str | Path, path: str | Path) -> Path:
    """Success over time (share of runs solved by time t), one panel per scene.

    Each planner keeps one colour and each metric one line style (:func:`draw_success`).
    """
    plt = pyplot()
    curves = success_curves(db)
    scenes = sorted(curves)
    fig, axes = plt.subplots(1, len(scenes), figsize=(5 * len(scenes), 4), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        draw_success(ax, curves[scene], scene)
    # handles long enough to show a whole dash-dot-dot period
    axes[0][-1].legend(fontsize=7, loc="lower right", handlelength=3.5)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
