#!/usr/bin/env bash
# Writes docs/architecture.dot, CMake's own picture of the evovox targets (`cmake --graphviz`,
# options in CMakeGraphVizOptions.cmake), and prints its edges one per line, as
# docs/architecture.md shows them. Needs a configured build/ (scripts/build.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && cmake --graphviz="$work/evovox.dot" "$here/build" >/dev/null)
# Keep CMake's graph, minus its legend.
awk '/subgraph clusterLegend/{skip=1} skip&&/^}/{skip=0; next} !skip' "$work/evovox.dot" >"$here/docs/architecture.dot"
grep -o '// .*' "$here/docs/architecture.dot" | sed 's#^// ##' | sort
