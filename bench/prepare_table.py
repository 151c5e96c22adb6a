#!/usr/bin/env python3
"""Partitioned vs. supported, like the paper's Table 3: runs `splitprint prepare` on paper models and
prints a markdown table from each job.json (docs/PREPARE.md shows the output and the command).

usage: bench/prepare_table.py [--cli build/cli/splitprint] [--profile profiles/prusa-mk3s.json]
                              [--size 80] [--theta DEG] [--timeout 900] [--out /tmp/prepare-table] [MODEL ...]
MODEL is a name in ../shared/models/paper/ (default: homer horse fertility hands tree) or a path.
"""

import argparse
import json
import pathlib
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parent.parent
PAPER = REPO.parent / "shared" / "models" / "paper"


def model_path(name):
    path = pathlib.Path(name)
    return path if path.suffix else PAPER / (name + ".obj")


def hours(seconds):
    return "?" if seconds is None else f"{seconds / 3600:.2f} h"


def metres(mm):
    return f"{mm / 1000:.2f} m"


def row(name, job, wall):
    plates = job["plates"]
    total = job["total"]
    unsupported = sum(p["analysis"]["unsupported_mm"] for p in plates)
    checked = sum(p["analysis"]["checked_mm"] for p in plates)
    longest = max(p["analysis"]["longest_run_mm"] for p in plates)
    skipped = sum(1 for p in job["parts"] if p["skipped"])
    trimmed = sum(1 for p in job["parts"] if p["base_trim_mm"] > 0)
    s = job.get("supported") or {}
    if s.get("error") or not s:
        supported = ["not sliced", "", "", ""]
    else:
        share = 100 * s["support_contact_area_mm2"] / s["surface_area_mm2"]
        supported = [hours(s["print_time_s"]), metres(s["filament_mm"]), str(s["plates"]),
                     f"{s['support_contact_area_mm2']:.0f} mm² ({share:.1f}%)"]
    parts = f"{len(job['parts'])}" + (f" ({skipped} crumb left out)" if skipped else "")
    attempts = job.get("attempts", [])
    seed = f"{job['partition']['seed']} of {len(attempts)} tried" if attempts else str(job["partition"]["seed"])
    verdict = "yes" if total["support_free"] else "**no**"
    return ([name, parts, seed, str(trimmed), str(total["plates"]), hours(total["print_time_s"]),
             metres(total["filament_mm"]), f"{unsupported:.1f} mm of {checked / 1000:.0f} m, longest {longest:.2f} mm",
             verdict, f"{sum(p['overhang_area_mm2'] for p in job['parts']):.0f} mm²"] + supported + [f"{wall:.0f} s"])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cli", default=str(REPO / "build" / "cli" / "splitprint"))
    parser.add_argument("--profile", default=str(REPO / "profiles" / "prusa-mk3s.json"))
    parser.add_argument("--size", type=float, default=80.0, help="longest side in mm (default 80)")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per model (default 900)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--theta", type=float, help="θcrit in degrees (default: the profile's)")
    parser.add_argument("--out", default="/tmp/prepare-table", help="job folders go here, one per model")
    parser.add_argument("models", nargs="*", default=["homer", "horse", "fertility", "hands", "tree"])
    args = parser.parse_args()

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    header = ["model", "parts", "seed", "trimmed bases", "plates", "time", "filament", "unsupported (analyser)",
              "support-free", "support contact", "time", "filament", "plates", "support contact", "prepare wall time"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name in args.models:
        job_dir = out / pathlib.Path(name).stem
        command = [args.cli, "prepare", str(model_path(name)), "--size", str(args.size), "--profile", args.profile,
                   "--out", str(job_dir), "--threads", str(args.threads)]
        if args.theta:
            command += ["--theta", f"{args.theta:g}"]
        print("+ " + " ".join(command), file=sys.stderr)
        start = time.monotonic()
        child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            _, stderr = child.communicate(timeout=args.timeout)
            failure = None if child.returncode == 0 else (stderr.strip().splitlines() or ["exit " + str(child.returncode)])[-1]
        except subprocess.TimeoutExpired:
            child.terminate()  # prepare cancels and removes its temporary folder
            child.communicate(timeout=120)
            failure = f"no job within {args.timeout:.0f} s"
        wall = time.monotonic() - start
        if failure:
            lines.append(f"| {name} | {failure} |" + " |" * (len(header) - 2))
        else:
            lines.append("| " + " | ".join(row(name, json.loads((job_dir / "job.json").read_text()), wall)) + " |")
        print(lines[-1], file=sys.stderr)
    print(f"Partitioned (left) vs. one piece with support in its best orientation (right); longest side "
          f"{args.size:.0f} mm, profile {pathlib.Path(args.profile).name}"
          + (f", θcrit {args.theta:g}°" if args.theta else "") + ".\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
