#!/usr/bin/env bash
# Issue 11, v6: System 2 on System 1's keypoint CNN (its image tokens are the CNN's
# keypoints), trained on Stage I's v4 demonstrations; its held-out evaluation; Stage II
# again from it: its rollouts under the DART disturbance on training seeds, the dataset
# of the successful ones, a small System 1 (48 px, 16 channels) distilled from them, and
# a DAgger round (System 1's own rollouts, every tick labelled by System 2). Resumable
# like stage1.sh: each step leaves DATA/.done_<step>; trainings resume from their last epoch.
#   experiments/pipeline/competent.sh [DATA_DIR]    (default: data; needs DATA_DIR/stage1_v4.h5
#                                                    from stage1.sh's demos_v4 and dataset_v4)
# Wall times on 2 cores: S2 ~65 min (3 epochs at ~80 samples/s; 110 min at 48 beside
# other work), each evaluation ~4 min, rollouts ~12 min, S1 ~20 min.
# Measured (2026-12-18, docs/results.md): s2_v6 reached 51.4 % on the 500 held-out
# episodes (never grasped 176), so the Stage II steps below were not run from it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data}
[[ -e "$D/stage1_v4.h5" ]] || { echo "competent: $D/stage1_v4.h5 (stage1.sh's dataset_v4) is missing" >&2; exit 2; }
PIPELINE=competent
source experiments/pipeline/step.sh
S2="$(realpath -m "$D/models/s2_v6cnn")"
S1="$(realpath -m "$D/models/s1_v6")"
S1_DAGGER="$(realpath -m "$D/models/s1_v6_dagger1")"

step s2_v6 ./ems train s2 --data "$D/stage1_v4.h5" --out "$S2" --encoder keypoint-cnn --channels 32 --keypoints 32 \
  --epochs 3 --image-size 64 --predicted 10 --film --augment sample --normalise-loss --lr-schedule warmup-cosine \
  --warmup-steps 300 --lr 5e-4 --aux-weight 0.3 --threads 2 --resume
step eval_s2_v6 experiments/pipeline/evaluate.sh experiments/s2_only.yaml "$D/eval50_s2_v6" 50 2 -- \
  --set slow_policy.model="$S2"

# Stage II: System 2's rollouts under the disturbance (seeds 0+), the successful ones
# up to 200 per task, and System 1 distilled from them, executing its 4-action chunks.
step rollouts_v6 ./ems collect experiments/collect/stage2_s2_rollouts.yaml --per-task 200 --max-rounds 2 --parallel 2 \
  --set slow_policy.model="$S2" --out "$D/stage2_v6"
step dataset_v6 ./ems dataset build "$D"/stage2_v6/round* --keep success --out "$D/stage2_v6.h5"
S1_FLAGS=(--image-size 48 --channels 16 --film --predicted 4 --augment sample --normalise-loss
          --lr-schedule warmup-cosine --warmup-steps 300 --aux-weight 0.3 --threads 2)
step s1_v6 ./ems train s1 --data "$D/stage2_v6.h5" --out "$S1" --epochs 3 "${S1_FLAGS[@]}" --resume
step eval_s1_v6 experiments/pipeline/evaluate.sh experiments/s1_only.yaml "$D/eval50_s1_v6" 50 2 -- \
  --set fast_policy.model="$S1" --set fast_policy.executable=4

# DAgger round 1: System 1's own rollouts on training seeds 60000+ (every episode kept),
# every logged tick labelled by System 2 on its views, and System 1 fine-tuned on
# System 2's rollouts plus these.
step dagger1_s1_rollouts ./ems collect experiments/s1_only.yaml --per-task 60 --keep all --seed-base 60000 --parallel 2 \
  --set fast_policy.model="$S1" --set fast_policy.executable=4 --out "$D/dagger_s1_r1"
step dagger1_s1_relabel ./ems dataset relabel "$D"/dagger_s1_r1/round* --teacher "$S2" --keep all \
  --out "$D/dagger_s1_r1.h5"
step s1_v6_dagger1 ./ems train s1 --data "$D/stage2_v6.h5,$D/dagger_s1_r1.h5" --out "$S1_DAGGER" --init "$S1" \
  --epochs 2 "${S1_FLAGS[@]}" --resume
step eval_s1_v6_dagger1 experiments/pipeline/evaluate.sh experiments/s1_only.yaml "$D/eval50_s1_v6_dagger1" 50 2 -- \
  --set fast_policy.model="$S1_DAGGER" --set fast_policy.executable=4
