#!/usr/bin/env bash
# The main job on the bundled example: install, build, check the model, partition it support-free,
# verify the partition independently, prepare the print job (lay out, slice with PrusaSlicer, check
# the toolpaths), then stream the plate's G-code to the simulated printer over a pty.
# Outputs land in out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null
cmake --build build/release -j"$(nproc)" --target splitprint
sp=build/release/cli/splitprint
shared=${SPLITPRINT_SHARED_DIR:-../shared}
model=examples/jack.obj
theta=135
mkdir -p out

echo "== check $model at θcrit $theta°, searching for a build direction"
if "$sp" check "$model" --theta "$theta" --orient; then
  echo "(printable in one piece)"
else
  echo "(no build direction prints it in one piece: it needs partitioning)"
fi

echo "== partition into out/jack"
rm -rf out/jack
"$sp" partition "$model" --theta "$theta" --out out/jack --seed 1 --threads 2

echo "== independent check of the partition"
/usr/bin/python3 "$shared/tools/verify-partition" "$model" out/jack --theta "$theta"

echo "== prepare the print job in out/jack-job (profile profiles/prusa-mk3s.json: layout, PrusaSlicer, toolpath check)"
rm -rf out/jack-job
"$sp" prepare "$model" --profile profiles/prusa-mk3s.json --theta "$theta" --out out/jack-job --seed 1 --threads 2

echo "== print out/jack-job/plate-0.gcode on the simulated printer (250000 baud, moves 1000x faster)"
"$sp" sim --link out/printer.tty --baud 250000 --speed 1000 --log out/executed.log > out/sim.out &
sim=$!
trap 'kill $sim 2>/dev/null || true' EXIT
for _ in $(seq 100); do [ -e out/printer.tty ] && break; sleep 0.1; done
"$sp" print out/jack-job/plate-0.gcode --port out/printer.tty --baud 250000 --buffer 4
echo "printed; the simulator's log of executed commands is out/executed.log"
