#!/bin/sh
# A roving-accelerometer hammer test of a "printed" part, and calibration from the mode shapes
# it gives (docs/tuning.md, "Pairing by shape"). Usage, from a scratch directory:
#   sh roving.sh LAYOUT [MODAL-FIT OPTIONS...]
# e.g. sh roving.sh docs/evidence/hammer/roving/skins.json --window 1.5
# The part is the layout with docs/evidence/hammer/printed-materials.json; the hammer strikes the
# top corner of the free end along y, the accelerometer reads y at ten points of the top edge;
# each response is the receptance on a 1 Hz grid to 50 kHz. Writes shapes.csv and report.json.
set -e
evovox=${EVOVOX:-evovox}
here=$(dirname "$0")
layout=$1
shift
files=""
points=""
simulated=""
for i in 1 2 3 4 5 6 7 8 9 10; do
  x=$(awk "BEGIN { print 0.004 * $i }")
  simulated="$simulated --frf p$i.csv --response-at $x,0.01"
  files="$files p$i.csv"
  points="$points --response-at $x,0.01:y"
done
# One solve, ten responses (each file as a run for its point alone would write it).
"$evovox" modes --layout "$layout" --materials "$here/../printed-materials.json" --modes 12 --frf-range 0:50000 \
  --frf-points 50001 --force-at 0.04,0.01 $simulated > /dev/null
"$evovox" modal-fit $files $points --shapes shapes.csv "$@"
"$evovox" calibrate --layout "$layout" --materials paper-two --shapes shapes.csv --fit E --json > report.json
