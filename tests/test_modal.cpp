// Modal solve: beam theory, convergence, scaling laws, orthogonality, free structures, threads.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <tuple>
#include <thread>

#include "evovox/fem/mac.h"
#include "evovox/fem/modal_model.h"
#include "evovox/fem/symmetric_block_product.h"
#include "support/layouts.h"
#include "evovox/materials/input_error.h"

namespace evovox::fem {
namespace {

ModalResult solve_ok(ModalModel& model, const VoxelLayout& layout) {
  ModalResult result = model.solve(layout);
  EXPECT_TRUE(result.ok()) << result.message;
  return result;
}

// Euler-Bernoulli cantilever: f_n = (beta_n L)^2 / (2 pi L^2) sqrt(E I / (rho A)).
TEST(ModalModel, SlenderCantileverMatchesEulerBernoulli) {
  const double E = 1e9, rho = 1000.0, a = 1e-3;
  const int nx = 200, ny = 4;
  ModalOptions options;
  options.mode_count = 3;
  ModalModel model(VoxelLayout({nx, ny, 1}, a, MaterialIndex{1}), test::single_material(E, 0.3, rho), {}, {}, options);
  const ModalResult result = solve_ok(model, VoxelLayout({nx, ny, 1}, a, MaterialIndex{1}));
  const double L = nx * a, h = ny * a;
  const double radius_of_gyration = h / std::sqrt(12.0);
  const double beta_l[] = {1.8751040687, 4.6940911330, 7.8547574382};
  for (int n = 0; n < 3; ++n) {
    const double analytic = beta_l[n] * beta_l[n] / (2 * std::numbers::pi * L * L) * radius_of_gyration * std::sqrt(E / rho);
    EXPECT_NEAR(result.frequencies_hz[n] / analytic, 1.0, 0.01) << "mode " << n + 1;
    // Shear and rotary inertia, which beam theory ignores, can only lower the frequency.
    EXPECT_LT(result.frequencies_hz[n], analytic * 1.001) << "mode " << n + 1;
  }
}

TEST(ModalModel, RefinementLowersEveryFrequencyWithShrinkingSteps) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout layout = test::random_layout({40, 10, 1}, 3);
  std::vector<std::vector<double>> f;
  for (int k : {1, 2, 4}) {  // nested meshes: the Rayleigh-Ritz bound makes the sequence monotone
    MeshOptions mesh_options;
    mesh_options.refinement = k;
    ModalModel model(layout, library, mesh_options);
    f.push_back(solve_ok(model, layout).frequencies_hz);
  }
  for (int i = 0; i < 10; ++i) {
    EXPECT_LT(f[1][i], f[0][i]) << "mode " << i + 1;
    EXPECT_LT(f[2][i], f[1][i]) << "mode " << i + 1;
    EXPECT_LT(f[1][i] - f[2][i], f[0][i] - f[1][i]) << "mode " << i + 1;
  }
}

TEST(ModalModel, LinearElementsConvergeFromAboveToTheQuadraticAnswer) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout layout = test::random_layout({20, 5, 1}, 5);
  MeshOptions quadratic;
  quadratic.refinement = 2;
  ModalModel reference(layout, library, quadratic);
  const double f_ref = solve_ok(reference, layout).frequencies_hz[0];
  double previous_error = 1e300;
  for (int k : {1, 2, 4}) {
    MeshOptions linear;
    linear.order = ElementOrder::kLinear;
    linear.refinement = k;
    ModalModel model(layout, library, linear);
    const double error = solve_ok(model, layout).frequencies_hz[0] - f_ref;
    EXPECT_GT(error, 0.0);  // Q4 is too stiff in bending
    EXPECT_LT(error, previous_error);
    previous_error = error;
  }
}

TEST(ModalModel, FrequenciesScaleWithSqrtEOverRhoAndInverseSize) {
  const VoxelLayout layout({30, 6, 1}, 1e-3, MaterialIndex{1});
  ModalModel base(layout, test::single_material(1e9, 0.3, 1000.0));
  ModalModel stiffer(layout, test::single_material(4e9, 0.3, 1000.0));
  ModalModel heavier(layout, test::single_material(1e9, 0.3, 4000.0));
  const VoxelLayout bigger_layout({30, 6, 1}, 2e-3, MaterialIndex{1});
  ModalModel bigger(bigger_layout, test::single_material(1e9, 0.3, 1000.0));
  const auto f = solve_ok(base, layout).frequencies_hz;
  const auto fe = solve_ok(stiffer, layout).frequencies_hz;
  const auto fr = solve_ok(heavier, layout).frequencies_hz;
  const auto fs = solve_ok(bigger, bigger_layout).frequencies_hz;
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(fe[i] / f[i], 2.0, 1e-9);
    EXPECT_NEAR(fr[i] / f[i], 0.5, 1e-9);
    EXPECT_NEAR(fs[i] / f[i], 0.5, 1e-9);
  }
}

// The same similarity laws for any multi-material layout, 2-D and 3-D: scaling every modulus
// by 4 doubles every frequency, every density by 4 halves it, and doubling the voxel size
// halves it.
class ScalingLaws : public ::testing::TestWithParam<std::tuple<GridSize, unsigned>> {};

MaterialLibrary scaled_two_materials(double e_factor, double rho_factor) {
  Material soft{"soft", 1e9 * e_factor, 0.3, 1000.0 * rho_factor, {}, "test"};
  Material stiff{"stiff", 1e10 * e_factor, 0.3, 1200.0 * rho_factor, {}, "test"};
  return MaterialLibrary("two", "", {soft, stiff});
}

TEST_P(ScalingLaws, HoldForRandomTwoMaterialLayouts) {
  const auto [size, seed] = GetParam();
  ModalOptions options;
  options.mode_count = 6;
  const VoxelLayout layout = test::random_layout(size, seed);
  const VoxelLayout bigger(size, 2e-3, layout.materials());
  ModalModel base(layout, scaled_two_materials(1, 1), {}, {}, options);
  ModalModel stiffer(layout, scaled_two_materials(4, 1), {}, {}, options);
  ModalModel heavier(layout, scaled_two_materials(1, 4), {}, {}, options);
  ModalModel larger(bigger, scaled_two_materials(1, 1), {}, {}, options);
  const auto f = solve_ok(base, layout).frequencies_hz;
  const auto fe = solve_ok(stiffer, layout).frequencies_hz;
  const auto fr = solve_ok(heavier, layout).frequencies_hz;
  const auto fs = solve_ok(larger, bigger).frequencies_hz;
  ASSERT_EQ(f.size(), 6u);
  for (std::size_t i = 0; i < f.size(); ++i) {
    EXPECT_NEAR(fe[i] / f[i], 2.0, 1e-8) << i;
    EXPECT_NEAR(fr[i] / f[i], 0.5, 1e-8) << i;
    EXPECT_NEAR(fs[i] / f[i], 0.5, 1e-8) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(SizesAndSeeds, ScalingLaws,
                         ::testing::Combine(::testing::Values(GridSize{30, 6, 1}, GridSize{16, 4, 1}, GridSize{8, 3, 3}),
                                            ::testing::Values(1u, 2u, 3u)));

TEST(ModalModel, MassMatrixSumsToTotalMass) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  for (GridSize size : {GridSize{12, 5, 1}, GridSize{5, 4, 3}}) {
    VoxelLayout layout = test::random_layout(size, 11);
    layout.set(0, 0, 0, 1);
    ModalModel model(layout, library, {}, BoundaryConditions::free_free());
    const auto matrices = model.assemble(layout.materials());
    const Eigen::SparseMatrix<double> M = matrices.mass.selfadjointView<Eigen::Upper>();
    const int d = layout.is_2d() ? 2 : 3;
    const double volume = std::pow(layout.voxel_size_m(), 3);
    const double total = static_cast<double>(layout.occupied_count()) * 1000.0 * volume;
    for (int c = 0; c < d; ++c) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(M.rows());
      for (std::size_t dof = c; dof < matrices.free_dof_of.size(); dof += d) e[matrices.free_dof_of[dof]] = 1.0;
      EXPECT_NEAR(e.dot(M * e), total, 1e-12 * total);
    }
  }
}

TEST(ModalModel, ModesAreMassOrthonormalStiffnessOrthogonalWithSmallResiduals) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  for (GridSize size : {GridSize{40, 10, 1}, GridSize{8, 4, 3}}) {
    const VoxelLayout layout = test::random_layout(size, 21);
    ModalModel model(layout, library);
    const ModalResult result = solve_ok(model, layout);
    const auto matrices = model.assemble(layout.materials());
    Eigen::MatrixXd phi(matrices.stiffness.rows(), result.mode_shapes.cols());
    for (std::size_t dof = 0; dof < matrices.free_dof_of.size(); ++dof) {
      if (matrices.free_dof_of[dof] >= 0) phi.row(matrices.free_dof_of[dof]) = result.mode_shapes.row(dof);
    }
    const Eigen::MatrixXd mm = phi.transpose() * (matrices.mass.selfadjointView<Eigen::Upper>() * phi);
    const Eigen::MatrixXd kk = phi.transpose() * (matrices.stiffness.selfadjointView<Eigen::Upper>() * phi);
    EXPECT_LT((mm - Eigen::MatrixXd::Identity(mm.rows(), mm.cols())).cwiseAbs().maxCoeff(), 1e-9);
    for (Eigen::Index i = 0; i < kk.rows(); ++i) {
      EXPECT_NEAR(kk(i, i) / result.eigenvalues[i], 1.0, 1e-9);
      for (Eigen::Index j = 0; j < kk.cols(); ++j) {
        if (i != j) {
          EXPECT_LT(std::abs(kk(i, j)), 1e-9 * result.eigenvalues.back());
        }
      }
    }
    for (double r : result.relative_residuals) EXPECT_LT(r, 1e-8);
    for (std::size_t i = 1; i < result.eigenvalues.size(); ++i) EXPECT_LE(result.eigenvalues[i - 1], result.eigenvalues[i]);
  }
}

TEST(ModalModel, SmallCoarseBeamsConvergeOnAllTenModes) {
  // Regression: the 10th mode of the all-stiff 12x3 beam once stopped at a residual of 1.03e-8.
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  for (GridSize size : {GridSize{12, 3, 1}, GridSize{8, 2, 1}, GridSize{14, 3, 1}, GridSize{16, 4, 1}, GridSize{6, 6, 1}}) {
    for (MaterialIndex fill : {MaterialIndex{1}, MaterialIndex{2}}) {
      const VoxelLayout layout(size, 1e-3, fill);
      ModalModel model(layout, library);
      const ModalResult result = model.solve(layout);
      EXPECT_TRUE(result.ok()) << size.nx << "x" << size.ny << " fill " << int(fill) << ": " << result.message;
    }
  }
}

TEST(ModalModel, SturmCountConfirmsNoEigenvalueMissed) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-ten");
  const VoxelLayout layout = test::random_layout({40, 10, 1}, 8, {10});
  ModalOptions options;
  options.verify_with_sturm_count = true;
  ModalModel model(layout, library, {}, {}, options);
  const ModalResult result = solve_ok(model, layout);
  ASSERT_TRUE(result.sturm_count.has_value());
  EXPECT_EQ(*result.sturm_count, 10);
}

TEST(ModalModel, FreeFreeStructureReportsOrSkipsRigidBodyModes) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout layout = test::random_layout({20, 5, 1}, 4);
  ModalModel reporting(layout, library, {}, BoundaryConditions::free_free());
  const ModalResult with_rigid = solve_ok(reporting, layout);
  ASSERT_EQ(with_rigid.frequencies_hz.size(), 10u);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(with_rigid.rigid_body[i]);
  EXPECT_FALSE(with_rigid.rigid_body[3]);
  EXPECT_GT(with_rigid.frequencies_hz[3], 100.0);

  ModalOptions skip;
  skip.skip_rigid_body_modes = true;
  ModalModel skipping(layout, library, {}, BoundaryConditions::free_free(), skip);
  const ModalResult elastic = solve_ok(skipping, layout);
  EXPECT_EQ(elastic.rigid_body_modes_skipped, 3);
  ASSERT_EQ(elastic.frequencies_hz.size(), 10u);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(elastic.frequencies_hz[i] / with_rigid.frequencies_hz[i + 3], 1.0, 1e-9);
  for (bool rigid : elastic.rigid_body) EXPECT_FALSE(rigid);
}

TEST(ModalModel, ThreeDimensionalFreeCubeHasSixRigidModes) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout layout = test::random_layout({3, 3, 3}, 2);
  ModalModel model(layout, library, {}, BoundaryConditions::free_free());
  const ModalResult result = solve_ok(model, layout);
  EXPECT_EQ(std::count(result.rigid_body.begin(), result.rigid_body.end(), true), 6);
}

TEST(ModalModel, DisconnectedLayoutIsRefusedUnlessAllowed) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  VoxelLayout layout({10, 3, 1}, 1e-3, MaterialIndex{1});
  for (int y = 0; y < 3; ++y) layout.set(5, y, 0, kEmptyVoxel);
  try {
    ModalModel model(layout, library);
    FAIL() << "a layout in two pieces was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 face-disconnected pieces"), std::string::npos) << e.what();
  }
  ModalOptions allow;
  allow.allow_disconnected = true;
  allow.skip_rigid_body_modes = false;
  ModalModel model(layout, library, {}, {}, allow);
  const ModalResult result = model.solve(layout);
  // The floating piece vibrates freely: its three rigid-body modes appear at zero frequency.
  ASSERT_FALSE(result.frequencies_hz.empty());
  EXPECT_EQ(std::count(result.rigid_body.begin(), result.rigid_body.end(), true), 3);
}

TEST(ModalModel, InvalidMaterialsAreAStatusNotACrash) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout envelope({6, 2, 1}, 1e-3, MaterialIndex{1});
  ModalModel model(envelope, library);
  VoxelLayout bad = envelope;
  bad.set(2, 1, 0, 7);
  EXPECT_EQ(model.solve(bad).status, ModalStatus::kInvalidMaterials);
  bad.set(2, 1, 0, kEmptyVoxel);
  EXPECT_EQ(model.solve(bad).status, ModalStatus::kInvalidMaterials);
  EXPECT_EQ(model.solve(VoxelLayout({5, 2, 1}, 1e-3, MaterialIndex{1})).status, ModalStatus::kInvalidMaterials);
}

TEST(ModalModel, WarmStartGivesTheSameModes) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout parent = test::random_layout({40, 10, 1}, 30);
  VoxelLayout child = parent;
  for (int x = 10; x < 14; ++x) child.set(x, 5, 0, child.at(x, 5, 0) == 1 ? 2 : 1);
  ModalModel model(parent, library);
  const ModalResult parent_result = solve_ok(model, parent);
  const ModalResult cold = solve_ok(model, child);
  const ModalResult warm = model.solve(child, &parent_result);
  ASSERT_TRUE(warm.ok()) << warm.message;
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(warm.frequencies_hz[i] / cold.frequencies_hz[i], 1.0, 1e-10);
  const Eigen::MatrixXd mac = modal_assurance_criterion(warm.mode_shapes, cold.mode_shapes);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(mac(i, i), 1.0, 1e-8);
}

TEST(ModalModel, ModalAssuranceCriterionIsOneForSameModesZeroForOthers) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout layout = test::random_layout({20, 5, 1}, 9);
  ModalModel model(layout, library);
  const ModalResult result = solve_ok(model, layout);
  const Eigen::MatrixXd mac = modal_assurance_criterion(result.mode_shapes, 3.0 * result.mode_shapes);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(mac(i, i), 1.0, 1e-12);
  // Mode shapes are M-orthogonal, not orthogonal, so off-diagonal MAC is small but not zero.
  const Eigen::MatrixXd e = Eigen::MatrixXd::Identity(4, 2);
  const Eigen::MatrixXd unit_mac = modal_assurance_criterion(e, e);
  EXPECT_DOUBLE_EQ(unit_mac(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(unit_mac(1, 1), 1.0);
}

TEST(ModalModel, OneModelPerThreadGivesIdenticalResults) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  std::vector<VoxelLayout> layouts;
  for (std::uint32_t s = 0; s < 6; ++s) layouts.push_back(test::random_layout({40, 10, 1}, 100 + s));
  ModalModel serial_model(layouts[0], library);
  std::vector<std::vector<double>> serial;
  for (const auto& l : layouts) serial.push_back(serial_model.solve(l).frequencies_hz);
  std::vector<std::vector<double>> parallel(layouts.size());
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      ModalModel model(layouts[0], library);
      for (std::size_t i = static_cast<std::size_t>(t); i < layouts.size(); i += 2) parallel[i] = model.solve(layouts[i]).frequencies_hz;
    });
  }
  for (auto& th : threads) th.join();
  for (std::size_t i = 0; i < layouts.size(); ++i) EXPECT_EQ(parallel[i], serial[i]);
}

// The optimizers' looser tolerances move the frequencies far less than any fitness can see, on
// noise-like and on smooth, banded (evolved-looking) layouts alike.
TEST(ModalModel, FrequenciesOnlyAgreesWithTheDefaultSolve) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const GridSize size{40, 10, 1};
  const VoxelLayout envelope(size, 1e-3, MaterialIndex{1});
  ModalModel tight(envelope, library);
  ModalModel loose(envelope, library, {}, {}, ModalOptions::FrequenciesOnly());
  std::vector<VoxelLayout> layouts;
  for (std::uint32_t seed = 0; seed < 4; ++seed) layouts.push_back(test::random_layout(size, seed));
  for (int bands = 1; bands <= 4; ++bands) {
    VoxelLayout banded = envelope;
    for (int x = 0; x < 40; ++x)
      for (int y = 0; y < 10; ++y) {
        const bool stiff = std::sin(bands * std::numbers::pi * (x + 0.5) / 40.0) * std::cos(0.3 * bands * y) > 0.0;
        banded.set(x, y, 0, stiff ? 2 : 1);
      }
    layouts.push_back(banded);
  }
  int fewer_solves = 0;
  for (const VoxelLayout& layout : layouts) {
    const ModalResult a = solve_ok(tight, layout);
    const ModalResult b = solve_ok(loose, layout);
    ASSERT_EQ(a.frequencies_hz.size(), b.frequencies_hz.size());
    for (std::size_t i = 0; i < a.frequencies_hz.size(); ++i) {
      EXPECT_NEAR(b.frequencies_hz[i], a.frequencies_hz[i], 1e-8 * a.frequencies_hz[i]) << "mode " << i + 1;
    }
    for (double r : b.relative_residuals) EXPECT_LE(r, ModalOptions::FrequenciesOnly().residual_tolerance);
    if (b.operator_applications < a.operator_applications) ++fewer_solves;
  }
  EXPECT_GE(fewer_solves, 6);  // the point of the looser setting
}

// The block kernel behind the residual check against Eigen's symmetric product, for block
// widths on both sides of every fixed-width kernel and the wide fallback.
TEST(SymmetricBlockProduct, EqualsEigensSelfAdjointProduct) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const GridSize size{9, 4, 1};
  ModalModel model(VoxelLayout(size, 1e-3, MaterialIndex{1}), library);
  const auto matrices = model.assemble(test::random_layout(size, 5).materials());
  for (const Eigen::SparseMatrix<double>* a : {&matrices.stiffness, &matrices.mass}) {
    const int n = static_cast<int>(a->rows());
    for (int columns : {1, 3, 4, 5, 11, 12, 16, 17, 23}) {
      const Eigen::MatrixXd x = Eigen::MatrixXd::Random(n, columns);
      const Eigen::MatrixXd expected = a->selfadjointView<Eigen::Upper>() * x;
      Eigen::MatrixXd y;
      symmetric_block_product(n, a->outerIndexPtr(), a->innerIndexPtr(), a->valuePtr(), x, y);
      ASSERT_EQ(y.rows(), n);
      ASSERT_EQ(y.cols(), columns);
      EXPECT_LE((y - expected).norm(), 1e-13 * expected.norm()) << columns << " columns";
    }
  }
}

TEST(ModalModel, InvalidOptionsAreRefused) {
  ModalOptions options;
  options.mode_count = 0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("mode_count"), std::string::npos);
  EXPECT_THROW(ModalModel(VoxelLayout({4, 2, 1}, 1e-3, MaterialIndex{1}), MaterialLibrary::builtin("paper-two"), {}, {},
                          options),
               InputError);
}

}  // namespace
}  // namespace evovox::fem
