"""Labeling throughput: local processes against a Dask cluster of 1 and 2 workers.

    python -m benchmarks.labeling.dask_throughput [--pairs 20000] [--shard-size 1000] [--repeats 3]
        [--quick] [--json]

Labels the same L-shape dataset (Δ = 0.025 m, N = 100, uniform pairs, seeded) into fresh
folders with ``build_dataset``: in this process (``workers=1``), with a pool of 2 local
processes (``workers=2``, its start-up included), and on a ``LocalCluster`` of 1 and of 2
worker processes with one thread each (started and warmed up before the clock starts, as a
cluster that is already running would be), and the same clusters without the
``MALLOC_TRIM_THRESHOLD_=65536`` that Dask's nanny gives its workers by default (it turns
off glibc's adaptive mmap threshold, so every large numpy array is mapped and faulted in
afresh). Every run writes the same rows; the script checks that. Runs are interleaved and
each figure is the best of ``--repeats``, since the machine may be shared; the CPU time of
all processes per label (this one, the pool's, the cluster's) is printed too, which other
work on the machine disturbs much less than the wall time. The per-task
overhead comes from the 1-worker cluster and the one local process run again with small
shards: ``(t_small - t_big) / (shards_small - shards_big)``; the local one is the cost of
writing a shard and the manifest, which both backends pay.

Needs the ``dask`` extra: ``pip install 'sv-planning[dask]'``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import platform  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from pathlib import Path  # noqa: E402

from benchmarks.common import argument_parser, print_json  # noqa: E402
from sv_planning.benchmarking import machine  # noqa: E402
from sv_planning.learn.dataset import DatasetSpec, build_dataset, load_dataset  # noqa: E402

_TRIM = "MALLOC_TRIM_THRESHOLD_"


def _cpu_seconds() -> float:
    """CPU time of this process, its reaped children and its live descendants."""
    import resource

    import psutil  # a dependency of distributed

    total = 0.0
    for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN):
        usage = resource.getrusage(who)
        total += usage.ru_utime + usage.ru_stime
    for child in psutil.Process().children(recursive=True):
        try:
            times = child.cpu_times()
            total += times.user + times.system
        except psutil.Error:
            pass
    return total


def _timed(spec, out, **backend) -> tuple[float, float]:
    """Wall and CPU seconds (all processes) to label ``spec`` into ``out``."""
    cpu, start = _cpu_seconds(), time.perf_counter()
    manifest = build_dataset(spec, out, progress=False, **backend)
    seconds, cpu = time.perf_counter() - start, _cpu_seconds() - cpu
    assert manifest["complete"], out
    return seconds, cpu


@contextmanager
def _cluster(n: int, trim: bool):
    """A client of a LocalCluster of ``n`` one-thread worker processes.

    ``trim=False`` starts the workers without the ``MALLOC_TRIM_THRESHOLD_=65536`` that
    Dask's nanny sets by default (``distributed.nanny.pre-spawn-environ``).
    """
    import dask
    from distributed import Client, LocalCluster

    before = os.environ.get(_TRIM)
    environ = {} if trim else {f"distributed.nanny.pre-spawn-environ.{_TRIM}": None}
    try:
        with (
            dask.config.set(environ),
            LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster, set_as_default=False) as client,
        ):
            yield client
    finally:  # the nanny sets its variables in this process too: later runs would inherit them
        if before is None:
            os.environ.pop(_TRIM, None)
        else:
            os.environ[_TRIM] = before


def main():
    parser = argument_parser(__doc__, quick="a smoke run: few pairs")
    parser.add_argument("--pairs", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs each")
    parser.add_argument("--shard-size", type=int, default=1000)
    parser.add_argument("--small-shard", type=int, default=50, help="shards of the overhead run")
    args = parser.parse_args()
    pairs, shard = (2000, 200) if args.quick else (args.pairs, args.shard_size)
    if args.quick:
        args.repeats = 1
    spec = DatasetSpec(robot="lshape", pairs=pairs, seed=11, shard_size=shard)
    small = DatasetSpec(robot="lshape", pairs=pairs, seed=11, shard_size=args.small_shard)
    warm = DatasetSpec(robot="lshape", pairs=8, seed=0, shard_size=1)
    best: dict[str, float] = {}
    best_cpu: dict[str, float] = {}
    loads = [os.getloadavg()[0]]  # other work on the machine shows here

    def keep(name: str, timing: tuple[float, float]) -> None:
        best[name] = min(timing[0], best.get(name, float("inf")))
        best_cpu[name] = min(timing[1], best_cpu.get(name, float("inf")))
        loads.append(os.getloadavg()[0])

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for r in range(args.repeats):  # interleaved, best of each: the machine is shared
            keep("local, 1 process", _timed(spec, tmp / f"local1-{r}", workers=1))
            t = _timed(small, tmp / f"local1-small-{r}", workers=1)
            keep(f"local, 1 process, shards of {small.shard_size}", t)
            keep("local, 2 processes", _timed(spec, tmp / f"local2-{r}", workers=2))
            for n, trim in ((1, True), (2, True), (1, False), (2, False)):
                name = f"dask, {n} worker{'s' * (n > 1)}" + ("" if trim else ", no malloc trim")
                with _cluster(n, trim) as client:
                    build_dataset(warm, tmp / f"w{n}{trim}-{r}", scheduler=client, progress=False)
                    keep(name, _timed(spec, tmp / f"dask{n}{trim}-{r}", scheduler=client))
                    if n == 1 and trim:
                        t = _timed(small, tmp / f"dask1-small-{r}", scheduler=client)
                        keep(f"{name}, shards of {small.shard_size}", t)
        reference = load_dataset(tmp / "local1-0")
        for name in ("local2-0", "dask1True-0", "dask2True-0", "dask1False-0", "dask2False-0"):
            assert load_dataset(tmp / name).digest == reference.digest, name
    runs = best
    extra = small.shards - spec.shards
    overhead = local_overhead = None
    if extra > 0:
        t_small = runs[f"dask, 1 worker, shards of {small.shard_size}"]
        overhead = (t_small - runs["dask, 1 worker"]) / extra
        t_small = runs[f"local, 1 process, shards of {small.shard_size}"]
        local_overhead = (t_small - runs["local, 1 process"]) / extra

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
        "cpu_seconds": best_cpu,
        "cpu_ms_per_label": {k: t / pairs * 1e3 for k, t in best_cpu.items()},
        "small_shard_size": args.small_shard,
        "task_overhead_seconds": overhead,
        "local_shard_overhead_seconds": local_overhead,
        "load_average_1min_max": max(loads),
    }
    print(
        f"labeling throughput, lshape, Δ = {spec.resolution} m, N = {spec.steps}, {pairs} pairs "
        f"in shards of {shard} ({report['machine']}; 1-min load average up to {max(loads):.1f})"
    )
    print(
        f"{'backend':36} {'seconds':>8} {'labels/s':>9} {'CPU ms/label':>13}"
        f"   (best of {args.repeats}; CPU: all processes)"
    )
    for name, seconds in runs.items():
        print(
            f"{name:36} {seconds:8.2f} {pairs / seconds:9.0f} {best_cpu[name] / pairs * 1e3:13.3f}"
        )
    if overhead is not None:
        print(
            f"per-shard overhead, shards of {args.small_shard} against {shard}: "
            f"{overhead * 1e3:.1f} ms on the 1-worker cluster, {local_overhead * 1e3:.1f} ms "
            "in one local process (writing the shard and the manifest)"
        )
    print_json(args, report)


if __name__ == "__main__":
    main()
