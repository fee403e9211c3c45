#!/usr/bin/env bash
# Installs, builds, and runs every test (unit, physics, CalculiX comparisons, CLI, examples).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/build.sh"
cd "$here/build"
ctest --output-on-failure -j"$(nproc)"
