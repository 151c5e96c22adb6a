#!/usr/bin/python3
"""Compares `splitprint partition` builds whose searches differ (other random sequences, other
choices) on seeds of their own: docs/RESULTS.md's seeds 1-3 have seen every change kept so far, so
a build that searches differently looks worse there by chance alone. For each model and seed, every
build runs once at the same θcrit and budget; the table gives each build's parts and seconds (as
partition_speed.py counts them: wall time with two threads or more) summed over the seeds, and how
many runs made fewer or more parts than the first build.

usage: bench/partition_ab.py --cli OLD --cli NEW [--models fertility,helix,...] [--theta 150]
                             [--cuts 1000] [--seeds 11,12,13] [--tolerance paper] [--threads 2]
"""
import argparse
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from partition_speed import SHARED, run  # noqa: E402  (one partition run, timed, and its parts)

MODELS = "fertility,hands,helix,homer,horse,knot,octopus,sculpture,tree"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cli", action="append", required=True, help="a splitprint binary (give two or more)")
    ap.add_argument("--models", default=MODELS)
    ap.add_argument("--theta", type=float, default=150)
    ap.add_argument("--cuts", type=int, default=1000)
    ap.add_argument("--seeds", default="11,12,13")
    ap.add_argument("--tolerance", default="paper", choices=["strict", "paper"])
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    if len(a.cli) < 2:
        ap.error("give --cli at least twice")
    seeds = [int(s) for s in a.seeds.split(",")]
    names = [os.path.basename(c) for c in a.cli]
    print(f"θcrit {a.theta:g}°, {a.cuts} cuts, seeds {a.seeds}, {a.tolerance} tolerance, {a.threads} threads; "
          "parts and seconds summed over the seeds")
    print("| model | " + " | ".join(f"{n} parts | {n} s" for n in names) + " | " +
          " | ".join(f"{n}: fewer / more" for n in names[1:]) + " |")
    print("|---" * (1 + 3 * len(names) - 1) + "|")
    totals = [[0, 0.0] for _ in names]
    changes = [[0, 0] for _ in names[1:]]
    with tempfile.TemporaryDirectory(prefix="partition-ab-") as tmp:
        for model in a.models.split(","):
            path = os.path.join(SHARED, "models", "paper", model + ".obj")
            row = [[0, 0.0] for _ in names]
            row_changes = [[0, 0] for _ in names[1:]]
            for seed in seeds:
                found = []
                for i, cli in enumerate(a.cli):
                    seconds, written = run(cli, path, argparse.Namespace(**{**vars(a), "seed": seed}),
                                           os.path.join(tmp, f"{model}-{seed}-{i}"))
                    if written is None:
                        print(f"{names[i]}: no partition of {model} with seed {seed}", file=sys.stderr)
                        return 1
                    parts = len(written)
                    found.append(parts)
                    row[i][0] += parts
                    row[i][1] += seconds
                for j, parts in enumerate(found[1:]):
                    row_changes[j][0] += parts < found[0]
                    row_changes[j][1] += parts > found[0]
            for i in range(len(names)):
                totals[i][0] += row[i][0]
                totals[i][1] += row[i][1]
            for j in range(len(changes)):
                changes[j][0] += row_changes[j][0]
                changes[j][1] += row_changes[j][1]
            print(f"| {model} | " + " | ".join(f"{p} | {s:.1f}" for p, s in row) + " | " +
                  " | ".join(f"{f} / {m}" for f, m in row_changes) + " |", flush=True)
    print("| all | " + " | ".join(f"{p} | {s:.1f}" for p, s in totals) + " | " +
          " | ".join(f"{f} / {m}" for f, m in changes) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
