#!/usr/bin/python3
"""Where a `splitprint partition` run leaves cores idle: samples the CPU time of each of its threads
(Linux /proc) every interval and prints a table, one row per interval, of the cores the run kept
busy and the busiest threads, then how long the run spent at each level of use. Written to find
the stretches where one search thread runs alone.

usage: bench/partition_threads.py [--cli build/cli/splitprint] [--interval 0.5] MODEL -- [partition options]
e.g.   bench/partition_threads.py ../shared/models/paper/fertility.obj -- --theta 160 --seed 2 \\
           --size 150 --tolerance paper --threads 2
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TICKS = os.sysconf("SC_CLK_TCK")


def thread_seconds(pid):
    """CPU seconds (user + system) of each live thread of the process, by thread id."""
    seconds = {}
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except FileNotFoundError:
        return seconds
    for tid in tids:
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as stat:
                fields = stat.read().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError):
            continue  # the thread ended between the listing and the read
        seconds[int(tid)] = (int(fields[11]) + int(fields[12])) / TICKS
    return seconds


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cli", default=os.path.join(ROOT, "build", "cli", "splitprint"))
    parser.add_argument("--interval", type=float, default=0.5)
    parser.add_argument("model")
    parser.add_argument("options", nargs=argparse.REMAINDER)
    a = parser.parse_args()
    options = a.options[1:] if a.options[:1] == ["--"] else a.options
    with tempfile.TemporaryDirectory() as out:
        proc = subprocess.Popen([a.cli, "partition", a.model, *options, "--out", os.path.join(out, "parts")],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        start = last_time = time.monotonic()
        last = {}
        rows = []
        while proc.poll() is None:
            time.sleep(a.interval)
            now = time.monotonic()
            current = thread_seconds(proc.pid)
            span = now - last_time
            # A thread first seen here ran since the last sample at most.
            busy = {tid: (s - last.get(tid, 0.0)) / span for tid, s in current.items()}
            if current:
                rows.append((now - start, span, busy))
            last, last_time = current, now
        stderr = proc.stderr.read()
    if proc.returncode != 0:
        sys.exit(f"partition failed ({proc.returncode}): {stderr.strip().splitlines()[-1] if stderr else ''}")
    print(f"{' '.join([os.path.basename(a.model), *options])}: {time.monotonic() - start:.1f} s\n")
    print("| s | cores busy | busiest threads (cores) |")
    print("|---|---|---|")
    levels = {"< 1.25": 0.0, "1.25-1.75": 0.0, ">= 1.75": 0.0}
    for at, span, busy in rows:
        total = sum(busy.values())
        top = sorted(busy.values(), reverse=True)[:3]
        print(f"| {at:.1f} | {total:.2f} | {' '.join(f'{b:.2f}' for b in top)} |")
        key = "< 1.25" if total < 1.25 else "1.25-1.75" if total < 1.75 else ">= 1.75"
        levels[key] += span
    print("\n| cores busy | seconds |")
    print("|---|---|")
    for key, seconds in levels.items():
        print(f"| {key} | {seconds:.1f} |")


if __name__ == "__main__":
    main()
