#!/usr/bin/env python3
"""Time-step convergence of soft-robot simulations: each robot simulated by `evovox simulate`
at the default step fraction (or --fraction F) and at half of it; prints both displacements and
their relative change. A fitness that changes by more than a few per cent with the integrator
step is not a measurement (docs/soft-robots.md, "Time-step convergence"). With --ensemble N each
step also simulates N nudged starts (`simulate --ensemble`), and the spread says whether the
robot's gait is stable enough for one run to mean anything.

    python3 scripts/timestep_convergence.py ROBOT.vxa|ROBOT.json... [--fraction 0.45] [--physics voxelyze]
        [--ensemble N] [--evovox build/cli/evovox] [-- extra simulate options]
"""
import argparse
import json
import subprocess
import sys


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
    args = parser.parse_args(argv)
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


if __name__ == "__main__":
    main()
