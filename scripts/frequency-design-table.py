#!/usr/bin/env python3
"""Tables for docs/frequency-design.md from the runs of scripts/frequency-design-evidence.sh.

Usage: python3 scripts/frequency-design-table.py OUT_DIR
Prints markdown: per target profile, each method's weighted squared error, modal solves and
wall time; how often each method beats NEAT; and writes OUT_DIR/methods.csv, other-runs.csv
(the 3-D beam, the blade, the quadratic-weighting runs) and quadratic-profiles.csv.
"""
import csv
import json
import os
import statistics
import sys

out = sys.argv[1]
methods = [m for m in ("neat", "gradient", "hybrid", "lsq") if os.path.isdir(os.path.join(out, m))]


def load(method, profile):
    path = os.path.join(out, method, f"profile-{profile}", "summary.json")
    if not os.path.exists(path):
        return None
    s = json.load(open(path))
    seconds = s.get("wall_seconds_this_session", 0.0)
    return {
        "loss": 1.0 / s["best_fitness"],
        "solves": s["evaluations"],
        "seconds": seconds,
        "errors": [abs(m["relative_error"]) for m in s["modes"]],
        "continuous": s.get("reachability", {}).get("best_continuous_loss"),
    }


rows = []
for p in range(1, 17):
    row = {"profile": p}
    for m in methods:
        r = load(m, p)
        if r:
            row[m] = r
    rows.append(row)

print("| profile | " + " | ".join(f"{m} error (solves, s)" for m in methods) + " |")
print("| --- |" + " --- |" * len(methods))
for row in rows:
    cells = []
    for m in methods:
        r = row.get(m)
        cells.append("-" if not r else f"{r['loss']:.4g} ({r['solves']}, {r['seconds']:.1f})")
    print(f"| {row['profile']} | " + " | ".join(cells) + " |")
print()
for m in methods:
    losses = [row[m]["loss"] for row in rows if m in row]
    solves = [row[m]["solves"] for row in rows if m in row]
    seconds = [row[m]["seconds"] for row in rows if m in row]
    if not losses:
        continue
    line = (f"- {m}: median weighted squared error {statistics.median(losses):.4g} "
            f"(range {min(losses):.4g} .. {max(losses):.4g}), median {statistics.median(solves):.0f} modal solves "
            f"(max {max(solves)}), median {statistics.median(seconds):.1f} s (max {max(seconds):.1f} s)")
    if m != "neat" and "neat" in methods:
        both = [row for row in rows if m in row and "neat" in row]
        wins = sum(1 for row in both if row[m]["loss"] < row["neat"]["loss"])
        ratio = [row[m]["solves"] / row["neat"]["solves"] for row in both]
        line += f"; lower than NEAT on {wins} of {len(both)} profiles, with {max(ratio):.3f} of its solves at most"
    if m != "neat":
        cont = [(row[m]["continuous"], row[m]["loss"]) for row in rows if m in row and row[m]["continuous"] is not None]
        below = sum(1 for c, l in cont if c <= l)
        line += f"; continuous optimum at or below the printable layout on {below} of {len(cont)}"
    print(line)

with open(os.path.join(out, "methods.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["profile", "method", "weighted_squared_error", "modal_solves", "wall_seconds", "continuous_loss"] +
               [f"abs_error_mode_{i}" for i in range(1, 11)])
    for row in rows:
        for m in methods:
            r = row.get(m)
            if r:
                w.writerow([row["profile"], m, r["loss"], r["solves"], r["seconds"], r["continuous"]] + r["errors"])


# The other runs: the 3-D beam, the blade, and the quadratic-weighting first-mode experiments
# (every run directory with a summary.json under them), written to OUT_DIR/other-runs.csv with
# the first-mode summary printed.
def other_runs():
    found = []
    for name in sorted(os.listdir(out)):
        top = os.path.join(out, name)
        if name in methods or name == "quadratic-profiles" or not os.path.isdir(top):
            continue
        if os.path.exists(os.path.join(top, "summary.json")):
            found.append(name)
        for sub in sorted(os.listdir(top), key=lambda s: (len(s), s)):
            if os.path.exists(os.path.join(top, sub, "summary.json")):
                found.append(f"{name}/{sub}")
    return found


with open(os.path.join(out, "other-runs.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["run", "weighted_squared_error", "modal_solves", "wall_seconds", "continuous_loss"] +
               [f"error_mode_{i}" for i in range(1, 11)])
    first_mode = {}
    for run in other_runs():
        s = json.load(open(os.path.join(out, run, "summary.json")))
        errors = [m["relative_error"] for m in s["modes"]]
        w.writerow([run, 1.0 / s["best_fitness"], s["evaluations"], round(s.get("wall_seconds_this_session", 0.0), 1),
                    s.get("reachability", {}).get("best_continuous_loss", "")] + errors)
        if run.startswith("quadratic") and "/" in run:
            first_mode.setdefault(run.split("/")[0], []).append(abs(errors[0]) * 100)
print()
for group, values in first_mode.items():
    print(f"- {group}: first-mode error over {len(values)} runs mean {statistics.mean(values):.3f} %, "
          f"median {statistics.median(values):.3f} %, range {min(values):.4f} .. {max(values):.4f} %, "
          f"{sum(v < 0.106 for v in values)} below the seed's 0.106 %")


# The quadratic weighting on every profile, one run each: OUT_DIR/quadratic-profiles.csv.
profiles_dir = os.path.join(out, "quadratic-profiles")
if os.path.isdir(profiles_dir):
    with open(os.path.join(out, "quadratic-profiles.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["profile_seed", "first_mode_error_percent", "continuous_first_mode_error_percent",
                    "weighted_squared_error", "continuous_weighted_squared_error", "modal_solves"])
        values = []
        for p in range(1, 17):
            path = os.path.join(profiles_dir, f"profile-{p}", "summary.json")
            if not os.path.exists(path):
                continue
            s = json.load(open(path))
            reach = s["reachability"]
            first = abs(s["modes"][0]["relative_error"]) * 100
            values.append(first)
            w.writerow([p, f"{first:.4f}", f"{abs(reach['continuous_objectives']['error_mode_1']) * 100:.4f}",
                        f"{1.0 / s['best_fitness']:.6g}", f"{reach['best_continuous_loss']:.6g}", s["evaluations"]])
    if values:
        print(f"- quadratic-profiles: first-mode error over {len(values)} profiles mean {statistics.mean(values):.3f} %, "
              f"median {statistics.median(values):.3f} %, {sum(v < 0.106 for v in values)} below the seed's 0.106 %")
