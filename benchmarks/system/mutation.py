"""Mutation testing of five core modules: how many wrong programs the tests catch.

For each module, mutmut (https://pypi.org/project/mutmut/, 3.10) writes small changes
("mutants") into a copy of the code: ``<`` for ``<=``, ``+`` for ``-``, a number off by one,
an argument dropped, a string changed. A mutant is *killed* when a test fails on it and
*survives* when all pass. Each module runs only the test files mapped to it below, and of
those only the tests that call the mutated function (mutmut records which test calls which
function in a first run); every mutant has a CPU-time limit of
``(its tests' time + --timeout-constant) x --timeout-multiplier x 2`` seconds and a
wall-clock limit of ``--wall-limit`` seconds.

Not part of the test suite or CI: a run of all five modules takes tens of minutes. Needs
mutmut in the virtual environment and the C kernels built in place (``./run.sh test`` does
that)::

    .venv/bin/pip install mutmut==3.10.0
    .venv/bin/python -m benchmarks.system.mutation                      # all five modules
    .venv/bin/python -m benchmarks.system.mutation --modules metric,metrics --json
    .venv/bin/python -m benchmarks.system.mutation --rev d23a92c          # the tests of a commit

Each module is tested in its own copy of the tree (``--workdir``, a temporary folder by
default), so the checkout is never changed. ``--rev`` copies the tree of that commit instead
of the working tree (the C kernels still come from the working tree), which measures the
tests of an earlier commit. ``--survivors FILE`` writes the diff of every mutant that no test
killed; ``--save FILE`` every mutant's status. ``--rerun FILE`` (a ``--save`` file of the same
source) runs only the mutants that FILE does not count as killed and keeps its kills: valid
when tests were only added since, as a test added cannot make a killed mutant survive.
``--sample N`` runs N mutants a module drawn at random (``--seed``), for a module whose full
run would take too long. docs/testing.md gives the scores of the tests of commit d23a92c
and of the current ones, the commands that made them, and every survivor with why it is
harmless.

Columns: ``total`` mutants; ``killed`` by a failing test; ``survived`` with every test
passing; ``no tests`` mutants of functions that no mapped test calls (survivors too);
``timeout`` over a time limit (a hang the mutant caused: detected, counted apart);
``skipped`` anything else mutmut reports (suspicious, segfault, not checked). ``score`` is
killed / total.
"""

from __future__ import annotations

import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from benchmarks.common import argument_parser, print_json

ROOT = Path(__file__).resolve().parents[2]

#: Each module and the test files that exercise it (found by grepping tests/ for its names).
MODULES: dict[str, tuple[str, tuple[str, ...]]] = {
    "labeler": (
        "sv_planning/sweep/labeler.py",
        (
            "tests/sweep/test_labeler_errors.py",
            "tests/sweep/test_exact_occupancy.py",
            "tests/sweep/test_properties.py",
            "tests/sweep/test_convergence.py",
            "tests/sweep/test_labeler.py",
            "tests/test_torch_labeler.py",
        ),
    ),
    "metric": (
        "sv_planning/planning/metric.py",
        (
            "tests/planning/test_metrics.py",
            "tests/planning/test_metric_interface.py",
            "tests/planning/test_public_helpers.py",
            "tests/planning/test_objective.py",
        ),
    ),
    "motion": (
        "sv_planning/planning/motion.py",
        (
            "tests/planning/test_motion.py",
            "tests/planning/test_motion_bound.py",
            "tests/planning/test_collision.py",
        ),
    ),
    "metrics": (
        "sv_planning/learn/metrics.py",
        ("tests/learn/test_model.py", "tests/learn/test_accuracy_metrics.py"),
    ),
    "checkpoint": (
        "sv_planning/learn/checkpoint.py",
        (
            "tests/learn/test_model.py",
            "tests/learn/test_checkpoint.py",
            "tests/robots/test_robot_spec.py",
            "tests/planning/test_metrics.py",
        ),
    ),
}

#: What of the tree the tests read besides sv_planning/ and tests/ (mutmut copies those).
ALSO_COPY = ("models/", "examples/", "benchmarks/", "scripts/", "docs/", "README.md", "setup.py")

STATUSES = ("killed", "survived", "no tests", "timeout", "skipped")

#: A pytest plugin for the copies. mutmut runs each mutant in a child forked from the process
#: that ran the tests first: tqdm's inter-process lock (and its monitor thread) taken in that
#: process left children blocked forever, so tqdm gets a plain thread lock and no monitor; and
#: mutmut limits CPU time only, so a child blocked on anything else ends after a wall-clock
#: limit too, as a timeout (mutmut's exit status 36).
PLUGIN = """
import os
import signal
import threading

import tqdm

tqdm.tqdm.monitor_interval = 0
tqdm.tqdm.set_lock(threading.RLock())


def pytest_sessionstart(session):
    if "__mutmut_" in os.environ.get("MUTANT_UNDER_TEST", ""):  # a mutant's child, not a setup run
        signal.signal(signal.SIGALRM, lambda *_: os._exit(36))
        signal.alarm(int(os.environ.get("SV_MUTATION_WALL_LIMIT", "600")))
"""


def _status(exit_code) -> str:
    from mutmut.stats import status_by_exit_code

    status = status_by_exit_code[exit_code]
    return status if status in STATUSES else "skipped"


def _copy_tree(dest: Path, rev: str | None) -> None:
    """The project's files (of the working tree, or of ``rev``) and the built kernels."""
    if rev is None:
        names = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT,
            check=True,
            capture_output=True,
        ).stdout.split(b"\0")
        for name in filter(None, names):
            src = ROOT / os.fsdecode(name)
            if src.is_file():
                (dest / os.fsdecode(name)).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dest / os.fsdecode(name))
    else:
        archive = subprocess.run(
            ["git", "archive", "--format=tar", rev], cwd=ROOT, check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "xf", "-"], cwd=dest, input=archive, check=True)
    kernels = sorted(ROOT.glob("sv_planning/**/*.so"))
    if not kernels:
        sys.exit("mutation.py: no built C kernels in sv_planning/; run ./run.sh test first")
    for so in kernels:
        shutil.copy2(so, dest / so.relative_to(ROOT))


def _write_config(dest: Path, module: str, tests: list[str], args) -> None:
    lines = [
        "[mutmut]",
        "source_paths = sv_planning/",
        f"only_mutate = {module}",
        "pytest_add_cli_args_test_selection =",
        *(f"    {t}" for t in tests),
        "pytest_add_cli_args =",
        "    -p",
        "    no:cacheprovider",
        "    -p",
        "    _mutation_plugin",
        "also_copy =",
        "    _mutation_plugin.py",
        *(f"    {p}" for p in ALSO_COPY if (dest / p).exists()),
        f"timeout_multiplier = {args.timeout_multiplier}",
        f"timeout_constant = {args.timeout_constant}",
        "use_git_change_detection = false",
    ]
    (dest / "setup.cfg").write_text("\n".join(lines) + "\n")
    (dest / "_mutation_plugin.py").write_text(PLUGIN)


def _diffs(dest: Path, module: str, names: list[str]) -> dict[str, str]:
    from mutmut.configuration import reset_config
    from mutmut.mutation.diff_apply import get_diff_for_mutant

    here = os.getcwd()
    os.chdir(dest)
    try:
        reset_config()
        return {n: get_diff_for_mutant(n, path=module) for n in names}
    finally:
        reset_config()
        os.chdir(here)


def _run_mutmut(dest: Path, names: list[str] | None, args) -> dict[str, str]:
    """``mutmut run`` in ``dest`` (all mutants, or ``names``); each mutant's status."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1", "PYTHONHASHSEED": "0",
           "SV_MUTATION_WALL_LIMIT": str(args.wall_limit)}  # fmt: skip
    cmd = [sys.executable, "-m", "mutmut", "run", "--max-children", str(args.max_children)]
    with open(dest / "mutmut.log", "w") as log:
        proc = subprocess.Popen(
            cmd + (names or []), cwd=dest, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
        )
        for chunk in iter(lambda: proc.stdout.read1(4096), b""):
            log.write(chunk.decode(errors="replace"))
            if not args.quiet:
                sys.stderr.write(chunk.decode(errors="replace"))
                sys.stderr.flush()
        proc.wait()
    module = _read_setting(dest, "only_mutate")
    meta_file = dest / "mutants" / (module + ".meta")
    if proc.returncode != 0 or not meta_file.is_file():
        sys.exit(f"mutation.py: mutmut failed on {module} (exit {proc.returncode}); "
                 f"see {dest / 'mutmut.log'}")  # fmt: skip
    exit_codes = json.loads(meta_file.read_text())["exit_code_by_key"]
    return {k: _status(v) for k, v in exit_codes.items()}


_GENERATE = """
import os
from mutmut.__main__ import create_mutants, store_lines_covered_by_tests
from mutmut.configuration import config, get_mutants_dir
from mutmut.mutation.trampoline import set_mutant_under_test
from mutmut.utils.file_utils import copy_also_copy_files, copy_src_dir, setup_source_paths
set_mutant_under_test("mutant_generation")
config()
os.makedirs(get_mutants_dir(), exist_ok=True)
copy_src_dir()
copy_also_copy_files()
setup_source_paths()
store_lines_covered_by_tests()
create_mutants(1)
"""


def _generate(dest: Path) -> list[str]:
    """The names of all mutants of ``dest``'s module, generated (mutmut's first step) only."""
    subprocess.run([sys.executable, "-c", _GENERATE], cwd=dest, check=True, capture_output=True)
    module = _read_setting(dest, "only_mutate")
    return sorted(
        json.loads((dest / "mutants" / (module + ".meta")).read_text())["exit_code_by_key"]
    )


def _read_setting(dest: Path, key: str) -> str:
    for line in (dest / "setup.cfg").read_text().splitlines():
        if line.startswith(f"{key} = "):
            return line.split(" = ", 1)[1]
    raise KeyError(key)


def run_module(name: str, workdir: Path, args, previous: dict | None = None) -> dict:
    """Mutate one module in a fresh copy of the tree; its counts, and its survivors' diffs.

    With ``previous`` (mutant -> status of an earlier run of the same source), only the
    mutants it does not count as killed run again; its kills stand.
    """
    module, mapped = MODULES[name]
    dest = workdir / name
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    _copy_tree(dest, args.rev)
    tests = [t for t in mapped if (dest / t).is_file()]
    if not tests:
        sys.exit(f"mutation.py: none of the test files of {name} exist: {mapped}")
    _write_config(dest, module, tests, args)
    start = time.perf_counter()
    generated = None
    if previous is None and args.sample:
        everyone = _generate(dest)
        generated = len(everyone)
        if args.sample < generated:
            sample = sorted(random.Random(args.seed).sample(everyone, args.sample))
            status = _run_mutmut(dest, sample, args)
            status = {k: status[k] for k in sample}
        else:
            status = _run_mutmut(dest, None, args)
    elif previous is None:
        status = _run_mutmut(dest, None, args)
    else:
        rerun = sorted(k for k, s in previous.items() if s != "killed")
        status = dict(previous)
        if rerun:
            again = _run_mutmut(dest, rerun, args)
            if not set(previous) <= set(again):
                sys.exit(f"mutation.py: the mutants of {module} differ from --rerun's (the "
                         "source changed?); run without --rerun")  # fmt: skip
            status.update({k: again[k] for k in rerun})
            generated = len(again)
    seconds = time.perf_counter() - start
    counts = Counter(status.values())
    total = len(status)
    not_killed = sorted(k for k, s in status.items() if s in ("survived", "no tests"))
    return {
        "module": module,
        "tests": tests,
        "total": total,
        "generated": total if generated is None else max(generated, total),
        **{s.replace(" ", "_"): counts.get(s, 0) for s in STATUSES},
        "score": counts.get("killed", 0) / total if total else float("nan"),
        "seconds": round(seconds, 1),
        "rerun_of": None if previous is None else str(args.rerun),
        "survivors": {k: status[k] for k in not_killed},
        "status": status,
        "diffs": _diffs(dest, module, not_killed) if args.survivors and not_killed else {},
    }


def main(argv=None) -> int:
    parser = argument_parser(__doc__)
    parser.add_argument(
        "--modules",
        default=",".join(MODULES),
        help=f"comma-separated, of {', '.join(MODULES)} (default: all)",
    )
    parser.add_argument(
        "--rev", default=None, help="test the tree of this git revision instead of the working tree"
    )
    parser.add_argument(
        "--workdir",
        type=Path,
        default=None,
        help="where the copies go (default: a temporary folder, removed)",
    )
    parser.add_argument(
        "--sample", type=int, default=0, help="run this many mutants a module, drawn at random"
    )
    parser.add_argument("--seed", type=int, default=0, help="of --sample's draw")
    parser.add_argument("--max-children", type=int, default=2, help="mutants run at once")
    parser.add_argument("--timeout-multiplier", type=float, default=5.0)
    parser.add_argument("--timeout-constant", type=float, default=5.0)
    parser.add_argument(
        "--wall-limit", type=int, default=600, help="seconds of wall-clock time a mutant may take"
    )
    parser.add_argument(
        "--survivors",
        type=Path,
        default=None,
        help="write the diff of every surviving mutant to this file",
    )
    parser.add_argument(
        "--save", type=Path, default=None, help="write every mutant's status to this JSON file"
    )
    parser.add_argument(
        "--rerun",
        type=Path,
        default=None,
        help="a --save file: run only the mutants it does not count as killed",
    )
    parser.add_argument("--quiet", action="store_true", help="no mutmut progress output")
    args = parser.parse_args(argv)
    names = [m.strip() for m in args.modules.split(",") if m.strip()]
    bad = [m for m in names if m not in MODULES]
    if bad or not names:
        parser.error(f"--modules: unknown {bad or names}; expected some of {', '.join(MODULES)}")
    try:
        import mutmut  # noqa: F401
    except ImportError:
        sys.exit("mutation.py: mutmut is not installed; .venv/bin/pip install mutmut==3.10.0")

    previous = {}
    if args.rerun is not None:
        previous = json.loads(args.rerun.read_text())["modules"]
        missing = [n for n in names if MODULES[n][0] not in previous]
        if missing:
            sys.exit(f"mutation.py: {args.rerun} has no results for {', '.join(missing)}")

    tmp = None
    workdir = args.workdir
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="sv-mutation-")
        workdir = Path(tmp.name)
    workdir = workdir.resolve()
    try:
        results = [
            run_module(name, workdir, args, previous.get(MODULES[name][0]) if previous else None)
            for name in names
        ]
    finally:
        if tmp is not None:
            tmp.cleanup()

    print()
    head = (
        f"{'module':34s} {'total':>6s} {'killed':>6s} {'surv.':>6s} {'no tests':>8s} "
        f"{'timeout':>7s} {'skipped':>7s} {'score':>6s} {'time':>7s}"
    )
    print(head)
    print("-" * len(head))
    for r in results:
        print(
            f"{r['module']:34s} {r['total']:6d} {r['killed']:6d} {r['survived']:6d} "
            f"{r['no_tests']:8d} {r['timeout']:7d} {r['skipped']:7d} {r['score']:6.1%} "
            f"{r['seconds']:6.0f}s"
        )
    for r in results:
        if r["generated"] != r["total"]:
            print(f"{r['module']}: a random sample of {r['total']} of its {r['generated']} mutants")
    for r in results:
        if r["survivors"]:
            print(f"\n{r['module']}: {len(r['survivors'])} not killed")
            for k, s in r["survivors"].items():
                print(f"  {k.rpartition('.')[2]}  ({s})")
    if args.survivors:
        with open(args.survivors, "w") as f:
            for r in results:
                for k, diff in r["diffs"].items():
                    f.write(f"# {k}: {r['survivors'][k]}\n{diff}\n\n")
    if args.save:
        saved = {"rev": args.rev, "modules": {r["module"]: r["status"] for r in results}}
        args.save.write_text(json.dumps(saved, indent=1) + "\n")
    modules = {
        r["module"]: {k: v for k, v in r.items() if k not in ("module", "diffs", "status")}
        for r in results
    }
    print_json(args, {"rev": args.rev, "modules": modules})
    return 0


if __name__ == "__main__":
    sys.exit(main())
