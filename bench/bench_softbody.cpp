// Soft-body simulator throughput:
//   BM_FilledCubeSteps/N/model: voxel-steps per second of a fully filled NxNxN actuated robot on
//     the floor (E 5e6 Pa, rho 1e6 kg/m^3, nu 0.35, bond damping 1), one thread, in the Voxelyze
//     model (0) or the classic one (2). Voxelyze itself on the same scene:
//     scripts/voxelyze-reference/ (docs/performance.md).
//   BM_MixedRobotSteps: the same for a 6x6x6 robot of all four materials, stiff bone included
//     (the common case in evolution), Voxelyze model.
//   BM_PopulationOf30: 30 different 6x6x6 robots evaluated (settle + 10 actuation cycles) over
//     a pool of 1 or 2 threads; robots per second.
//   BM_ElectroSteps/N/electro: chapter 4's cost per step: an NxNxN robot of conductive muscle (1 mm,
//     the electro palette) with the pacemaker at its centre, its muscles driven by the membrane
//     model (electro = 1: events, strains, the step), or the same body stepped with its muscles'
//     strains held (electro = 0). The goal: electrophysiology adds at most 10 % to a step.
//   BM_ControllerEvaluation/N/closed: chapters 5-6, one whole robot evaluation (0.05 s settling,
//     2 cycles of a 10 Hz clock) of an NxNxN robot of muscle and soft tissue carrying an open-loop
//     controller (closed = 0: a phase per voxel) or a closed-loop one (closed = 1: a network per
//     muscle, updated every 1 ms). The goal: closed loop costs at most 20 % more at 10^3.
//   BM_CageSteps/N/caged: chapter 3's cost per step: an NxNxN robot of muscle and soft tissue
//     (random, equal shares) standing in its cage (caged = 1: every robot voxel tested against
//     the wall voxels each step, with contact and friction; N = 11 in the seed's 15 x 15 x 11 cage
//     with apertures of 10, N = 5 in the 9 x 9 x 6 cage of the section 3.4 evidence), or the same
//     robot on the open floor (caged = 0); 2000 actuated steps from rest each iteration. The
//     goal: the cage costs at most 3 times the step.
// Run: build/bench/bench_softbody --benchmark_counters_tabular=true

#include <random>

#include <benchmark/benchmark.h>

#include "evovox/cage/cage_task.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/softbody/electrophysiology.h"
#include "evovox/softbody/soft_body.h"

namespace {

using namespace evovox;
using namespace evovox::softbody;
using namespace evovox::locomotion;

void run_steps(benchmark::State& state, const VoxelLayout& robot, PhysicsModel model) {
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");
  PhysicsOptions options;
  options.model = model;
  SoftBody body(robot, library, options);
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
void BM_FilledCubeSteps(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  // index 1 of soft-robot: muscle, E 5e6 Pa
  run_steps(state, VoxelLayout(GridSize{n, n, n}, 0.01, MaterialIndex{1}), static_cast<PhysicsModel>(state.range(1)));
}
BENCHMARK(BM_FilledCubeSteps)
    ->Args({10, static_cast<int>(PhysicsModel::kVoxelyze)})
    ->Args({6, static_cast<int>(PhysicsModel::kVoxelyze)})
    // The mid-frame loop, which voxelyze-mid-frame and voxelyze-corrected run.
    ->Args({10, static_cast<int>(PhysicsModel::kVoxelyzeMidFrame)})
    ->Args({6, static_cast<int>(PhysicsModel::kVoxelyzeMidFrame)})
    ->Args({10, static_cast<int>(PhysicsModel::kClassic)})
    ->Args({6, static_cast<int>(PhysicsModel::kClassic)})
    ->Unit(benchmark::kMicrosecond);

// A 6x6x6 robot of muscle, tissue, counter-phase muscle and stiff bone in equal shares (the
// layout of scripts/voxelyze-reference/mixed6.txt, so Voxelyze runs the same robot).
VoxelLayout mixed_robot() {
  VoxelLayout robot(GridSize{6, 6, 6}, 0.01);
  std::mt19937 rng(6);
  for (auto& m : robot.materials()) m = static_cast<MaterialIndex>(1 + rng() % 4);
  return robot;
}

void BM_MixedRobotSteps(benchmark::State& state) { run_steps(state, mixed_robot(), PhysicsModel::kVoxelyze); }
BENCHMARK(BM_MixedRobotSteps)->Unit(benchmark::kMicrosecond);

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

// The cells of an all-conductive-muscle body, the pacemaker at the grid's centre.
std::vector<TissueCell> conductive_muscle_cells(const SoftBody& body, int n) {
  std::vector<TissueCell> cells(body.voxel_count());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& g = body.grid_coordinates()[i];
    cells[i] = {g, true, true, g == std::array<int, 3>{n / 2, n / 2, n / 2}};
  }
  return cells;
}

void BM_ElectroSteps(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool electro = state.range(1) != 0;
  const MaterialLibrary library = MaterialLibrary::builtin("electro");
  const VoxelLayout robot(GridSize{n, n, n}, 0.001, MaterialIndex{1});  // conductive muscle
  PhysicsOptions options;
  options.actuation_frequency_hz = 80.0;  // one contraction per 12.5 ms refractory period
  options.driven_strain_amplitude = 0.39;
  SoftBody body(robot, library, options);
  ExcitableTissue tissue(conductive_muscle_cells(body, n), MembraneOptions{});
  std::vector<double> strains;
  const auto step = [&](bool membrane) {
    if (membrane) {
      tissue.advance_to(body.time_s());
      tissue.strains(body.time_s(), strains);
      body.set_actuation_strains(strains);
    }
    body.step(true);
  };
  // Both variants start from the same moving, deformed state, waves under way; the reference then
  // steps with its muscles' strains held, so the difference is the membrane model's cost alone.
  while (body.time_s() < 0.05 && body.status() != SimulationStatus::kDiverged) step(true);
  for (auto _ : state) step(electro);
  if (body.status() == SimulationStatus::kDiverged) state.SkipWithError(body.divergence_message().c_str());
  benchmark::DoNotOptimize(body.centre_of_mass());
  state.counters["voxel_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(body.voxel_count()),
                         benchmark::Counter::kIsRate);
  state.counters["time_step_us"] = 1e6 * body.time_step_s();
}
// The membrane model's work per step alone (events, strains, handing them to the body), on the
// clock of the same body's steps: its share of BM_ElectroSteps/N/1.
void BM_MembraneUpdate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const MaterialLibrary library = MaterialLibrary::builtin("electro");
  PhysicsOptions options;
  options.actuation_frequency_hz = 80.0;
  options.driven_strain_amplitude = 0.39;
  SoftBody body(VoxelLayout(GridSize{n, n, n}, 0.001, MaterialIndex{1}), library, options);
  ExcitableTissue tissue(conductive_muscle_cells(body, n), MembraneOptions{});
  std::vector<double> strains;
  double t = 0.0;
  for (auto _ : state) {
    tissue.advance_to(t);
    tissue.strains(t, strains);
    body.set_actuation_strains(strains);
    t += body.time_step_s();
  }
  benchmark::DoNotOptimize(strains.data());
  state.counters["firings"] = static_cast<double>(tissue.total_firings());
}
BENCHMARK(BM_MembraneUpdate)->Arg(10)->Arg(5)->Unit(benchmark::kMicrosecond);

BENCHMARK(BM_ElectroSteps)->Args({10, 0})->Args({10, 1})->Args({5, 0})->Args({5, 1})->Unit(benchmark::kMicrosecond);

void BM_ControllerEvaluation(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool closed = state.range(1) != 0;
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");
  std::mt19937_64 rng(7);
  VoxelLayout robot(GridSize{n, n, n}, 0.01);
  for (MaterialIndex& m : robot.materials()) m = std::bernoulli_distribution(0.7)(rng) ? 1 : 2;  // muscle or soft
  if (closed) {
    ClosedLoopControl control;
    std::uniform_int_distribution<int> weight(-1, 1);
    control.synapses.resize(robot.materials().size());
    for (SynapseWeights& w : control.synapses)
      for (std::int8_t& s : w) s = static_cast<std::int8_t>(weight(rng));
    robot.set_closed_loop(control);
  } else {
    ActuationControl control{10.0, {}};
    std::uniform_real_distribution<double> phase(-3.14159, 3.14159);
    for (std::size_t v = 0; v < robot.materials().size(); ++v) control.phase_offsets_rad.push_back(phase(rng));
    robot.set_control(control);
  }
  LocomotionOptions options;
  options.settle_time_s = 0.05;
  options.actuation_cycles = 2;
  LocomotionResult result;
  for (auto _ : state) result = simulate_locomotion(robot, library, options);
  if (result.status != SimulationStatus::kCompleted) state.SkipWithError(result.message.c_str());
  state.counters["steps"] = static_cast<double>(result.steps);
}
BENCHMARK(BM_ControllerEvaluation)->Args({10, 0})->Args({10, 1})->Args({5, 0})->Args({5, 1})->Unit(benchmark::kMillisecond);

void BM_CageSteps(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool caged = state.range(1) != 0;
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");
  VoxelLayout robot(GridSize{n, n, n}, 0.01);
  std::mt19937 rng(3);
  for (auto& m : robot.materials()) m = static_cast<MaterialIndex>(1 + rng() % 2);  // muscle or soft tissue
  cage::CageGeometry geometry;  // the seed's 15 x 15 x 11, aperture 10
  if (n < 11) geometry = cage::CageGeometry{9, 6, 4, 1, 2};
  softbody::PhysicsOptions physics;
  physics.actuation_frequency_hz = 4.0;  // the cage runs' clock
  // Each iteration the same span from the same start (a step's cost depends on the state: the
  // contacts it has), so both variants time identical work but for the walls.
  constexpr long kSteps = 2000;
  std::size_t voxels = 0, walls = 0;
  for (auto _ : state) {
    SoftBody body(robot, library, physics);
    if (caged) {
      body.add_obstacle({cage::cage_layout(geometry, 0.01), cage::cage_origin_m(geometry, robot.size(), 0.01), 5e8});
    }
    for (long k = 0; k < kSteps; ++k) body.step(true);
    if (body.status() == SimulationStatus::kDiverged) state.SkipWithError("the robot diverged");
    benchmark::DoNotOptimize(body.centre_of_mass());
    voxels = body.voxel_count();
    walls = body.obstacle_voxel_count();
  }
  const double steps = static_cast<double>(state.iterations()) * static_cast<double>(kSteps);
  state.counters["steps"] = static_cast<double>(kSteps);  // per iteration: a step is Time / steps
  state.counters["voxel_steps_per_s"] = benchmark::Counter(steps * static_cast<double>(voxels), benchmark::Counter::kIsRate);
  state.counters["wall_voxels"] = static_cast<double>(walls);
}
BENCHMARK(BM_CageSteps)->Args({11, 0})->Args({11, 1})->Args({5, 0})->Args({5, 1})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
