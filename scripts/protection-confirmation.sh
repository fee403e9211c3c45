#!/usr/bin/env bash
# The pre-registered confirmation of chapter 6's headline at this machine's scale
# (docs/evidence/es/5x5x5/confirmation-plan.md): seeds 9-16, protection with the 20 % change
# threshold against none, 5x5x5 open loop, 15 + 15, 10 cycles, 1000 generations. The two
# treatments of one seed run side by side, one thread each (about 45 minutes a seed on 2 cores).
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
job=(robot --engine es --controller open-loop --shape 5x5x5 --population 30 --generations 1000 --min-fill 0.1
     --min-muscle 0.05 --min-muscle-grid 0 --cycles 10 --threads 1 --quiet)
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
for k in $(seq "$first" "$last"); do
  one protected "$k" --protect morphology --change-threshold 0.2 &
  p=$!
  one unprotected "$k" --protect none &
  u=$!
  wait "$p"
  wait "$u"
done
# The one look of the plan, once all 16 runs have finished.
"$evovox" stats "$out/protected" "$out/unprotected" --out "$out/stats" --no-plot
