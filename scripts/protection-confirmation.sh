#!/usr/bin/env bash
# The pre-registered confirmation of chapter 6's headline at this machine's scale
# (docs/evidence/es/5x5x5/confirmation-plan.md): seeds 9-16, protection with the 20 % change
# threshold against none, 5x5x5 open loop, 15 + 15, 10 cycles, 1000 generations: 16 runs, two at a
# time on one thread each (45-65 minutes a run on this 2-core machine, about 7 hours in all).
# Stopped runs resume exactly where their checkpoint left them; finished runs are skipped, so the
# script can be run again until every run is done, then it prints the test.
#
#   bash scripts/protection-confirmation.sh [EVOVOX] [OUT] [FIRST_SEED] [LAST_SEED]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
evovox=${1:-$here/build/cli/evovox}
out=${2:-/tmp/evovox-confirmation}
first=${3:-9}
last=${4:-16}
source "$here/scripts/protection-settings.sh"
job=("${protection_settings[@]}" --controller open-loop --shape 5x5x5 --generations 1000 --threads 1)
one() {  # TREATMENT SEED EXTRA-OPTIONS...
  local dir=$out/$1/seed-$2 seed=$2
  shift 2
  if [ -f "$dir/summary.json" ]; then return 0; fi
  if [ -f "$dir/checkpoint.json" ]; then
    "$evovox" robot --resume "$dir" --generations 1000 --threads 1 --quiet
  else
    "$evovox" "${job[@]}" --seed "$seed" "$@" --out "$dir"
  fi
}
# Two runs at a time, in the order protected 9, unprotected 9, protected 10, ...: a slot is
# refilled as soon as a run ends (protected runs are the slower, so pairing them would idle a core).
running=0
for k in $(seq "$first" "$last"); do
  for treatment in protected unprotected; do
    if [ "$running" -ge 2 ]; then
      wait -n
      running=$((running - 1))
    fi
    if [ "$treatment" = protected ]; then
      one protected "$k" --protect morphology --change-threshold 0.2 &
    else
      one unprotected "$k" --protect none &
    fi
    running=$((running + 1))
  done
done
while [ "$running" -gt 0 ]; do
  wait -n
  running=$((running - 1))
done
# The one look of the plan, once all 16 runs have finished.
"$evovox" stats "$out/protected" "$out/unprotected" --out "$out/stats" --no-plot
