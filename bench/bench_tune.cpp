// The tuning hot paths on the seed's default problem (40x10 beam, paper-two, 10 modes, profile
// seed 1, linear weights): one generation of CPPN-NEAT (population 30: decode 30 CPPNs, solve
// the distinct layouts, breed; the default run is 1000 of these), one continuous evaluation of
// the gradient methods (blend solve and all sensitivities), and a whole default gradient design
// (4 starts, 2 000 solves); and, after a printed part's hammer test, the modal fit of its
// response. Figures and whole-run wall times: docs/performance.md.
//
// Run: build/bench/bench_tune --benchmark_min_time=5

#include <array>
#include <complex>
#include <numbers>
#include <vector>

#include <benchmark/benchmark.h>

#include "evovox/cppn/network.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/fem/forced_response.h"
#include "evovox/resonance/modal_fit.h"
#include "evovox/resonance/resonance_task.h"

namespace {

using namespace evovox;

resonance::ResonanceSetup default_setup() {
  resonance::ResonanceSetup setup;
  setup.envelope = VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1});
  setup.library = MaterialLibrary::builtin("paper-two");
  setup.modal.mode_count = 10;
  setup.targets_hz.assign(10, 1.0);
  setup.targets_hz = resonance::generate_profile(resonance::frequency_bounds(setup), 1);
  return setup;
}

void BM_DefaultTuningGeneration(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const resonance::ResonanceTask task(default_setup());
  const resonance::ResonanceSetup& setup = task.setup();
  const cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, setup.envelope};
  core::EvaluationPool pool(task, threads);
  engines::CppnEvolution evolution({}, cppn::chapter7_inputs(), decoder, {40, 10, 1}, 1e-3, pool, 1);
  long solves_before = 0;
  for (auto _ : state) evolution.step();
  solves_before = evolution.history().back().evaluations;
  state.counters["solves_per_generation"] = static_cast<double>(solves_before) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DefaultTuningGeneration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// One evaluation of the continuous relaxation with its gradient: what each step of MMA costs.
// state.range(0) = 1 asks for derivatives, 0 for the loss only.
void BM_ContinuousEvaluation40x10(benchmark::State& state) {
  const resonance::ResonanceTask task(default_setup());
  auto evaluator = task.make_continuous_evaluator({3.0});
  std::vector<double> x(400);
  for (std::size_t v = 0; v < x.size(); ++v) x[v] = 0.2 + 0.6 * static_cast<double>((v * 7919) % 400) / 400.0;
  const bool derivatives = state.range(0) == 1;
  std::uint64_t step = 0;
  for (auto _ : state) {
    // Move every variable by up to 0.02 each time, about an MMA step late in a run (the
    // evaluator warm-starts from the previous modes).
    for (std::size_t v = 0; v < x.size(); ++v) {
      const double u = static_cast<double>((v * 2654435761ULL + ++step * 40503ULL) % 1000) / 1000.0 - 0.5;
      x[v] = std::min(0.95, std::max(0.05, x[v] + 0.04 * u));
    }
    benchmark::DoNotOptimize(evaluator->evaluate(x, derivatives).loss);
  }
}
BENCHMARK(BM_ContinuousEvaluation40x10)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The default `tune --method gradient` run: 4 starts of MMA with continuation, threshold,
// polish and the continuous refinement, within 2 000 modal solves.
void BM_GradientDesignDefault(benchmark::State& state) {
  const resonance::ResonanceTask task(default_setup());
  double loss = 0.0;
  long solves = 0;
  for (auto _ : state) {
    core::EvaluationPool pool(task, static_cast<int>(state.range(0)));
    const gradient::GradientSummary summary = gradient::GradientDesign(task, pool, gradient::GradientOptions{}).run();
    loss = summary.final_loss;
    solves = summary.solves;
  }
  state.counters["weighted_squared_error"] = loss;
  state.counters["modal_solves"] = static_cast<double>(solves);
}
BENCHMARK(BM_GradientDesignDefault)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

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

// A hammer test as the docs make one: the seed's all-stiff 40x10 beam struck at its free top
// corner along y, the accelerance at each point of `accelerometer_at` (along y), 50 000 points
// on a 1 Hz grid to 50 kHz (as an analyser's export), 2 % damping, from 12 modes.
std::vector<resonance::MeasuredFrf> stiff_beam_hammer_test(const std::vector<std::array<double, 3>>& accelerometer_at) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout layout(GridSize{40, 10, 1}, 1e-3, MaterialIndex{2});
  fem::ModalModel model(layout, library, {}, {}, fem::ModalOptions{.mode_count = 12});
  const fem::ModalResult modes = model.solve(layout);
  if (!modes.ok()) return {};
  std::vector<double> grid;
  for (int k = 1; k <= 50000; ++k) grid.push_back(k);
  const std::size_t corner = fem::nearest_node(model.mesh(), {0.04, 0.01, 0.0}) * 2 + 1;
  std::vector<resonance::MeasuredFrf> frfs;
  for (const std::array<double, 3>& point : accelerometer_at) {
    resonance::MeasuredFrf frf;
    frf.quantity = resonance::FrfQuantity::kAccelerance;
    frf.frequency_hz = grid;
    const std::size_t at = fem::nearest_node(model.mesh(), point) * 2 + 1;
    const std::vector<std::complex<double>> h = fem::receptance(model.mesh(), modes, at, corner, grid);
    for (std::size_t k = 0; k < h.size(); ++k) frf.value.push_back(-std::pow(2.0 * std::numbers::pi * grid[k], 2) * h[k]);
    frfs.push_back(std::move(frf));
  }
  return frfs;
}

void fit_every_iteration(benchmark::State& state, const std::vector<resonance::MeasuredFrf>& frfs,
                         const resonance::ModalFitOptions& options = {}) {
  if (frfs.empty()) state.SkipWithError("the beam's modal solve failed");
  std::size_t fitted = 0;
  for (auto _ : state) {
    const resonance::ModalFitSummary r = resonance::fit_modes(frfs, options);
    if (r.status != resonance::ModalFitStatus::kConverged) state.SkipWithError(r.message.c_str());
    fitted = r.modes.size();
  }
  state.counters["modes"] = static_cast<double>(fitted);
}

// `evovox modal-fit` on the hammer test's driving point (the accelerometer at the corner): the
// fit finds and fits the modes that stand out.
void BM_ModalFitHammer50k(benchmark::State& state) {
  fit_every_iteration(state, stiff_beam_hammer_test({{0.04, 0.01, 0.0}}));
}
BENCHMARK(BM_ModalFitHammer50k)->Unit(benchmark::kMillisecond);

// The same hammer test with the accelerometer roved over the top edge: ten points, fitted
// together (modal-fit with ten files: one frequency and damping per mode, a modal constant per
// point); the standard errors from the Jacobian's response blocks included.
std::vector<resonance::MeasuredFrf> ten_point_roving_test() {
  std::vector<std::array<double, 3>> points;
  for (int p = 1; p <= 10; ++p) points.push_back({0.004 * p, 0.01, 0.0});
  return stiff_beam_hammer_test(points);
}

void BM_ModalFitTenResponses50k(benchmark::State& state) { fit_every_iteration(state, ten_point_roving_test()); }
BENCHMARK(BM_ModalFitTenResponses50k)->Unit(benchmark::kMillisecond);

// The same with Ceres' covariance (sparse QR of the whole Jacobian), which the response blocks
// replace: the difference of the two is the covariance's own cost.
void BM_ModalFitTenResponses50kCeresCovariance(benchmark::State& state) {
  resonance::ModalFitOptions options;
  options.covariance = resonance::FitCovariance::kCeres;
  fit_every_iteration(state, ten_point_roving_test(), options);
}
BENCHMARK(BM_ModalFitTenResponses50kCeresCovariance)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
