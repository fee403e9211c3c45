#!/usr/bin/env bash
# Static analysis of evovox's library and command sources (not tests, benchmarks or examples)
# with clang-tidy: Clang's static analyzer (core, C++) and the bug-prone patterns below, which
# are checks for defects, not for style. Reads build/compile_commands.json (any configured
# build). About 17 minutes on two cores (docs/hardening.md). Prints the diagnostics; exit 0
# (exit 2 without clang-tidy).
#
#   bash scripts/tidy.sh            # every library and command source
#   bash scripts/tidy.sh fem/*.cpp  # some
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
if ! command -v clang-tidy >/dev/null; then
  echo "tidy.sh: clang-tidy is not installed (Debian: apt-get install clang-tidy)" >&2
  exit 2
fi
[ -f "$here/build/compile_commands.json" ] || cmake -S "$here" -B "$here/build" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
checks='-*,clang-analyzer-core.*,clang-analyzer-cplusplus.*,clang-analyzer-deadcode.DeadStores'
for c in use-after-move dangling-handle integer-division undefined-memory-manipulation infinite-loop sizeof-expression \
  string-constructor suspicious-string-compare suspicious-memset-usage unused-return-value fold-init-type inaccurate-erase \
  incorrect-roundings move-forwarding-reference sizeof-container string-integer-assignment swapped-arguments \
  terminating-continue too-small-loop-variable undelegated-constructor unhandled-self-assignment virtual-near-miss branch-clone; do
  checks="$checks,bugprone-$c"
done
checks="$checks,performance-unnecessary-copy-initialization,performance-move-const-arg,performance-for-range-copy"
cd "$here"
if [ $# -gt 0 ]; then files=("$@"); else mapfile -t files < <(git ls-files '*.cpp' | grep -v '^tests/\|^bench/\|^examples/\|^scripts/'); fi
printf '%s\n' "${files[@]}" | xargs -P"$(nproc)" -n4 clang-tidy -p build --quiet --checks="$checks" 2>/dev/null | grep -E 'warning:|error:' -A3 || true
