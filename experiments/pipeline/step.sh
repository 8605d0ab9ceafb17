# Sourced by the stage pipelines: `step NAME COMMAND...` runs COMMAND once. It leaves
# $D/.done_NAME and is skipped when that exists, and appends its wall time to
# $D/${PIPELINE}_wall_times.txt. Needs D (the data folder) and PIPELINE (stage1, stage2, stage3).
# Also: switcher_start (how a switcher training starts or resumes) and drop_camera_logs.
step() {
  local name=$1
  shift
  if [[ -e "$D/.done_$name" ]]; then echo "$PIPELINE: $name done before"; return; fi
  echo "$PIPELINE: $name: $*"
  local start=$SECONDS
  local rc=0
  "$@" || rc=$?
  # ems collect exits 3 when a task kept fewer episodes than asked: still data.
  if (( rc != 0 )) && ! [[ $rc == 3 && $1 == ./ems && $2 == collect ]]; then return "$rc"; fi
  echo "$name $((SECONDS - start)) s" >> "$D/${PIPELINE}_wall_times.txt"
  touch "$D/.done_$name"
}

# Appends to the array named $1 how `ems train switcher --out $2` starts: --resume once
# $2 holds a checkpoint, --config $3 before (a resumed training keeps its own config).
switcher_start() {
  local -n start_args=$1
  if [[ -e "$2/checkpoint/trainer.json" ]]; then start_args+=(--resume); else start_args+=(--config "$3"); fi
}

# A stage's camera logs, once its dataset (which holds the frames) is built, unless
# KEEP_CAMERA_LOGS=1 (`ems video --rerender` renders an episode again from its log.lcm).
drop_camera_logs() { [[ ${KEEP_CAMERA_LOGS:-0} == 1 ]] || rm -f "$1"/round*/log.CAMERAS.lcm; }
