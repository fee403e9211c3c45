#!/usr/bin/env python3
"""Time-step convergence of soft-robot simulations: each robot simulated by `evovox simulate`
at the default step fraction (or --fraction F) and at half of it; prints both displacements and
their relative change. A fitness that changes by more than a few per cent with the integrator
step is not a measurement (docs/soft-robots.md, "Time-step convergence").

    python3 scripts/timestep_convergence.py ROBOT.vxa|ROBOT.json... [--fraction 0.45] [--physics voxelyze]
        [--evovox build/cli/evovox] [-- extra simulate options]
"""
import argparse
import json
import subprocess
import sys


def displacement(evovox, robot, fraction, physics, extra):
    command = [evovox, "simulate", robot, "--json", "--dt-fraction", str(fraction)] + extra
    if physics:
        command += ["--physics", physics]
    out = subprocess.run(command, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(command)} failed:\n{out.stdout}{out.stderr}")
    result = json.loads(out.stdout)
    return result["displacement_voxels"], result["time_step_s"]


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
    parser.add_argument("--evovox", default="build/cli/evovox")
    args = parser.parse_args(argv)
    print(f"{'robot':40s} {'dt (s)':>10s} {'displacement':>13s} {'at dt/2':>10s} {'change':>8s}")
    worst = 0.0
    for robot in args.robots:
        d1, dt = displacement(args.evovox, robot, args.fraction, args.physics, extra)
        d2, _ = displacement(args.evovox, robot, args.fraction / 2, args.physics, extra)
        change = abs(d1 - d2) / max(abs(d2), 1e-12)
        worst = max(worst, change)
        print(f"{robot[-40:]:40s} {dt:10.3g} {d1:13.4f} {d2:10.4f} {100 * change:7.2f}%")
    print(f"largest change: {100 * worst:.2f} %")


if __name__ == "__main__":
    main()
