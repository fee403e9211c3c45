// Benchmarks of the modal re-evaluation, the hot path of every optimizer.
//
// Run: build/bench/bench_modal --benchmark_min_time=2
// Figures and the machine they came from: docs/performance.md.

#include <random>

#include <Eigen/SparseCholesky>
#include <Spectra/SymGEigsShiftSolver.h>
#include <Spectra/MatOp/SparseSymMatProd.h>

#include <benchmark/benchmark.h>

#include "evovox/fem/element_matrices.h"
#include "evovox/fem/forced_response.h"
#include "evovox/fem/modal_model.h"
#include "evovox/fem/modal_participation.h"
#include "evovox/fem/symmetric_block_product.h"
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
void reevaluate(benchmark::State& state, GridSize size, fem::FactorizationOptions::Method method,
                fem::ModalOptions options = {}) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  options.factorization = method;
  fem::ModalModel model(VoxelLayout(size, 1e-3, MaterialIndex{1}), library, {}, {}, options);
  std::vector<VoxelLayout> layouts;
  for (std::uint32_t i = 0; i < 16; ++i) layouts.push_back(random_two_material_layout(size, i));
  // A model's first solve also allocates its numeric factor and the Lanczos workspace (about 250
  // ms of a 3-D model's first 850): solved once untimed, so that a 3-D benchmark's few
  // iterations measure re-evaluation, as a design run repeats it.
  if (!model.solve(layouts.back()).ok()) state.SkipWithError("the warm-up solve failed");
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
  state.counters["metis"] = model.fill_ordering() == fem::FactorizationOptions::Ordering::kMetis ? 1.0 : 0.0;
}

fem::ModalOptions ordered_by(fem::FactorizationOptions::Ordering ordering) {
  fem::ModalOptions options;
  options.ordering = ordering;
  return options;
}

void BM_Beam40x10_Q8(benchmark::State& state) {
  reevaluate(state, {40, 10, 1}, fem::FactorizationOptions::Method::kAuto);
}
BENCHMARK(BM_Beam40x10_Q8)->Unit(benchmark::kMillisecond);

// The optimizers' setting: frequencies only, looser Lanczos and residual tolerances.
// Continuous materials (issue 11): a random blend of paper-two's materials solved, then d lambda /
// d x for all 10 modes and 400 voxels; the second figure is the sensitivities alone, to set
// against the solve.
fem::MaterialBlend random_blend_40x10(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  fem::MaterialBlend blend = fem::MaterialBlend::uniform({40, 10, 1}, 1, 2, 0.5);
  for (double& x : blend.fraction) x = u(rng);
  return blend;
}

void BM_Blend40x10_Solve(benchmark::State& state) {
  fem::ModalModel model(VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1}), MaterialLibrary::builtin("paper-two"));
  std::vector<fem::MaterialBlend> blends;
  for (std::uint32_t i = 0; i < 8; ++i) blends.push_back(random_blend_40x10(i));
  std::size_t next = 0;
  for (auto _ : state) benchmark::DoNotOptimize(model.solve(blends[next++ % blends.size()]).frequencies_hz.data());
}
BENCHMARK(BM_Blend40x10_Solve)->Unit(benchmark::kMillisecond);

void BM_Blend40x10_Sensitivities(benchmark::State& state) {
  fem::ModalModel model(VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1}), MaterialLibrary::builtin("paper-two"));
  const fem::MaterialBlend blend = random_blend_40x10(1);
  const fem::ModalResult modes = model.solve(blend);
  if (!modes.ok()) state.SkipWithError(modes.message.c_str());
  for (auto _ : state) benchmark::DoNotOptimize(model.eigenvalue_sensitivities(blend, modes).data());
  state.counters["voxels_x_modes"] = 400.0 * static_cast<double>(modes.eigenvalues.size());
}
BENCHMARK(BM_Blend40x10_Sensitivities)->Unit(benchmark::kMillisecond);

// Effective modal masses of the 10 modes of a random 40x10 layout (`modes --effective-mass`):
// one assembly and a mass product per rigid motion, to set against BM_Beam40x10_Q8's solve.
void BM_EffectiveMass40x10(benchmark::State& state) {
  const GridSize size{40, 10, 1};
  fem::ModalModel model(VoxelLayout(size, 1e-3, MaterialIndex{1}), MaterialLibrary::builtin("paper-two"));
  const VoxelLayout layout = random_two_material_layout(size, 1);
  const fem::ModalResult modes = model.solve(layout);
  if (!modes.ok()) state.SkipWithError(modes.message.c_str());
  for (auto _ : state) {
    benchmark::DoNotOptimize(fem::modal_participation(model, layout.materials(), modes).effective_masses.data());
  }
}
BENCHMARK(BM_EffectiveMass40x10)->Unit(benchmark::kMillisecond);

// A hammer test's receptance (`modes --frf --force-at`): the default 1 000 frequencies (and the
// 10 natural ones) from the 10 modes of a random 40x10 layout, to set against the solve.
void BM_Receptance40x10(benchmark::State& state) {
  const GridSize size{40, 10, 1};
  fem::ModalModel model(VoxelLayout(size, 1e-3, MaterialIndex{1}), MaterialLibrary::builtin("paper-two"));
  const VoxelLayout layout = random_two_material_layout(size, 1);
  const fem::ModalResult modes = model.solve(layout);
  if (!modes.ok()) state.SkipWithError(modes.message.c_str());
  std::vector<double> frequencies;
  for (int k = 0; k < 1010; ++k) frequencies.push_back(modes.frequencies_hz.back() * k / 1009.0);
  const std::size_t tip = fem::nearest_node(model.mesh(), {0.04, 0.005, 0.0}) * 2 + 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(fem::receptance(model.mesh(), modes, tip, tip, frequencies).data());
  }
}
BENCHMARK(BM_Receptance40x10)->Unit(benchmark::kMillisecond);

void BM_Beam40x10_Q8_FrequenciesOnly(benchmark::State& state) {
  reevaluate(state, {40, 10, 1}, fem::FactorizationOptions::Method::kAuto, fem::ModalOptions::FrequenciesOnly());
}
BENCHMARK(BM_Beam40x10_Q8_FrequenciesOnly)->Unit(benchmark::kMillisecond);

// K X and M X for the 11-vector residual block of the 40x10 beam: evovox's one-pass block
// kernel (state.range(0) = 1) against Eigen's selfadjointView product (0).
void BM_SymmetricBlockProduct(benchmark::State& state) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const GridSize size{40, 10, 1};
  fem::ModalModel model(VoxelLayout(size, 1e-3, MaterialIndex{1}), library);
  const fem::ModalModel::Matrices matrices = model.assemble(random_two_material_layout(size, 3).materials());
  const Eigen::SparseMatrix<double>& K = matrices.stiffness;
  const Eigen::SparseMatrix<double>& M = matrices.mass;
  const Eigen::MatrixXd X = Eigen::MatrixXd::Random(K.rows(), 11);
  const bool own_kernel = state.range(0) == 1;
  Eigen::MatrixXd KX, MX;
  for (auto _ : state) {
    if (own_kernel) {
      fem::symmetric_block_product(static_cast<int>(K.rows()), K.outerIndexPtr(), K.innerIndexPtr(), K.valuePtr(), X, KX);
      fem::symmetric_block_product(static_cast<int>(M.rows()), M.outerIndexPtr(), M.innerIndexPtr(), M.valuePtr(), X, MX);
    } else {
      KX.noalias() = K.selfadjointView<Eigen::Upper>() * X;
      MX.noalias() = M.selfadjointView<Eigen::Upper>() * X;
    }
    benchmark::DoNotOptimize(KX.data());
    benchmark::DoNotOptimize(MX.data());
  }
}
BENCHMARK(BM_SymmetricBlockProduct)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_Beam40x10_Q8_Simplicial(benchmark::State& state) {
  reevaluate(state, {40, 10, 1}, fem::FactorizationOptions::Method::kSimplicial);
}
BENCHMARK(BM_Beam40x10_Q8_Simplicial)->Unit(benchmark::kMillisecond);

void BM_Beam40x10_Q8_Supernodal(benchmark::State& state) {
  reevaluate(state, {40, 10, 1}, fem::FactorizationOptions::Method::kSupernodal);
}
BENCHMARK(BM_Beam40x10_Q8_Supernodal)->Unit(benchmark::kMillisecond);

void BM_Beam40x10_Q8_SupernodalEigenBlocks(benchmark::State& state) {
  reevaluate(state, {40, 10, 1}, fem::FactorizationOptions::Method::kSupernodalEigenBlocks);
}
BENCHMARK(BM_Beam40x10_Q8_SupernodalEigenBlocks)->Unit(benchmark::kMillisecond);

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
  reevaluate(state, {80, 20, 1}, fem::FactorizationOptions::Method::kAuto);
}
BENCHMARK(BM_Beam80x20_Q8)->Unit(benchmark::kMillisecond);

void BM_Beam40x10x4_H20(benchmark::State& state) {
  reevaluate(state, {40, 10, 4}, fem::FactorizationOptions::Method::kAuto);
}
BENCHMARK(BM_Beam40x10x4_H20)->Unit(benchmark::kMillisecond);

// Fill-reducing orderings (ModalOptions::ordering): the default (AMD in 2-D; in 3-D the better of
// AMD and METIS, METIS on these meshes) against the other one, on a slender and a compact 3-D
// part and on the 2-D beam.
void BM_Beam40x10x4_H20_Amd(benchmark::State& state) {
  reevaluate(state, {40, 10, 4}, fem::FactorizationOptions::Method::kAuto, ordered_by(fem::FactorizationOptions::Ordering::kAmd));
}
BENCHMARK(BM_Beam40x10x4_H20_Amd)->Unit(benchmark::kMillisecond);

void BM_Block12x12x6_H20(benchmark::State& state) {
  reevaluate(state, {12, 12, 6}, fem::FactorizationOptions::Method::kAuto);
}
BENCHMARK(BM_Block12x12x6_H20)->Unit(benchmark::kMillisecond);

void BM_Block12x12x6_H20_Amd(benchmark::State& state) {
  reevaluate(state, {12, 12, 6}, fem::FactorizationOptions::Method::kAuto, ordered_by(fem::FactorizationOptions::Ordering::kAmd));
}
BENCHMARK(BM_Block12x12x6_H20_Amd)->Unit(benchmark::kMillisecond);

void BM_Beam40x10_Q8_Metis(benchmark::State& state) {
  reevaluate(state, {40, 10, 1}, fem::FactorizationOptions::Method::kAuto, ordered_by(fem::FactorizationOptions::Ordering::kMetis));
}
BENCHMARK(BM_Beam40x10_Q8_Metis)->Unit(benchmark::kMillisecond);

// Where a 3-D evaluation's time goes: the numeric factorization of the 40x10x4 beam's K in its
// model's (METIS) order, CHOLMOD supernodal as in every 3-D solve (state.range(0) = 0), and
// one solve with state.range(0) right-hand sides at once (the Lanczos iteration's solves are
// single vectors; a block method would solve several).
void BM_FactorizeOrSolve40x10x4_H20(benchmark::State& state) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout layout = random_two_material_layout({40, 10, 4}, 3);
  const fem::ModalModel model(layout, library);
  Eigen::SparseMatrix<double> K = model.assemble(layout.materials()).stiffness;
  K.makeCompressed();
  const int n = static_cast<int>(K.rows());
  const fem::CscPattern pattern{n, K.outerIndexPtr(), K.innerIndexPtr()};
  fem::FactorizationOptions options;
  options.method = fem::FactorizationOptions::Method::kSupernodal;
  options.ordering = fem::FactorizationOptions::Ordering::kNatural;  // assembled in the model's order
  const std::unique_ptr<fem::Factorization> factor = fem::make_factorization(pattern, options);
  if (factor->factorize(K.valuePtr()) != fem::FactorizationStatus::kSuccess) state.SkipWithError("factorization failed");
  const auto columns = static_cast<int>(state.range(0));
  const Eigen::MatrixXd b = Eigen::MatrixXd::Random(n, std::max(columns, 1));
  Eigen::MatrixXd x(n, std::max(columns, 1));
  for (auto _ : state) {
    if (columns == 0) {
      benchmark::DoNotOptimize(factor->factorize(K.valuePtr()));
    } else {
      factor->solve(b.data(), x.data(), columns);
      benchmark::DoNotOptimize(x.data());
    }
  }
  state.counters["columns"] = columns;
  state.counters["factor_nnz"] = static_cast<double>(factor->factor_nonzeros());
}
BENCHMARK(BM_FactorizeOrSolve40x10x4_H20)->Arg(0)->Arg(1)->Arg(11)->Unit(benchmark::kMillisecond);

// The plain wrapper the re-evaluation is measured against: assemble K and M from triplets,
// factorize K with Eigen's SimplicialLDLT (ordering included) and run Spectra's generalized
// shift-invert solver, all from scratch for every layout.
struct LdltInverse {
  using Scalar = double;
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>* ldlt;
  Eigen::Index rows() const { return ldlt->rows(); }
  Eigen::Index cols() const { return ldlt->cols(); }
  void set_shift(double) {}
  void perform_op(const double* x, double* y) const {
    Eigen::Map<Eigen::VectorXd>(y, rows()) = ldlt->solve(Eigen::Map<const Eigen::VectorXd>(x, rows()));
  }
};

void BM_Beam40x10_Q8_PlainWrapperBaseline(benchmark::State& state) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const GridSize size{40, 10, 1};
  const fem::Mesh mesh = fem::build_mesh(VoxelLayout(size, 1e-3, MaterialIndex{1}));
  const auto clamped = fem::clamped_nodes(mesh, {});
  std::vector<int> free_dof(mesh.dof_count(), -1);
  int n = 0;
  for (std::size_t node = 0; node < mesh.node_count(); ++node)
    for (int c = 0; c < 2; ++c)
      if (!clamped[node]) free_dof[node * 2 + static_cast<std::size_t>(c)] = n++;
  std::vector<VoxelLayout> layouts;
  for (std::uint32_t i = 0; i < 16; ++i) layouts.push_back(random_two_material_layout(size, i));
  std::size_t next = 0;
  for (auto _ : state) {
    const VoxelLayout& layout = layouts[next++ % layouts.size()];
    std::vector<Eigen::Triplet<double>> k_triplets, m_triplets;
    for (std::size_t e = 0; e < mesh.element_count(); ++e) {
      const Material& material = library.at(layout.materials()[mesh.element_voxel[e]]);
      const fem::ElementMatrices em = fem::cube_element_matrices(mesh.element_type, mesh.plane_model,
                                                                 mesh.element_size_m, mesh.thickness_m, material);
      const int* nodes = mesh.element_nodes(e);
      for (int p = 0; p < 16; ++p)
        for (int q = 0; q < 16; ++q) {
          const int gp = free_dof[static_cast<std::size_t>(nodes[p / 2] * 2 + p % 2)];
          const int gq = free_dof[static_cast<std::size_t>(nodes[q / 2] * 2 + q % 2)];
          if (gp < 0 || gq < 0) continue;
          k_triplets.emplace_back(gp, gq, em.stiffness(p, q));
          m_triplets.emplace_back(gp, gq, em.mass(p, q));
        }
    }
    Eigen::SparseMatrix<double> K(n, n), M(n, n);
    K.setFromTriplets(k_triplets.begin(), k_triplets.end());
    M.setFromTriplets(m_triplets.begin(), m_triplets.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(K);
    LdltInverse op{&ldlt};
    Spectra::SparseSymMatProd<double> mass(M);
    Spectra::SymGEigsShiftSolver<LdltInverse, Spectra::SparseSymMatProd<double>, Spectra::GEigsMode::ShiftInvert> eigs(
        op, mass, 10, 25, 0.0);
    eigs.init();
    eigs.compute(Spectra::SortRule::LargestMagn, 100, 1e-10, Spectra::SortRule::SmallestAlge);
    if (eigs.info() != Spectra::CompInfo::Successful) state.SkipWithError("baseline did not converge");
    benchmark::DoNotOptimize(eigs.eigenvalues().data());
  }
}
BENCHMARK(BM_Beam40x10_Q8_PlainWrapperBaseline)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
