#!/usr/bin/env bash
# Train MeanFuser with lerobot-train on the recorded demonstrations (recipes/record_demos.sh), then pick
# the checkpoint on the validation seeds (never the test seeds). Rerunning resumes an unfinished run.
#
#   PROFILE=cpu (default): the 2-core recipe. Small widths (the shipped checkpoint is a few MB), batch 32,
#     STEPS=5000 (2000 steps still drifted off the road), a higher learning rate (5e-4 instead of the
#     public 2e-4) for the short run, and HISTORY=2 BEV frames (the current one and 0.5 s before: other
#     cars' speeds become visible; highway collisions 12 % -> 5 %; see reports/meanfuser.md). About
#     66 minutes alone on 2 cores (0.79 s per step: LeRobot's loader pays about 5 ms per observation key
#     and sample for the history); HISTORY=1 (the paper's single frame) takes about 30 minutes.
#     Run nothing else meanwhile: an evaluation beside it made a step 7x slower (thread oversubscription).
#   PROFILE=gpu: the paper-sized widths (d_model 128, FFN 1024, ARM MLP 1024) with a ResNet-34 backbone,
#     batch 256, 30,000 steps.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1
PROFILE=${PROFILE:-cpu}
DATA=${DATA:-data/demos_train}
OUT=${OUT:-outputs/train/meanfuser}  # the shipped checkpoint: outputs/train/meanfuser_hist2
SEED=${SEED:-1000}
HISTORY=${HISTORY:-2}  # BEV frames per input (bev_history_frames); 1 = the paper's single frame
case "$PROFILE" in
  cpu) STEPS=${STEPS:-5000}; BATCH=${BATCH:-32}; DEVICE=cpu
       SIZE=(--policy.encoder_ffn_dim=256 --policy.head_ffn_dim=512 --policy.arm_ffn_dim=256 --policy.arm_hidden_dim=256 --policy.optimizer_lr=5e-4) ;;
  gpu) STEPS=${STEPS:-30000}; BATCH=${BATCH:-256}; DEVICE=cuda
       SIZE=(--policy.backbone=resnet34 --policy.encoder_ffn_dim=1024 --policy.arm_ffn_dim=1024) ;;
  *) echo "PROFILE: expected cpu or gpu, got '$PROFILE'" >&2; exit 2 ;;
esac
SAVE_FREQ=$(( STEPS / 4 ))
FINAL="$OUT/checkpoints/$(printf '%06d' "$STEPS")/pretrained_model/model.safetensors"
if [ -f "$FINAL" ]; then
  echo "training done: $FINAL"
elif [ -f "$OUT/checkpoints/last/pretrained_model/train_config.json" ]; then
  .venv/bin/lerobot-train --config_path="$OUT/checkpoints/last/pretrained_model/train_config.json" --resume=true --steps="$STEPS"
else
  .venv/bin/lerobot-train --policy.type=meanfuser --dataset.repo_id=local/demos_train --dataset.root="$DATA" \
    --policy.push_to_hub=false --policy.device="$DEVICE" --steps="$STEPS" --batch_size="$BATCH" --seed="$SEED" \
    --policy.scheduler_decay_steps="$STEPS" --save_freq="$SAVE_FREQ" --log_freq=50 --num_workers=1 \
    --wandb.enable=false --output_dir="$OUT" --job_name=meanfuser --policy.bev_history_frames="$HISTORY" "${SIZE[@]}"
fi
.venv/bin/python -m meanfuser_policy.eval.select_checkpoint --run "$OUT" --episodes "${VAL_EPISODES:-10}" --last "${SELECT_LAST:-2}"
