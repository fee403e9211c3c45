#!/usr/bin/env bash
# The step check with engine es (docs/soft-robots.md, "Selecting for a converged step"): for
# seeds 1-5, chapter 6's exploratory setting (15 + 15 robots, 10 cycles, 4x4x4, 150 generations)
# with `--step-tolerance 0.02` and without it; best robots, generations.csv, summaries and wall
# times are copied to the evidence directory, with `evovox stats --at-converged-step` of the two.
# About 20 minutes on two cores.
#
#   bash scripts/es-step-tolerance-evidence.sh [EVOVOX] [EVIDENCE_DIR] [RUNS_DIR]
#
# Defaults: build/cli/evovox, docs/evidence/es/step-tolerance, /tmp/es-step-tolerance.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
source "$here/scripts/timed-run.sh"
evovox=${1:-$here/build/cli/evovox}
evidence=${2:-$here/docs/evidence/es/step-tolerance}
runs=${3:-/tmp/es-step-tolerance}
job=(robot --engine es --population 30 --min-fill 0.1 --min-muscle 0.05 --min-muscle-grid 0 --cycles 10
     --generations 150 --quiet)
mkdir -p "$evidence" "$runs"
echo "seed,kind,seconds" > "$evidence/times.csv"
for k in 1 2 3 4 5; do
  for kind in checked off; do
    dir="$runs/$kind-seed-$k"
    rm -rf "$dir"
    extra=()
    [ "$kind" = checked ] && extra=(--step-tolerance 0.02)
    timed_run "$evidence/times.csv" "$k" "$kind" "$evovox" "${job[@]}" --seed "$k" "${extra[@]}" --out "$dir"
    cp "$dir/best_robot.json" "$evidence/$kind-best-seed-$k.json"
    cp "$dir/generations.csv" "$evidence/$kind-generations-seed-$k.csv"
    cp "$dir/summary.json" "$evidence/$kind-summary-seed-$k.json"
    mkdir -p "$runs/$kind"
    ln -sfn "$dir" "$runs/$kind/seed-$k"  # the treatments, as `evovox stats` reads them
  done
done
"$evovox" stats "$runs/off" "$runs/checked" --at-converged-step --no-plot --out "$runs/stats"
cp "$runs/stats/stats.md" "$evidence/stats-at-converged-step.md"
python3 "$here/scripts/timestep_convergence.py" "$evidence"/*-best-seed-*.json --search --evovox "$evovox" \
  --csv "$evidence/timestep-search.csv"
echo "evidence in $evidence (runs in $runs)"
