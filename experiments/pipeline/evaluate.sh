#!/usr/bin/env bash
# A held-out evaluation split over P process sets side by side (each on its own LCM
# port, as `ems launch` picks one): set p runs trials [p*N/P, (p+1)*N/P) of every task,
# i.e. seeds 100000 + that range, so the P sets together are exactly the one-set run of
# N trials per task. Camera frames stay out of the logs. Then `ems analyze` over all sets.
#   experiments/pipeline/evaluate.sh EXPERIMENT.yaml OUT_DIR [TRIALS_PER_TASK [SETS]] [-- --set k=v ...]
# e.g. experiments/pipeline/evaluate.sh experiments/s2_only.yaml data/eval50_s2 50 2 -- \
#        --set slow_policy.model=models/s2
# Wall time of the whole evaluation goes to OUT_DIR/wall_s.txt. SEED_BASE (default
# 100000, the held-out seeds) moves the seeds, e.g. to validation seeds among the
# training ones.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
[[ $# -ge 2 ]] || { sed -n 2,9p "$0" >&2; exit 2; }
EXPERIMENT=$1 OUT=$2
shift 2
TRIALS=50 SETS=2
if [[ $# -gt 0 && $1 != -- ]]; then TRIALS=$1; shift; fi
if [[ $# -gt 0 && $1 != -- ]]; then SETS=$1; shift; fi
[[ $# -gt 0 && $1 == -- ]] && shift
(( TRIALS >= 1 && SETS >= 1 && SETS <= TRIALS )) || { echo "evaluate: need 1 <= SETS <= TRIALS" >&2; exit 2; }
mkdir -p "$OUT"
start=$(date +%s.%N)
pids=() dirs=()
for ((p = 0; p < SETS; ++p)); do
  first=$(( p * TRIALS / SETS )) next=$(( (p + 1) * TRIALS / SETS ))
  dir="$OUT/set$p"
  dirs+=("$dir")
  ./ems launch "$EXPERIMENT" "$@" --set trials=$(( next - first )) --set seed_base=$(( ${SEED_BASE:-100000} + first )) \
    --set log.cameras=false --out "$dir" > "$OUT/set$p.out" 2>&1 &
  pids+=($!)
done
status=0
for pid in "${pids[@]}"; do wait "$pid" || status=$?; done
end=$(date +%s.%N)
awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f\n", b - a }' > "$OUT/wall_s.txt"
[[ $status -eq 0 ]] || { echo "evaluate: a process set failed (see $OUT/set*.out)" >&2; exit "$status"; }
./ems analyze "${dirs[@]}" --out "$OUT/report" | tee "$OUT/analyze.txt"
echo "evaluate: $TRIALS trials per task on $SETS sets in $(cat "$OUT/wall_s.txt") s wall"
