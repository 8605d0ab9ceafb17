#!/usr/bin/env bash
# Issue 13's rows: the bundled learned systems with the paper's modelled latencies
# (experiments/latency/: S2 as PI0, normal(100, 10) ms >= 60; S1 as BC-ViLT, normal(10,
# 2) ms >= 5), lockstep on the held-out seeds (TRIALS per task, 2 process sets each),
# then realtime (TRIALS_REALTIME per task, one set at a time so nothing disturbs the wall
# clock), and one `ems analyze` over all of them. Resumable per row ($D/.done_latency_*).
#   experiments/pipeline/latency.sh [DATA_DIR]          (default: data)
#   S2=models/s2 S1=models/s1 PREFETCH_S2=models/s2 TRIALS=50 TRIALS_REALTIME=5
# The prefetch row needs a System 2 that predicts at least 9 actions (8 executable + 1).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data}
mkdir -p "$D"
S2=$(realpath "${S2:-models/s2}") S1=$(realpath "${S1:-models/s1}")
PREFETCH_S2=$(realpath "${PREFETCH_S2:-models/s2}")
TRIALS=${TRIALS:-50} TRIALS_REALTIME=${TRIALS_REALTIME:-5}
PIPELINE=latency
source experiments/pipeline/step.sh
models=(--set slow_policy.model="$S2" --set fast_policy.model="$S1")

row() {  # row NAME EXPERIMENT [--set ...]
  local name=$1 experiment=$2
  shift 2
  step "latency_$name" experiments/pipeline/evaluate.sh "$experiment" "$D/latency_$name" "$TRIALS" 2 -- "$@"
}
row s1_only experiments/latency/s1_only.yaml --set fast_policy.model="$S1"
row s2_only experiments/latency/s2_only.yaml --set slow_policy.model="$S2"
row s2_prefetch experiments/latency/s2_only_prefetch.yaml --set slow_policy.model="$PREFETCH_S2"
row fixed experiments/latency/fixed_switching.yaml "${models[@]}"
row ems experiments/latency/ems.yaml "${models[@]}"
# Fixed switching at EMS-DQN's slow share (every-13: rho_sw 0.105 without latency).
row fixed13 experiments/latency/fixed_switching.yaml "${models[@]}" --set switcher.every_k=13 --set system=fixed-every-13-latency
row s2_none experiments/s2_only.yaml --set slow_policy.model="$S2" --set system=S2-no-latency

realtime() {  # realtime NAME EXPERIMENT [--set ...]
  local name=$1 experiment=$2
  shift 2
  step "latency_realtime_$name" ./ems launch "$experiment" "$@" --set clock=realtime --set trials="$TRIALS_REALTIME" \
    --set seed_base=100000 --set log.cameras=false --out "$D/latency_realtime_$name"
}
realtime s2_only experiments/latency/s2_only.yaml --set slow_policy.model="$S2" --set system=S2-latency-realtime
realtime fixed experiments/latency/fixed_switching.yaml "${models[@]}" --set system=fixed-latency-realtime
realtime ems experiments/latency/ems.yaml "${models[@]}" --set system=EMS-DQN-latency-realtime

./ems analyze "$D"/latency_*/set*/ "$D"/latency_realtime_* --out "$D/latency_report" | tee "$D/latency_analyze.txt"
