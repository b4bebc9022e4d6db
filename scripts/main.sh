#!/usr/bin/env bash
# The README main job: set up .venv if needed, record a small demonstration dataset, picture it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1
exec .venv/bin/python -m meanfuser_policy.demo --out outputs/demo "$@"
