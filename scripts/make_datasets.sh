#!/usr/bin/env bash
# The datasets behind the pretrained checkpoints in models/ (Δ = 0.025 m, N = 100).
#
#   scripts/make_datasets.sh [ROBOT...]     (default: lshape panda iiwa14)
#
# For each robot under data/ROBOT/, each with its own seed:
#   train           100 000 motions, 30 % short
#   test-uniform     10 000 held-out uniform motions
#   test-short        5 000 held-out short motions
#   recall-uniform   50 queries x 200 uniform candidates (neighbour recall@10)
#   recall-short     50 queries x 200 nearby candidates
#   recall-uniform-large   more uniform groups: 500 queries (L-shape), 250 (arms)
#   recall-short-large     500 queries x 200 nearby candidates (L-shape)
# and for the L-shape also train-1m, 1 000 000 motions (30 % short).
# Rerunning the script resumes whatever an interrupted run left unfinished.
set -euo pipefail
cd "$(dirname "$0")/.."
sv="${SV_PLANNING_VENV:-.venv}/bin/sv-planning"
robots=("$@")
[ ${#robots[@]} -gt 0 ] || robots=(lshape panda iiwa14)
for r in "${robots[@]}"; do
    "$sv" label --robot "$r" --pairs 100000 --seed 1 --local-fraction 0.3 --out "data/$r/train"
    "$sv" label --robot "$r" --pairs 10000 --seed 2 --out "data/$r/test-uniform"
    "$sv" label --robot "$r" --pairs 5000 --seed 3 --local-fraction 1.0 --out "data/$r/test-short"
    "$sv" label --robot "$r" --pairs 10000 --group-size 200 --seed 4 --shard-size 1000 \
        --out "data/$r/recall-uniform"
    "$sv" label --robot "$r" --pairs 10000 --group-size 200 --seed 5 --local-fraction 1.0 \
        --shard-size 1000 --out "data/$r/recall-short"
    if [ "$r" = lshape ]; then large=100000; else large=50000; fi
    "$sv" label --robot "$r" --pairs "$large" --group-size 200 --seed 14 --shard-size 5000 \
        --out "data/$r/recall-uniform-large"
    if [ "$r" = lshape ]; then
        "$sv" label --robot lshape --pairs 100000 --group-size 200 --seed 15 \
            --local-fraction 1.0 --shard-size 5000 --out data/lshape/recall-short-large
        "$sv" label --robot lshape --pairs 1000000 --seed 11 --local-fraction 0.3 \
            --shard-size 5000 --out data/lshape/train-1m
    fi
done
