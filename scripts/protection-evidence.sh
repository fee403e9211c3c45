#!/usr/bin/env bash
# Chapter 6's headline at this machine's scale: robots and their open-loop controllers evolved
# by the (mu + lambda) engine (robot --engine es) with morphological innovation protection
# against without, then `evovox stats` (Mann-Whitney U, medians with bootstrap intervals, fitness
# over generations). Results: docs/soft-robots.md.
#
#   bash scripts/protection-evidence.sh [EVOVOX] [OUT] [RUNS] [GENERATIONS] [SHAPE] [CONTROLLER] [THRESHOLD]
#
# Defaults 6 runs x 150 generations of 4x4x4 open-loop robots (40 minutes on 2 cores); the
# issue's scale is 8 runs x 300 generations of 5x5x5 open-loop (about 2 hours). THRESHOLD is the
# protected treatment's --change-threshold (6.2.10; default 0: every body change resets the age).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
evovox=${1:-$here/build/cli/evovox}
out=${2:-/tmp/evovox-protection}
runs=${3:-6}
generations=${4:-150}
shape=${5:-4x4x4}
controller=${6:-open-loop}
threshold=${7:-0}
source "$here/scripts/protection-settings.sh"
job=("${protection_settings[@]}" --controller "$controller" --shape "$shape" --generations "$generations" --runs "$runs"
     --threads 2)
"$evovox" "${job[@]}" --protect morphology --change-threshold "$threshold" --out "$out/protected"
"$evovox" "${job[@]}" --protect none --out "$out/unprotected"
"$evovox" stats "$out/protected" "$out/unprotected" --out "$out/stats" --no-plot
