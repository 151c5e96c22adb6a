#!/usr/bin/python3
"""Runs `splitprint partition` over the paper's models (scaled to 150 mm) and the CAD models, checks
every output with ../shared/tools/verify-partition, and writes docs/RESULTS.md next to the paper's
Table 2. The table is rewritten after every run, so an interrupted sweep still records what ran.

usage: bench/partition_results.py [--cli PATH] [--models homer,knot,...] [--thetas 135,150,160]
                                  [--seeds 1,2,3] [--modes strict,paper,strict-noridges] [--cad] [--timeout S]
                                  [--search-end backtrack|budget]
                                  [--out docs/RESULTS.md] [--resume [--rerun]]
Hand-written notes under a "## Notes" heading at the end of OUT are kept when the table is rewritten.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared")
BUDGET = {135: 3000, 150: 1000, 160: 1000}
# The rule each mode runs and verifies with. strict is splitprint's default, which also judges sharp
# ridges; strict-noridges is the strict rule (faces and vertices only), which is what
# verify-partition checks without --paper-tolerance.
MODES = {"paper": ["--tolerance", "paper"],
         "strict": ["--tolerance", "strict"],
         "strict-noridges": ["--tolerance", "strict", "--ridges", "ignore"]}
NOTES_HEADING = "## Notes"


def paper_table():
    """model -> {theta: (seconds, parts or None)} from TABLE2.md."""
    table = {}
    text = open(os.path.join(SHARED, "models", "paper", "TABLE2.md")).read()
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 6 or not cells[5].endswith(".obj"):
            continue
        row = {}
        for theta, cell in zip((135, 150, 160), cells[2:5]):
            m = re.match(r"(\d+):(\d+), (\d+)", cell)
            row[theta] = (int(m[1]) * 60 + int(m[2]), int(m[3])) if m else (None, None)
        table[cells[5][:-4]] = (cells[1], row)
    return table


def run_one(cli, model, theta, seed, mode, timeout, search_end):
    out = tempfile.mkdtemp(prefix="partition-bench-")
    target = os.path.join(out, "parts")
    cmd = [cli, "partition", model, "--theta", str(theta), "--out", target, "--size", "150",
           "--cuts", str(BUDGET.get(theta, 1000)), "--seed", str(seed), "--search-end", search_end] + MODES[mode]
    start = time.monotonic()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"parts": None, "seconds": timeout, "verify": "timeout"}
    seconds = time.monotonic() - start
    if proc.returncode != 0:
        return {"parts": None, "seconds": seconds, "verify": "no result"}
    spec = json.load(open(os.path.join(target, "partition.json")))
    # preview.ply is the scaled input, which is what to_print maps from.
    verify = [os.path.join(SHARED, "tools", "verify-partition"), os.path.join(target, "preview.ply"), target,
              "--theta", str(theta)] + (["--paper-tolerance"] if mode == "paper" else [])
    v = subprocess.run(verify, capture_output=True, text=True)
    subprocess.run(["rm", "-rf", out])
    return {"parts": len(spec["parts"]), "seconds": seconds, "verify": "OK" if v.returncode == 0 else "FAIL",
            "best_found_seconds": spec["stats"].get("best_found_seconds"),
            "stages": spec["stats"].get("stages"),
            "verify_output": v.stdout.strip().splitlines()[-1:]}


def write_results(path, rows, paper, commands):
    lines = ["# Partition results against the paper's Table 2", "",
             "Produced by " + " then ".join("`" + c + "`" for c in commands) +
             " (bench/partition_results.py; raw runs in the .json beside this file). Models scaled to 150 mm longest side;",
             "cut budget 3k at 135°, 1k at 150°/160°; `splitprint partition` default threads (both cores).",
             "parts: min / median over the seeds run; seconds: median wall time of the whole command",
             "(this machine's 2 cores are shared with other work, so times are pessimistic).",
             "mode: paper is `--tolerance paper`; strict is splitprint's default, which also judges sharp ridges;",
             "strict-noridges is `--ridges ignore`, the issue's strict rule (faces and vertices only).",
             "verify: ../shared/tools/verify-partition on every output (--paper-tolerance in paper mode).",
             "best found: median of `stats.best_found_seconds` in partition.json, when the search found the",
             "partition it kept (the rest of the budget found nothing better); '-' for runs from before it was recorded.", "",
             "| model | faces | θcrit | mode | seeds | parts min/median | seconds | best found (s) | verify | paper parts | paper seconds |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (name, theta, mode), runs in rows.items():
        faces, ptab = paper.get(name, ("-", {}))
        psec, pparts = ptab.get(theta, (None, None))
        found = [r["parts"] for r in runs if r["parts"] is not None]
        parts = f"{min(found)} / {statistics.median(found):g}" if found else "none"
        secs = statistics.median(r["seconds"] for r in runs)
        best = best_found(runs)
        verdicts = sorted(set(r["verify"] for r in runs))
        lines.append(f"| {name} | {faces} | {theta} | {mode} | {len(runs)} | {parts} | {secs:.1f} | "
                     f"{'-' if best is None else f'{best:.1f}'} | "
                     f"{', '.join(verdicts)} | {pparts if pparts else 'none' if paper.get(name) else '-'} | "
                     f"{psec if psec is not None else '-'} |")
    lines += summary_lines(rows, paper)
    # Notes written by hand below the table survive the rewrite.
    notes = ""
    if os.path.exists(path):
        old = open(path).read()
        at = old.find("\n" + NOTES_HEADING)
        notes = old[at:] if at >= 0 else ""
    open(path, "w").write("\n".join(lines) + "\n" + notes)


def best_found(runs):
    """Median best_found_seconds over the runs, if every run that found a partition recorded it."""
    found = [r.get("best_found_seconds") for r in runs if r["parts"] is not None]
    if not found or any(b is None for b in found):
        return None
    return statistics.median(found)


def summary_lines(rows, paper):
    """Per mode, over the rows where the paper has a result: parts and time against the paper's."""
    lines = ["", "## Summary (written by the script)", ""]
    for mode in MODES:
        at_most, above, fast, ratios, beyond, best_fast, best_rows = [], [], [], [], [], [], 0
        for (name, theta, m), runs in rows.items():
            psec, pp = paper.get(name, ("-", {}))[1].get(theta, (None, None))
            found = [r["parts"] for r in runs if r["parts"] is not None]
            if m == mode and name in paper and not pp:
                beyond.append(f"{name} {theta}°: {min(found) if found else 'none'}")
            if m != mode or not pp:
                continue
            label = f"{name} {theta}°"
            if found:
                (at_most if min(found) <= pp else above).append(f"{label} ({min(found)}/{pp})")
            ratio = statistics.median(r["seconds"] for r in runs) / psec
            ratios.append(ratio)
            if ratio <= 0.1:
                fast.append(label)
            best = best_found(runs)
            if best is not None:
                best_rows += 1
                if best / psec <= 0.1:
                    best_fast.append(label)
        if not ratios:
            continue
        n = len(ratios)
        lines += [f"- {mode}: fewest parts ≤ the paper's on {len(at_most)} of {n} rows; more on "
                  f"{len(above)}: {', '.join(above) or 'none'} (ours/paper's);",
                  f"  time ≤ 1/10 of the paper's on {len(fast)} of {n} rows ({', '.join(fast) or 'none'}); "
                  f"median time ratio {statistics.median(ratios):.2f}, range {min(ratios):.2f}-{max(ratios):.2f}."]
        if best_rows:
            lines.append(f"  The kept partition was found within 1/10 of the paper's time on {len(best_fast)} of the "
                         f"{best_rows} rows that record it ({', '.join(best_fast) or 'none'}).")
        if beyond:
            lines.append(f"  Where the paper has no result, fewest parts: {', '.join(beyond)}.")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cli", default=os.path.join(ROOT, "build", "cli", "splitprint"))
    ap.add_argument("--models", help="comma-separated names from ../shared/models/paper (default: all; "
                    "--models= with --cad: the CAD models alone)")
    ap.add_argument("--thetas", default="135,150,160")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--modes", default="strict,paper",
                    help="comma-separated, of " + ", ".join(MODES))
    ap.add_argument("--cad", action="store_true", help="also the models in ../shared/models/cad (at 150°)")
    ap.add_argument("--timeout", type=float, default=900)
    ap.add_argument("--search-end", default="backtrack", choices=("backtrack", "budget"),
                    help="passed to splitprint partition (keep one OUT per choice: runs are keyed without it)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "RESULTS.md"))
    ap.add_argument("--resume", action="store_true",
                    help="keep the runs recorded in OUT's .json (skip them, merge the tables); "
                         "lets a sweep be resumed or split into several commands")
    ap.add_argument("--rerun", action="store_true",
                    help="with --resume: run the selected jobs again, replacing their recorded runs "
                         "(after a change that moves their times or parts)")
    ap.add_argument("--render", action="store_true",
                    help="only rewrite OUT from the runs recorded in its .json")
    a = ap.parse_args()
    unknown = [m for m in a.modes.split(",") if m not in MODES]
    if unknown:
        ap.error("unknown mode " + ", ".join(unknown))
    if a.render:
        record = os.path.splitext(a.out)[0] + ".json"
        saved = json.load(open(record))
        write_results(a.out, table_rows(saved["runs"], paper_table()), paper_table(), saved["commands"])
        return
    if a.rerun and not a.resume:
        ap.error("--rerun needs --resume")
    paper = paper_table()
    names = [n for n in a.models.split(",") if n] if a.models is not None else sorted(paper)
    jobs = [(os.path.join(SHARED, "models", "paper", n + ".obj"), n, int(t)) for t in a.thetas.split(",") for n in names]
    if a.cad:
        cad = os.path.join(SHARED, "models", "cad")
        jobs += [(os.path.join(cad, f), os.path.splitext(f)[0], 150) for f in sorted(os.listdir(cad))]
    record = os.path.splitext(a.out)[0] + ".json"
    runs, commands = [], []
    if a.resume and os.path.exists(record):
        saved = json.load(open(record))
        runs, commands = saved["runs"], saved["commands"]
    commands.append("bench/partition_results.py " + " ".join(sys.argv[1:]))
    if a.rerun:
        selected = {(name, theta, mode, int(seed)) for _, name, theta in jobs
                    for mode in a.modes.split(",") for seed in a.seeds.split(",")}
        runs = [r for r in runs if (r["model"], r["theta"], r["mode"], r["seed"]) not in selected]
    done = {(r["model"], r["theta"], r["mode"], r["seed"]) for r in runs}
    for path, name, theta in jobs:
        for mode in a.modes.split(","):
            for seed in a.seeds.split(","):
                if (name, theta, mode, int(seed)) in done:
                    continue
                r = run_one(a.cli, path, theta, int(seed), mode, a.timeout, a.search_end)
                print(f"{name} {theta} {mode} seed {seed}: {r}", flush=True)
                runs.append(dict(r, model=name, theta=theta, mode=mode, seed=int(seed)))
                with open(record, "w") as f:
                    json.dump({"commands": commands, "runs": runs}, f, indent=1)
                write_results(a.out, table_rows(runs, paper), paper, commands)


def table_rows(runs, paper):
    """Runs grouped by (model, θ, mode): paper models by θ as in Table 2, then the CAD models."""
    rows = {}
    order = {t: i for i, t in enumerate((150, 160, 135))}
    for r in sorted(runs, key=lambda r: (r["model"] not in paper, order.get(r["theta"], 9), r["model"],
                                         list(MODES).index(r["mode"]), r["seed"])):
        rows.setdefault((r["model"], r["theta"], r["mode"]), []).append(r)
    return rows


if __name__ == "__main__":
    main()
