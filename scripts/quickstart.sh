#!/usr/bin/env bash
# The main job on the bundled example: install, build, then check -> partition -> verify ->
# slice -> stream to the simulated printer. Outputs land in out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null
cmake --build build/release -j"$(nproc)" --target splitprint
sp=build/release/cli/splitprint
model=examples/jack.obj
out=out/jack
theta=135

echo "== check: $model at θcrit $theta°"
"$sp" check "$model" --theta "$theta" || echo "(not printable in one piece as it lies, as expected)"

echo "== partition"
rm -rf "$out"
"$sp" partition "$model" --theta "$theta" --out "$out" --seed 1
/usr/bin/python3 ../shared/tools/verify-partition "$model" "$out" --theta "$theta" 2>/dev/null \
  || /usr/bin/python3 "$(dirname "$0")/../../shared/tools/verify-partition" "$model" "$out" --theta "$theta"
