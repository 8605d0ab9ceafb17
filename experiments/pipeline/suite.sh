#!/usr/bin/env bash
# Table I's learned rows for another suite (object, goal, long), with the recipe that
# made the spatial defaults competent (competent.sh), started from those defaults:
#   - Stage I: 200 expert demonstrations per task under the DART disturbance;
#   - System 2: models/s2 fine-tuned on them (2 epochs, then 4 more; the vocabulary
#     grows by the suite's words, LoadMatching remaps the word embedding);
#   - Stage II: System 2's disturbed rollouts on training seeds, the successful ones,
#     and System 1 = models/s1 fine-tuned on them (distillation; 3 epochs, then 5 more);
#   - the held-out evaluations (50 trials per task, seeds 100000-): S1-only, S2-only,
#     fixed every-4 and EMS-DQN with the bundled switcher (its state has no task);
#   - Stage III on the suite: the online DQN trained with the suite's two systems as the
#     bundled one was, and its held-out evaluation.
# Resumable like competent.sh: each step leaves DATA/.done_<step>.
# single_arm (Table II's simple and hard bottle into basket) runs on the RM75: every
# step gets robot=rm75, the Panda models are fine-tuned on the RM75's demonstrations
# (their proprio, end-effector pose and fingers, and actions are the robot's tool
# frame, not its joints), and the bundled switcher (its state normalised for the Panda's
# joints) is left out: only the suite's own switcher runs.
#   experiments/pipeline/suite.sh SUITE [DATA_DIR]     (default DATA_DIR: data/SUITE)
#   DEMOS_PER_TASK=200 ROLLOUTS_PER_TASK=100 DQN_EPISODES=1500 THREADS=2
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
[[ $# -ge 1 ]] || { sed -n 2,15p "$0" >&2; exit 2; }
SUITE=$1
D=${2:-data/$SUITE}
mkdir -p "$D"
PIPELINE=suite_$SUITE
source experiments/pipeline/step.sh
S2="$(realpath -m "$D/models/s2")"
S1="$(realpath -m "$D/models/s1")"
ON_SUITE=(--set suite="$SUITE")
ROBOT=panda
if [[ $SUITE == single_arm ]]; then ROBOT=rm75; fi
[[ $SUITE != dual_arm ]] || { echo "suite.sh: dual_arm has its own pipeline (dual_arm.sh)" >&2; exit 2; }
ON_SUITE+=(--set robot=$ROBOT)
COMMON=(--film --augment sample --normalise-loss --lr-schedule warmup-cosine --aux-weight 0.3 --threads "${THREADS:-2}")

step demos ./ems collect experiments/collect/stage1_dart.yaml "${ON_SUITE[@]}" --per-task "${DEMOS_PER_TASK:-200}" --out "$D/stage1" --parallel 2
step dataset ./ems dataset build "$D"/stage1/round* --out "$D/stage1.h5"
# The dataset holds the frames: a stage's camera logs (about 5 GB per 1000 episodes) go
# once it is built, unless KEEP_CAMERA_LOGS=1 (`ems video --rerender` renders an episode
# again from its log.lcm).
step drop_stage1_cameras drop_camera_logs "$D/stage1"
step s2 ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s2" --init models/s2 --epochs 2 --image-size 64 \
  --predicted 10 --warmup-steps 200 --lr 3e-4 "${COMMON[@]}" --resume
step eval_s2 experiments/pipeline/evaluate.sh experiments/s2_only.yaml "$D/eval50_s2" 50 2 -- "${ON_SUITE[@]}" \
  --set slow_policy.model="$S2"
# Measured on object: 50.0 %, failing on the grasp (never grasped 134) and on the object
# (wrong object 86: mustard 0/50): the suite's new words start as the unknown word and
# two epochs did not teach them. Four more epochs from it, a fresh warm-up and cosine.
S2="$(realpath -m "$D/models/s2b")"
step s2b ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s2b" --init "$D/models/s2" --epochs 4 --image-size 64 \
  --predicted 10 --warmup-steps 200 --lr 3e-4 "${COMMON[@]}" --resume
step eval_s2b experiments/pipeline/evaluate.sh experiments/s2_only.yaml "$D/eval50_s2b" 50 2 -- "${ON_SUITE[@]}" \
  --set slow_policy.model="$S2"

step rollouts ./ems collect experiments/collect/stage2_s2_rollouts.yaml "${ON_SUITE[@]}" --per-task "${ROLLOUTS_PER_TASK:-100}" --max-rounds 2 \
  --parallel 2 --set slow_policy.model="$S2" --out "$D/stage2"
step dataset_s1 ./ems dataset build "$D"/stage2/round* --keep success --out "$D/stage2.h5"
step drop_stage2_cameras drop_camera_logs "$D/stage2"
step s1 ./ems train s1 --data "$D/stage2.h5" --out "$D/models/s1" --init models/s1 --epochs 3 --image-size 48 \
  --channels 16 --predicted 4 --warmup-steps 200 --lr 5e-4 "${COMMON[@]}" --resume
step eval_s1 experiments/pipeline/evaluate.sh experiments/s1_only.yaml "$D/eval50_s1" 50 2 -- "${ON_SUITE[@]}" \
  --set fast_policy.model="$S1" --set fast_policy.executable=4
# Measured on object: 37.4 % (never grasped 176), its losses still falling: 5 more
# epochs from it at a lower rate, as the spatial System 1 (competent.sh, s1_v7b).
S1="$(realpath -m "$D/models/s1b")"
step s1b ./ems train s1 --data "$D/stage2.h5" --out "$D/models/s1b" --init "$D/models/s1" --epochs 5 --image-size 48 \
  --channels 16 --predicted 4 --warmup-steps 200 --lr 3e-4 "${COMMON[@]}" --resume
step eval_s1b experiments/pipeline/evaluate.sh experiments/s1_only.yaml "$D/eval50_s1b" 50 2 -- "${ON_SUITE[@]}" \
  --set fast_policy.model="$S1" --set fast_policy.executable=4

BOTH=(--set slow_policy.model="$S2" --set fast_policy.model="$S1")
step eval_fixed experiments/pipeline/evaluate.sh experiments/fixed_switching.yaml "$D/eval50_fixed" 50 2 -- \
  "${ON_SUITE[@]}" "${BOTH[@]}"
if [[ $ROBOT == panda ]]; then
  step eval_ems experiments/pipeline/evaluate.sh experiments/ems.yaml "$D/eval50_ems" 50 2 -- "${ON_SUITE[@]}" "${BOTH[@]}"
fi

# Stage III on this suite: the online enhanced DQN as the bundled switcher was trained
# (experiments/pipeline/stage3.sh's base recipe: 1500 episodes on training seeds 30000+,
# 2 updates per transition, the slow call priced by dual ascent towards 0.13 of the
# ticks), with this suite's two systems; then its held-out evaluation.
DQN_CONFIG="$D/switcher_dqn_config.json"
echo '{"dqn": {"updates_per_transition": 2, "n_step": 1}, "reward": {"slow_call_cost": 0.01,' \
  '"target_slow_share": 0.13, "cost_step": 0.02}, "state_features": [], "snapshot_every": 250}' > "$DQN_CONFIG"
DQN_ARGS=(--algo dqn experiments/ems.yaml --episodes "${DQN_EPISODES:-1500}" --out "$D/switcher_dqn" --seed-base 30000
          --set log.cameras=false "${ON_SUITE[@]}" "${BOTH[@]}")
switcher_start DQN_ARGS "$D/switcher_dqn" "$DQN_CONFIG"
step dqn ./ems train switcher "${DQN_ARGS[@]}"
step eval_ems_dqn experiments/pipeline/evaluate.sh experiments/ems.yaml "$D/eval50_ems_dqn" 50 2 -- "${ON_SUITE[@]}" \
  "${BOTH[@]}" --set switcher.model="$(realpath -m "$D/switcher_dqn")" --set system=EMS-DQN-$SUITE
