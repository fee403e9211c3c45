#!/usr/bin/env bash
# The main job on the built-in default: installs, builds, then prints the first 10 natural
# frequencies of the seed's 40x10 cantilever (all stiff, clamped at x-min).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/build.sh"
"$here/build/cli/evovox" modes "$@"
