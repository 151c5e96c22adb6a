#!/usr/bin/env bash
# Builds a libFuzzer target with clang (plus ASan/UBSan) and runs it for a bounded time:
# run_fuzz.sh TARGET SOURCE_DIR WORK_DIR [SECONDS], TARGET being response_parser, gcode or mesh_readers.
# Exits 77 (skipped) without clang++.
set -euo pipefail
target=$1
src=$2
work=$3
seconds=${4:-20}
command -v clang++ >/dev/null || { echo "clang++ not found: fuzzing skipped"; exit 77; }
case "$target" in
  response_parser)
    sources=("$src/printer/src/response.cpp")
    flags=(-I"$src/printer/include")
    libs=()
    max_len=512
    seeds=response_seeds
    ;;
  gcode)
    sources=("$src/printer/src/gcode_line.cpp" "$src/printer/src/toolpath.cpp" "$src/printer/src/errors.cpp")
    flags=(-I"$src/printer/include" -I"$src/core/include")
    libs=()
    max_len=2048
    seeds=gcode_seeds
    ;;
  mesh_readers)
    # What load_mesh reaches: the readers, validation, repair and the mesh it builds.
    sources=()
    for f in mesh_readers read_stl read_obj read_off read_ply validate repair soup_topology mesh_io mesh staged_folder; do
      sources+=("$src/core/src/$f.cpp")
    done
    flags=(-I"$src/core/include" -I"$src/core/src" -isystem /usr/include/eigen3 -DEIGEN_INITIALIZE_MATRICES_BY_ZERO)
    libs=(-lOpenMeshCore)
    max_len=4096
    seeds=mesh_seeds
    ;;
  *)
    echo "unknown fuzz target $target" >&2
    exit 2
    ;;
esac
mkdir -p "$work/corpus-$target"
clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined "${flags[@]}" \
  "$src/tests/fuzz/fuzz_$target.cpp" "${sources[@]}" "${libs[@]}" -o "$work/fuzz_$target"
# Crash, leak and timeout reports go into the work folder, not the test's working directory.
"$work/fuzz_$target" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix="$work/" "$work/corpus-$target" "$src/tests/fuzz/$seeds"
