#!/usr/bin/env bash
# Builds the response-parser fuzz target with clang's libFuzzer (plus ASan/UBSan) and runs it for a
# bounded time: run_fuzz.sh SOURCE_DIR WORK_DIR [SECONDS]. Exits 77 (skipped) without clang++.
set -euo pipefail
src=$1
work=$2
seconds=${3:-20}
command -v clang++ >/dev/null || { echo "clang++ not found: fuzzing skipped"; exit 77; }
mkdir -p "$work/corpus"
clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I"$src/printer/include" "$src/tests/fuzz/fuzz_response_parser.cpp" "$src/printer/src/response.cpp" \
  -o "$work/fuzz_response_parser"
"$work/fuzz_response_parser" -max_total_time="$seconds" -max_len=512 -timeout=5 \
  "$work/corpus" "$src/tests/fuzz/response_seeds"
