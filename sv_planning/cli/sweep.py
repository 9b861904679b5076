"""``sv-planning sweep``: the swept volume of one straight C-space motion."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ..sweep import SweptVolumeLabeler
from ._common import (
    add_json_arg,
    add_label_settings,
    add_robot_args,
    decomposition_of,
    label_resolution,
    load,
    units_of,
)


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``sweep`` and its options to the subparsers ``sub``."""
    p = sub.add_parser("sweep", help="swept volume of one straight C-space motion")
    add_robot_args(p)
    p.add_argument("--q1", type=float, nargs="+", required=True, help="start configuration")
    p.add_argument("--q2", type=float, nargs="+", required=True, help="end configuration")
    add_label_settings(p)
    p.add_argument(
        "--html",
        metavar="FILE",
        help="write a 3D page of the motion and its swept volume (opens offline; needs "
        "the viz extra: pip install 'sv-planning[viz]')",
    )
    p.add_argument(
        "--png",
        metavar="FILE",
        help="write a picture of that page (needs headless Chromium: apt-get install chromium)",
    )
    add_json_arg(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``sv-planning sweep`` with the parsed ``args``; returns the exit status."""
    robot = load(args)
    labeler = SweptVolumeLabeler(
        robot,
        resolution=label_resolution(args, robot),
        steps=args.steps,
        decompose=decomposition_of(args),
    )
    length, volume_unit = units_of(robot)
    q1, q2 = np.array(args.q1, dtype=float), np.array(args.q2, dtype=float)
    if args.png:
        from ..viz import find_chromium

        find_chromium()  # no browser: say so before the work
    start = time.perf_counter()
    stats = labeler.stats(q1, q2)
    elapsed = time.perf_counter() - start
    cells = int(stats.cells[0])
    volume = cells * labeler.cell_volume
    result = {
        "robot": robot.name,
        "q1": list(map(float, args.q1)),
        "q2": list(map(float, args.q2)),
        "resolution": labeler.resolution,
        "units": length,
        "steps": labeler.steps,
        "decompose": None if labeler.decomposition is None else labeler.decomposition.to_dict(),
        "cells": cells,
        "sv": volume,
        "seconds": elapsed,
    }
    print(f"robot       {robot.name} ({robot.dof} DOF)")
    print(f"grid        Δ = {labeler.resolution:g} {length}, N = {labeler.steps}")
    if labeler.parts.decomposed:
        split = ", ".join(f"{k} {v}" for k, v in labeler.parts.decomposed.items())
        print(f"parts       non-convex meshes as convex parts: {split}")
    print(f"cells       {cells}")
    shown = f"{volume:.6f}" if volume_unit == "m³" else f"{volume:.6g}"
    print(f"swept volume {shown} {volume_unit}")
    print(f"time        {elapsed * 1e3:.2f} ms")
    if args.html or args.png:
        from ..viz import save_html, save_png, sweep_page

        page = sweep_page(robot, q1, q2, labeler.cells(q1, q2), resolution=labeler.resolution)
        if args.html:
            result["html"] = str(save_html(page, args.html))
            print(f"page        {result['html']}")
        if args.png:
            result["png"] = str(save_png(page, args.png))
            print(f"picture     {result['png']}")
    if args.json:
        print(json.dumps(result))
    return 0
