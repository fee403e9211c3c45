// Soft-body simulator throughput, the two figures of the soft-robot issue:
//   BM_FilledCubeSteps: voxel-steps per second of a fully filled 10x10x10 actuated robot on the
//     floor (E 5e6 Pa, rho 1e6 kg/m^3, nu 0.35, bond damping 1), one thread.
//   BM_PopulationOf30: 30 different 6x6x6 robots evaluated (settle + 10 actuation cycles) over
//     a pool of 1 or 2 threads; robots per second.
// Run: build/bench/bench_softbody --benchmark_counters_tabular=true

#include <random>

#include <benchmark/benchmark.h>

#include "evovox/core/evaluation_pool.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/softbody/soft_body.h"

namespace {

using namespace evovox;
using namespace evovox::softbody;
using namespace evovox::locomotion;

void BM_FilledCubeSteps(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");  // index 1: muscle, E 5e6
  const VoxelLayout cube(GridSize{n, n, n}, 0.01, MaterialIndex{1});
  SoftBody body(cube, library, PhysicsOptions{});
  body.run_until(0.05, true);  // on the floor and moving
  for (auto _ : state) {
    body.step(true);
  }
  benchmark::DoNotOptimize(body.centre_of_mass());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(body.voxel_count()));
  state.counters["voxel_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(body.voxel_count()),
                         benchmark::Counter::kIsRate);
  state.counters["links"] = static_cast<double>(body.link_count());
}
BENCHMARK(BM_FilledCubeSteps)->Arg(10)->Arg(6)->Unit(benchmark::kMicrosecond);

void BM_PopulationOf30(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const LocomotionTask task(MaterialLibrary::builtin("soft-robot"), LocomotionOptions{});
  // Soft materials only (no stiff voxels), so every robot runs at the same time step and the
  // comparison between thread counts is not skewed by one slow robot.
  std::mt19937 rng(1);
  std::vector<VoxelLayout> robots;
  for (int r = 0; r < 30; ++r) {
    VoxelLayout layout(GridSize{6, 6, 6}, 0.01);
    for (auto& m : layout.materials()) m = static_cast<MaterialIndex>(1 + rng() % 3);
    robots.push_back(layout);
  }
  for (auto _ : state) {
    core::EvaluationPool pool(task, threads);  // fresh: no cache hits
    benchmark::DoNotOptimize(pool.evaluate(robots));
  }
  state.counters["robots_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 30.0, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PopulationOf30)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
