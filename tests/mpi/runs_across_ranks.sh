#!/usr/bin/env bash
# `evovox tune --runs K` and `evovox robot --runs K` across MPI ranks write the directory a single
# process writes, file for file (timings and the output path aside), with 2 and 3 ranks; a killed
# rank ends the job with an error exit, not a hang. Run by ctest when the build has MPI: runs_across_ranks.sh EVOVOX.
set -euo pipefail
evovox=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mpi=(mpirun --oversubscribe --allow-run-as-root)
# Under AddressSanitizer (scripts/sanitize.sh) Open MPI's ranks report the allocations its
# plugins keep (ompi_op_base_op_select and frames in plugins unloaded at exit, which no
# suppression can name): leak checks are off here; every other test checks evovox's own.
# (ldd's output read whole first: under pipefail, `ldd | grep -q` fails whenever grep exits at the
# match before ldd has written the rest and ldd dies of SIGPIPE, and the check then missed the
# sanitizer build now and then.)
libraries=$(ldd "$evovox" 2>/dev/null || true)
if [[ "$libraries" == *libasan* ]]; then
  export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0"
  mpi+=(-x ASAN_OPTIONS)
fi
job=(tune --shape 20x5 --modes 4 --population 12 --generations 6 --runs 3 --threads 1 --quiet)

"$evovox" "${job[@]}" --out "$work/single"
for ranks in 2 3; do
  "${mpi[@]}" -np $ranks "$evovox" "${job[@]}" --out "$work/ranks-$ranks"
  for seed in 1 2 3; do
    a="$work/single/seed-$seed"
    b="$work/ranks-$ranks/seed-$seed"
    for f in best.json best_layout.json final_layout.json checkpoint.json best_genome.dot; do
      cmp "$a/$f" "$b/$f" || { echo "FAIL: $ranks ranks, seed $seed: $f differs"; exit 1; }
    done
    # generations.csv without the evaluation and cache counts' neighbours: identical anyway.
    cmp "$a/generations.csv" "$b/generations.csv" || { echo "FAIL: $ranks ranks, seed $seed: generations.csv"; exit 1; }
    diff <(grep -v wall_seconds "$a/summary.json") <(grep -v wall_seconds "$b/summary.json") >/dev/null ||
      { echo "FAIL: $ranks ranks, seed $seed: summary.json differs beyond timings"; exit 1; }
    diff <(grep -v '"out"' "$a/config.json") <(grep -v '"out"' "$b/config.json") >/dev/null ||
      { echo "FAIL: $ranks ranks, seed $seed: config.json differs beyond the output path"; exit 1; }
  done
  echo "ok: $ranks ranks wrote the single-process results"
done

# Robot runs the same way.
robots=(robot --shape 3x3x3 --population 4 --generations 2 --cycles 1 --settle 0.1 --threads 1 --runs 3 --quiet)
"$evovox" "${robots[@]}" --out "$work/robots-single"
"${mpi[@]}" -np 2 "$evovox" "${robots[@]}" --out "$work/robots-ranks"
for seed in 1 2 3; do
  for f in best.json best_robot.json best_robot.vxa generations.csv checkpoint.json best_trajectory.csv; do
    cmp "$work/robots-single/seed-$seed/$f" "$work/robots-ranks/seed-$seed/$f" ||
      { echo "FAIL: robot runs, seed $seed: $f differs"; exit 1; }
  done
done
echo "ok: robot runs across 2 ranks wrote the single-process results"
# One run under 2 ranks: one rank runs it, in out itself; a command that shares no work runs once.
one=(robot --shape 3x3x3 --population 4 --generations 2 --cycles 1 --settle 0.1 --threads 1 --quiet)
"$evovox" "${one[@]}" --out "$work/one-single"
"${mpi[@]}" -np 2 "$evovox" "${one[@]}" --out "$work/one-ranks"
for f in best.json generations.csv checkpoint.json best_robot.vxa best_trajectory.csv; do
  cmp "$work/one-single/$f" "$work/one-ranks/$f" || { echo "FAIL: one robot run's evaluations across 2 ranks: $f"; exit 1; }
done
# Without --quiet, rank 0 says what sharing cost (once).
shared=$("${mpi[@]}" -np 2 "$evovox" robot --shape 3x3x3 --population 4 --generations 2 --cycles 1 --settle 0.1 \
  --threads 1 --out "$work/one-loud" | grep -c "^shared [0-9]* evaluations with 1 worker rank (")
[ "$shared" -eq 1 ] || { echo "FAIL: the sharing report appeared $shared times"; exit 1; }
# The same for a tuning run (its evaluations shared with rank 1), with 3 ranks.
tune1=(tune --shape 20x5 --modes 4 --population 12 --generations 6 --threads 1 --quiet)
"$evovox" "${tune1[@]}" --out "$work/tune-single"
"${mpi[@]}" -np 3 "$evovox" "${tune1[@]}" --out "$work/tune-ranks"
for f in best.json generations.csv checkpoint.json best_layout.json; do
  cmp "$work/tune-single/$f" "$work/tune-ranks/$f" || { echo "FAIL: one tuning run's evaluations across 3 ranks: $f"; exit 1; }
done
# Worker ranks with two threads each evaluate the same robots.
"${mpi[@]}" -np 2 "$evovox" robot --shape 3x3x3 --population 4 --generations 2 --cycles 1 --settle 0.1 --threads 2 --quiet \
  --out "$work/one-threads"
for f in best.json generations.csv checkpoint.json; do
  cmp "$work/one-single/$f" "$work/one-threads/$f" || { echo "FAIL: one robot run, worker threads: $f"; exit 1; }
done
# A gradient run's starts (and its polish's evaluations) across 2 ranks, a hybrid run across 3.
for method in gradient hybrid; do
  g=(tune --method $method --shape 20x5 --modes 4 --starts 4 --threads 1 --quiet)
  # The hybrid's gradient part gets what NEAT leaves of the budget, and must hold 4 starts.
  if [ $method = hybrid ]; then g+=(--budget 400 --population 12); else g+=(--budget 300); fi
  "$evovox" "${g[@]}" --out "$work/$method-single"
  ranks=2; [ $method = hybrid ] && ranks=3
  "${mpi[@]}" -np $ranks "$evovox" "${g[@]}" --out "$work/$method-ranks"
  for f in best.json best_layout.json continuous.json checkpoint.json; do
    cmp "$work/$method-single/$f" "$work/$method-ranks/$f" || { echo "FAIL: $method run across $ranks ranks: $f"; exit 1; }
  done
done
echo "ok: gradient starts across 2 ranks, a hybrid run across 3, worker ranks with 2 threads"
# A chapter-3 cage run with multi-objective NEAT: its evaluations across 2 ranks.
cage=(robot --task cage-move --selection pareto --shape 3x3x3 --cage 7x7x4 --aperture 3 --population 4 --generations 2
      --cycles 1 --settle 0.05 --threads 1 --quiet)
"$evovox" "${cage[@]}" --out "$work/cage-single"
"${mpi[@]}" -np 2 "$evovox" "${cage[@]}" --out "$work/cage-ranks"
for f in best.json generations.csv checkpoint.json best_cage.json; do
  cmp "$work/cage-single/$f" "$work/cage-ranks/$f" || { echo "FAIL: cage run across 2 ranks: $f"; exit 1; }
done
echo "ok: a Pareto NEAT cage run across 2 ranks"
# --distribute chosen: two runs each shared by both ranks; one run handed whole to one rank.
two=(tune --shape 20x5 --modes 4 --population 12 --generations 5 --runs 2 --threads 1 --quiet)
"$evovox" "${two[@]}" --out "$work/two-single"
"${mpi[@]}" -np 2 "$evovox" "${two[@]}" --distribute evaluations --out "$work/two-shared"
for seed in 1 2; do
  for f in best.json generations.csv checkpoint.json; do
    cmp "$work/two-single/seed-$seed/$f" "$work/two-shared/seed-$seed/$f" || { echo "FAIL: --distribute evaluations: seed $seed: $f"; exit 1; }
  done
done
"${mpi[@]}" -np 2 "$evovox" "${tune1[@]}" --distribute runs --out "$work/tune-whole"
cmp "$work/tune-single/checkpoint.json" "$work/tune-whole/checkpoint.json" || { echo "FAIL: --distribute runs, one run"; exit 1; }
echo "ok: --distribute evaluations (2 runs) and --distribute runs (1 run)"
# Resumed under MPI (and the other way round): the uninterrupted run's results. The counts of
# evaluations and cache hits (columns 6 and 7) may differ: the cache is not checkpointed.
short=(robot --shape 3x3x3 --population 4 --cycles 1 --settle 0.1 --threads 1 --quiet)
"$evovox" "${short[@]}" --generations 4 --out "$work/straight"
"$evovox" "${short[@]}" --generations 2 --out "$work/resumed-mpi"
"${mpi[@]}" -np 2 "$evovox" robot --resume "$work/resumed-mpi" --generations 4 --quiet
"${mpi[@]}" -np 2 "$evovox" "${short[@]}" --generations 2 --out "$work/resumed-single"
"$evovox" robot --resume "$work/resumed-single" --generations 4 --quiet
for d in resumed-mpi resumed-single; do
  for f in best.json best_robot.vxa; do
    cmp "$work/straight/$f" "$work/$d/$f" || { echo "FAIL: $d: $f"; exit 1; }
  done
  cmp <(cut -d, --complement -f6,7 "$work/straight/generations.csv") <(cut -d, --complement -f6,7 "$work/$d/generations.csv") ||
    { echo "FAIL: $d: generations.csv"; exit 1; }
done
echo "ok: a run resumed under MPI, and an MPI run resumed in one process, reach the uninterrupted result"
lines=$("${mpi[@]}" -np 2 "$evovox" modes --shape 12x3 --modes 3 | grep -c "^status")
[ "$lines" -eq 1 ] || { echo "FAIL: modes under 2 ranks printed $lines results"; exit 1; }
echo "ok: one run's evaluations across ranks (robot 2, tune 3) and a non-distributed command under 2 ranks"

# A rank killed mid-job, whether it runs whole runs or a run's evaluations: mpirun must end with
# an error within the timeout, never hang.
kill_rank_1() {
  local name=$1
  shift
  local start status victim="" launcher
  start=$(date +%s)
  set +e
  timeout 120 "${mpi[@]}" -np 2 "$evovox" "$@" --out "$work/$name" > "$work/$name.log" 2>&1 &
  launcher=$!
  for _ in $(seq 1 100); do
    for p in $(pgrep -f "evovox $1 "); do
      if tr '\0' '\n' < /proc/$p/environ 2>/dev/null | grep -x 'OMPI_COMM_WORLD_RANK=1' >/dev/null; then victim=$p; fi
    done
    [ -n "$victim" ] && break
    sleep 0.1
  done
  [ -n "$victim" ] || { echo "FAIL: $name: rank 1 never started"; exit 1; }
  sleep 1
  kill -9 "$victim"
  wait $launcher
  status=$?
  set -e
  local elapsed=$(( $(date +%s) - start ))
  if [ $status -eq 0 ] || [ $status -eq 124 ]; then
    echo "FAIL: $name: exit status $status after ${elapsed}s (0 = success, 124 = hang until the timeout)"
    cat "$work/$name.log"
    exit 1
  fi
  echo "ok: $name: a killed rank ended the job with status $status after ${elapsed}s"
}
kill_rank_1 killed-runs tune --shape 40x10 --modes 6 --population 20 --generations 400 --runs 4 --threads 1 --quiet
kill_rank_1 killed-evaluations robot --generations 200 --population 20 --threads 1 --quiet
