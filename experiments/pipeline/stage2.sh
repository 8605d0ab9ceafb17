#!/usr/bin/env bash
# Stage II end to end: rollouts of the bundled System 2 under the DART disturbance on
# training seeds, topped up for the tasks where System 2 rarely succeeds, a dataset with
# Stage I's demo count (per task too, when every task has enough rollouts; the dataset
# step prints each task's count against Stage I), and the System 1 distillation. These are the
# commands that made models/s1 (docs/results.md). Resumable like stage3.sh: each step
# leaves DATA/.done_<step> and is skipped when that exists. About 1 hour on 2 cores.
#   experiments/pipeline/stage2.sh [DATA_DIR]    (default: data; needs DATA_DIR/stage1.h5)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
D=${1:-data}
S2=${S2_MODEL:-models/s2}
[[ -e "$D/stage1.h5" ]] || { echo "stage2: $D/stage1.h5 (the Stage I dataset) is missing" >&2; exit 2; }

PIPELINE=stage2
source experiments/pipeline/step.sh
S2_ROLLOUTS=(./ems collect experiments/collect/stage2_s2_rollouts.yaml --parallel 2 --set slow_policy.model="$S2")

# Seeds 0-97 per task: two rounds over every task (52 trials, then 46 for the tasks
# still short).
step rollouts "${S2_ROLLOUTS[@]}" --per-task 52 --max-rounds 2 --out "$D/stage2_long"
# Seeds 98-179: two rounds over the five tasks below Stage I's counts.
step topup_short "${S2_ROLLOUTS[@]}" --per-task 42 --max-rounds 2 --seed-base 98 \
  --set 'tasks=[red_cube_on_plate,red_cube_in_basket,bottle_on_plate,red_cube_in_bowl,stack_blue_cube_on_red_cube]' \
  --out "$D/stage2_topup"
# Seeds from 178: the two tasks System 2 solves least often under the disturbance.
# (topup_short's second round used seeds up to 179, so 178-179 ran twice for these two
# tasks; all four of those episodes failed, so no demo repeats. The dataset step warns
# about any task and seed kept twice.)
step topup_stack "${S2_ROLLOUTS[@]}" --per-task 500 --max-rounds 1 --seed-base 178 --set 'tasks=[stack_blue_cube_on_red_cube]' \
  --out "$D/stage2_topup_stack"
step topup_bowl "${S2_ROLLOUTS[@]}" --per-task 120 --max-rounds 1 --seed-base 178 --set 'tasks=[red_cube_in_bowl]' \
  --out "$D/stage2_topup_bowl"
# Stage I's count per task, the first successful rollouts in this order.
step dataset ./ems dataset build "$D"/stage2_long/round* "$D"/stage2_topup/round* "$D"/stage2_topup_stack/round* \
  "$D"/stage2_topup_bowl/round* --out "$D/stage2.h5" --keep success --match-counts "$D/stage1.h5"
step s1 ./ems train s1 --data "$D/stage2.h5" --out "$D/models/s1" --epochs 24 --threads 2
step eval_s1 ./ems launch experiments/s1_only.yaml --set trials=50 --set fast_policy.model="$(realpath "$D/models/s1")" \
  --set log.cameras=false --out "$D/eval50_s1"
