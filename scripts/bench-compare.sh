#!/usr/bin/env bash
# Interleaved benchmark comparison of two builds of evovox (for instance main before and after a
# change): runs bench_modal, bench_softbody and bench_tune from OLD and NEW in turn, REPS times,
# and prints each benchmark's median real time per build and the ratio NEW / OLD. Interleaving
# spreads the host's noise over both builds alike.
#   bash scripts/bench-compare.sh OLD_BUILD_DIR NEW_BUILD_DIR [REPS]
set -euo pipefail
old=$1 new=$2 reps=${3:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() {  # build label rep
  local b=$1 label=$2 rep=$3
  taskset -c 1 "$b/bench/bench_modal" --benchmark_filter='BM_Beam40x10_Q8$|FrequenciesOnly|40x10x4_H20' \
    --benchmark_min_time=1 --benchmark_format=json >"$work/$label-modal-$rep.json" 2>/dev/null
  taskset -c 1 "$b/bench/bench_softbody" --benchmark_filter=Filled --benchmark_min_time=1 \
    --benchmark_format=json >"$work/$label-softbody-$rep.json" 2>/dev/null
  "$b/bench/bench_tune" --benchmark_filter='DefaultTuningGeneration/2|Decode' --benchmark_min_time=2 \
    --benchmark_format=json >"$work/$label-tune-$rep.json" 2>/dev/null
}
for rep in $(seq 1 "$reps"); do
  run "$old" old "$rep"
  run "$new" new "$rep"
done
python3 - "$work" <<'PY'
import glob, json, statistics, sys
work = sys.argv[1]
times = {}
for label in ("old", "new"):
    for path in sorted(glob.glob(f"{work}/{label}-*.json")):
        for b in json.load(open(path))["benchmarks"]:
            scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]
            times.setdefault(b["name"], {}).setdefault(label, []).append(b["real_time"] * scale)
print(f"{'benchmark':48s} {'old ms':>10s} {'new ms':>10s} {'new/old':>8s}  runs")
for name, t in times.items():
    o, n = statistics.median(t["old"]), statistics.median(t["new"])
    print(f"{name:48s} {o:10.4f} {n:10.4f} {n / o:8.3f}  {len(t['old'])}+{len(t['new'])}")
PY
