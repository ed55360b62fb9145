# Sourced by .ci/run and scripts/test-all.sh: `step LABEL command...` runs
# one stage and records its wall time; the table prints when the script
# exits, after a failure too (then naming the stage that failed), so a CI
# log always ends with where the minutes went, and with the disk left free
# after each stage (a fresh clone holds ~9 GB after a whole run; a full disk once
# failed CI in the middle of a build).
_step_rows=()
_step_now=""
_free_gb() { df -Pk . | awk 'NR == 2 { printf "%.1f", $4 / 1048576 }'; }
step() {
  local label=$1 t0=$SECONDS
  shift
  _step_now=$label
  "$@"
  _step_rows+=("$(printf '%6d s  %6s GB free  %s' $((SECONDS - t0)) "$(_free_gb)" "$label")")
  _step_now=""
}
_step_report() {
  local rc=$?
  printf '\n== stage times (%s, %d s in all)\n' "$(basename "$0")" "$SECONDS"
  [ ${#_step_rows[@]} -eq 0 ] || printf '%s\n' "${_step_rows[@]}"
  [ -z "$_step_now" ] || printf '%8s  %6s GB free  %s: failed (exit %d)\n' "" "$(_free_gb)" "$_step_now" "$rc"
  return "$rc"
}
trap _step_report EXIT
