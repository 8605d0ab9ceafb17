#!/usr/bin/env bash
# Issue 13's prefetch rows with a System 2 trained for them: one that predicts from an
# observation 3 ticks old (ems train --target-shift 3, manifest action_lead) and reads
# the 3 actions the fuser's queue runs meanwhile (--read-queue, FUSER_QUEUE), fine-tuned
# from models/s2 on the Stage I demonstrations; then held-out evaluations under PI0's
# modelled latency (normal(100, 10) ms >= 60, 2 or 3 ticks) with prefetch 3, beside the
# synchronous baseline (hold) and the same model without the queue input. Resumable per
# step ($D/.done_*).
#   experiments/pipeline/lead.sh [DATA_DIR]          (default: data/lead)
#   TRIALS=50 (per task); ROWS=s2: the System 2 rows only
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data/lead}
mkdir -p "$D"
TRIALS=${TRIALS:-50}
PIPELINE=lead
source experiments/pipeline/step.sh
COMMON=(--init models/s2 --epochs 2 --image-size 64 --predicted 10 --warmup-steps 200 --lr 3e-4 --film --augment sample
        --normalise-loss --lr-schedule warmup-cosine --aux-weight 0.3 --threads "${THREADS:-2}" --resume)

# The Stage I demonstrations (competent.sh's demos_v4: the same seeds and counts).
step demos ./ems collect experiments/collect/stage1_dart.yaml --per-task 200 --out "$D/stage1" --parallel 2
step dataset ./ems dataset build "$D"/stage1/round* --out "$D/stage1.h5"
step s2_lead3 ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s2_lead3" --target-shift 3 "${COMMON[@]}"
step s2_lead3q ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s2_lead3q" --target-shift 3 --read-queue \
  "${COMMON[@]}"
step s2_lead2q ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s2_lead2q" --target-shift 2 --read-queue \
  "${COMMON[@]}"
# System 1 the same way, so that under prefetch its chunks follow the queue too (each fast
# decision then runs its 4 actions, as under hold). A deviation: models/s1 was distilled
# from System 2's rollouts (lost with that data), and this fine-tuning uses the expert's
# demonstrations.
step s1_lead3q ./ems train s1 --data "$D/stage1.h5" --out "$D/models/s1_lead3q" --init models/s1 --epochs 2 \
  --image-size 48 --channels 16 --predicted 4 --target-shift 3 --read-queue --warmup-steps 200 --lr 3e-4 --film \
  --augment sample --normalise-loss --lr-schedule warmup-cosine --aux-weight 0.3 --threads "${THREADS:-2}" --resume

row() {  # row NAME EXPERIMENT [--set ...]
  local name=$1 experiment=$2
  shift 2
  step "eval_$name" experiments/pipeline/evaluate.sh "$experiment" "$D/eval_$name" "$TRIALS" 2 -- "$@"
}
# With a lead of 3 nothing is stale, so each chunk runs 5 actions as in the synchronous
# loop: the decision opens with 3 left, which run while it computes.
row s2_hold experiments/latency/s2_only.yaml
row s2_lead3q experiments/latency/s2_only_prefetch.yaml --set slow_policy.model="$(realpath "$D/models/s2_lead3q")" \
  --set slow_policy.executable=5 --set system=S2-prefetch-lead3-queue
row s2_lead3 experiments/latency/s2_only_prefetch.yaml --set slow_policy.model="$(realpath "$D/models/s2_lead3")" \
  --set slow_policy.executable=5 --set system=S2-prefetch-lead3
row s2_lead3q_e3 experiments/latency/s2_only_prefetch.yaml --set slow_policy.model="$(realpath "$D/models/s2_lead3q")" \
  --set slow_policy.executable=3 --set system=S2-prefetch-lead3-queue-3
# A lead of 2 with prefetch 2: exact at d = 2, one stale action at d = 3.
row s2_lead2q experiments/latency/s2_only_prefetch.yaml --set slow_policy.model="$(realpath "$D/models/s2_lead2q")" \
  --set slow_policy.executable=5 --set prefetch_ticks=2 --set system=S2-prefetch-2-lead2-queue
row s2_prefetch experiments/latency/s2_only_prefetch.yaml
experiments/pipeline/stage3_table.py --latency "$D"/eval_s2_hold "$D"/eval_s2_lead3q "$D"/eval_s2_lead3 \
  "$D"/eval_s2_lead3q_e3 "$D"/eval_s2_lead2q "$D"/eval_s2_prefetch | tee "$D/lead_table_s2.md"
[[ ${ROWS:-all} == s2 ]] && exit 0
S2Q=$(realpath "$D/models/s2_lead3q") S1Q=$(realpath "$D/models/s1_lead3q")
PREFETCH=(--set while_waiting=continue --set prefetch_ticks=3 --set overlap=incoming)
row s1_hold experiments/latency/s1_only.yaml
row s1_lead3q experiments/latency/s1_only.yaml --set fast_policy.model="$S1Q" "${PREFETCH[@]}" \
  --set system=S1-prefetch-lead3-queue
row ems_hold experiments/latency/ems.yaml
row ems_lead3q experiments/latency/ems.yaml --set slow_policy.model="$S2Q" --set fast_policy.model="$S1Q" \
  "${PREFETCH[@]}" --set system=EMS-DQN-prefetch-lead3-queue
row fixed_lead3q experiments/latency/fixed_switching.yaml --set slow_policy.model="$S2Q" --set fast_policy.model="$S1Q" \
  "${PREFETCH[@]}" --set system=fixed-every-4-prefetch-lead3-queue
experiments/pipeline/stage3_table.py --latency "$D"/eval_s2_hold "$D"/eval_s2_lead3q "$D"/eval_s2_lead3 \
  "$D"/eval_s2_prefetch "$D"/eval_s1_hold "$D"/eval_s1_lead3q "$D"/eval_ems_hold "$D"/eval_ems_lead3q \
  "$D"/eval_fixed_lead3q | tee "$D/lead_table.md"
