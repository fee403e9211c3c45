# Sourced by the evidence scripts: timed_run TIMES_CSV SEED KIND COMMAND... runs COMMAND and
# appends "SEED,KIND,wall seconds" to TIMES_CSV (the rows of their times.csv).
timed_run() {
  local times=$1 seed=$2 kind=$3
  shift 3
  local start end
  start=$(date +%s.%N)
  "$@"
  end=$(date +%s.%N)
  printf '%s,%s,%.0f\n' "$seed" "$kind" "$(echo "$end - $start" | bc)" >> "$times"
}
