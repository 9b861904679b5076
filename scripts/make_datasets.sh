#!/usr/bin/env bash
# The datasets behind the pretrained checkpoints in models/ (Δ = 0.025 m, N = 100).
#
#   scripts/make_datasets.sh [ROBOT...]     (default: lshape panda iiwa14)
#
# For each robot: 100 000 training motions (30 % short), 10 000 held-out uniform motions,
# 5 000 held-out short motions, each with its own seed, under data/ROBOT/. Rerunning the
# script resumes whatever an interrupted run left unfinished.
set -euo pipefail
cd "$(dirname "$0")/.."
sv="${SV_PLANNING_VENV:-.venv}/bin/sv-planning"
for robot in "${@:-lshape panda iiwa14}"; do
    for r in $robot; do
        "$sv" label --robot "$r" --pairs 100000 --seed 1 --local-fraction 0.3 --out "data/$r/train"
        "$sv" label --robot "$r" --pairs 10000 --seed 2 --out "data/$r/test-uniform"
        "$sv" label --robot "$r" --pairs 5000 --seed 3 --local-fraction 1.0 --out "data/$r/test-short"
    done
done
