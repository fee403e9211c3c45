// Continuous materials and exact eigenvalue sensitivities: a blend at fractions 0 and 1 is the
// discrete layout; d lambda / d x matches central finite differences on random blends in 2-D
// and 3-D; bad blends are refused with the voxel named.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <tuple>

#include "evovox/fem/modal_model.h"
#include "support/layouts.h"

namespace evovox::fem {
namespace {

MaterialBlend random_blend(GridSize grid, unsigned seed, double penalty) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  MaterialBlend blend = MaterialBlend::uniform(grid, 1, 2, 0.5, penalty);
  for (double& x : blend.fraction) x = u(rng);
  return blend;
}

TEST(Blend, FractionsZeroAndOneAreTheDiscreteMaterials) {
  const MaterialLibrary library = test::two_materials(0.3);
  const GridSize grid{16, 4, 1};
  const VoxelLayout layout = test::random_layout(grid, 3);
  ModalModel model(VoxelLayout(grid, 1e-3, MaterialIndex{1}), library);
  MaterialBlend blend = MaterialBlend::uniform(grid, 1, 2, 0.0);
  for (std::size_t v = 0; v < grid.count(); ++v) blend.fraction[v] = layout.materials()[v] == 2 ? 1.0 : 0.0;
  const ModalResult discrete = model.solve(layout);
  const ModalResult blended = model.solve(blend);
  ASSERT_TRUE(discrete.ok() && blended.ok()) << blended.message;
  for (std::size_t i = 0; i < discrete.frequencies_hz.size(); ++i) {
    EXPECT_EQ(blended.frequencies_hz[i], discrete.frequencies_hz[i]) << i;  // the same matrices, bit for bit
  }
}

TEST(Blend, InvalidBlendsAreRefusedWithTheVoxel) {
  const GridSize grid{6, 2, 1};
  ModalModel model(VoxelLayout(grid, 1e-3, MaterialIndex{1}), test::two_materials(0.3));
  MaterialBlend blend = MaterialBlend::uniform(grid, 1, 2, 0.5);
  blend.fraction[4] = 1.5;
  ModalResult r = model.solve(blend);
  EXPECT_EQ(r.status, ModalStatus::kInvalidMaterials);
  EXPECT_NE(r.message.find("voxel 4 has fraction 1.5"), std::string::npos) << r.message;
  blend.fraction[4] = 0.5;
  blend.to[2] = 3;
  r = model.solve(blend);
  EXPECT_NE(r.message.find("allowed 1..2"), std::string::npos) << r.message;
  blend.fraction.pop_back();
  EXPECT_EQ(model.solve(blend).status, ModalStatus::kInvalidMaterials);
  EXPECT_THROW(model.eigenvalue_sensitivities(blend, ModalResult{}), std::invalid_argument);
}

// Central differences with step h on a few voxels of a random blend, every mode, against the
// analytic sensitivities (relative 1e-6); the SIMP penalty 1 and 3.
class Sensitivities : public ::testing::TestWithParam<std::tuple<GridSize, unsigned, double>> {};

TEST_P(Sensitivities, MatchCentralFiniteDifferences) {
  const auto [grid, seed, penalty] = GetParam();
  ModalOptions options;
  options.mode_count = 6;
  // Different Poisson ratios and densities: the element-matrix rule, not only E and rho.
  const MaterialLibrary library("pair", "", {Material{"soft", 1e9, 0.3, 1000.0, {}, "test"},
                                             Material{"stiff", 1e10, 0.35, 1300.0, {}, "test"}});
  ModalModel model(VoxelLayout(grid, 1e-3, MaterialIndex{1}), library, {}, {}, options);
  const MaterialBlend blend = random_blend(grid, seed, penalty);
  const ModalResult base = model.solve(blend);
  ASSERT_TRUE(base.ok()) << base.message;
  const Eigen::MatrixXd analytic = model.eigenvalue_sensitivities(blend, base);
  // Central differences with Richardson extrapolation, (4 D(h/2) - D(h)) / 3, error O(h^4): a
  // large step keeps the rounding of low eigenvalues (about eps lambda_max / lambda relative,
  // 1e-12 here) far below the tolerance, and the extrapolation removes the truncation error.
  const double h = 1e-2;
  const auto central = [&](std::size_t v, double step) {
    MaterialBlend plus = blend, minus = blend;
    plus.fraction[v] += step;
    minus.fraction[v] -= step;
    const ModalResult up = model.solve(plus), down = model.solve(minus);
    EXPECT_TRUE(up.ok() && down.ok());
    std::vector<double> d(base.eigenvalues.size());
    for (std::size_t i = 0; i < d.size(); ++i) d[i] = (up.eigenvalues[i] - down.eigenvalues[i]) / (2.0 * step);
    return d;
  };
  std::mt19937 rng(seed + 100);
  for (int probe = 0; probe < 4; ++probe) {
    const std::size_t v = rng() % grid.count();
    const std::vector<double> coarse = central(v, h), fine = central(v, h / 2);
    for (std::size_t i = 0; i < base.eigenvalues.size(); ++i) {
      const double fd = (4.0 * fine[i] - coarse[i]) / 3.0;
      // Relative 1e-6, with a floor of 1e-10 lambda for voxels that barely move a mode.
      EXPECT_NEAR(analytic(static_cast<Eigen::Index>(v), static_cast<Eigen::Index>(i)), fd,
                  1e-6 * std::abs(fd) + 1e-10 * base.eigenvalues[i])
          << "voxel " << v << " mode " << i + 1;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(GridsSeedsPenalties, Sensitivities,
                         ::testing::Combine(::testing::Values(GridSize{16, 4, 1}, GridSize{6, 3, 2}),
                                            ::testing::Values(1u, 2u), ::testing::Values(1.0, 3.0)));

TEST(Sensitivities, SumOverVoxelsIsTheDerivativeOfAUniformChange) {
  // Every voxel's fraction raised together: d lambda / d t = sum over v of d lambda / d x_v.
  const GridSize grid{12, 3, 1};
  ModalModel model(VoxelLayout(grid, 1e-3, MaterialIndex{1}), test::two_materials(0.3));
  const MaterialBlend blend = random_blend(grid, 5, 3.0);
  const ModalResult base = model.solve(blend);
  ASSERT_TRUE(base.ok());
  const Eigen::VectorXd total = model.eigenvalue_sensitivities(blend, base).colwise().sum();
  const auto central = [&](double step) {
    MaterialBlend plus = blend, minus = blend;
    for (double& x : plus.fraction) x += step;
    for (double& x : minus.fraction) x -= step;
    const ModalResult up = model.solve(plus), down = model.solve(minus);
    std::vector<double> d(base.eigenvalues.size());
    for (std::size_t i = 0; i < d.size(); ++i) d[i] = (up.eigenvalues[i] - down.eigenvalues[i]) / (2.0 * step);
    return d;
  };
  const std::vector<double> coarse = central(1e-2), fine = central(5e-3);
  for (std::size_t i = 0; i < base.eigenvalues.size(); ++i) {
    const double fd = (4.0 * fine[i] - coarse[i]) / 3.0;
    EXPECT_NEAR(total[static_cast<Eigen::Index>(i)] / fd, 1.0, 1e-6) << i;
  }
}

TEST(Sensitivities, ClusterSumOfARepeatedPairIsExact) {
  // A cantilever of square section has equal bending pairs; a voxel off the axis splits a pair
  // non-smoothly, so each eigenvalue alone has no derivative there, but the pair's sum (a
  // symmetric function of the cluster) has, and it is the sum of the two sensitivities whatever
  // basis of the pair the solver returns.
  const GridSize grid{10, 2, 2};
  ModalOptions options;
  options.mode_count = 4;
  ModalModel model(VoxelLayout(grid, 1e-3, MaterialIndex{1}), test::two_materials(0.3),
                   {}, BoundaryConditions{}, options);
  const MaterialBlend blend = MaterialBlend::uniform(grid, 1, 2, 0.5);
  const ModalResult base = model.solve(blend);
  ASSERT_TRUE(base.ok()) << base.message;
  ASSERT_NEAR(base.eigenvalues[1] / base.eigenvalues[0], 1.0, 1e-8);  // the repeated pair
  const Eigen::MatrixXd analytic = model.eigenvalue_sensitivities(blend, base);
  const std::size_t v = VoxelLayout(grid, 1e-3).linear_index(3, 1, 0);
  const auto pair_sum = [&](double dx) {
    MaterialBlend moved = blend;
    moved.fraction[v] += dx;
    const ModalResult r = model.solve(moved);
    EXPECT_TRUE(r.ok());
    return r.eigenvalues[0] + r.eigenvalues[1];
  };
  const double h = 1e-2;
  const double coarse = (pair_sum(h) - pair_sum(-h)) / (2 * h);
  const double fine = (pair_sum(h / 2) - pair_sum(-h / 2)) / h;
  const double fd = (4 * fine - coarse) / 3;
  EXPECT_NEAR((analytic(static_cast<Eigen::Index>(v), 0) + analytic(static_cast<Eigen::Index>(v), 1)) / fd, 1.0, 1e-6);
}

}  // namespace
}  // namespace evovox::fem
