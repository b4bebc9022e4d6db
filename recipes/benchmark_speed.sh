#!/usr/bin/env bash
# Speed rows of the benchmark (reports/benchmark/speed_<device>.json and .md): parameters, planning-head
# and end-to-end latency at batch 1, throughput at batch 64, for every method as a ratio to MeanFuser
# measured in the same process. Networks are built from the cells' configs (random weights): no trained
# run is needed. About 2 minutes on 2 CPU cores; on a GPU: DEVICE=cuda bash recipes/benchmark_speed.sh,
# then python -m meanfuser_policy.benchmark.report adds the GPU table.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1
DEVICE=${DEVICE:-cpu}
THREADS=${THREADS:-2}
.venv/bin/python -m meanfuser_policy.benchmark.speed --device "$DEVICE" --threads "$THREADS"
.venv/bin/python -m meanfuser_policy.benchmark.report
