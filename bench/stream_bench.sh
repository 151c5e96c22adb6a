#!/usr/bin/env bash
# Streaming benchmark: lines/second from `splitprint print` to `splitprint sim` at 115200 baud with
# a real G-code file, against the wire limit (bytes / 11520 per second), plain ok with --buffer 4,
# ADVANCED_OK, 1% corrupted lines, and the same file through Debian's printcore.
#   bench/stream_bench.sh [SPLITPRINT_BINARY] [GCODE_FILE] [LINES]
# LINES cuts the file (default 6000, about 20 s a row). Seconds are the wall time of the whole
# host process (connection included). Prints the machine's load before the table.
set -euo pipefail
bin=${1:-build/release/cli/splitprint}
file=${2:-../shared/gcode/fandisk-40mm.gcode}
lines=${3:-6000}
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
head -n "$lines" "$file" > "$work/job.gcode"
# The wire carries what the host sends: each command stripped of comments and extra blanks,
# numbered from 1 (after M110 N0) with its XOR checksum, and a newline. Counted exactly.
read -r commands wire_bytes < <(/usr/bin/python3 - "$work/job.gcode" <<'PY'
import sys
n = size = 0
for raw in open(sys.argv[1], encoding="utf-8", errors="replace"):
    command = " ".join(raw.split(";")[0].split())
    if not command:
        continue
    n += 1
    line = "N%d %s" % (n, command)
    checksum = 0
    for c in line.encode():
        checksum ^= c
    size += len(line) + len("*%d\n" % checksum)
print(n, size)
PY
)

start_sim() {  # start_sim NAME SIM-ARGS...
  local name=$1; shift
  "$bin" sim --link "$work/$name.tty" --baud 115200 --speed 1000 "$@" >"$work/$name.out" 2>"$work/$name.err" &
  sim_pid=$!
  for _ in $(seq 100); do [ -s "$work/$name.out" ] && break; sleep 0.05; done
  [ -s "$work/$name.out" ] || { echo "splitprint sim did not start: $(cat "$work/$name.err")" >&2; exit 1; }
}
stop_sim() { kill -INT "$sim_pid" 2>/dev/null || true; wait "$sim_pid" 2>/dev/null || true; }

row() {  # row LABEL SECONDS
  awk -v label="$1" -v s="$2" -v bytes="$wire_bytes" -v n="$commands" 'BEGIN {
    wire = bytes / 11520; printf "| %-34s | %8.1f | %8.0f | %8.0f | %5.1f%% |\n", label, s, n / s, n / wire, 100 * wire / s }'
}

splitprint_run() {  # splitprint_run LABEL "SIM-ARGS" "PRINT-ARGS"
  start_sim "$1" $2
  local t0 t1 out
  t0=$(date +%s.%N)
  out=$("$bin" print "$work/job.gcode" --port "$work/$1.tty" --baud 115200 --quiet $3)
  t1=$(date +%s.%N)
  stop_sim
  row "$1" "$(echo "$t1 - $t0" | bc)"
  echo "    $out" >&2
}

echo "load average before the runs: $(cut -d' ' -f1-3 /proc/loadavg); $commands commands, $wire_bytes wire bytes"
echo
echo "| run | seconds | lines/s | wire limit lines/s | of wire |"
echo "|---|---|---|---|---|"
splitprint_run "splitprint, plain ok, --buffer 4" "" "--buffer 4"
splitprint_run "splitprint, ADVANCED_OK" "--advanced-ok" ""
splitprint_run "splitprint, ADVANCED_OK, 1% corrupt" "--advanced-ok --faults corrupt=0.01" ""
splitprint_run "splitprint, plain ok, 1% corrupt" "--faults corrupt=0.01" "--buffer 4"
if command -v printcore >/dev/null; then
  start_sim printcore
  t0=$(date +%s.%N)
  /usr/bin/python3 "$(command -v printcore)" -b 115200 -s "$work/printcore.tty" "$work/job.gcode" \
    >"$work/printcore.log" 2>&1 </dev/null || { echo "printcore failed:" >&2; tail -c 2000 "$work/printcore.log" >&2; }
  t1=$(date +%s.%N)
  stop_sim
  row "printcore (printrun), plain ok" "$(echo "$t1 - $t0" | bc)"
fi
