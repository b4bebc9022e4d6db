#!/usr/bin/env bash
# Closed-loop reference rows (issue 3): reference planner, demonstrator and constant velocity on the
# held-out test seeds, 100 episodes per scenario, results under reports/eval/<policy>/ (resumable:
# finished episodes are skipped). The reference and demonstrator rows cost about 20 s per highway
# episode with 2 workers on 2 CPU cores: most of it is the privileged reference planner that EP needs.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
EPISODES=${EPISODES:-100}
WORKERS=${WORKERS:-2}
for policy in reference constant_velocity demonstrator; do
  .venv/bin/python -m meanfuser_policy.eval.run --policy "$policy" --scenarios highway merge \
    --episodes "$EPISODES" --workers "$WORKERS" --out "reports/eval/$policy"
done
.venv/bin/python -m meanfuser_policy.eval.compare --root reports/eval
