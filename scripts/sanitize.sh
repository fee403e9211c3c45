#!/usr/bin/env bash
# Builds evovox with AddressSanitizer + UndefinedBehaviorSanitizer in build-sanitize/ and runs
# the whole test suite under them. Any sanitizer report fails the run (halt_on_error; UBSan
# reports are errors too). Suppressed: only leaks inside third-party libraries we cannot fix
# (scripts/sanitize-leaks.supp). About 25 minutes on two cores (docs/hardening.md).
#
#   bash scripts/sanitize.sh            # configure, build, ctest
#   bash scripts/sanitize.sh --build    # configure and build only (for scripts/fuzz.py)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/setup.sh"
build="$here/build-sanitize"
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DEVOVOX_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j"$(nproc)"
[ "${1:-}" = "--build" ] && exit 0
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=0:exitcode=99"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:exitcode=99"
export LSAN_OPTIONS="suppressions=$here/scripts/sanitize-leaks.supp:print_suppressions=0"
cd "$build"
# Sanitized code runs 2-5 times slower: a longer per-test timeout than the normal suite's.
ctest --output-on-failure -j"$(nproc)" --timeout 1800
