#!/usr/bin/env bash
# Section 3.4 at this machine's scale: robots evolved to get out of a cage (cage-move, Pareto NEAT
# on voxels outside and size), soft (E 1 MPa) against stiff (10 MPa), then `evovox stats` on the
# two treatments (Mann-Whitney U, medians with bootstrap intervals). Results: docs/soft-robots.md.
#
#   bash scripts/cage-treatment-evidence.sh [EVOVOX] [OUT] [RUNS]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
evovox=${1:-$here/build/cli/evovox}
out=${2:-/tmp/evovox-cage-treatments}
runs=${3:-6}
job=(robot --task cage-move --selection pareto --shape 5x5x5 --cage 9x9x6 --aperture 4 --population 20
     --generations 12 --cycles 20 --runs "$runs" --threads 2 --quiet)
for treatment in soft stiff; do
  "$evovox" "${job[@]}" --materials "$here/docs/evidence/cage/cage-$treatment.json" --out "$out/$treatment"
done
"$evovox" stats "$out/soft" "$out/stiff" --require spans_full_face --out "$out/stats" --no-plot
