// One generation of the seed's default tuning run (40x10 beam, paper-two, 10 modes, population
// 30): decode 30 CPPNs, solve the distinct layouts, breed. The full default run is 1000 of
// these; the figure and the wall time of a whole run are in docs/performance.md.
//
// Run: build/bench/bench_tune --benchmark_min_time=5

#include <benchmark/benchmark.h>

#include "evovox/optimize/cppn_evolution.h"
#include "evovox/optimize/resonance_task.h"

namespace {

using namespace evovox;

void BM_DefaultTuningGeneration(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  optimize::ResonanceSetup setup;
  setup.envelope = VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1});
  setup.library = MaterialLibrary::builtin("paper-two");
  setup.modal.mode_count = 10;
  setup.targets_hz.assign(10, 1.0);
  setup.targets_hz = optimize::generate_profile(optimize::frequency_bounds(setup), 1);
  const optimize::ResonanceTask task(setup);
  const cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, setup.envelope};
  optimize::CppnEvolution evolution({}, cppn::chapter7_inputs(), decoder, {40, 10, 1}, 1e-3, task, threads, 1);
  long solves_before = 0;
  for (auto _ : state) evolution.step();
  solves_before = evolution.history().back().evaluations;
  state.counters["solves_per_generation"] = static_cast<double>(solves_before) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DefaultTuningGeneration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
