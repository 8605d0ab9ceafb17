#!/usr/bin/env bash
# Issue 13, item 6: the online DQN switcher trained with the slow system's modelled
# latency in the loop (experiments/latency/ems.yaml: System 2 as PI0, normal(100, 10) ms,
# the arm holding), its reward charging what a slow call really costs, the idle ticks it
# causes (reward.idle_tick_cost per WAIT tick), instead of a constant or a target share.
# 0.006 per idle tick prices a call of about 2.5 idle ticks near the 0.0148 dual ascent
# found for the 0.13 share (docs/results.md). Then its held-out evaluation under the same
# latency. Resumable per step ($D/.done_*); the training resumes from its checkpoint.
# TICK_COST > 0 prices time itself instead: every tick of the episode, idle or not
# (reward.tick_cost), so the switcher is trained for completion time at the success it
# keeps; NAME keeps the variants apart in one DATA_DIR. With BIASES (a comma-separated
# list of switcher.slow_bias values) the held-out row's bias is chosen on validation seeds
# 40000+ (20 trials per task) by select_switcher.py --objective completion: the fastest
# mean completion among the biases within 2 points of S2-hold's success on those seeds.
# EXPERIMENT is the experiment trained and evaluated (another pair of systems, e.g.
# experiments/latency/ems_s1_v4.yaml).
#   experiments/pipeline/latency_switcher.sh [DATA_DIR]     (default: data)
#   IDLE_TICK_COST=0.006 TICK_COST=0 NAME=switcher_dqn_idle DQN_EPISODES=1500 TRIALS=50 BIASES=
#   EXPERIMENT=experiments/latency/ems.yaml STATE_FEATURES=
# The time-priced switcher of docs/results.md ("A switcher priced on time"):
#   IDLE_TICK_COST=0 TICK_COST=0.002 NAME=switcher_dqn_time2 BIASES=0,-0.01,-0.02,-0.03,-0.04,-0.06 \
#     experiments/pipeline/latency_switcher.sh data/time
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data}
mkdir -p "$D"
IDLE_TICK_COST=${IDLE_TICK_COST:-0.006} TICK_COST=${TICK_COST:-0} NAME=${NAME:-switcher_dqn_idle}
DQN_EPISODES=${DQN_EPISODES:-1500} TRIALS=${TRIALS:-50} EXPERIMENT=${EXPERIMENT:-experiments/latency/ems.yaml}
PIPELINE=latency_switcher
source experiments/pipeline/step.sh
name=$NAME
suffix=${name#switcher_dqn_}
# STATE_FEATURES: switcher-state groups after the base 28 (e.g. task,held), comma-separated.
features=""
[[ -z ${STATE_FEATURES:-} ]] || features=", \"state_features\": [\"${STATE_FEATURES//,/\", \"}\"]"
echo "{\"dqn\": {\"updates_per_transition\": 2}, \"reward\": {\"slow_call_cost\": 0, \"idle_tick_cost\": $IDLE_TICK_COST," \
  "\"tick_cost\": $TICK_COST}," \
  "\"snapshot_every\": 250$features}" > "$D/${name}_config.json"
args=(--algo dqn "$EXPERIMENT" --episodes "$DQN_EPISODES" --out "$D/$name" --seed-base 30000
      --set log.cameras=false)
switcher_start args "$D/$name" "$D/${name}_config.json"
step "dqn_$suffix" ./ems train switcher "${args[@]}"
step "latency_ems_$suffix" experiments/pipeline/evaluate.sh "$EXPERIMENT" "$D/latency_ems_$suffix" "$TRIALS" 2 -- \
  --set switcher.model="$(realpath "$D/$name")" --set system="EMS-DQN-$suffix-cost-latency"
[[ -n ${BIASES:-} ]] || exit 0
step validation_s2_hold env SEED_BASE=40000 experiments/pipeline/evaluate.sh experiments/latency/s2_only.yaml \
  "$D/validation_s2_hold" 20 2
step "select_$suffix" experiments/pipeline/select_switcher.py "$D/$name" --experiment "$EXPERIMENT" \
  --biases "$BIASES" --final-only --objective completion --baseline "$D/validation_s2_hold"
bias=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["selected_slow_bias"])' "$D/$name/selection.json")
step "latency_ems_${suffix}_selected" experiments/pipeline/evaluate.sh "$EXPERIMENT" \
  "$D/latency_ems_${suffix}_selected" "$TRIALS" 2 -- --set switcher.model="$(realpath "$D/$name")" \
  --set switcher.slow_bias="$bias" --set system="EMS-DQN-$suffix-cost-latency-bias$bias"
