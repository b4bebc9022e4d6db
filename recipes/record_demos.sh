#!/usr/bin/env bash
# Record the demonstration datasets: train and validation splits of highway + merge (datasets/README.md).
# The defaults are the benchmark's data (reports/benchmark.md, reports/meanfuser.md): 100 + 100 train
# episodes (7,452 frames) and 10 + 10 validation episodes (745 frames). Timed on 2 CPU cores with
# 2 workers and nothing else running: 10.3 minutes for train, 0.7 for val. A rerun appends only what is
# missing (--resume).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1
TRAIN_EPISODES=${TRAIN_EPISODES:-100}  # per scenario
VAL_EPISODES=${VAL_EPISODES:-10}       # per scenario
WORKERS=${WORKERS:-2}
for split in train val; do
  n=$TRAIN_EPISODES; [ "$split" = val ] && n=$VAL_EPISODES
  root=data/demos_$split
  flag=""; [ -d "$root" ] && flag="--resume"
  .venv/bin/python -m meanfuser_policy.data.record --root "$root" --split "$split" --episodes "$n" \
    --scenarios highway merge --workers "$WORKERS" $flag
done
