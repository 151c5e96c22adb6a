#!/usr/bin/env bash
# Installs what is needed, builds with warnings as errors, and runs every test; then again under
# AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs=$(nproc)

cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSPLITPRINT_WERROR=ON
cmake --build build/release -j"$jobs"
ctest --test-dir build/release --output-on-failure -j"$jobs" -LE wip

# Tests labelled wip cover unfinished work (docs/STATUS.md) and are not run here yet.
# The sanitizer run skips the benchmarks and the long property sweeps (label "slow"): those run above.
cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" -DSPLITPRINT_WERROR=ON -DSPLITPRINT_SANITIZE=ON \
  -DSPLITPRINT_BUILD_BENCH=OFF
cmake --build build/asan -j"$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build/asan --output-on-failure -j"$jobs" -LE "slow|wip"
