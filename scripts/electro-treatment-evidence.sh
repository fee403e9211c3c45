#!/usr/bin/env bash
# Chapter 4's treatments at this machine's scale: electrophysiological robots (robot --task
# electro, 5x5x5, 1 mm voxels): the baseline (pacemaker at the centre, 40 beats/s, 0.5 s,
# contraction first) against the top corner (4.3.1), expansion first (4.3.4), 80 beats/s for
# 0.5 s and for 0.25 s (4.3.2: per second and per beat), and touch sensors against the fast
# pacemaker (4.3.3); then `evovox stats` on each pair (Mann-Whitney U, medians with bootstrap
# intervals). About 70 minutes on 2 cores. Results: docs/soft-robots.md.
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
"$evovox" "${job[@]}" --pacemaker-rate 80 --evaluation-time 0.25 --out "$out/fast-half-time"
"$evovox" "${job[@]}" --pacemaker-rate 80 --out "$out/fast"
"$evovox" "${job[@]}" --drive touch --out "$out/touch"
# Random search with the evolved runs' budget (about 820 distinct robots each: 20 x 50 less the
# cache's repeats), the control for the baseline.
"$evovox" robot --task electro --shape 5x5x5 --population 820 --generations 1 --runs "$runs" --threads 2 --quiet --out "$out/random"
"$evovox" stats "$out/centre" "$out/random" --out "$out/stats-evolved-vs-random" --no-plot
"$evovox" stats "$out/centre" "$out/top-corner" --out "$out/stats-placement" --no-plot
"$evovox" stats "$out/centre" "$out/expansion" --out "$out/stats-stroke" --no-plot
"$evovox" stats "$out/centre" "$out/fast-half-time" --out "$out/stats-speed-per-beat" --no-plot
"$evovox" stats "$out/fast" "$out/centre" --out "$out/stats-speed" --no-plot
"$evovox" stats "$out/fast" "$out/touch" --out "$out/stats-touch" --no-plot
