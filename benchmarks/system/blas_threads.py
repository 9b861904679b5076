"""Why planners run BLAS on one thread: SV′ queries with a busy core, with 1 and 2 threads.

    python -m benchmarks.system.blas_threads [--robot lshape] [--queries 300] [--quick] [--json]

Times one-against-n queries of SV′ on every state (the small pretrained network; n = 200
and 1 000 random states, a new query each time, the path through numpy's BLAS), with BLAS
limited to 1 thread and with 2, first on an otherwise idle machine and then while another
process keeps one core busy (a Python busy loop, started here). Prints the mean, the 99th
percentile and the longest query in µs. With two threads and a busy core, each product
waits for a time slice; one thread does not.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from benchmarks.common import argument_parser, print_json
from sv_planning import load_robot
from sv_planning.learn.checkpoint import load_pretrained
from sv_planning.planning import SVDistance


def _times(metric, states, queries) -> np.ndarray:
    metric.distances(queries[0], states)
    out = np.empty(len(queries))
    for i, q in enumerate(queries):
        t0 = time.perf_counter()
        metric.distances(q, states)
        out[i] = time.perf_counter() - t0
    return out * 1e6


def main() -> None:
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robot", default="lshape")
    p.add_argument("--queries", type=int, default=300)
    args = p.parse_args()
    queries = 30 if args.quick else args.queries
    robot = load_robot(args.robot)
    metric = SVDistance(load_pretrained(robot, "fast"), robot)
    rng = np.random.default_rng(0)
    rows = []
    for load in ("idle", "one core busy"):
        burner = None
        if load != "idle":
            burner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
            time.sleep(0.5)
        try:
            for n in (200, 1000):
                states = robot.sample_uniform(n, rng)
                for threads in (1, 2):
                    with threadpool_limits(threads, user_api="blas"):
                        t = _times(metric, states, robot.sample_uniform(queries, rng))
                    rows.append(
                        {
                            "load": load,
                            "n": n,
                            "blas_threads": threads,
                            "mean_us": float(t.mean()),
                            "p99_us": float(np.quantile(t, 0.99)),
                            "max_us": float(t.max()),
                        }
                    )
        finally:
            if burner is not None:
                burner.kill()
                burner.wait()
    print(f"{robot.name}: SV′ on every state, {queries} queries each, {os.cpu_count()} cores")
    print(f"{'load':14} {'n':>6} {'BLAS threads':>13} {'mean µs':>9} {'p99 µs':>9} {'max µs':>9}")
    for r in rows:
        print(
            f"{r['load']:14} {r['n']:6d} {r['blas_threads']:13d} {r['mean_us']:9.1f} "
            f"{r['p99_us']:9.1f} {r['max_us']:9.1f}"
        )
    print_json(args, {"robot": robot.name, "queries": queries, "rows": rows})


if __name__ == "__main__":
    main()
