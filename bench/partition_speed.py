#!/usr/bin/python3
"""Times `splitprint partition` builds against each other on the same runs: a fixed cut budget and
seed, so builds that search alike make the same cuts; prints a table of the fastest seconds of
several repetitions per build, and whether every build wrote the same parts as the first. With one
search thread (the default) the seconds are user CPU time; with --threads 2 or more, wall time,
which is what using several cores changes.

usage: bench/partition_speed.py --cli OLD --cli NEW [--models fertility,helix,...] [--theta 150]
                                [--cuts 300] [--seed 1] [--tolerance paper] [--repeat 3] [--threads 1]
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared")


def run(cli, model, a, out):
    """Seconds of one partition run (user CPU for one thread, else wall) and its parts (file, volume,
    faces), or None."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
    start = time.monotonic()
    cmd = [cli, "partition", model, "--theta", str(a.theta), "--size", "150", "--cuts", str(a.cuts),
           "--seed", str(a.seed), "--threads", str(a.threads), "--tolerance", a.tolerance, "--out", out]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if a.threads == 1:
        seconds = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - before
    else:
        seconds = time.monotonic() - start
    if proc.returncode != 0:
        return seconds, None
    spec = json.load(open(os.path.join(out, "partition.json")))
    return seconds, [(p["file"], p["volume_mm3"], p["faces"]) for p in spec["parts"]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cli", action="append", required=True, help="a splitprint binary (give two or more)")
    ap.add_argument("--models", default="fertility,hands,helix,knot,octopus,sculpture")
    ap.add_argument("--theta", type=float, default=150)
    ap.add_argument("--cuts", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--tolerance", default="paper", choices=["strict", "paper"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    if len(a.cli) < 2:
        ap.error("give --cli at least twice")
    names = [os.path.basename(c) for c in a.cli]
    threads, clock = ("one thread", "user") if a.threads == 1 else (f"{a.threads} threads", "wall")
    print(f"θcrit {a.theta:g}°, {a.cuts} cuts, seed {a.seed}, {a.tolerance} tolerance, {threads}; "
          f"fastest {clock} seconds of {a.repeat}")
    print("| model | " + " | ".join(names) + " | " + " | ".join(f"{n} / {names[0]}" for n in names[1:]) +
          " | same parts |")
    print("|---" * (2 * len(names) + 1) + "|")
    same_everywhere = True
    with tempfile.TemporaryDirectory(prefix="partition-speed-") as tmp:
        for model in a.models.split(","):
            path = os.path.join(SHARED, "models", "paper", model + ".obj")
            best, parts = [], []
            for i, cli in enumerate(a.cli):
                times = []
                for r in range(a.repeat):
                    seconds, found = run(cli, path, a, os.path.join(tmp, f"{model}-{i}-{r}"))
                    times.append(seconds)
                best.append(min(times))
                parts.append(found)
            same = all(p == parts[0] for p in parts) and parts[0] is not None
            same_everywhere = same_everywhere and same
            ratios = " | ".join(f"{b / best[0]:.2f}" for b in best[1:])
            print(f"| {model} | " + " | ".join(f"{b:.2f}" for b in best) + f" | {ratios} | "
                  f"{'yes' if same else 'NO' if parts[0] is not None else 'no partition'} |", flush=True)
    return 0 if same_everywhere else 1


if __name__ == "__main__":
    sys.exit(main())
