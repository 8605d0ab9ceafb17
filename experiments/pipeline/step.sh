# Sourced by the stage pipelines: `step NAME COMMAND...` runs COMMAND once. It leaves
# $D/.done_NAME and is skipped when that exists, and appends its wall time to
# $D/${PIPELINE}_wall_times.txt. Needs D (the data folder) and PIPELINE (stage1, stage2, stage3).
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
