#!/usr/bin/env bash
# The benchmark of issue 5 (reports/benchmark.md): every cell of meanfuser_policy/benchmark/cells.py
# trained with lerobot-train on the same data and budget, chosen on validation seeds, evaluated on 100
# test episodes per scenario, then the speed rows and the report. Resumable at every level: a rerun
# skips finished cells, resumes a cut-off training from its last checkpoint and an evaluation from its
# last finished episode. On 2 CPU cores: about 100 minutes per trained cell (M0, measured: 47 training,
# 8 selection, 44 test evaluation), 40 per evaluation-only one, 3.5 hours or more for LeRobot's diffusion
# policy: some 30 hours in all; run nothing else meanwhile.
#   CELLS="transfuser diffusiondrive" bash recipes/benchmark.sh   # some cells only
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1
# The datasets every learned method trains and is selected on (100 + 100 train, 10 + 10 validation episodes).
TRAIN_EPISODES=100 VAL_EPISODES=10 bash recipes/record_demos.sh
# The reference rows of the main table (same test seeds; finished episodes are skipped).
bash recipes/eval_reference.sh
.venv/bin/python -m meanfuser_policy.benchmark.runner ${CELLS:+--cells $CELLS}
