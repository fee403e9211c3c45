// Benchmarks of the modal re-evaluation, the hot path of every optimizer.
//
// Run: build/bench/bench_modal --benchmark_min_time=2
// Figures and the machine they came from: docs/performance.md.

#include <random>

#include <benchmark/benchmark.h>

#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"

namespace {

using namespace evovox;

VoxelLayout random_two_material_layout(GridSize size, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution stiff(0.5);
  VoxelLayout layout(size, 1e-3, MaterialIndex{1});
  for (auto& m : layout.materials()) m = stiff(rng) ? 2 : 1;
  return layout;
}

// A fresh random layout every iteration: no warm start.
void reevaluate(benchmark::State& state, GridSize size, fem::SparseCholesky::Options::Method method) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  fem::ModalOptions options;
  options.factorization = method;
  fem::ModalModel model(VoxelLayout(size, 1e-3, MaterialIndex{1}), library, {}, {}, options);
  std::vector<VoxelLayout> layouts;
  for (std::uint32_t i = 0; i < 16; ++i) layouts.push_back(random_two_material_layout(size, i));
  std::size_t next = 0;
  long applications = 0;
  for (auto _ : state) {
    const fem::ModalResult result = model.solve(layouts[next++ % layouts.size()]);
    if (!result.ok()) state.SkipWithError(result.message.c_str());
    applications += result.operator_applications;
    benchmark::DoNotOptimize(result.frequencies_hz.data());
  }
  state.counters["solves_per_eval"] = static_cast<double>(applications) / static_cast<double>(state.iterations());
  state.counters["dofs"] = static_cast<double>(model.free_dof_count());
  state.counters["factor_nnz"] = static_cast<double>(model.factor_nonzeros());
}

void BM_Beam40x10_Q8(benchmark::State& state) {
  reevaluate(state, {40, 10, 1}, fem::SparseCholesky::Options::Method::kAuto);
}
BENCHMARK(BM_Beam40x10_Q8)->Unit(benchmark::kMillisecond);

void BM_Beam40x10_Q8_Simplicial(benchmark::State& state) {
  reevaluate(state, {40, 10, 1}, fem::SparseCholesky::Options::Method::kSimplicial);
}
BENCHMARK(BM_Beam40x10_Q8_Simplicial)->Unit(benchmark::kMillisecond);

void BM_Beam40x10_Q8_Supernodal(benchmark::State& state) {
  reevaluate(state, {40, 10, 1}, fem::SparseCholesky::Options::Method::kSupernodal);
}
BENCHMARK(BM_Beam40x10_Q8_Supernodal)->Unit(benchmark::kMillisecond);

// An optimizer's offspring differ from their parent in a few voxels: warm-start from the
// parent's modes after flipping 5% of the voxels.
void BM_Beam40x10_Q8_WarmStart(benchmark::State& state) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const GridSize size{40, 10, 1};
  fem::ModalModel model(VoxelLayout(size, 1e-3, MaterialIndex{1}), library);
  std::mt19937 rng(7);
  VoxelLayout parent = random_two_material_layout(size, 1);
  fem::ModalResult parent_result = model.solve(parent);
  std::uniform_int_distribution<std::size_t> pick(0, size.count() - 1);
  long applications = 0;
  for (auto _ : state) {
    state.PauseTiming();
    VoxelLayout child = parent;
    for (int k = 0; k < 20; ++k) {
      auto& m = child.materials()[pick(rng)];
      m = m == 1 ? 2 : 1;
    }
    state.ResumeTiming();
    const fem::ModalResult result = model.solve(child, &parent_result);
    if (!result.ok()) state.SkipWithError(result.message.c_str());
    applications += result.operator_applications;
    benchmark::DoNotOptimize(result.frequencies_hz.data());
  }
  state.counters["solves_per_eval"] = static_cast<double>(applications) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Beam40x10_Q8_WarmStart)->Unit(benchmark::kMillisecond);

void BM_Beam80x20_Q8(benchmark::State& state) {
  reevaluate(state, {80, 20, 1}, fem::SparseCholesky::Options::Method::kAuto);
}
BENCHMARK(BM_Beam80x20_Q8)->Unit(benchmark::kMillisecond);

void BM_Beam40x10x4_H20(benchmark::State& state) {
  reevaluate(state, {40, 10, 4}, fem::SparseCholesky::Options::Method::kAuto);
}
BENCHMARK(BM_Beam40x10x4_H20)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
