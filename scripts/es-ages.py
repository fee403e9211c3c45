#!/usr/bin/env python3
"""Chapter 5's and 6.3.2's measures over `evovox robot --engine es` runs: for each treatment
directory (a --runs output, seed-N/ages.csv inside), the median across runs of the best robot's
body age (generations since its body last changed enough) and of the generations since the best
ever improved (stagnation), at a few generations.

    python3 scripts/es-ages.py PROTECTED_DIR UNPROTECTED_DIR [--every 25]
"""
import argparse
import csv
import os
import statistics
import sys


def load(directory):
    runs = []
    for name in sorted(os.listdir(directory)):
        path = os.path.join(directory, name, "ages.csv")
        if not os.path.isfile(path):
            continue
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        runs.append([(int(r["best_body_age"]), int(r["generations_since_improvement"])) for r in rows])
    if not runs:
        sys.exit(f"{directory}: no seed-*/ages.csv (runs of robot --engine es)")
    return runs


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("treatments", nargs="+")
    parser.add_argument("--every", type=int, default=25)
    args = parser.parse_args()
    data = {os.path.basename(os.path.normpath(d)): load(d) for d in args.treatments}
    length = min(len(run) for runs in data.values() for run in runs)
    print("| generation | " + " | ".join(f"{t}: best body age, stagnation (medians of {len(r)} runs)" for t, r in data.items()) + " |")
    print("| --- |" + " --- |" * len(data))
    for g in list(range(0, length, args.every)) + ([length - 1] if (length - 1) % args.every else []):
        cells = []
        for runs in data.values():
            age = statistics.median(run[g][0] for run in runs)
            stagnation = statistics.median(run[g][1] for run in runs)
            cells.append(f"{age:g}, {stagnation:g}")
        print(f"| {g} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
