#!/usr/bin/env python3
"""The secondary tests of the chapter-6 confirmation (docs/evidence/es/5x5x5/confirmation-plan.md),
made with SciPy's Mann-Whitney U, independent of evovox's own, once all 16 runs have finished:

  - seeds 9-16 at the run's step: the primary test again (a check on `evovox stats`),
  - seeds 9-16 at half the step (each champion's `best_time_step_check`),
  - seeds 1-16 pooled, both ways: the exploratory seeds 1-8 from their per-run values
    (docs/evidence/es/5x5x5/exploratory-1000.csv; their run directories were lost), 9-16 from
    OUT's run directories.

One-sided, protected better; exact where no two values tie, else the normal approximation.
Refuses to run while any of the 16 runs is unfinished: the plan allows one look.

    /usr/bin/python3 scripts/protection-pooled.py OUT [--exploratory CSV]   (Debian: python3-scipy)
"""
import argparse
import csv
import json
import os
import statistics
import sys

from scipy.stats import mannwhitneyu

SEEDS = range(9, 17)
TREATMENTS = ("protected", "unprotected")


def confirmation_values(out):
    values = {t: {"step": [], "half": []} for t in TREATMENTS}
    missing = []
    for treatment in TREATMENTS:
        for seed in SEEDS:
            path = os.path.join(out, treatment, f"seed-{seed}", "summary.json")
            if not os.path.isfile(path):
                missing.append(path)
                continue
            with open(path) as f:
                summary = json.load(f)
            check = summary.get("best_time_step_check", {})
            if not check.get("completed", False):
                sys.exit(f"{path}: best_time_step_check.completed is not true; no half-step value")
            try:
                values[treatment]["step"].append(float(summary["best_displacement_voxels"]))
                values[treatment]["half"].append(float(check["half_step_displacement_voxels"]))
            except (KeyError, TypeError, ValueError) as e:
                sys.exit(f"{path}: field {e} missing or not a number")
    if missing:
        sys.exit("not all 16 runs have finished (the plan allows one look, at the end); missing:\n  "
                 + "\n  ".join(missing))
    return values


def exploratory_values(path):
    values = {t: {"step": [], "half": []} for t in TREATMENTS}
    with open(path) as f:
        for line, row in enumerate(csv.DictReader(f), start=2):
            try:
                treatment = row["treatment"]
                if treatment not in values:
                    sys.exit(f"{path}:{line}: treatment '{treatment}' is not one of {', '.join(TREATMENTS)}")
                values[treatment]["step"].append(float(row["best_displacement_voxels"]))
                values[treatment]["half"].append(float(row["half_step_displacement_voxels"]))
            except (KeyError, TypeError, ValueError) as e:
                sys.exit(f"{path}:{line}: field {e} missing or not a number")
    return values


def test(protected, unprotected):
    tied = len(set(protected + unprotected)) < len(protected) + len(unprotected)
    method = "asymptotic" if tied else "exact"
    r = mannwhitneyu(protected, unprotected, alternative="greater", method=method)
    return r.statistic, r.pvalue, method


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="the confirmation's OUT directory (protected/seed-K, unprotected/seed-K)")
    parser.add_argument("--exploratory", default=os.path.join(here, "..", "docs", "evidence", "es", "5x5x5",
                                                              "exploratory-1000.csv"))
    args = parser.parse_args()
    confirmation = confirmation_values(args.out)
    exploratory = exploratory_values(args.exploratory)
    print("| runs | measured at | protected median | unprotected median | U | p one-sided | method |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for label, sets in (("seeds 9-16", [confirmation]), ("seeds 1-16 pooled", [exploratory, confirmation])):
        for key, where in (("step", "run's step"), ("half", "half step")):
            p = [v for s in sets for v in s["protected"][key]]
            u = [v for s in sets for v in s["unprotected"][key]]
            statistic, pvalue, method = test(p, u)
            print(f"| {label} ({len(p)} + {len(u)}) | {where} | {statistics.median(p):.1f} | {statistics.median(u):.1f} | "
                  f"{statistic:g} | {pvalue:.3g} | {method} |")


if __name__ == "__main__":
    main()
