#!/usr/bin/env bash
# Stage III end to end: behaviour data on training seeds, offline IQL, online DQN, and
# the evaluation runs of the results table (docs/results.md) and of the frontier
# (success against slow share: fixed every-k for k = 1..8, random, S1 and S2 only). Resumable: each step
# leaves DATA/.done_<step> and is skipped when that exists; the online DQN run resumes
# from its checkpoint. Long: about 3 to 4 hours on 2 cores. Every evaluation is split
# over SETS process sets side by side (experiments/pipeline/evaluate.sh: the same seeds
# as one set); an evaluation made before (e.g. S2 only by competent.sh) is reused by
# linking it as DATA/eval_NAME and touching DATA/.done_eval_NAME.
#   experiments/pipeline/stage3.sh [DATA_DIR]      (default: data)
# Lanes: LANES="online fixed offline" (the default) runs those side by side; a subset
# runs only those (e.g. LANES=offline after the others); "ablation" trains and
# evaluates the DQN switchers of the state ablation, "costs" those with Monte-Carlo
# returns at three target shares.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data}
mkdir -p "$D"
COST=${SLOW_CALL_COST:-0.01}      # reward cost per slow call (learning/rl/reward.h)
# Online DQN's slow share of ticks to hold by dual ascent on the slow call's price
# (SlowCallPrice); empty: the fixed COST. 0.13 of the ticks is rho_sw 0.15.
TARGET_SHARE=${TARGET_SLOW_SHARE-0.13}
DQN_EPISODES=${DQN_EPISODES:-1500}
DQN_UPDATES=${DQN_UPDATES:-2}      # gradient updates per new transition
DQN_SNAPSHOT_EVERY=${DQN_SNAPSHOT_EVERY:-250}  # episodes between the snapshots validation chooses from
VALIDATION_TRIALS=${VALIDATION_TRIALS:-10}     # per task, on seeds from 40000
MAX_RHO=${MAX_RHO:-0.15}                       # the validation choice's largest rho_sw
TRIALS=${TRIALS:-50}
BEHAVIOUR_PER_TASK=${BEHAVIOUR_PER_TASK:-50}   # random-switching behaviour episodes per task
SETS=${SETS:-2}
LANES=${LANES:-online fixed offline}
TRIALS_REALTIME=${TRIALS_REALTIME:-10}

PIPELINE=stage3
source experiments/pipeline/step.sh

# Three lanes run side by side (a lockstep process set leaves a core idle while it waits
# on messages, so two or three sets use 2 cores better than one); realtime runs go last,
# alone, so nothing else disturbs their wall clock.
evaluate() {
  local name=$1 experiment=$2
  shift 2
  step "eval_$name" experiments/pipeline/evaluate.sh "$experiment" "$D/eval_$name" "$TRIALS" "$SETS" -- "$@"
}

# Lane A: behaviour data on training seeds (random switching, which tries both systems
# in every phase, and the fixed every-4 schedule; every episode kept), transitions,
# offline IQL, and its evaluation.
lane_offline() {
  # One slow chance per episode from a mixture (nearly-fast to all-slow episodes).
  step behaviour_random ./ems collect experiments/collect/stage3_random_switching.yaml --per-task "$BEHAVIOUR_PER_TASK" \
    --keep all --max-rounds 1 --parallel "$SETS" --seed-base 20000 --set log.cameras=false \
    --set 'switcher.slow_probabilities=[0, 0.1, 0.25, 0.5, 1]' --out "$D/stage3_random"
  step behaviour_fixed ./ems collect experiments/fixed_switching.yaml --per-task 10 --keep all --max-rounds 1 \
    --parallel "$SETS" --seed-base 21000 --set log.cameras=false --out "$D/stage3_fixed"
  step transitions ./ems dataset transitions "$D"/stage3_random/round0_set* "$D"/stage3_fixed/round0_set* \
    --slow-call-cost "$COST" --out "$D/stage3.h5"
  # Both ways of acting on the learnt critics: the AWR policy and greedy Q.
  echo '{"normalise_advantages": true}' > "$D/iql_config.json"
  echo '{"normalise_advantages": true, "extraction": "greedy-q"}' > "$D/iql_greedy_config.json"
  step iql ./ems train switcher --algo iql --data "$D/stage3.h5" --out "$D/switcher_iql" --config "$D/iql_config.json"
  step iql_greedy ./ems train switcher --algo iql --data "$D/stage3.h5" --out "$D/switcher_iql_greedy" \
    --config "$D/iql_greedy_config.json"
  evaluate ems_iql experiments/ems_iql.yaml --set switcher.model="$(realpath "$D/switcher_iql")"
  evaluate ems_iql_greedy experiments/ems_iql.yaml --set switcher.model="$(realpath "$D/switcher_iql_greedy")" \
    --set system=EMS-IQL-greedy-Q
}

# Lane B: online enhanced DQN (process sets whose switcher learns as it acts; training
# seeds from 30000), then its evaluations with and without fusion.
# train_dqn NAME FEATURES [SHARE [N_STEP]]: DATA/NAME, the switcher state's extra groups
# FEATURES (a JSON list, learning/rl/switcher_state.h), the target slow share SHARE
# (default TARGET_SHARE) and n-step returns N_STEP (default 1; 0: Monte-Carlo), then its
# held-out evaluation.
train_dqn() {
  local name=$1 features=$2 share=${3-$TARGET_SHARE} n_step=${4:-1}
  local reward="\"slow_call_cost\": $COST"
  [[ -n "$share" ]] && reward+=", \"target_slow_share\": $share, \"cost_step\": 0.02"
  echo "{\"dqn\": {\"updates_per_transition\": $DQN_UPDATES, \"n_step\": $n_step}, \"reward\": {$reward}," \
    "\"state_features\": $features, \"snapshot_every\": $DQN_SNAPSHOT_EVERY}" > "$D/${name}_config.json"
  local args=(--algo dqn experiments/ems.yaml --episodes "$DQN_EPISODES" --out "$D/$name" --seed-base 30000
              --set log.cameras=false)
  switcher_start args "$D/$name" "$D/${name}_config.json"
  step "${name#switcher_}" ./ems train switcher "${args[@]}"
  local system=EMS-DQN
  [[ $name == switcher_dqn ]] || system="EMS-DQN-${name#switcher_dqn_}"
  evaluate "ems_${name#switcher_}" experiments/ems.yaml --set switcher.kind=dqn --set switcher.model="$(realpath "$D/$name")" \
    --set system="$system"
  # The snapshot (or final model) best on validation seeds, evaluated on the held-out ones.
  # Its rho_sw cap is MAX_RHO scaled by the target's rho (share / (1 - share)).
  if [[ -d "$D/$name/snapshots" ]]; then
    local max_rho=$MAX_RHO
    [[ -n "$share" && -n "$TARGET_SHARE" ]] && max_rho=$(awk -v s="$share" -v t="$TARGET_SHARE" -v m="$MAX_RHO" \
      'BEGIN { printf "%.3f", m * (s / (1 - s)) / (t / (1 - t)) }')
    step "select_${name#switcher_}" experiments/pipeline/select_switcher.py "$D/$name" --trials "$VALIDATION_TRIALS" \
      --sets "$SETS" --max-rho "$max_rho"
    evaluate "ems_${name#switcher_}_selected" experiments/ems.yaml --set switcher.kind=dqn \
      --set switcher.model="$(realpath "$D/$name/selected")" --set system="$system-selected"
  fi
}
lane_online() {
  train_dqn switcher_dqn '[]'
  evaluate ems_dqn_nofusion experiments/ems.yaml --set fusion=false --set system=EMS-DQN-no-fusion --set switcher.kind=dqn \
    --set switcher.model="$(realpath "$D/switcher_dqn")"
}

# Lane D: the state ablation, after lane B's DQN: the derived features (held, ticks since
# the last slow call, slow calls so far), then those and the task one-hot.
lane_ablation() {
  train_dqn switcher_dqn_derived '["held", "since_slow", "slow_calls"]'
  train_dqn switcher_dqn_task '["held", "since_slow", "slow_calls", "task"]'
}

# Lane E: the base state with Monte-Carlo returns (every decision's return to the
# episode's end, no bootstrap), at the base recipe's target share and at two others, for
# EMS-DQN at several costs along the frontier.
lane_costs() {
  train_dqn switcher_dqn_mc '[]' "$TARGET_SHARE" 0
  train_dqn switcher_dqn_mc_share25 '[]' 0.25 0
  train_dqn switcher_dqn_mc_share06 '[]' 0.06 0
}

# Lane C: the fixed schedules along the whole trade-off (every-k, k = 1..8 and 13, about one
# slow chunk per episode; every-4 is
# the published baseline), random switching at three chances, S1 only and S2 only
# (held-out seeds): the frontier EMS is compared against.
lane_fixed() {
  evaluate fixed experiments/fixed_switching.yaml
  for k in 13 8 2 6 3 5 1; do
    evaluate "fixed_every$k" experiments/fixed_switching.yaml --set switcher.every_k=$k --set system=fixed-every-$k
  done
  for p in 0.1 0.25 0.5; do
    evaluate "random_$p" experiments/fixed_switching.yaml --set switcher.kind=random --set switcher.slow_probability=$p \
      --set switcher.seed=7 --set system=random-$p
  done
  evaluate s1_only experiments/s1_only.yaml
  evaluate s2_only experiments/s2_only.yaml
}

for lane in $LANES; do
  "lane_$lane" > "$D/stage3_lane_$lane.log" 2>&1 &
done
failed=0
for job in $(jobs -p); do wait "$job" || failed=1; done
if (( failed )); then echo "stage3: a lane failed; see $D/stage3_lane_*.log" >&2; exit 1; fi

# Realtime completion time (wall clock), one set at a time.
realtime() {
  local name=$1
  shift
  step "realtime_$name" ./ems launch "$@" --set clock=realtime --set trials="$TRIALS_REALTIME" \
    --set log.cameras=false --out "$D/realtime_$name"
}
[[ -e "$D/.done_dqn" ]] || { echo "stage3: no trained DQN switcher yet; realtime rows and the report wait for it"; exit 0; }
realtime s2 experiments/s2_only.yaml
realtime s1 experiments/s1_only.yaml
realtime ems_dqn experiments/ems.yaml --set switcher.kind=dqn --set switcher.model="$(realpath "$D/switcher_dqn")"
./ems analyze "$D"/eval_*/set*/ "$D"/realtime_* --out "$D/stage3_report"
# The frontier figure (lockstep runs only): $D/stage3_frontier/frontier.png.
./ems analyze "$D"/eval_*/set*/ --out "$D/stage3_frontier"
