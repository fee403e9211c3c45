#!/usr/bin/env bash
# The runs behind docs/frequency-design.md: each method at its default budget on the 40x10 beam
# for target profiles 1-16 (linear weights), the quadratic-weighting first-mode experiment, a
# 3-D beam, the blade envelope and a synthetic calibration. Usage:
#   bash scripts/frequency-design-evidence.sh OUT_DIR [PART...]
# PART is any of neat gradient hybrid lsq quadratic 3d blade calibration (default: all). NEAT
# runs two at a time on one thread each; the gradient methods use both cores one run at a time
# (their wall times are the ones quoted).
set -euo pipefail
out=${1:?usage: frequency-design-evidence.sh OUT_DIR [PART...]}
shift || true
parts=${*:-neat gradient hybrid lsq quadratic 3d blade calibration}
here=$(cd "$(dirname "$0")/.." && pwd)
evovox="${EVOVOX:-$here/build/cli/evovox}"  # EVOVOX: another build (a frozen copy while rebuilding)
mkdir -p "$out"
has() { [[ " $parts " == *" $1 "* ]]; }

if has neat; then
  seq 1 16 | xargs -P 2 -I{} sh -c "[ -f '$out/neat/profile-{}/summary.json' ] || \
    '$evovox' tune --profile-seed {} --seed 1 --threads 1 --quiet --out '$out/neat/profile-{}'"
fi
for method in gradient hybrid lsq; do
  if has $method; then
    for p in $(seq 1 16); do
      [ -f "$out/$method/profile-$p/summary.json" ] ||
        "$evovox" tune --method $method --profile-seed $p --seed 1 --threads 2 --quiet --out "$out/$method/profile-$p"
    done
  fi
done
if has quadratic; then
  for method in gradient hybrid lsq; do
    [ -f "$out/quadratic-$method/seed-16/summary.json" ] ||
      "$evovox" tune --method $method --weights quadratic --runs 16 --seed 1 --profile-seed 1 --threads 2 --quiet \
        --out "$out/quadratic-$method"
  done
  # The same 16 seeds with larger budgets: 8 000 solves with either polish, and NEAT's kind of
  # budget (its default run takes about 20 000 solves).
  for polish in single pairs; do
    [ -f "$out/quadratic-8000-$polish/seed-16/summary.json" ] ||
      "$evovox" tune --method gradient --weights quadratic --runs 16 --seed 1 --profile-seed 1 --budget 8000 \
        --starts 8 --polish $polish --threads 2 --quiet --out "$out/quadratic-8000-$polish"
  done
  [ -f "$out/quadratic-20000-pairs/seed-16/summary.json" ] ||
    "$evovox" tune --method gradient --weights quadratic --runs 16 --seed 1 --profile-seed 1 --budget 20000 \
      --starts 20 --threads 2 --quiet --out "$out/quadratic-20000-pairs"
  # One run for each of profiles 1-16.
  for p in $(seq 1 16); do
    [ -f "$out/quadratic-profiles/profile-$p/summary.json" ] ||
      "$evovox" tune --method gradient --weights quadratic --profile-seed $p --seed 1 --threads 1 --quiet \
        --out "$out/quadratic-profiles/profile-$p"
  done
fi
if has 3d; then
  [ -f "$out/3d-gradient/summary.json" ] ||
    "$evovox" tune --method gradient --shape 20x6x3 --modes 10 --threads 2 --quiet --out "$out/3d-gradient"
  [ -f "$out/3d-neat/summary.json" ] ||
    "$evovox" tune --shape 20x6x3 --modes 10 --generations 100 --threads 2 --quiet --out "$out/3d-neat"
fi
if has blade; then
  [ -f "$out/blade-gradient/summary.json" ] ||
    "$evovox" tune --method gradient --envelope "$here/data/parts/blade.stl" --resolution 24 --clamp x-min --modes 4 \
      --threads 2 --quiet --out "$out/blade-gradient"
  [ -f "$out/blade-neat/summary.json" ] ||
    "$evovox" tune --envelope "$here/data/parts/blade.stl" --resolution 24 --clamp x-min --modes 4 --generations 100 \
      --threads 2 --quiet --out "$out/blade-neat"
fi
if has calibration; then
  # A printed part's "measured" frequencies: the gradient layout of profile 1 solved with
  # materials 12 % softer / 7 % stiffer than nominal, with 0.1 % noise.
  mkdir -p "$out/calibration"
  python3 - "$here" "$out/calibration" <<'PY'
import json, sys
here, out = sys.argv[1], sys.argv[2]
lib = json.load(open(f"{here}/data/materials/paper-two.json"))
lib["name"] = "paper-two-as-printed"
lib["materials"][0]["youngs_modulus_pa"] *= 1.12
lib["materials"][1]["youngs_modulus_pa"] *= 0.93
json.dump(lib, open(f"{out}/true-materials.json", "w"), indent=1)
PY
  layout="$out/gradient/profile-1/best_layout.json"
  "$evovox" modes --layout "$layout" --materials "$out/calibration/true-materials.json" --modes 10 --json > "$out/calibration/true-modes.json"
  python3 - "$out/calibration" <<'PY'
import json, random, sys
out = sys.argv[1]
random.seed(2026)
f = json.load(open(f"{out}/true-modes.json"))["frequencies_hz"]
open(f"{out}/measured.txt", "w").write("\n".join(repr(x * (1 + random.gauss(0, 1e-3))) for x in f) + "\n")
PY
  "$evovox" calibrate --layout "$layout" --materials paper-two --measured "$out/calibration/measured.txt" --fit E \
    --out "$out/calibration/calibrated.json" --json > "$out/calibration/report.json"
fi
