#!/usr/bin/env bash
# The main job on the built-in default: installs, builds, then runs the seed's resonance tuning
# (40x10 cantilever clamped at x-min, paper-two materials, 10 modes, a generated target profile,
# population 30, 1000 generations) into ./evovox-run, printing the per-mode error table.
# Extra arguments go to `evovox tune` (e.g. --generations 100 --out my-run).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/build.sh"
out=evovox-run
for arg in "$@"; do
  case "$arg" in --out|--out=*|--resume|--resume=*) out="" ;; esac
done
if [ -n "$out" ] && [ -e "$out/checkpoint.json" ]; then
  # Running the default again continues (or re-reports) the previous default run.
  exec "$here/build/cli/evovox" tune --resume "$out" "$@"
fi
exec "$here/build/cli/evovox" tune "$@"
