#!/usr/bin/env bash
# A two-arm switcher on Stack Bowls Two: the bimanual expert as System 2, the ACT-style
# learned System 1 of experiments/pipeline/dual_arm.sh (DATA_DIR/../dual_arm/models/s1),
# and online EMS-DQN on both arms' states (the launcher adds the state group arm1 and the
# RM75's joint ranges from the experiment), trained towards the slow share of ticks
# of fixed every-4 (0.25) by dual ascent; then held-out evaluations (50 trials, seeds
# 100000-) of fixed every-4 and EMS-DQN on the same two systems.
# Resumable: each step leaves DATA/.done_<step>.
#   experiments/pipeline/dual_arm_switcher.sh [DATA_DIR]     (default data/dual_arm_switcher)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data/dual_arm_switcher}
mkdir -p "$D"
PIPELINE=dual_arm_switcher
source experiments/pipeline/step.sh
S1="$(realpath -m "${S1_MODEL:-data/dual_arm/models/s1}")"
EPISODES=${EPISODES:-200}
echo '{"dqn": {"updates_per_transition": 2}, "reward": {"slow_call_cost": 0, "target_slow_share": 0.25,' \
  '"cost_step": 0.02}, "state_features": ["held"], "checkpoint_every": 10}' > "$D/switcher_dqn_config.json"
args=(--algo dqn experiments/dual_arm/ems_expert_s2.yaml --episodes "$EPISODES" --out "$D/switcher_dqn"
      --seed-base 30000 --set log.cameras=false --set fast_policy.model="$S1")
switcher_start args "$D/switcher_dqn" "$D/switcher_dqn_config.json"
step dqn ./ems train switcher "${args[@]}"
step eval_fixed experiments/pipeline/evaluate.sh experiments/dual_arm/ems_expert_s2.yaml "$D/eval50_fixed" 50 2 -- \
  --set fast_policy.model="$S1" --set switcher.kind=every-k --set switcher.every_k=4 --set 'switcher.model=""' \
  --set system=fixed-every-4
step eval_ems experiments/pipeline/evaluate.sh experiments/dual_arm/ems_expert_s2.yaml "$D/eval50_ems" 50 2 -- \
  --set fast_policy.model="$S1" --set switcher.model="$(realpath "$D/switcher_dqn")"
