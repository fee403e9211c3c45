#!/usr/bin/env bash
# Chapter 4's treatments at this machine's scale: electrophysiological robots (robot --task
# electro, 5x5x5, 1 mm voxels) evolved with the pacemaker at the centre (the baseline) against the
# top corner (4.3.1), and contracting first (the baseline) against expanding first (4.3.4); then
# `evovox stats` on each pair (Mann-Whitney U, medians with bootstrap intervals). Results:
# docs/soft-robots.md.
#
#   bash scripts/electro-treatment-evidence.sh [EVOVOX] [OUT] [RUNS] [GENERATIONS]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
evovox=${1:-$here/build/cli/evovox}
out=${2:-/tmp/evovox-electro-treatments}
runs=${3:-8}
generations=${4:-50}
job=(robot --task electro --shape 5x5x5 --population 20 --generations "$generations" --runs "$runs" --threads 2 --quiet)
"$evovox" "${job[@]}" --out "$out/centre"
"$evovox" "${job[@]}" --pacemaker top-corner --out "$out/top-corner"
"$evovox" "${job[@]}" --first-stroke expansion --out "$out/expansion"
"$evovox" stats "$out/centre" "$out/top-corner" --out "$out/stats-placement" --no-plot
"$evovox" stats "$out/centre" "$out/expansion" --out "$out/stats-stroke" --no-plot
