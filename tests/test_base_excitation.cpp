// Transmissibility under base excitation (fem/base_excitation.h) against the closed-form
// response of a base-driven Euler-Bernoulli cantilever, against a direct solve of the undamped
// equations with every mode, and against the half-power bandwidth of a damped resonance.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>

#include "evovox/fem/base_excitation.h"
#include "evovox/fem/modal_model.h"
#include "evovox/fem/modal_participation.h"
#include "support/dense_modes.h"
#include "support/layouts.h"
#include "support/slender_cantilever.h"

namespace evovox::fem {
namespace {

// The absolute tip motion over the base motion of a uniform cantilever whose clamp moves
// harmonically: (cosh bL + cos bL) / (1 + cosh bL cos bL), with b^4 = rho A omega^2 / (E I)
// (from w(0) = Y, w'(0) = 0, w''(L) = w'''(L) = 0).
double cantilever_tip_transmissibility(double omega, double e, double rho, double length, double height) {
  const double b = std::pow(12.0 * rho * omega * omega / (e * height * height), 0.25) * length;
  return (std::cosh(b) + std::cos(b)) / (1.0 + std::cosh(b) * std::cos(b));
}

// The slender cantilever of tests/support (L/h = 80, 12 modes).
using Beam = test::SlenderCantilever;

// Undamped, between and below the first four resonances: within 1 % of the closed form (of
// the larger of |T| and 1, as the response passes through anti-resonances). Measured: 2e-5 at
// 0.3 f1, 0.05-0.2 % between resonances, 0.8 % at 0.85 f3.
TEST(BaseExcitation, ACantileversTipFollowsTheClosedForm) {
  const Beam beam;
  ASSERT_TRUE(beam.modes.ok()) << beam.modes.message;
  const ModalParticipation p = modal_participation(beam.model, beam.layout.materials(), beam.modes);
  const double length = Beam::kLength, height = Beam::kHeight, e = Beam::kYoungsModulus, rho = Beam::kDensity;
  const std::vector<double> frequencies = Beam::off_resonance_frequencies();
  BaseExcitationOptions options;
  options.direction = RigidMotion::kY;
  options.damping = ModalDamping::uniform(0.0);
  const auto t = base_transmissibility(beam.model.mesh(), beam.modes, p, beam.tip_dof(), frequencies, options);
  for (std::size_t k = 0; k < frequencies.size(); ++k) {
    const double theory = cantilever_tip_transmissibility(2.0 * std::numbers::pi * frequencies[k], e, rho, length, height);
    EXPECT_NEAR(t[k].real(), theory, 0.01 * std::max(1.0, std::abs(theory))) << frequencies[k] << " Hz";
    EXPECT_NEAR(t[k].imag(), 0.0, 1e-12) << "undamped: in or out of phase";
  }
  // At rest the tip moves with the clamp.
  const double zero[] = {0.0};
  EXPECT_NEAR(base_transmissibility(beam.model.mesh(), beam.modes, p, beam.tip_dof(), zero, options)[0].real(), 1.0, 1e-15);
}

// With every mode of a small model, modal superposition is the direct solve of
// (K - omega^2 M) q = omega^2 M r u_g at any frequency that is not a natural one.
TEST(BaseExcitation, WithEveryModeItIsTheDirectSolution) {
  for (const GridSize size : {GridSize{5, 2, 1}, GridSize{3, 2, 2}}) {
    const VoxelLayout layout = test::random_layout(size, 21);
    const MaterialLibrary library = test::two_densities();
    ModalModel model(layout, library);
    const ModalModel::Matrices matrices = model.assemble(layout.materials());
    const test::DenseModes dense = test::dense_modes(model, matrices);
    ASSERT_TRUE(dense.modes.ok());
    const Eigen::MatrixXd& k = dense.stiffness;
    const Eigen::MatrixXd& m = dense.mass;
    const ModalResult& all = dense.modes;
    const ModalParticipation p = modal_participation(model.mesh(), matrices.mass, matrices.free_dof_of, all.mode_shapes);
    const int d = model.mesh().dimension;
    const Eigen::VectorXd r = [&] {
      Eigen::VectorXd v = Eigen::VectorXd::Zero(k.cols());
      for (std::size_t dof = 0; dof < matrices.free_dof_of.size(); ++dof)
        if (matrices.free_dof_of[dof] >= 0 && static_cast<int>(dof % static_cast<std::size_t>(d)) == 1) v[matrices.free_dof_of[dof]] = 1.0;
      return v;
    }();
    const double f1 = std::sqrt(all.eigenvalues[0]) / (2.0 * std::numbers::pi);
    const std::vector<double> frequencies{0.37 * f1, 1.61 * f1, 3.3 * f1};
    BaseExcitationOptions options;
    options.damping = ModalDamping::uniform(0.0);
    // The last free node's y dof.
    std::size_t dof = model.mesh().dof_count() - static_cast<std::size_t>(d) + 1;
    while (matrices.free_dof_of[dof] < 0) dof -= static_cast<std::size_t>(d);
    const auto t = base_transmissibility(model.mesh(), all, p, dof, frequencies, options);
    for (std::size_t j = 0; j < frequencies.size(); ++j) {
      const double omega = 2.0 * std::numbers::pi * frequencies[j];
      const Eigen::VectorXd q = (k - omega * omega * m).lu().solve(omega * omega * (m * r));
      const double direct = 1.0 + q[matrices.free_dof_of[dof]];
      EXPECT_NEAR(t[j].real() / direct, 1.0, 1e-8) << size.nx << "x" << size.ny << "x" << size.nz << " at " << frequencies[j];
    }
  }
}

// A damped resonance: the half-power bandwidth of the first peak is 2 zeta f1 (to first order
// in zeta), and the peak grows as 1 / zeta.
TEST(BaseExcitation, AResonancesBandwidthIsTwiceTheDampingRatio) {
  const Beam beam;
  ASSERT_TRUE(beam.modes.ok()) << beam.modes.message;
  const ModalParticipation p = modal_participation(beam.model, beam.layout.materials(), beam.modes);
  const double f1 = beam.modes.frequencies_hz[0];
  std::vector<double> grid;
  for (int k = 0; k <= 20000; ++k) grid.push_back(f1 * (0.9 + 0.2 * k / 20000.0));
  std::vector<double> peaks;
  for (const double zeta : {0.01, 0.02}) {
    BaseExcitationOptions options;
    options.damping = ModalDamping::uniform(zeta);
    const auto t = base_transmissibility(beam.model.mesh(), beam.modes, p, beam.tip_dof(), grid, options);
    double peak = 0.0;
    for (const auto& v : t) peak = std::max(peak, std::abs(v));
    double low = 0.0, high = 0.0;
    for (std::size_t k = 0; k < grid.size(); ++k) {
      if (std::abs(t[k]) >= peak / std::sqrt(2.0)) {
        if (low == 0.0) low = grid[k];
        high = grid[k];
      }
    }
    EXPECT_NEAR((high - low) / (2.0 * zeta * f1), 1.0, 0.02) << "zeta " << zeta;
    peaks.push_back(peak);
  }
  EXPECT_NEAR(peaks[0] / peaks[1], 2.0, 0.02);
  // About 1 / (2 zeta) times the first mode's share of the tip's motion, phi_1(L) Gamma_1 =
  // 2 sqrt(0.6131) = 1.566 in beam theory (phi_1(L) = 2 with int phi_1^2 = L, and Gamma_1^2 the
  // 61.31 % effective mass; the shares of all modes add up to 1).
  EXPECT_NEAR(peaks[1] * 2.0 * 0.02, 1.566, 0.03);
}

TEST(BaseExcitation, RefusesWhatIsNotABaseExcitation) {
  const Beam beam;
  const ModalParticipation p = modal_participation(beam.model, beam.layout.materials(), beam.modes);
  const double f[] = {10.0};
  BaseExcitationOptions options;
  options.direction = RigidMotion::kZ;  // a 2-D part moves in its plane
  EXPECT_THROW(base_transmissibility(beam.model.mesh(), beam.modes, p, 1, f, options), std::invalid_argument);
  options.direction = RigidMotion::kRotationZ;
  EXPECT_THROW(base_transmissibility(beam.model.mesh(), beam.modes, p, 1, f, options), std::invalid_argument);
  options = {};
  options.damping = ModalDamping::uniform(1.0);
  EXPECT_THROW(base_transmissibility(beam.model.mesh(), beam.modes, p, 1, f, options), std::invalid_argument);
  options = {};
  const double negative[] = {-1.0};
  EXPECT_THROW(base_transmissibility(beam.model.mesh(), beam.modes, p, 1, negative, options), std::invalid_argument);
  EXPECT_THROW(base_transmissibility(beam.model.mesh(), beam.modes, p, beam.model.mesh().dof_count(), f, options),
               std::invalid_argument);
  // A free part: its rigid-body modes say it has no supports.
  ModalModel free(beam.layout, beam.library, {}, BoundaryConditions::free_free(), ModalOptions{.mode_count = 5});
  const ModalResult free_modes = free.solve(beam.layout);
  ASSERT_TRUE(free_modes.ok());
  const ModalParticipation free_p = modal_participation(free, beam.layout.materials(), free_modes);
  EXPECT_THROW(base_transmissibility(free.mesh(), free_modes, free_p, 1, f, options), std::invalid_argument);
}

}  // namespace
}  // namespace evovox::fem
