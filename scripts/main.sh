#!/usr/bin/env bash
# The README main job: set up .venv if needed, record demonstrations, train MeanFuser with lerobot-train,
# evaluate it closed loop (flags: --quick, --pretrained; see meanfuser_policy/demo.py).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1
exec .venv/bin/python -m meanfuser_policy.demo --out outputs/demo "$@"
