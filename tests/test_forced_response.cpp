// Receptance to a point force (fem/forced_response.h) against the closed-form response of an
// Euler-Bernoulli cantilever driven at its tip, against the direct solve of the damped equations
// with every mode, against a free body's rigid mass line, and against Foster's theorem for a
// driving point (an anti-resonance between each pair of resonances).

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>

#include "evovox/fem/forced_response.h"
#include "evovox/fem/modal_model.h"
#include "support/dense_modes.h"
#include "support/layouts.h"
#include "support/slender_cantilever.h"

namespace evovox::fem {
namespace {

// The tip deflection per newton of a uniform cantilever under a harmonic tip force:
//   H = (sin bL cosh bL - sinh bL cos bL) / (E I b^3 (1 + cos bL cosh bL)),  b^4 = rho A omega^2 / (E I)
// (from w(0) = w'(0) = 0, w''(L) = 0, E I w'''(L) = -F); L^3 / (3 E I) as omega -> 0.
double cantilever_tip_receptance(double omega, double e, double rho, double length, double height, double thickness) {
  const double ei = e * thickness * height * height * height / 12.0;
  const double b = std::pow(rho * thickness * height * omega * omega / ei, 0.25);
  const double bl = b * length;
  return (std::sin(bl) * std::cosh(bl) - std::sinh(bl) * std::cos(bl)) / (ei * b * b * b * (1.0 + std::cos(bl) * std::cosh(bl)));
}

// The slender cantilever of tests/support (L/h = 80, 12 modes).
using Beam = test::SlenderCantilever;

// Undamped, at rest and below and between the first four resonances: within 0.2 % of the closed
// form (of the static compliance L^3 / 3EI where the response passes near zero). Measured: 6e-5
// at rest (the modes left out and shear), 1e-5 to 1e-4 elsewhere, 6e-4 at 1.2 f1.
TEST(ForcedResponse, ACantileversTipFollowsTheClosedForm) {
  const Beam beam;
  ASSERT_TRUE(beam.modes.ok()) << beam.modes.message;
  const double length = Beam::kLength, height = Beam::kHeight, e = Beam::kYoungsModulus, rho = Beam::kDensity,
               t = Beam::kThickness;
  std::vector<double> frequencies = Beam::off_resonance_frequencies();
  frequencies.insert(frequencies.begin(), 0.0);
  const auto h = receptance(beam.model.mesh(), beam.modes, beam.tip_dof(), beam.tip_dof(), frequencies,
                            ForcedResponseOptions{.damping = ModalDamping::uniform(0.0)});
  const double statics = length * length * length / (3.0 * e * t * height * height * height / 12.0);
  for (std::size_t k = 0; k < frequencies.size(); ++k) {
    const double omega = 2.0 * std::numbers::pi * frequencies[k];
    const double theory = omega == 0.0 ? statics : cantilever_tip_receptance(omega, e, rho, length, height, t);
    EXPECT_NEAR(h[k].real(), theory, 0.002 * std::max(std::abs(theory), statics)) << frequencies[k] << " Hz";
    EXPECT_EQ(h[k].imag(), 0.0) << "undamped: in or out of phase";
  }
}

// With every mode of a small model, modal superposition is the direct solve of
// (K - omega^2 M + i omega C) u = e_k with the modal damping matrix C = M Phi diag(2 zeta
// omega_i) Phi^T M, at any frequency, force and response dof; so also H_jk = H_kj. Rayleigh
// damping is checked against C = alpha M + beta K itself, built without the modes.
class EveryMode : public ::testing::TestWithParam<GridSize> {};

TEST_P(EveryMode, ItIsTheDirectSolution) {
  const VoxelLayout layout = test::random_layout(GetParam(), 23);
  ModalModel model(layout, test::two_densities());
  const ModalModel::Matrices matrices = model.assemble(layout.materials());
  const test::DenseModes dense = test::dense_modes(model, matrices);
  ASSERT_TRUE(dense.modes.ok());
  const Eigen::MatrixXd& k = dense.stiffness;
  const Eigen::MatrixXd& m = dense.mass;
  Eigen::MatrixXd phi(k.rows(), k.cols());  // the modes over the free dofs
  for (std::size_t dof = 0; dof < matrices.free_dof_of.size(); ++dof)
    if (matrices.free_dof_of[dof] >= 0)
      phi.row(matrices.free_dof_of[dof]) = dense.modes.mode_shapes.row(static_cast<Eigen::Index>(dof));
  const Eigen::VectorXd lambda = Eigen::Map<const Eigen::VectorXd>(dense.modes.eigenvalues.data(), k.cols());
  // Two free dofs of the mesh, far apart: the last free node's y and the middle free node's x.
  const auto d = static_cast<std::size_t>(model.mesh().dimension);
  std::size_t j = model.mesh().dof_count() - d + 1;
  while (matrices.free_dof_of[j] < 0) j -= d;
  std::size_t i = (model.mesh().node_count() / 2) * d;
  while (matrices.free_dof_of[i] < 0) i += d;
  const double f1 = std::sqrt(lambda[0]) / (2.0 * std::numbers::pi);
  const std::vector<double> frequencies{0.0, 0.37 * f1, 1.61 * f1, 3.3 * f1};
  const double omega1 = std::sqrt(lambda[0]);
  const std::vector<ModalDamping> dampings{ModalDamping::uniform(0.0), ModalDamping::uniform(0.05),
                                           ModalDamping::proportional(0.03 * omega1, 0.02 / omega1)};
  for (const ModalDamping& damping : dampings) {
    const double zeta = damping.rayleigh ? -1.0 : damping.ratio;  // for the messages
    const Eigen::MatrixXd c = damping.rayleigh
                                  ? Eigen::MatrixXd(damping.alpha_per_s * m + damping.beta_s * k)
                                  : Eigen::MatrixXd(m * phi * (2.0 * damping.ratio * lambda.cwiseSqrt()).asDiagonal() *
                                                    phi.transpose() * m);
    const ForcedResponseOptions options{.damping = damping};
    const auto ji = receptance(model.mesh(), dense.modes, j, i, frequencies, options);
    const auto ij = receptance(model.mesh(), dense.modes, i, j, frequencies, options);
    for (std::size_t n = 0; n < frequencies.size(); ++n) {
      const double omega = 2.0 * std::numbers::pi * frequencies[n];
      const Eigen::MatrixXcd dynamic = (k - omega * omega * m).cast<std::complex<double>>() +
                                       std::complex<double>(0.0, omega) * c.cast<std::complex<double>>();
      Eigen::VectorXcd force = Eigen::VectorXcd::Zero(k.cols());
      force[matrices.free_dof_of[i]] = 1.0;
      const std::complex<double> direct = dynamic.lu().solve(force)[matrices.free_dof_of[j]];
      EXPECT_NEAR(std::abs(ji[n] - direct) / std::abs(direct), 0.0, 1e-8) << "zeta " << zeta << " at " << frequencies[n];
      EXPECT_NEAR(std::abs(ij[n] - ji[n]) / std::abs(direct), 0.0, 1e-12) << "reciprocity";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(TwoAndThreeD, EveryMode,
                         ::testing::Values(GridSize{5, 2, 1}, GridSize{4, 3, 1}, GridSize{3, 2, 2}));

// A free body far below its first elastic resonance moves rigidly: the accelerance -omega^2 H
// of a point driven along y at distance e from the centre of mass is 1/m + e^2/J (J about the
// centre), and 1/m for a force through the centre.
TEST(ForcedResponse, AFreeBodyFollowsItsRigidMassLine) {
  const VoxelLayout layout({12, 4, 1}, 1e-3, MaterialIndex{1});
  const double rho = 1250.0;
  const MaterialLibrary library = test::single_material(2e9, 0.3, rho);
  ModalModel model(layout, library, {}, BoundaryConditions::free_free(), ModalOptions{.mode_count = 5});
  const ModalResult modes = model.solve(layout);
  ASSERT_TRUE(modes.ok()) << modes.message;
  ASSERT_TRUE(modes.rigid_body[0] && modes.rigid_body[1] && modes.rigid_body[2] && !modes.rigid_body[3]);
  const double mass = rho * 0.012 * 0.004 * 0.001;
  const double inertia = mass * (0.012 * 0.012 + 0.004 * 0.004) / 12.0;
  const std::vector<double> low{modes.frequencies_hz[3] / 1000.0};
  const std::size_t end = nearest_node(model.mesh(), {0.012, 0.002, 0.0}) * 2 + 1;
  const std::size_t centre = nearest_node(model.mesh(), {0.006, 0.002, 0.0}) * 2;
  const double omega2 = std::pow(2.0 * std::numbers::pi * low[0], 2);
  const double at_end = -omega2 * receptance(model.mesh(), modes, end, end, low)[0].real();
  EXPECT_NEAR(at_end / (1.0 / mass + 0.006 * 0.006 / inertia), 1.0, 1e-5);
  const double at_centre = -omega2 * receptance(model.mesh(), modes, centre, centre, low)[0].real();
  EXPECT_NEAR(at_centre * mass, 1.0, 1e-5);
}

// Foster's theorem: an undamped driving-point receptance rises with frequency between its poles,
// so between each pair of resonances it crosses zero once (an anti-resonance), as a hammer test
// on the point it measures shows. Poles of modes the point does not move in are no poles.
TEST(ForcedResponse, ADrivingPointHasAnAntiresonanceBetweenResonances) {
  const Beam beam;
  ASSERT_TRUE(beam.modes.ok());
  const std::size_t dof = beam.tip_dof();
  std::vector<double> poles;
  double largest = 0.0;
  for (Eigen::Index i = 0; i < beam.modes.mode_shapes.cols(); ++i)
    largest = std::max(largest, std::abs(beam.modes.mode_shapes(static_cast<Eigen::Index>(dof), i)));
  for (Eigen::Index i = 0; i < beam.modes.mode_shapes.cols(); ++i)
    if (std::abs(beam.modes.mode_shapes(static_cast<Eigen::Index>(dof), i)) > 1e-6 * largest)
      poles.push_back(beam.modes.frequencies_hz[static_cast<std::size_t>(i)]);
  ASSERT_GE(poles.size(), 6u);
  for (std::size_t p = 0; p + 1 < poles.size(); ++p) {
    std::vector<double> grid;
    for (int k = 1; k < 400; ++k) grid.push_back(poles[p] + (poles[p + 1] - poles[p]) * k / 400.0);
    const auto h = receptance(beam.model.mesh(), beam.modes, dof, dof, grid, ForcedResponseOptions{.damping = ModalDamping::uniform(0.0)});
    int crossings = 0;
    for (std::size_t k = 1; k < h.size(); ++k) {
      EXPECT_GT(h[k].real(), h[k - 1].real()) << "between " << poles[p] << " and " << poles[p + 1] << " Hz";
      if ((h[k].real() > 0.0) != (h[k - 1].real() > 0.0)) ++crossings;
    }
    EXPECT_EQ(crossings, 1) << "between " << poles[p] << " and " << poles[p + 1] << " Hz";
  }
}

// Rayleigh damping is modal damping with zeta_i = alpha / (2 omega_i) + beta omega_i / 2: given
// those ratios mode by mode, the response is the same; ratios per mode must be one per mode.
TEST(ForcedResponse, RayleighDampingIsItsRatiosPerMode) {
  const Beam beam;
  ASSERT_TRUE(beam.modes.ok());
  const double w1 = std::sqrt(beam.modes.eigenvalues[0]);
  const ModalDamping rayleigh = ModalDamping::proportional(0.02 * w1, 0.001 / w1);
  std::vector<double> ratios;
  for (std::size_t i = 0; i < beam.modes.eigenvalues.size(); ++i) {
    ratios.push_back(*rayleigh.ratio_of(i, beam.modes.eigenvalues[i]));
  }
  EXPECT_NEAR(ratios[0], 0.0105, 1e-15);  // 0.02 / 2 + 0.001 / 2 at omega_1
  EXPECT_GT(ratios.back(), ratios[1]) << "stiffness-proportional damping grows with frequency";
  std::vector<double> grid;
  for (int k = 0; k <= 200; ++k) grid.push_back(beam.modes.frequencies_hz[5] * k / 200.0);
  const std::size_t dof = beam.tip_dof();
  const auto a = receptance(beam.model.mesh(), beam.modes, dof, dof, grid, ForcedResponseOptions{.damping = rayleigh});
  const auto b = receptance(beam.model.mesh(), beam.modes, dof, dof, grid,
                            ForcedResponseOptions{.damping = ModalDamping::per_mode_ratios(ratios)});
  for (std::size_t k = 0; k < grid.size(); ++k) EXPECT_NEAR(std::abs(a[k] - b[k]) / std::abs(b[k]), 0.0, 1e-12) << grid[k];
  std::string error;
  EXPECT_FALSE(ModalDamping::per_mode_ratios({0.01, 0.02}).IsValid(12, &error));
  EXPECT_NE(error.find("2 damping ratios for 12 modes"), std::string::npos) << error;
  EXPECT_FALSE(ModalDamping::proportional(-1.0, 0.0).IsValid(12, &error));
  EXPECT_FALSE(ModalDamping::proportional(0.0, std::nan("")).IsValid(12, &error));
  EXPECT_FALSE(ModalDamping::proportional(1e300, 1e300).IsValid(12, &error));  // once: NaN at 0 Hz
  EXPECT_NE(error.find("allowed 0 .. 1e30 each"), std::string::npos) << error;
  EXPECT_TRUE(ModalDamping::proportional(0.0, 0.0).IsValid(12, &error));
  // A rigid-body mode has no ratio under mass-proportional damping, but a finite term alpha.
  EXPECT_FALSE(ModalDamping::proportional(3.0, 0.0).ratio_of(0, 0.0).has_value());
  EXPECT_EQ(ModalDamping::proportional(3.0, 0.0).coefficient(0, 0.0), 3.0);
}

TEST(ForcedResponse, RefusesWhatItCannotAnswer) {
  const Beam beam;
  const double f[] = {10.0};
  const std::size_t dof = beam.tip_dof();
  EXPECT_THROW(receptance(beam.model.mesh(), beam.modes, dof, dof, f, ForcedResponseOptions{.damping = ModalDamping::uniform(1.0)}),
               std::invalid_argument);
  const double negative[] = {-1.0};
  EXPECT_THROW(receptance(beam.model.mesh(), beam.modes, dof, dof, negative), std::invalid_argument);
  const double nan[] = {std::nan("")};
  EXPECT_THROW(receptance(beam.model.mesh(), beam.modes, dof, dof, nan), std::invalid_argument);
  EXPECT_THROW(receptance(beam.model.mesh(), beam.modes, beam.model.mesh().dof_count(), dof, f), std::invalid_argument);
  EXPECT_THROW(receptance(beam.model.mesh(), beam.modes, dof, beam.model.mesh().dof_count(), f), std::invalid_argument);
  // A free part: infinite at 0 Hz, and without its rigid-body modes the mass line is missing.
  const VoxelLayout small({6, 2, 1}, 1e-3, MaterialIndex{1});
  ModalModel free(small, beam.library, {}, BoundaryConditions::free_free(), ModalOptions{.mode_count = 5});
  const ModalResult free_modes = free.solve(small);
  ASSERT_TRUE(free_modes.ok());
  const double zero[] = {0.0};
  EXPECT_THROW(receptance(free.mesh(), free_modes, 1, 1, zero), std::invalid_argument);
  EXPECT_NO_THROW(receptance(free.mesh(), free_modes, 1, 1, f));
  ModalModel skipping(small, beam.library, {}, BoundaryConditions::free_free(),
                      ModalOptions{.mode_count = 5, .skip_rigid_body_modes = true});
  const ModalResult elastic = skipping.solve(small);
  ASSERT_TRUE(elastic.ok());
  EXPECT_THROW(receptance(skipping.mesh(), elastic, 1, 1, f), std::invalid_argument);
}

}  // namespace
}  // namespace evovox::fem
