#!/usr/bin/env bash
# Closed-loop test rows of MeanFuser (issue 4): the checkpoint chosen on the validation seeds by
# recipes/train_meanfuser.sh (default outputs/train/meanfuser/best), 100 held-out test episodes per
# scenario into OUT (default reports/eval/meanfuser; resumable), the GMN component report and the speed
# benchmark into REPORT (default reports/meanfuser). SHIP=1 first copies that checkpoint into the package
# as the registry's `meanfuser` default.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1
CKPT=${CKPT:-outputs/train/meanfuser/best}
EPISODES=${EPISODES:-100}
WORKERS=${WORKERS:-2}
OUT=${OUT:-reports/eval/meanfuser}
REPORT=${REPORT:-reports/meanfuser}
SHIPPED=meanfuser_policy/checkpoints/meanfuser_default
if [ "${SHIP:-0}" = 1 ]; then
  rm -rf "$SHIPPED" && mkdir -p "$SHIPPED"
  cp -L "$CKPT"/*.json "$CKPT"/*.safetensors "$SHIPPED"/
  CKPT=$SHIPPED
fi
.venv/bin/python -m meanfuser_policy.eval.run --policy "$CKPT" --scenarios highway merge --episodes "$EPISODES" \
  --workers "$WORKERS" --out "$OUT"
.venv/bin/python -m meanfuser_policy.model.gmn_report --checkpoint "$CKPT" --dataset data/demos_val --out "$REPORT"
.venv/bin/python -m meanfuser_policy.model.benchmark --checkpoint "$CKPT" --out "$REPORT/speed.json"
