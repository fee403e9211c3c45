#!/usr/bin/env python3
"""A bounded mutation fuzzer for evovox's parsers and run files.

Takes the seed inputs of tests/fuzz-corpus/, writes mutants of them (byte edits, and for JSON
edits of one value: extreme numbers, wrong types, deep nesting, removed keys, resized arrays),
runs the evovox command that reads each kind, and sorts the outcomes:

  ok        exit 0, or exit 1 / 2 with a message naming the input (the program refused it)
  crash     a signal, or a sanitizer report (AddressSanitizer, UBSan "runtime error", leaks)
  hang      still running after --timeout seconds
  unclear   exit 1 / 2 without the input's name, or with the JSON library's raw text

Every finding is kept under --out with the input, the command and the output, so it can be
replayed. Run it against the sanitizer build (scripts/sanitize.sh --build):

  python3 scripts/fuzz.py --binary build-sanitize/cli/evovox --count 300 --out /tmp/fuzz
  python3 scripts/fuzz.py --kinds layout,stl --count 50          # a few kinds, quick

Same --seed, same mutants. Exit status 1 when anything but "ok" was found.
"""

import argparse
import concurrent.futures
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CORPUS = os.path.join(ROOT, "tests", "fuzz-corpus")

# kind: (seed files or run directories under the corpus, which file of a run is mutated,
#        the command; {in} is the mutated input, {dir} a scratch run directory, {tmp} a scratch path)
KINDS = {
    "layout": (["layout/beam.json"], None, "modes --layout {in} --modes 3 --effective-mass --frf {tmp}.csv --frf-points 20"),
    # The receptance to a point force, the part also free (its rigid mass line).
    "layout-force": (["layout/beam.json"], None,
                     "modes --layout {in} --modes 8 --clamp none --frf {tmp}.csv --frf-points 20 --force-at 0.008,0.002 "
                     "--response-at 0,0"),
    "materials": (["materials/paper-two.json"], None, "modes --shape 6x2 --modes 3 --materials {in}"),
    "graded-layout": (["layout/graded.json"], None,
                      "export {in} --format slices,3mf --dpi-x 100 --dpi-y 100 --layer 0.25mm --out {tmp}"),
    "palette": (["palette/palette.json"], None,
                "export " + os.path.join(CORPUS, "layout/graded.json") +
                " --format slices --dpi-x 100 --dpi-y 100 --layer 0.25mm --palette {in} --out {tmp}"),
    "config-json": (["config/tune.json"], None,
                    "tune --config {in} --generations 2 --population 4 --threads 1 --quiet --out {tmp}"),
    "config-toml": (["config/tune.toml"], None,
                    "tune --config {in} --generations 2 --population 4 --threads 1 --quiet --out {tmp}"),
    "robot-config": (["config/robot.json"], None,
                     "robot --config {in} --generations 1 --population 2 --threads 1 --quiet --out {tmp}"),
    "control-layout": (["layout/robot-with-control.json"], None, "simulate {in} --cycles 1"),
    "recorded-layout": (["layout/robot-with-record.json"], None, "simulate {in}"),
    "graded-modes": (["layout/graded.json"], None, "modes --layout {in} --modes 3 --effective-mass --frf {tmp}.csv --frf-points 20"),
    "closed-loop-layout": (["layout/robot-with-closed-loop.json"], None, "simulate {in} --cycles 1 --settle 0.05"),
    "electro-config": (["config/electro.json"], None,
                       "robot --config {in} --generations 1 --population 2 --threads 1 --quiet --out {tmp}"),
    "targets-csv": (["targets/targets.csv", "targets/targets-table.csv"], None, "profile --shape 8x4 --modes 3 --targets {in}"),
    "targets-json": (["targets/targets.json"], None, "profile --shape 8x4 --modes 3 --targets {in}"),
    "measured": (["measured/measured.txt", "measured/measured-modes.csv"], None,
                 "calibrate --layout " + os.path.join(CORPUS, "layout/beam.json") + " --measured {in} --fit E --out {tmp}.json"),
    # A measured response: evovox's own receptance, and an analyser's magnitude/phase export.
    "frf": (["frf/hammer.csv"], None, "modal-fit {in} --out {tmp}.csv --write-model {tmp}-model.csv"),
    "frf-analyser": (["frf/analyser.csv"], None,
                     "modal-fit {in} --quantity accelerance --mode-numbers 1,2,4 --out {tmp}.csv"),
    # A response fitted with another on the same grid (the other, unmutated, is the beam's
    # response at another point), their shapes written; and the shapes calibrate pairs by MAC.
    "frf-several": (["frf/beam-point-a.csv"], None,
                    "modal-fit {in} " + os.path.join(CORPUS, "frf/beam-point-b.csv") +
                    " --response-at 0.008,0.004:y --response-at 0.004,0.004:y --shapes {tmp}.csv --out {tmp}-modes.csv"),
    "shapes": (["shapes/beam-shapes.csv"], None,
               "calibrate --layout " + os.path.join(CORPUS, "layout/beam.json") + " --shapes {in} --fit E --out {tmp}.json"),
    # The same shapes' constants weighing the part (the hammer at the free end's top corner).
    "shapes-weighed": (["shapes/beam-shapes.csv"], None,
                       "calibrate --layout " + os.path.join(CORPUS, "layout/beam.json") +
                       " --shapes {in} --fit E,density --reference-at 0.008,0.004:y --out {tmp}.json"),
    # Another tool's file, and one evovox wrote (its Evovox block: settling, model, revision).
    "vxa": (["vxa/robot.vxa", "vxa/evovox-revision.vxa"], None, "simulate {in} --cycles 1"),
    # Without --cycles: the file's stop time (0.5 s, two cycles) sets what is measured.
    "vxa-stop": (["vxa/short-stop.vxa"], None, "simulate {in}"),
    "stl": (["mesh/beam_stiff.stl", "mesh/ascii_soft.stl"], None, "voxelize {in} --resolution 6 --out {tmp}.json"),
    "obj": (["mesh/cube.obj"], None, "voxelize {in} --resolution 6 --out {tmp}.json"),
    "off": (["mesh/cube.off"], None, "voxelize {in} --resolution 6 --out {tmp}.json"),
    "ply": (["mesh/cube.ply"], None, "voxelize {in} --resolution 6 --out {tmp}.json"),
    "checkpoint-cppn": (["runs/tune-cppn"], "checkpoint.json", "tune --resume {dir} --generations 3 --threads 1 --quiet"),
    "checkpoint-direct": (["runs/tune-direct"], "checkpoint.json", "tune --resume {dir} --generations 3 --threads 1 --quiet"),
    "checkpoint-gradient": (["runs/tune-gradient"], "checkpoint.json", "tune --resume {dir} --threads 1 --quiet"),
    "checkpoint-hybrid": (["runs/tune-hybrid"], "checkpoint.json", "tune --resume {dir} --threads 1 --quiet"),
    "checkpoint-robot": (["runs/robot-cppn"], "checkpoint.json", "robot --resume {dir} --generations 3 --threads 1 --quiet"),
    "checkpoint-es": (["runs/robot-es"], "checkpoint.json", "robot --resume {dir} --generations 3 --threads 1 --quiet"),
    "checkpoint-es-closed": (["runs/robot-es-closed"], "checkpoint.json",
                             "robot --resume {dir} --generations 3 --threads 1 --quiet"),
    "run-config": (["runs/tune-cppn"], "config.json", "tune --resume {dir} --generations 3 --threads 1 --quiet"),
    "stats": (["runs/tune-cppn"], "generations.csv", "stats {dir} " + os.path.join(CORPUS, "runs/tune-cppn-2") + " --no-plot --out {tmp}"),
    "stats-summary": (["runs/tune-cppn"], "summary.json", "stats {dir} " + os.path.join(CORPUS, "runs/tune-cppn-2") + " --no-plot --out {tmp}"),
    # A walking run's summary (its champion's step search), compared at the converged step.
    "stats-walking": (["runs/robot-walk"], "summary.json",
                      "stats {dir} " + os.path.join(CORPUS, "runs/robot-walk-2") + " --at-converged-step --no-plot --out {tmp}"),
}

EXTREMES = ["0", "-1", "1", "2", "-2147483649", "2147483648", "4294967304", "9223372036854775808", "1e400",
            "-1e400", "1e-320", "1e308", "-0", "0.5", "nan", "inf", "3.0", "1e9", "-1e9", "65537"]

SANITIZER = re.compile(r"AddressSanitizer|LeakSanitizer|runtime error:|UndefinedBehaviorSanitizer")


def mutate_bytes(data, rng):
    data = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(6)
        if not data:
            data += b"0"
        pos = rng.randrange(len(data))
        if op == 0:
            data[pos] = rng.randrange(256)
        elif op == 1:
            del data[pos:pos + rng.randint(1, 16)]
        elif op == 2:
            data[pos:pos] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
        elif op == 3:  # a number replaced by an extreme one
            text = data.decode("latin-1")
            numbers = list(re.finditer(r"-?\d+(\.\d+)?([eE][-+]?\d+)?", text))
            if numbers:
                m = rng.choice(numbers)
                text = text[:m.start()] + rng.choice(EXTREMES) + text[m.end():]
                data = bytearray(text.encode("latin-1"))
        elif op == 4:  # a chunk repeated
            end = min(len(data), pos + rng.randint(1, 64))
            data[pos:pos] = data[pos:end] * rng.randint(1, 50)
        else:
            data = data[:pos]  # truncated
    return bytes(data)


def json_nodes(doc, path=()):
    yield path, doc
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from json_nodes(v, path + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from json_nodes(v, path + (i,))


def mutate_json(data, rng):
    try:
        doc = json.loads(data)
    except ValueError:
        return mutate_bytes(data, rng)
    nodes = list(json_nodes(doc))
    path, value = rng.choice(nodes)
    replacements = [None, -1, 0, 4294967304, 2 ** 63, 1e308, -1e308, 1e-320, "x", "", [], {}, True, 0.5, -2147483000,
                    [[[[[[[[]]]]]]]]]
    op = rng.randrange(5)
    if op == 0 or not path:
        new = rng.choice(replacements)
    elif op == 1 and isinstance(value, list) and value:
        new = value[: rng.randrange(len(value))] if rng.random() < 0.5 else value + value[: rng.randint(1, 3)]
    elif op == 2 and isinstance(value, (int, float)) and not isinstance(value, bool):
        new = rng.choice([value + 1, value - 1, -value, value * 1000, value * 1e300 if value else 1e300])
    elif op == 3:
        new = "__delete__"
    else:
        new = rng.choice(replacements)
    if not path:
        doc = new if new != "__delete__" else {}
    else:
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        if new == "__delete__":
            del parent[path[-1]]
        else:
            parent[path[-1]] = new
    text = json.dumps(doc)
    text = text.replace("1e+308", rng.choice(["1e+308", "1e400"]))
    if rng.random() < 0.05:  # deep nesting somewhere
        text = text.replace("[]", "[" * 100000 + "]" * 100000, 1)
    return text.encode()


def classify(code, output, names):
    if SANITIZER.search(output) or code == 99 or code < 0 or code > 2:
        return "crash"
    if code == 0:
        return "ok"
    if "json.exception" in output or not any(n in output for n in names):
        return "unclear"
    return "ok"


def one_case(args, kind, index, seed_input=None):
    """A mutant of one of the kind's seed inputs; with `seed_input`, that seed itself, unmutated,
    which must be accepted (exit 0): a seed the program refuses tests only that refusal, so a
    corpus that no longer fits the program (a new limit, a renamed field) is a finding, "stale"."""
    rng = random.Random(f"{args.seed}:{kind}:{index}")
    seeds, run_file, command = KINDS[kind]
    seed = seed_input or rng.choice(seeds)
    scratch = tempfile.mkdtemp(prefix=f"evovox-fuzz-{kind}-")
    try:
        source = os.path.join(CORPUS, seed)
        if run_file:
            run_dir = os.path.join(scratch, "run")
            shutil.copytree(source, run_dir)
            target = os.path.join(run_dir, run_file)
        else:
            run_dir = os.path.join(scratch, "run")
            target = os.path.join(scratch, "input" + os.path.splitext(seed)[1])
            shutil.copy(source, target)
        with open(target, "rb") as f:
            data = f.read()
        if not seed_input:
            is_json = target.endswith(".json")
            mutant = mutate_json(data, rng) if is_json and rng.random() < 0.7 else mutate_bytes(data, rng)
            with open(target, "wb") as f:
                f.write(mutant)
        line = command.format(**{"in": target, "dir": run_dir, "tmp": os.path.join(scratch, "out")})
        env = dict(os.environ)
        env.setdefault("ASAN_OPTIONS", "halt_on_error=1:detect_leaks=1:exitcode=99")
        env.setdefault("UBSAN_OPTIONS", "halt_on_error=1:print_stacktrace=1:exitcode=99")
        env.setdefault("LSAN_OPTIONS", f"suppressions={os.path.join(HERE, 'sanitize-leaks.supp')}:print_suppressions=0")
        began = time.monotonic()
        try:
            done = subprocess.run([args.binary] + line.split(), capture_output=True, timeout=args.timeout, env=env)
            output = (done.stdout + done.stderr).decode("utf-8", "replace")
            verdict = classify(done.returncode, output, [target, run_dir, os.path.basename(target)])
            code = done.returncode
            if seed_input and verdict == "ok" and code != 0:
                verdict = "stale"
        except subprocess.TimeoutExpired as e:
            output = ((e.stdout or b"") + (e.stderr or b"")).decode("utf-8", "replace")
            verdict, code = "hang", None
        seconds = time.monotonic() - began
        if verdict != "ok":
            keep = os.path.join(args.out, f"{verdict}-{kind}-{'seed-' + str(-index) if seed_input else index}")
            os.makedirs(keep, exist_ok=True)
            shutil.copy(target, os.path.join(keep, os.path.basename(target)))
            with open(os.path.join(keep, "report.txt"), "w") as f:
                f.write(f"kind: {kind}\nseed input: {seed}\nexit: {code}\ncommand: evovox {line}\n\n{output[-20000:]}")
        return kind, verdict, seconds, code == 0
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--binary", default=os.path.join(ROOT, "build-sanitize", "cli", "evovox"))
    parser.add_argument("--kinds", default=",".join(KINDS), help="comma-separated, of: " + ", ".join(KINDS))
    parser.add_argument("--count", type=int, default=300, help="mutants per kind")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds before a run counts as a hang")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", default="fuzz-findings")
    args = parser.parse_args()
    kinds = [k for k in args.kinds.split(",") if k]
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        parser.error("unknown kind(s): " + ", ".join(unknown))
    if not os.path.exists(args.binary):
        parser.error(f"{args.binary}: no such program (build it with scripts/sanitize.sh --build)")
    os.makedirs(args.out, exist_ok=True)
    began = time.monotonic()
    tally = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(one_case, args, k, i) for k in kinds for i in range(args.count)]
        # Every seed input as it is, first of all (index -1, -2, ...: not counted as mutants).
        futures += [pool.submit(one_case, args, k, -(j + 1), seed) for k in kinds for j, seed in enumerate(KINDS[k][0])]
        for future in concurrent.futures.as_completed(futures):
            kind, verdict, seconds, accepted = future.result()
            entry = tally.setdefault(kind, {"ok": 0, "crash": 0, "hang": 0, "unclear": 0, "seconds": 0.0, "accepted": 0,
                                            "stale": 0})
            entry[verdict] += 1
            entry["accepted"] += accepted
            entry["seconds"] += seconds
    # "accepted": exit 0 (the mutant was still a valid input); the other "ok" runs were refused.
    # "stale": a seed input itself refused (the runs include the kind's seeds, run unmutated).
    print(f"{'kind':20} {'runs':>5} {'ok':>5} {'accepted':>8} {'crash':>5} {'hang':>5} {'unclear':>7} {'stale':>5} {'s/run':>6}")
    bad = 0
    for kind in kinds:
        e = tally[kind]
        runs = e["ok"] + e["crash"] + e["hang"] + e["unclear"] + e["stale"]
        bad += runs - e["ok"]
        print(f"{kind:20} {runs:5d} {e['ok']:5d} {e['accepted']:8d} {e['crash']:5d} {e['hang']:5d} {e['unclear']:7d} "
              f"{e['stale']:5d} {e['seconds'] / runs:6.2f}")
    print(f"{sum(len(range(args.count)) for _ in kinds)} mutants in {time.monotonic() - began:.0f} s; "
          f"{bad} findings in {args.out}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
