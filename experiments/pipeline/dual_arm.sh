#!/usr/bin/env bash
# Table II's dual-arm row ("Stack Bowls Two" on two RM75s), learned:
#   - Stage I: 100 bimanual expert demonstrations under the DART disturbance, through
#     the process set (14-D actions, agentview and both wrists logged);
#   - System 2: the keypoint CNN on the three views (22 proprio features, 14-D
#     actions) predicting 20-action chunks, the slot executing 10 (the paper's chunk 20);
#   - System 1: ACT-style, a small transformer (width 64, 2 layers) predicting 20-action
#     chunks, one action per tick as their temporal ensemble (the paper's ACT), trained
#     on the same demonstrations (ACT is an imitation learner);
#   - held-out evaluations, 50 trials: S2-only, S1-only, fixed every-4.
# From scratch: a one-arm model has other input and output sizes. Resumable like
# competent.sh: each step leaves DATA/.done_<step>.
#   experiments/pipeline/dual_arm.sh [DATA_DIR]     (default data/dual_arm)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data/dual_arm}
mkdir -p "$D"
PIPELINE=dual_arm
source experiments/pipeline/step.sh
S2="$(realpath -m "$D/models/s2")"
S1="$(realpath -m "$D/models/s1")"
COMMON=(--film --augment sample --normalise-loss --lr-schedule warmup-cosine --aux-weight 0.3 --threads "${THREADS:-2}")

step demos ./ems collect experiments/dual_arm/collect_dart.yaml --per-task 100 --out "$D/stage1" --parallel "${COLLECT_SETS:-2}"
step dataset ./ems dataset build "$D"/stage1/round* --out "$D/stage1.h5"
step s2 ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s2" --epochs 6 --image-size 64 --predicted 20 \
  --warmup-steps 300 "${COMMON[@]}" --resume
step eval_s2 experiments/pipeline/evaluate.sh experiments/dual_arm/s2_only.yaml "$D/eval50_s2" 50 2 -- \
  --set slow_policy.model="$S2"
# Measured: 0/50 (released off target 38, dropped 8, never grasped 3); its losses still
# falling (validation L1 0.0785): 10 more epochs from it.
S2="$(realpath -m "$D/models/s2b")"
step s2b ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s2b" --init "$D/models/s2" --epochs 10 --image-size 64 \
  --predicted 20 --warmup-steps 200 --lr 3e-4 "${COMMON[@]}" --resume
step eval_s2b experiments/pipeline/evaluate.sh experiments/dual_arm/s2_only.yaml "$D/eval50_s2b" 50 2 -- \
  --set slow_policy.model="$S2"
step s1 ./ems train s2 --data "$D/stage1.h5" --out "$D/models/s1" --epochs 5 --image-size 48 --ensemble --predicted 20 \
  --width 64 --layers 2 --warmup-steps 300 "${COMMON[@]}" --resume
step eval_s1 experiments/pipeline/evaluate.sh experiments/dual_arm/s1_only.yaml "$D/eval50_s1" 50 2 -- \
  --set fast_policy.model="$S1"
step eval_fixed experiments/pipeline/evaluate.sh experiments/dual_arm/fixed_switching.yaml "$D/eval50_fixed" 50 2 -- \
  --set slow_policy.model="$S2" --set fast_policy.model="$S1"
