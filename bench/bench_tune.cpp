// One generation of the seed's default tuning run (40x10 beam, paper-two, 10 modes, population
// 30): decode 30 CPPNs, solve the distinct layouts, breed. The full default run is 1000 of
// these; the figure and the wall time of a whole run are in docs/performance.md.
//
// Run: build/bench/bench_tune --benchmark_min_time=5

#include <benchmark/benchmark.h>

#include "evovox/cppn/network.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/resonance/resonance_task.h"

namespace {

using namespace evovox;

void BM_DefaultTuningGeneration(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  resonance::ResonanceSetup setup;
  setup.envelope = VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1});
  setup.library = MaterialLibrary::builtin("paper-two");
  setup.modal.mode_count = 10;
  setup.targets_hz.assign(10, 1.0);
  setup.targets_hz = resonance::generate_profile(resonance::frequency_bounds(setup), 1);
  const resonance::ResonanceTask task(setup);
  const cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, setup.envelope};
  core::EvaluationPool pool(task, threads);
  engines::CppnEvolution evolution({}, cppn::chapter7_inputs(), decoder, {40, 10, 1}, 1e-3, pool, 1);
  long solves_before = 0;
  for (auto _ : state) evolution.step();
  solves_before = evolution.history().back().evaluations;
  state.counters["solves_per_generation"] = static_cast<double>(solves_before) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DefaultTuningGeneration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Compiling a CPPN and decoding it over the 400-voxel beam, for a genome grown by 40 structural
// mutations: what each candidate costs before its modal solve.
void BM_DecodeCppn40x10(benchmark::State& state) {
  engines::NeatOptions options;
  engines::NeatEngine engine(options, 11, 1, 3);
  cppn::Genome genome = engine.population().front().genome;
  for (int k = 0; k < 20; ++k) {
    engine.mutate_add_node(genome);
    engine.mutate_add_connection(genome);
  }
  const Eigen::ArrayXXd inputs = cppn::input_table({40, 10, 1}, cppn::chapter7_inputs());
  const cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1})};
  for (auto _ : state) {
    const cppn::CompiledNetwork network(genome);
    const VoxelLayout layout = cppn::decode(decoder, network.evaluate(inputs), {40, 10, 1}, 1e-3);
    benchmark::DoNotOptimize(layout.materials().data());
  }
  state.counters["hidden_nodes"] = genome.hidden_count();
  state.counters["connections"] = static_cast<double>(genome.connections.size());
}
BENCHMARK(BM_DecodeCppn40x10)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
