#!/usr/bin/env python3
"""Time-step convergence of soft-robot simulations: each robot simulated by `evovox simulate`
at the default step fraction (or --fraction F) and at half of it; prints both displacements and
their relative change. A fitness that changes by more than a few per cent with the integrator
step is not a measurement (docs/soft-robots.md, "Time-step convergence"). With --ensemble N each
step also simulates N nudged starts (`simulate --ensemble`), and the spread says whether the
robot's gait is stable enough for one run to mean anything. With --fractions F1,F2,... it sweeps:
every robot at every F and F/2, a table of the changes on halving, and the largest change per F
(whether some step meets a tolerance on all the robots); --csv writes every displacement. With
--search it lets `simulate --converge` choose each robot's step (halving from --fraction until
two halvings each change the displacement by less than --tolerance) and tabulates the steps found;
with --ensemble N as well, the search compares each step's ensemble mean instead of its one run.

    python3 scripts/timestep_convergence.py ROBOT.vxa|ROBOT.json... [--fraction 0.45] [--physics voxelyze]
        [--ensemble N] [--evovox build/cli/evovox] [-- extra simulate options]
    python3 scripts/timestep_convergence.py ROBOT... --fractions 0.3,0.2,0.1 [--tolerance 0.02] [--csv OUT.csv]
    python3 scripts/timestep_convergence.py ROBOT... --search [--fraction F] [--tolerance 0.02] [--ensemble N]
        [--csv OUT.csv]
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time


def simulate(evovox, robot, fraction, physics, ensemble, extra):
    command = [evovox, "simulate", robot, "--json", "--dt-fraction", str(fraction)] + extra
    if physics:
        command += ["--physics", physics]
    if ensemble:
        command += ["--ensemble", str(ensemble)]
    out = subprocess.run(command, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(command)} failed:\n{out.stdout}{out.stderr}")
    return json.loads(out.stdout)


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        extra = argv[argv.index("--") + 1:]
        argv = argv[:argv.index("--")]
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("robots", nargs="+")
    parser.add_argument("--fraction", type=float, default=0.45, help="step fraction to test (default 0.45, the default)")
    parser.add_argument("--physics", default="", help="physics model (default: the file's or voxelyze)")
    parser.add_argument("--ensemble", type=int, default=0, help="also N nudged starts at each step (simulate --ensemble)")
    parser.add_argument("--evovox", default="build/cli/evovox")
    parser.add_argument("--fractions", default="", help="sweep: comma-separated step fractions, each against its half")
    parser.add_argument("--tolerance", type=float, default=0.02, help="sweep or search: the change on halving to meet (default 2 %%)")
    parser.add_argument("--csv", default="", help="sweep or search: write one row per simulation (sweep) or robot (search)")
    parser.add_argument("--search", action="store_true", help="let simulate --converge choose each robot's step")
    args = parser.parse_args(argv)
    if args.fractions and args.search:
        sys.exit("--fractions and --search: choose one")
    if args.fractions:
        sys.exit(sweep(args, extra))
    if args.search:
        sys.exit(search(args, extra))
    header = f"{'robot':40s} {'dt (s)':>10s} {'displacement':>13s} {'at dt/2':>10s} {'change':>8s}"
    if args.ensemble:
        header += f" {'ensemble mean':>14s} {'at dt/2':>10s} {'change':>8s} {'spreads':>16s}"
    print(header)
    worst = 0.0
    for robot in args.robots:
        r1 = simulate(args.evovox, robot, args.fraction, args.physics, args.ensemble, extra)
        r2 = simulate(args.evovox, robot, args.fraction / 2, args.physics, args.ensemble, extra)
        d1, d2 = r1["displacement_voxels"], r2["displacement_voxels"]
        change = abs(d1 - d2) / max(abs(d2), 1e-12)
        worst = max(worst, change)
        line = f"{robot[-40:]:40s} {r1['time_step_s']:10.3g} {d1:13.4f} {d2:10.4f} {100 * change:7.2f}%"
        if args.ensemble:
            e1, e2 = r1["ensemble"], r2["ensemble"]
            m1, m2 = e1["mean_voxels"], e2["mean_voxels"]
            spreads = f"{100 * e1['relative_spread']:.2f}%, {100 * e2['relative_spread']:.2f}%"
            line += f" {m1:14.4f} {m2:10.4f} {100 * abs(m1 - m2) / max(abs(m2), 1e-12):7.2f}% {spreads:>16s}"
        print(line)
    print(f"largest change: {100 * worst:.2f} %")


def search(args, extra):
    """Each robot's step chosen by `simulate --converge`; returns 0 when every robot has one, 1
    otherwise."""
    rows = []
    print(f"{'robot':40s} {'converged':>9s} {'fraction':>9s} {'dt (s)':>10s} {'displacement':>13s} {'runs':>5s} "
          f"{'largest change':>15s} {'seconds':>8s}")
    for robot in args.robots:
        command = [args.evovox, "simulate", robot, "--json", "--dt-fraction", str(args.fraction),
                   "--converge", str(args.tolerance)] + extra
        if args.physics:
            command += ["--physics", args.physics]
        if args.ensemble:
            # The search then compares the ensembles' means (simulate --converge --ensemble).
            command += ["--ensemble", str(args.ensemble)]
        start = time.monotonic()
        out = subprocess.run(command, capture_output=True, text=True)
        seconds = time.monotonic() - start
        # Exit 1 with a report is "no step converged"; anything else without one is a failure.
        try:
            report = json.loads(out.stdout)["time_step_convergence"]
        except (ValueError, KeyError):
            sys.exit(f"{' '.join(command)} failed:\n{out.stdout}{out.stderr}")
        trials = report["trials"]
        chosen = report["chosen_trial"]
        fraction = args.fraction / 2 ** chosen if report["converged"] else float("nan")
        largest = max(t["change_on_halving"] for t in trials)
        # What the search compared: the single run's displacement or the ensemble's mean.
        displacement = trials[chosen]["compared_voxels"] if report["converged"] else float("nan")
        rows.append([robot, report["converged"], fraction, report["time_step_s"] if report["converged"] else float("nan"),
                     displacement, len(trials), largest, seconds,
                     " ".join(f"{t['compared_voxels']:.4f}" for t in trials)])
        print(f"{robot[-40:]:40s} {str(report['converged']):>9s} {fraction:9.4g} {rows[-1][3]:10.3g} "
              f"{displacement:13.4f} {len(trials):5d} {100 * largest:14.2f}% {seconds:8.1f}")
    if args.csv:
        with open(args.csv, "w", newline="") as out:
            writer = csv.writer(out)
            writer.writerow(["robot", "converged", "fraction", "time_step_s", "displacement_voxels", "simulations",
                             "largest_change_on_halving", "seconds", "displacements_by_halving"])
            for r in rows:
                writer.writerow([r[0], r[1], f"{r[2]:g}", f"{r[3]:.6g}", f"{r[4]:.6f}", r[5], f"{r[6]:.6f}",
                                 f"{r[7]:.1f}", r[8]])
    missing = [r[0] for r in rows if not r[1]]
    if missing:
        print(f"no step found for {len(missing)} of {len(rows)} robots: " + ", ".join(missing))
        return 1
    print(f"every robot has a step at which {args.tolerance:g} holds on halving")
    return 0


def sweep(args, extra):
    """Each robot at each fraction and its half; returns 0 when some fraction meets the tolerance
    on every robot, 1 otherwise (the table says which)."""
    try:
        fractions = [float(f) for f in args.fractions.split(",")]
    except ValueError:
        sys.exit(f"--fractions: {args.fractions!r} is not a comma-separated list of numbers")
    if not fractions or any(not 0 < f <= 1 for f in fractions):
        sys.exit("--fractions: every fraction must lie in (0, 1]")
    steps = sorted(set(fractions + [f / 2 for f in fractions]), reverse=True)
    runs = {}
    for robot in args.robots:
        for f in steps:
            runs[(robot, f)] = simulate(args.evovox, robot, f, args.physics, 0, extra)
    if args.csv:
        with open(args.csv, "w", newline="") as out:
            writer = csv.writer(out)
            writer.writerow(["robot", "fraction", "time_step_s", "displacement_voxels"])
            for (robot, f), r in runs.items():
                writer.writerow([robot, f"{f:g}", f"{r['time_step_s']:.6g}", f"{r['displacement_voxels']:.6f}"])
    names = [os.path.basename(robot)[-16:] for robot in args.robots]
    print(f"{'fraction':>9s} " + " ".join(f"{n:>16s}" for n in names) + f" {'largest':>8s}")
    met = []
    for f in fractions:
        changes = []
        for robot in args.robots:
            d1 = runs[(robot, f)]["displacement_voxels"]
            d2 = runs[(robot, f / 2)]["displacement_voxels"]
            changes.append(abs(d1 - d2) / max(abs(d2), 1e-12))
        largest = max(changes)
        if largest < args.tolerance:
            met.append(f)
        print(f"{f:9.4g} " + " ".join(f"{100 * c:15.2f}%" for c in changes) + f" {100 * largest:7.2f}%")
    if met:
        print(f"under {100 * args.tolerance:g} % on every robot at: " + ", ".join(f"{f:g}" for f in met))
        return 0
    print(f"no fraction keeps every robot under {100 * args.tolerance:g} % on halving")
    return 1


if __name__ == "__main__":
    main()
