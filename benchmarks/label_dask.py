"""Labeling throughput: local processes against a Dask cluster of 1 and 2 workers.

    python benchmarks/label_dask.py [--pairs 20000] [--shard-size 1000] [--repeats 3]
        [--quick] [--json]

Labels the same L-shape dataset (Δ = 0.025 m, N = 100, uniform pairs, seeded) into fresh
folders with ``build_dataset``: in this process (``workers=1``), with a pool of 2 local
processes (``workers=2``, its start-up included), and on a ``LocalCluster`` of 1 and of 2
worker processes with one thread each (started and warmed up before the clock starts, as a
cluster that is already running would be). Every run writes the same rows; the script
checks that. Runs are interleaved and each figure is the best of ``--repeats``, since the
machine may be shared. Then the per-task overhead of the cluster: the 1-worker cluster
with small shards and with the usual ones, ``(t_small - t_big) / (tasks_small - tasks_big)``.

Needs the ``dask`` extra: ``pip install 'sv-planning[dask]'``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from sv_planning.learn.dataset import DatasetSpec, build_dataset, load_dataset  # noqa: E402


def machine() -> str:
    """The CPU's model name and core count."""
    name = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            lines = [line for line in f if line.startswith("model name")]
        name = lines[0].split(":", 1)[1].strip()
    except (OSError, IndexError):
        pass
    return f"{name}, {os.cpu_count()} cores"


def _timed(spec, out, **backend) -> float:
    start = time.perf_counter()
    manifest = build_dataset(spec, out, progress=False, **backend)
    seconds = time.perf_counter() - start
    assert manifest["complete"], out
    return seconds


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs each")
    parser.add_argument("--shard-size", type=int, default=1000)
    parser.add_argument("--small-shard", type=int, default=50, help="shards of the overhead run")
    parser.add_argument("--quick", action="store_true", help="a smoke run: few pairs")
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    args = parser.parse_args()
    from distributed import Client, LocalCluster

    pairs, shard = (2000, 200) if args.quick else (args.pairs, args.shard_size)
    if args.quick:
        args.repeats = 1
    spec = DatasetSpec(robot="lshape", pairs=pairs, seed=11, shard_size=shard)
    small = DatasetSpec(robot="lshape", pairs=pairs, seed=11, shard_size=args.small_shard)
    warm = DatasetSpec(robot="lshape", pairs=8, seed=0, shard_size=1)
    best: dict[str, float] = {}

    def keep(name: str, seconds: float) -> None:
        best[name] = min(seconds, best.get(name, float("inf")))

    overhead = None
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for r in range(args.repeats):  # interleaved, best of each: the machine is shared
            keep("local, 1 process", _timed(spec, tmp / f"local1-{r}", workers=1))
            keep("local, 2 processes", _timed(spec, tmp / f"local2-{r}", workers=2))
            for n in (1, 2):
                with (
                    LocalCluster(
                        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
                    ) as cluster,
                    Client(cluster, set_as_default=False) as client,
                ):
                    build_dataset(warm, tmp / f"warm{n}-{r}", scheduler=client, progress=False)
                    name = f"dask, {n} worker{'s' * (n > 1)}"
                    keep(name, _timed(spec, tmp / f"dask{n}-{r}", scheduler=client))
                    if n == 1 and r == 0:
                        t_small = _timed(small, tmp / "dask1-small", scheduler=client)
                        t_big = _timed(spec, tmp / "dask1-big", scheduler=client)
                        extra = small.shards - spec.shards
                        overhead = (t_small - t_big) / extra if extra > 0 else None
        reference = load_dataset(tmp / "local1-0")
        for name in ("local2-0", "dask1-0", "dask2-0"):
            assert load_dataset(tmp / name).digest == reference.digest, name
    runs = best

    report = {
        "machine": machine(),
        "python": platform.python_version(),
        "robot": "lshape",
        "resolution": spec.resolution,
        "steps": spec.steps,
        "pairs": pairs,
        "shard_size": shard,
        "repeats": args.repeats,
        "seconds": runs,
        "labels_per_second": {k: pairs / t for k, t in runs.items()},
        "small_shard_size": args.small_shard,
        "task_overhead_seconds": overhead,
    }
    print(
        f"labeling throughput, lshape, Δ = {spec.resolution} m, N = {spec.steps}, {pairs} pairs "
        f"in shards of {shard} ({report['machine']})"
    )
    print(f"{'backend':22} {'seconds':>8} {'labels/s':>9}   (best of {args.repeats})")
    for name, seconds in runs.items():
        print(f"{name:22} {seconds:8.2f} {pairs / seconds:9.0f}")
    if overhead is not None:
        print(
            f"per-task overhead of the cluster: {overhead * 1e3:.1f} ms "
            f"(1 worker, shards of {args.small_shard} against {shard})"
        )
    if args.json:
        print(json.dumps(report))


if __name__ == "__main__":
    main()
