#!/usr/bin/env bash
# Evolution against random search on five seeds (docs/soft-robots.md, "Evolved robots walk"):
# for K = 1..5, the default run `evovox robot --seed K` and, as its control, random search with
# the same budget (`--generations 1 --population 530`), both in the given physics model; their
# best robots, pictures and generations.csv are copied to the evidence directory, and the wall
# times written to times.csv. About half an hour on two cores with the voxelyze model. Options
# after the fourth argument go to every run (evolved and random alike).
#
#   scripts/robot-evidence.sh build/cli/evovox voxelyze docs/evidence/robots/voxelyze /tmp/robot-runs
#   scripts/robot-evidence.sh build/cli/evovox voxelyze docs/evidence/robots/step-tolerance /tmp/st \
#       --step-tolerance 0.02
set -euo pipefail
source "$(dirname "$0")/timed-run.sh"
if [ $# -lt 4 ]; then
  echo "usage: $0 EVOVOX PHYSICS EVIDENCE_DIR RUNS_DIR [ROBOT OPTIONS...]" >&2
  exit 2
fi
evovox=$1
physics=$2
evidence=$3
runs=$4
shift 4
mkdir -p "$evidence" "$runs"
echo "seed,kind,seconds" > "$evidence/times.csv"
for k in 1 2 3 4 5; do
  for kind in evolved random; do
    dir="$runs/$kind-seed-$k"
    rm -rf "$dir"
    extra=()
    [ "$kind" = random ] && extra=(--generations 1 --population 530)
    timed_run "$evidence/times.csv" "$k" "$kind" \
      "$evovox" robot --seed "$k" --physics "$physics" "${extra[@]}" "$@" --out "$dir" --quiet
  done
  cp "$runs/evolved-seed-$k/best_robot.vxa" "$evidence/best-seed-$k.vxa"
  cp "$runs/evolved-seed-$k/best.png" "$evidence/best-seed-$k.png"
  cp "$runs/evolved-seed-$k/generations.csv" "$evidence/generations-seed-$k.csv"
  cp "$runs/random-seed-$k/best_robot.vxa" "$evidence/random-530-best-seed-$k.vxa"
  cp "$runs/random-seed-$k/generations.csv" "$evidence/random-530-seed-$k.csv"
done
echo "evidence in $evidence (runs in $runs)"
