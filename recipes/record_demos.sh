#!/usr/bin/env bash
# Record the demonstration datasets: train and validation splits of highway + merge (datasets/README.md).
# Sized for 2 CPU cores: at the measured 25 frames/s with 2 workers, the 400 train episodes (about
# 15,000 frames: 53 per 30 s highway episode, about 21 per merge episode) should take about 10 minutes
# (an estimate, not yet timed). A rerun appends only what is missing (--resume).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1
TRAIN_EPISODES=${TRAIN_EPISODES:-200}  # per scenario
VAL_EPISODES=${VAL_EPISODES:-20}       # per scenario
WORKERS=${WORKERS:-2}
for split in train val; do
  n=$TRAIN_EPISODES; [ "$split" = val ] && n=$VAL_EPISODES
  root=data/demos_$split
  flag=""; [ -d "$root" ] && flag="--resume"
  .venv/bin/python -m meanfuser_policy.data.record --root "$root" --split "$split" --episodes "$n" \
    --scenarios highway merge --workers "$WORKERS" $flag
done
