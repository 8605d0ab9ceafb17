#!/usr/bin/env bash
# Stage I end to end (issue 11): expert demonstrations under the DART disturbance with
# clean labels (100 per task on training seeds), the dataset, a 50-per-task dataset for
# the paper's demo count, System 2 (96 px views, FiLM stem, 10 predicted / 5 executed /
# 1 redundant, per-sample shifts, per-entry normalised loss, warm-up + cosine) and its
# held-out evaluation with failure classes. Resumable like stage2.sh: each step leaves
# DATA/.done_<step>; the training resumes from its last epoch when interrupted.
#   experiments/pipeline/stage1.sh [DATA_DIR]    (default: data)
# Wall times on 2 cores: collection ~7 min, dataset ~1 min, S2 ~1.5 h (12 epochs at ~130
# samples/s with nothing else running), evaluation ~15 min.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data}
EPOCHS=${S2_EPOCHS:-12}
mkdir -p "$D"
PIPELINE=stage1
source experiments/pipeline/step.sh

step demos ./ems collect experiments/collect/stage1_dart.yaml --per-task 100 --out "$D/stage1_v2" --parallel 2
step dataset ./ems dataset build "$D"/stage1_v2/round* --out "$D/stage1_v2.h5"
step dataset50 ./ems dataset build "$D"/stage1_v2/round* --per-task 50 --out "$D/stage1_v2_50.h5"
S2_FLAGS=(--image-size 96 --patch 16 --predicted 10 --film --augment sample --normalise-loss
          --lr-schedule warmup-cosine --warmup-steps 500 --lr 3e-4 --threads 2)
# --resume on a fresh folder starts from scratch; after an interruption it continues.
step s2 ./ems train s2 --data "$D/stage1_v2.h5" --out "$D/models/s2_v2" --epochs "$EPOCHS" "${S2_FLAGS[@]}" --resume
step eval_s2 ./ems launch experiments/s2_only.yaml --set trials=50 --set slow_policy.model="$(realpath -m "$D/models/s2_v2")" \
  --set log.cameras=false --out "$D/eval50_s2_v2"
step analyze_s2 ./ems analyze "$D/eval50_s2_v2" --out "$D/eval50_s2_v2/report"
# The paper's 50 demonstrations per task, same recipe.
step s2_50 ./ems train s2 --data "$D/stage1_v2_50.h5" --out "$D/models/s2_v2_50" --epochs "$EPOCHS" "${S2_FLAGS[@]}" --resume
step eval_s2_50 ./ems launch experiments/s2_only.yaml --set trials=50 \
  --set slow_policy.model="$(realpath -m "$D/models/s2_v2_50")" --set log.cameras=false --out "$D/eval50_s2_v2_50"

# DAgger round 1: rollouts of s2_v2 on training seeds 50000+ under the same disturbance,
# every episode kept, the expert's action for every logged tick of them and of the
# demonstrations, and s2_v2 fine-tuned on the union (2 epochs, ~1 h).
step dagger1_rollouts ./ems collect experiments/collect/dagger_s2.yaml --per-task 50 --keep all --seed-base 50000 \
  --set slow_policy.model="$(realpath -m "$D/models/s2_v2")" --out "$D/dagger_s2_r1" --parallel 2
step dagger1_relabel ./ems dataset relabel "$D"/stage1_v2/round* "$D"/dagger_s2_r1/round* --teacher expert --keep all \
  --out "$D/dagger_s2_r1.h5"
step s2_dagger1 ./ems train s2 --data "$D/dagger_s2_r1.h5" --out "$D/models/s2_dagger1" --init "$D/models/s2_v2" \
  --epochs 2 --image-size 96 --patch 16 --predicted 10 --film --augment sample --normalise-loss \
  --lr-schedule warmup-cosine --warmup-steps 200 --lr 1.5e-4 --threads 2 --resume
step eval_s2_dagger1 experiments/pipeline/evaluate.sh experiments/s2_only.yaml "$D/eval50_s2_dagger1" 50 2 -- \
  --set slow_policy.model="$(realpath -m "$D/models/s2_dagger1")"

# Issue 11, v3: 200 demonstrations per task (seeds 0-~220, ~5 min), the dataset with the
# privileged goal positions (obs/goal_*_pos, from SIM_STATE), and the bundled
# models/s2_v2 fine-tuned on it with the auxiliary goal-position head (4 epochs, ~1 h at
# ~126 samples/s), then its 500-episode evaluation. (Recorded before the expert's yaw change
# of v4 below; with today's expert these steps give v4's demonstrations.)
step demos_v3 ./ems collect experiments/collect/stage1_dart.yaml --per-task 200 --out "$D/stage1_v3" --parallel 2
step dataset_v3 ./ems dataset build "$D"/stage1_v3/round* --out "$D/stage1_v3.h5"
step s2_v3aux ./ems train s2 --data "$D/stage1_v3.h5" --out "$D/models/s2_v3aux" --init models/s2_v2 --epochs 4 \
  --image-size 96 --patch 16 --predicted 10 --film --augment sample --normalise-loss --lr-schedule warmup-cosine \
  --warmup-steps 300 --lr 2e-4 --aux-weight 0.3 --threads 2 --resume
step eval_s2_v3aux experiments/pipeline/evaluate.sh experiments/s2_only.yaml "$D/eval50_s2_v3aux" 50 2 -- \
  --set slow_policy.model="$(realpath -m "$D/models/s2_v3aux")"

# Issue 11, v4: the expert turns to a cube's yaw only over it and closes only aligned
# (sim/expert.cc); 200 demonstrations per task again (~10 min), the dataset, and
# s2_v3aux fine-tuned on them for 2 epochs (~32 min at ~120 samples/s), evaluated.
step demos_v4 ./ems collect experiments/collect/stage1_dart.yaml --per-task 200 --out "$D/stage1_v4" --parallel 2
step dataset_v4 ./ems dataset build "$D"/stage1_v4/round* --out "$D/stage1_v4.h5"
step s2_v4aux ./ems train s2 --data "$D/stage1_v4.h5" --out "$D/models/s2_v4aux" --init "$D/models/s2_v3aux" --epochs 2 \
  --image-size 96 --patch 16 --predicted 10 --film --augment sample --normalise-loss --lr-schedule warmup-cosine \
  --warmup-steps 200 --lr 1.5e-4 --aux-weight 0.3 --threads 2 --resume
step eval_s2_v4aux experiments/pipeline/evaluate.sh experiments/s2_only.yaml "$D/eval50_s2_v4aux" 50 2 -- \
  --set slow_policy.model="$(realpath -m "$D/models/s2_v4aux")"
