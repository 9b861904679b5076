#!/usr/bin/env bash
# The two commands of sv-planning, each self-contained on a fresh machine:
#
#   ./run.sh demo [args]   set up .venv, then label random motions of every robot and report
#   ./run.sh test [args]   set up .venv, then run the test suite (what CI runs)
#
# The virtual environment is created on first use and reused while pyproject.toml and the
# C kernel are unchanged. SV_PLANNING_VENV overrides its location.
set -euo pipefail
cd "$(dirname "$0")"
venv="${SV_PLANNING_VENV:-.venv}"

setup() {
    if [ ! -x "$venv/bin/python" ]; then
        python3 -m venv "$venv"
    fi
    local stamp="$venv/.sv-planning-installed"
    local want
    want=$(cat pyproject.toml setup.py sv_planning/*.h sv_planning/*/*.c | sha256sum | cut -d' ' -f1)
    if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ] \
        || ! "$venv/bin/python" -c "import sv_planning.sweep._voxel, sv_planning.learn._mlp, sv_planning.planning._collide" 2>/dev/null; then
        echo "run.sh: installing sv-planning into $venv ..." >&2
        "$venv/bin/python" -m pip install -q --upgrade pip
        # A CPU build of torch; an unpinned torch would pull a multi-GB CUDA build.
        "$venv/bin/python" -m pip install -q "torch==2.13.0"
        "$venv/bin/python" -m pip install -q -e ".[dev,dask]"
        echo "$want" > "$stamp"
    fi
}

cmd="${1:-}"
shift || true
case "$cmd" in
    demo)
        setup
        exec "$venv/bin/sv-planning" demo "$@"
        ;;
    test)
        setup
        "$venv/bin/ruff" check setup.py sv_planning tests benchmarks examples
        exec "$venv/bin/python" -m pytest -q "$@"
        ;;
    *)
        echo "usage: ./run.sh demo|test [args...]" >&2
        exit 2
        ;;
esac
