#!/usr/bin/env bash
# Issue 11, v7: System 2 on System 1's architecture, larger in what it predicts.
#   - Stage I: the v4 demonstrations (200 per task under the DART disturbance, clean
#     labels) and their dataset, and a 50-per-task dataset for the paper's demo count.
#   - System 2: models/s1_v4's network (64 px views, FiLM keypoint CNN of 32 channels and
#     32 keypoints per view, MLP head) with its chunk extended from 4 to 10 predicted
#     actions (5 executed, 1 redundant, 4 training targets only; the new actions start as
#     copies of the last one), fine-tuned on the demonstrations.
#   - Stage II: System 2's rollouts under the disturbance on training seeds, the
#     successful ones, and System 1 distilled from them: a smaller network (48 px, 16
#     channels), executing its 4-action chunks.
# Resumable like stage1.sh: each step leaves DATA/.done_<step>; trainings resume from
# their last epoch.
#   experiments/pipeline/competent.sh [DATA_DIR]    (default: data)
# Wall times measured on 2 cores (2026-12-19, data/competent_wall_times.txt):
# demonstrations 9.5 min, dataset 2.5 min, System 2 19 min (2 epochs at 192 samples/s),
# each evaluation 3-6 min, rollouts ~20 min per 2000 episodes, System 1 5 + 10 min,
# the 50-demo System 2 29 min (beside other work).
# Results: System 2 90.8 % (models/s2), System 1 74.0 % then 83.8 % (models/s1), the
# 50-demo System 2 84.0 % (models/s2_50); docs/results.md.
# (v6, System 2 as a transformer on the keypoint CNN's tokens, reached 51.4 %:
# docs/results.md.)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data}
mkdir -p "$D"
PIPELINE=competent
source experiments/pipeline/step.sh
# Trainings take paths relative to the repository (they go into provenance.json); the
# evaluations absolute ones (the launcher resolves a model path from its own folder).
S2="$(realpath -m "$D/models/s2_v7")"
S1="$(realpath -m "$D/models/s1_v7")"

step demos_v4 ./ems collect experiments/collect/stage1_dart.yaml --per-task 200 --out "$D/stage1_v4" --parallel 2
step dataset_v4 ./ems dataset build "$D"/stage1_v4/round* --out "$D/stage1_v4.h5"
step dataset_v4_50 ./ems dataset build "$D"/stage1_v4/round* --per-task 50 --out "$D/stage1_v4_50.h5"

COMMON=(--film --augment sample --normalise-loss --lr-schedule warmup-cosine --aux-weight 0.3 --threads 2)
step s2_v7 ./ems train s1 --data "$D/stage1_v4.h5" --out "$D/models/s2_v7" --init models/s1_v4 --epochs 2 --image-size 64 \
  --predicted 10 --warmup-steps 200 --lr 3e-4 "${COMMON[@]}" --resume
step eval_s2_v7 experiments/pipeline/evaluate.sh experiments/s2_only.yaml "$D/eval50_s2_v7" 50 2 -- \
  --set slow_policy.model="$S2"

step rollouts_v7 ./ems collect experiments/collect/stage2_s2_rollouts.yaml --per-task 200 --max-rounds 2 --parallel 2 \
  --set slow_policy.model="$S2" --out "$D/stage2_v7"
step dataset_v7 ./ems dataset build "$D"/stage2_v7/round* --keep success --out "$D/stage2_v7.h5"
step s1_v7 ./ems train s1 --data "$D/stage2_v7.h5" --out "$D/models/s1_v7" --epochs 3 --image-size 48 --channels 16 --predicted 4 \
  --warmup-steps 300 "${COMMON[@]}" --resume
step eval_s1_v7 experiments/pipeline/evaluate.sh experiments/s1_only.yaml "$D/eval50_s1_v7" 50 2 -- \
  --set fast_policy.model="$S1" --set fast_policy.executable=4
# Measured: s1_v7 solved 74.0 % (never grasped 71), under the 80 % asked for, with its
# losses still falling; 5 more epochs from it at half the rate.
S1B="$(realpath -m "$D/models/s1_v7b")"
step s1_v7b ./ems train s1 --data "$D/stage2_v7.h5" --out "$D/models/s1_v7b" --init "$D/models/s1_v7" --epochs 5 --image-size 48 --channels 16 \
  --predicted 4 --warmup-steps 200 --lr 5e-4 "${COMMON[@]}" --resume
step eval_s1_v7b experiments/pipeline/evaluate.sh experiments/s1_only.yaml "$D/eval50_s1_v7b" 50 2 -- \
  --set fast_policy.model="$S1B" --set fast_policy.executable=4
# Measured: s1_v7b solved 83.8 %, bundled as models/s1.
# The paper's 50 demonstrations per task: System 2's network and chunk from scratch on
# the 50-per-task dataset (no --init: models/s1_v4 has seen all 200).
S2_50="$(realpath -m "$D/models/s2_v7_50")"
step s2_v7_50 ./ems train s1 --data "$D/stage1_v4_50.h5" --out "$D/models/s2_v7_50" --epochs 10 --image-size 64 --predicted 10 \
  --warmup-steps 300 "${COMMON[@]}" --resume
step eval_s2_v7_50 experiments/pipeline/evaluate.sh experiments/s2_only.yaml "$D/eval50_s2_v7_50" 50 2 -- \
  --set slow_policy.model="$S2_50"
