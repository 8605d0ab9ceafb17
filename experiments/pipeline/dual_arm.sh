#!/usr/bin/env bash
# Table II's dual-arm row ("Stack Bowls Two" on two RM75s), learned:
#   - Stage I: bimanual expert demonstrations under the DART disturbance, through the
#     process set (14-D actions, agentview and both wrists logged);
#   - System 2: the keypoint CNN on the three views (22 proprio features, 14-D
#     actions) predicting 20-action chunks, the slot executing 10 (the paper's chunk 20);
#   - System 1: ACT-style, a small transformer (width 64, 2 layers) predicting 20-action
#     chunks, one action per tick as their temporal ensemble (the paper's ACT), trained
#     on the same demonstrations (ACT is an imitation learner);
#   - held-out evaluations, 50 trials: S2-only, S1-only (ensembled, and executing 10 of
#     its 20 actions), fixed every-4.
# From scratch: a one-arm model has other input and output sizes. Resumable like
# competent.sh: each step leaves DATA/.done_<step>.
# First pass (2026-12-24): 100 demos, System 2 6 + 10 epochs, ACT 5 epochs: every
# learned row 0/50 (System 2 set the left bowl down a few cm beside the mat). This
# recipe has 5 times the demos and trains System 2 12 epochs in one cosine schedule,
# then 8 more; Stage III (steps dqn, eval_ems) at the end.
#   experiments/pipeline/dual_arm.sh [DATA_DIR]     (default data/dual_arm)
#   DEMOS_PER_TASK=500 S2_EPOCHS=12 S2B_EPOCHS=8 S1_EPOCHS=8 DQN_EPISODES=300 THREADS=2 COLLECT_SETS=2
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data/dual_arm}
mkdir -p "$D"
PIPELINE=dual_arm
source experiments/pipeline/step.sh
S2="$(realpath -m "$D/models/s2")"
S1="$(realpath -m "$D/models/s1")"
COMMON=(--film --augment sample --normalise-loss --lr-schedule warmup-cosine --aux-weight 0.3 --threads "${THREADS:-2}")

step demos ./ems collect experiments/dual_arm/collect_dart.yaml --per-task "${DEMOS_PER_TASK:-500}" --out "$D/stage1" \
  --parallel "${COLLECT_SETS:-2}"
step dataset ./ems dataset build "$D"/stage1/round* --out "$D/stage1.h5"
step drop_stage1_cameras drop_camera_logs "$D/stage1"
step s2 ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s2" --epochs "${S2_EPOCHS:-12}" --image-size 64 \
  --predicted 20 --warmup-steps 300 "${COMMON[@]}" --resume
step eval_s2 experiments/pipeline/evaluate.sh experiments/dual_arm/s2_only.yaml "$D/eval50_s2" 50 2 -- \
  --set slow_policy.model="$S2"
# Measured (2026-12-25, 500 demos): 22/50, failing at the stack (the right bowl let go
# a few cm short), its losses still falling: 8 more epochs from it.
S2="$(realpath -m "$D/models/s2b")"
step s2b ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s2b" --init "$D/models/s2" --epochs "${S2B_EPOCHS:-8}" \
  --image-size 64 --predicted 20 --warmup-steps 200 --lr 3e-4 "${COMMON[@]}" --resume
step eval_s2b experiments/pipeline/evaluate.sh experiments/dual_arm/s2_only.yaml "$D/eval50_s2b" 50 2 -- \
  --set slow_policy.model="$S2"
step s1 ./ems train s2 --data "$D/stage1.h5" --out "$D/models/s1" --epochs "${S1_EPOCHS:-8}" --image-size 48 --ensemble \
  --predicted 20 --width 64 --layers 2 --warmup-steps 300 "${COMMON[@]}" --resume
step eval_s1 experiments/pipeline/evaluate.sh experiments/dual_arm/s1_only.yaml "$D/eval50_s1" 50 2 -- \
  --set fast_policy.model="$S1"
# The same System 1 committing to its chunk, 10 of 20 open-loop (no ensemble): on the
# single arm, re-planning every tick was far under executing the chunk (docs/results.md,
# "Temporal ensemble": models/s1_v4 16 % ensembled, 90.2 % executing 4 of 4).
step eval_s1_chunk experiments/pipeline/evaluate.sh experiments/dual_arm/s1_only.yaml "$D/eval50_s1_chunk" 50 2 -- \
  --set fast_policy.model="$S1" --set fast_policy.executable=10
step eval_fixed experiments/pipeline/evaluate.sh experiments/dual_arm/fixed_switching.yaml "$D/eval50_fixed" 50 2 -- \
  --set slow_policy.model="$S2" --set fast_policy.model="$S1"

# Stage III: online EMS-DQN with these two systems (both arms' states, the slow call
# priced towards 0.13 of the ticks; DQN_EPISODES=300), and its held-out evaluation.
DQN_CONFIG="$D/switcher_dqn_config.json"
echo '{"dqn": {"updates_per_transition": 2, "n_step": 1}, "reward": {"slow_call_cost": 0.01,' \
  '"target_slow_share": 0.13, "cost_step": 0.02}, "state_features": ["held"], "checkpoint_every": 10,' \
  '"snapshot_every": 100}' > "$DQN_CONFIG"
DQN_ARGS=(--algo dqn experiments/dual_arm/ems.yaml --episodes "${DQN_EPISODES:-300}" --out "$D/switcher_dqn"
          --seed-base 30000 --set log.cameras=false --set slow_policy.model="$S2" --set fast_policy.model="$S1")
switcher_start DQN_ARGS "$D/switcher_dqn" "$DQN_CONFIG"
step dqn ./ems train switcher "${DQN_ARGS[@]}"
step eval_ems experiments/pipeline/evaluate.sh experiments/dual_arm/ems.yaml "$D/eval50_ems" 50 2 -- \
  --set slow_policy.model="$S2" --set fast_policy.model="$S1" --set switcher.model="$(realpath -m "$D/switcher_dqn")"
