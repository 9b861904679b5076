"""Evaluate an SVModel on held-out datasets, and draw the paper's Figures 3 and 4."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .dataset import Dataset
from .metrics import euclidean, neighbour_recall, regression_metrics
from .sv_model import SVModel


def evaluate(model: SVModel, datasets: dict[str, Dataset]) -> dict:
    """Metrics of ``model`` on each named dataset.

    A dataset made with ``group_size > 1`` (a query and its candidates) is scored by
    neighbour recall@10 of SV′ and, as the baseline, of Euclidean distance; the others by
    MAE, mean relative error, R² and Spearman ρ (with Spearman ρ of Euclidean distance).
    """
    out = {}
    for name, ds in datasets.items():
        pred = model.predict(ds.q1, ds.q2)
        group = int(ds.manifest["spec"].get("group_size", 1))
        if group > 1:
            out[name] = {
                "queries": len(ds) // group,
                "candidates": group,
                "recall@10": neighbour_recall(ds.sv, pred, group),
                "recall@10_euclidean": neighbour_recall(ds.sv, euclidean(ds.q1, ds.q2), group),
            }
        else:
            m = regression_metrics(ds.sv, pred)
            m["spearman_euclidean"] = regression_metrics(ds.sv, euclidean(ds.q1, ds.q2))["spearman"]
            out[name] = m
    return out


def figures(model: SVModel, ds: Dataset, out_dir: str | os.PathLike, title: str = "") -> list[Path]:
    """Draw the paper's Figures 3 and 4 for ``ds`` as PNG files in ``out_dir``.

    Figure 3: histograms of SV, SV′ and SV′ − SV. Figure 4: SV against SV′ and against
    Euclidean distance scaled to the same mean.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    pred = model.predict(ds.q1, ds.q2)
    sv = ds.sv
    name = title or model.robot_name

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    bins = np.linspace(0, max(sv.max(), pred.max()), 60)
    axes[0].hist(sv, bins=bins, color="tab:gray")
    axes[0].set_title("SV (labels)")
    axes[1].hist(pred, bins=bins, color="tab:blue")
    axes[1].set_title("SV′ (network)")
    diff = pred - sv
    lim = np.quantile(np.abs(diff), 0.995)
    axes[2].hist(diff, bins=np.linspace(-lim, lim, 60), color="tab:orange")
    axes[2].set_title("SV′ − SV")
    for ax in axes:
        ax.set_xlabel("m³")
        ax.locator_params(axis="x", nbins=5)
    axes[0].set_ylabel("motions")
    fig.suptitle(f"{name}: {len(sv)} held-out motions")
    fig.tight_layout()
    f3 = out_dir / "figure3_histograms.png"
    fig.savefig(f3, dpi=120)
    plt.close(fig)

    eu = euclidean(ds.q1, ds.q2)
    eu_scaled = eu * sv.mean() / eu.mean()
    order = np.argsort(sv)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    idx = order[:: max(1, len(order) // 2000)]
    ax.scatter(sv[idx], eu_scaled[idx], s=6, c="tab:green", marker="o", label="Euclidean (scaled)")
    ax.scatter(sv[idx], pred[idx], s=6, c="tab:blue", marker="D", label="SV′ (network)")
    top = max(sv.max(), pred.max())
    ax.plot([0, top], [0, top], "k--", lw=0.8)
    ax.set_xlabel("SV (labels), m³")
    ax.set_ylabel("estimate, m³")
    ax.set_title(f"{name}: SV′ and Euclidean distance against SV")
    ax.legend(loc="upper left")
    fig.tight_layout()
    f4 = out_dir / "figure4_scatter.png"
    fig.savefig(f4, dpi=120)
    plt.close(fig)
    return [f3, f4]
