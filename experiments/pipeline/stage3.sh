#!/usr/bin/env bash
# Stage III end to end: behaviour data on training seeds, offline IQL, online DQN, and
# the evaluation runs of the results table (docs/results.md). Resumable: each step
# leaves DATA/.done_<step> and is skipped when that exists; the online DQN run resumes
# from its checkpoint. Long: about 3 hours on 2 cores.
#   experiments/pipeline/stage3.sh [DATA_DIR]      (default: data)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data}
mkdir -p "$D"
COST=${SLOW_CALL_COST:-0.01}      # reward cost per slow call (learning/rl/reward.h)
DQN_EPISODES=${DQN_EPISODES:-500}
TRIALS=${TRIALS:-50}

step() {
  local name=$1
  shift
  if [[ -e "$D/.done_$name" ]]; then echo "stage3: $name done before"; return; fi
  echo "stage3: $name: $*"
  local start=$SECONDS
  "$@"
  echo "$name $((SECONDS - start)) s" >> "$D/stage3_wall_times.txt"
  touch "$D/.done_$name"
}

# 1. Behaviour data, training seeds: random switching (both systems tried in every
#    phase) and the fixed every-4 schedule, every episode kept.
step behaviour_random ./ems collect experiments/collect/stage3_random_switching.yaml --per-task 20 --keep all \
  --max-rounds 1 --parallel 2 --seed-base 20000 --out "$D/stage3_random"
step behaviour_fixed ./ems collect experiments/fixed_switching.yaml --per-task 10 --keep all --max-rounds 1 \
  --parallel 2 --seed-base 21000 --out "$D/stage3_fixed"
step transitions ./ems dataset transitions "$D"/stage3_random/round0_set* "$D"/stage3_fixed/round0_set* \
  --slow-call-cost "$COST" --out "$D/stage3.h5"

# 2. Offline IQL from the logs.
step iql ./ems train switcher --algo iql --data "$D/stage3.h5" --out "$D/switcher_iql"

# 3. Online enhanced DQN: process sets whose switcher learns as it acts (seeds from 30000).
echo "{\"reward\": {\"slow_call_cost\": $COST}}" > "$D/dqn_config.json"
dqn_args=(--algo dqn experiments/ems.yaml --episodes "$DQN_EPISODES" --out "$D/switcher_dqn" --seed-base 30000)
if [[ -e "$D/switcher_dqn/checkpoint/trainer.json" ]]; then dqn_args+=(--resume); else dqn_args+=(--config "$D/dqn_config.json"); fi
step dqn ./ems train switcher "${dqn_args[@]}"

# 4. The results table, held-out seeds (100000+), lockstep; logs without camera frames
#    (10 GB per 500 episodes with them; ems analyze needs none).
evaluate() {
  local name=$1
  shift
  step "eval_$name" ./ems launch "$@" --set trials="$TRIALS" --set log.cameras=false --out "$D/eval_$name"
}
evaluate fixed experiments/fixed_switching.yaml
evaluate ems_dqn experiments/ems.yaml --set switcher.kind=dqn --set switcher.model="$(realpath "$D/switcher_dqn")"
evaluate ems_iql experiments/ems.yaml --set switcher.kind=iql --set switcher.model="$(realpath "$D/switcher_iql")"
evaluate ems_dqn_nofusion experiments/ems.yaml --set fusion=false --set switcher.kind=dqn \
  --set switcher.model="$(realpath "$D/switcher_dqn")"
./ems analyze "$D"/eval_* --out "$D/stage3_report"
