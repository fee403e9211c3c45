// Modal parameters from a frequency response (tasks/resonance/modal_fit.h): synthetic responses
// of known modes, exact and with noise, in each quantity; the finite-element model's own
// receptance (its natural frequencies and the damping it was given); peaks, statuses and the
// reader of measured files.

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "evovox/fem/forced_response.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/resonance/measured_frf.h"
#include "evovox/resonance/modal_fit.h"
#include "support/errors.h"
#include "support/slender_cantilever.h"

namespace evovox {
namespace {

using resonance::FrfQuantity;
using resonance::IdentifiedMode;
using resonance::MeasuredFrf;
using resonance::ModalFitOptions;
using resonance::ModalFitStatus;

constexpr double kTwoPi = 2.0 * std::numbers::pi;

IdentifiedMode mode(double hz, double zeta, std::complex<double> constant) {
  IdentifiedMode m;
  m.frequency_hz = hz;
  m.damping_ratio = zeta;
  m.responses.resize(1);
  m.responses[0].modal_constant = constant;
  return m;
}

// Four modes: two close ones (about two half-power bandwidths apart at any damping: peak
// picking cannot part modes closer than that), one with a complex constant (non-proportional
// damping), one of opposite sign (a transfer response).
std::vector<IdentifiedMode> four_modes(double zeta) {
  return {mode(120.0, zeta, {2.0e3, 0.0}), mode(410.0, zeta * 0.8, {-1.5e3, 0.0}),
          mode(410.0 * (1.0 + 5.0 * zeta), zeta * 1.2, {3.0e3, 4.0e2}), mode(1300.0, zeta, {8.0e3, 0.0})};
}

// The response of `modes` (with residuals) on an even grid, optionally with relative complex
// Gaussian noise of `noise` (rms of |e| / |H|).
MeasuredFrf synthetic(const std::vector<IdentifiedMode>& modes, std::complex<double> upper, std::complex<double> lower,
                      FrfQuantity quantity, double low_hz, double high_hz, double step_hz, double noise = 0.0,
                      unsigned seed = 1, std::size_t response = 0) {
  MeasuredFrf frf;
  frf.quantity = quantity;
  frf.origin = "synthetic";
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise / std::sqrt(2.0));
  const int n = resonance::power_of_i_omega(quantity);
  for (double hz = low_hz; hz <= high_hz + 1e-9; hz += step_hz) {
    const double w = kTwoPi * hz;
    std::complex<double> h = upper - lower / (w * w);
    for (const IdentifiedMode& m : modes) {
      const double wr = kTwoPi * m.frequency_hz;
      h += m.responses[response].modal_constant / std::complex<double>(wr * wr - w * w, 2.0 * m.damping_ratio * wr * w);
    }
    std::complex<double> v = std::pow(std::complex<double>(0.0, w), n) * h;
    if (noise > 0.0) v *= std::complex<double>(1.0 + gauss(rng), gauss(rng));
    frf.frequency_hz.push_back(hz);
    frf.value.push_back(v);
  }
  return frf;
}

// --- exact responses: every quantity, three damping levels --------------------------------------

struct ExactCase {
  FrfQuantity quantity;
  double zeta;
};

class ExactResponse : public ::testing::TestWithParam<ExactCase> {};

TEST_P(ExactResponse, RecoversEveryModalParameter) {
  const auto [quantity, zeta] = GetParam();
  const std::vector<IdentifiedMode> truth = four_modes(zeta);
  const MeasuredFrf frf = synthetic(truth, {}, {}, quantity, 20.0, 2000.0, 0.5);
  const resonance::ModalFitSummary r = resonance::fit_modes(frf, {});
  ASSERT_EQ(r.status, ModalFitStatus::kConverged) << r.message;
  ASSERT_EQ(r.modes.size(), truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR(r.modes[i].frequency_hz / truth[i].frequency_hz, 1.0, 1e-9) << "mode " << i + 1;
    EXPECT_NEAR(r.modes[i].damping_ratio / truth[i].damping_ratio, 1.0, 1e-7) << "mode " << i + 1;
    EXPECT_LT(std::abs(r.modes[i].responses[0].modal_constant - truth[i].responses[0].modal_constant),
              1e-7 * std::abs(truth[i].responses[0].modal_constant))
        << "mode " << i + 1;
    // The starting values come from the peaks: near, not equal.
    EXPECT_NEAR(r.modes[i].peak_hz / truth[i].frequency_hz, 1.0, 0.03) << "mode " << i + 1;
  }
  // Every mode of the response is fitted: the backgrounds vanish.
  for (const IdentifiedMode& m : r.modes) {
    EXPECT_LT(std::abs(m.responses[0].background_m_per_n) + std::abs(m.responses[0].background_slope_m_per_n),
              1e-7 * std::abs(m.responses[0].modal_constant) / std::pow(kTwoPi * m.frequency_hz, 2) / m.damping_ratio);
  }
  EXPECT_LT(r.rms_relative_residual, 1e-9);
  EXPECT_GT(r.initial_rms_relative_residual, 1e-3);
  EXPECT_LT(r.points, frf.frequency_hz.size());
}

// A grid coarser than the peaks, as `modes --frf` gives by default: the stiff 40x4 beam's tip
// receptance at 400 points from 0 Hz to its fifth mode (91 Hz steps; mode 1's half-power
// half-width is 25 Hz, so three of them hold one point either side of the top). Each window
// keeps four points either side, enough for its mode and its background: with one, the fit took
// 58 iterations to put mode 1 6e-5 off and its damping 10 % off (measured 2026-12-25).
TEST(ModalFit, GridCoarserThanThePeaks) {
  const VoxelLayout beam({40, 4, 1}, 1e-3, MaterialIndex{2});
  fem::ModalModel model(beam, MaterialLibrary::builtin("paper-two"), {}, {}, fem::ModalOptions{.mode_count = 5});
  const fem::ModalResult modes = model.solve(beam);
  ASSERT_TRUE(modes.ok()) << modes.message;
  MeasuredFrf frf;
  frf.origin = "40x4";
  for (int k = 0; k < 400; ++k) frf.frequency_hz.push_back(modes.frequencies_hz.back() * k / 399.0);
  const std::size_t tip = fem::nearest_node(model.mesh(), {0.04, 0.002, 0.0}) * 2 + 1;
  for (const auto& h : fem::receptance(model.mesh(), modes, tip, tip, frf.frequency_hz)) frf.value.push_back(h);
  const resonance::ModalFitSummary r = resonance::fit_modes(frf, {});
  ASSERT_EQ(r.status, ModalFitStatus::kConverged) << r.message;
  EXPECT_LT(r.iterations, 30);
  // The bending modes 1, 2 and 4 stand out (3 is the extension mode, 5 the band's last point).
  ASSERT_EQ(r.modes.size(), 3u);
  const int shown[] = {0, 1, 3};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.modes[i].frequency_hz / modes.frequencies_hz[shown[i]], 1.0, 1e-5) << "mode " << shown[i] + 1;
    EXPECT_NEAR(r.modes[i].damping_ratio / 0.02, 1.0, 1e-3) << "mode " << shown[i] + 1;
  }
}

// Modes outside the fit (one above the band, a free part's rigid-body mass line below it) are
// the windows' backgrounds: the modes in the band come out all but exact.
TEST(ModalFit, ModesOutsideTheBandAreTheBackground) {
  std::vector<IdentifiedMode> truth = four_modes(0.02);
  std::vector<IdentifiedMode> with_above = truth;
  with_above.push_back(mode(2600.0, 0.02, {2.0e4, 0.0}));
  const MeasuredFrf frf = synthetic(with_above, {1e-9, 0.0}, {40.0, 0.0}, FrfQuantity::kAccelerance, 20.0, 2000.0, 0.5);
  const resonance::ModalFitSummary r = resonance::fit_modes(frf, {});
  ASSERT_EQ(r.status, ModalFitStatus::kConverged) << r.message;
  ASSERT_EQ(r.modes.size(), truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    // Measured at most 4e-6 (mode 4, nearest the mode above the band).
    EXPECT_NEAR(r.modes[i].frequency_hz / truth[i].frequency_hz, 1.0, 1e-5) << "mode " << i + 1;
    EXPECT_NEAR(r.modes[i].damping_ratio / truth[i].damping_ratio, 1.0, 1e-3) << "mode " << i + 1;
  }
  resonance::ModalFitOptions bare;
  bare.background_terms = false;
  const resonance::ModalFitSummary without = resonance::fit_modes(frf, bare);
  ASSERT_EQ(without.modes.size(), truth.size());
  EXPECT_GT(std::abs(without.modes[0].frequency_hz / truth[0].frequency_hz - 1.0),
            10.0 * std::abs(r.modes[0].frequency_hz / truth[0].frequency_hz - 1.0))
      << "without a background the mass line biases the lowest mode";
}

INSTANTIATE_TEST_SUITE_P(ModalFit, ExactResponse,
                         ::testing::Values(ExactCase{FrfQuantity::kReceptance, 0.005}, ExactCase{FrfQuantity::kReceptance, 0.02},
                                           ExactCase{FrfQuantity::kReceptance, 0.05}, ExactCase{FrfQuantity::kMobility, 0.02},
                                           ExactCase{FrfQuantity::kAccelerance, 0.005}, ExactCase{FrfQuantity::kAccelerance, 0.02},
                                           ExactCase{FrfQuantity::kAccelerance, 0.05}));

// --- noise: the errors are small and the standard errors say how small ---------------------------

class NoisyResponse : public ::testing::TestWithParam<unsigned> {};

TEST_P(NoisyResponse, ErrorsWithinTheirStandardErrors) {
  const std::vector<IdentifiedMode> truth = four_modes(0.02);
  // 1 % noise on every point of an accelerance, as a careful hammer test averages to.
  const MeasuredFrf frf = synthetic(truth, {2e-9, 0.0}, {40.0, 0.0}, FrfQuantity::kAccelerance, 20.0, 2000.0, 0.5, 0.01,
                                    GetParam());
  const resonance::ModalFitSummary r = resonance::fit_modes(frf, {});
  ASSERT_EQ(r.status, ModalFitStatus::kConverged) << r.message;
  ASSERT_EQ(r.modes.size(), truth.size()) << "a peak of the noise taken for a mode, or a mode missed";
  // The noise itself, relative to the response's size (below 1 % only near anti-resonances).
  EXPECT_GT(r.rms_relative_residual, 0.005);
  EXPECT_LT(r.rms_relative_residual, 0.0105);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const IdentifiedMode& m = r.modes[i];
    ASSERT_TRUE(m.frequency_se_hz && m.damping_ratio_se) << r.covariance_note;
    const double f_error = m.frequency_hz - truth[i].frequency_hz, z_error = m.damping_ratio - truth[i].damping_ratio;
    EXPECT_LT(std::abs(f_error) / truth[i].frequency_hz, 3e-4) << "mode " << i + 1;
    EXPECT_LT(std::abs(z_error) / truth[i].damping_ratio, 0.05) << "mode " << i + 1;
    // Within 4.5 standard errors (a chance of about 1e-5 per value for a right standard error),
    // and the standard error not inflated by more than a factor 10 over the error seen.
    EXPECT_LT(std::abs(f_error), 4.5 * *m.frequency_se_hz) << "mode " << i + 1;
    EXPECT_LT(std::abs(z_error), 4.5 * *m.damping_ratio_se) << "mode " << i + 1;
    EXPECT_LT(*m.frequency_se_hz / truth[i].frequency_hz, 2e-4) << "mode " << i + 1;
  }
}

INSTANTIATE_TEST_SUITE_P(ModalFit, NoisyResponse, ::testing::Range(1u, 9u));

// Over many noise seeds the errors divided by their standard errors have unit variance, as a
// standard error must (the fit's covariance is right, not only conservative).
TEST(ModalFit, StandardErrorsAreCalibrated) {
  const std::vector<IdentifiedMode> truth = four_modes(0.02);
  double sum = 0.0;
  int count = 0;
  for (unsigned seed = 100; seed < 140; ++seed) {
    const MeasuredFrf frf = synthetic(truth, {2e-9, 0.0}, {40.0, 0.0}, FrfQuantity::kReceptance, 20.0, 2000.0, 1.0, 0.02, seed);
    const resonance::ModalFitSummary r = resonance::fit_modes(frf, {});
    ASSERT_EQ(r.modes.size(), truth.size());
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const double z = (r.modes[i].frequency_hz - truth[i].frequency_hz) / *r.modes[i].frequency_se_hz;
      sum += z * z;
      ++count;
    }
  }
  // 160 values: the mean square of a unit normal lies in 0.7..1.3 with probability 0.99.
  EXPECT_NEAR(sum / count, 1.0, 0.3);
}

// --- the finite-element model's own response -----------------------------------------------------

struct FemCase {
  FrfQuantity quantity;
  bool rayleigh;
};

class FemResponse : public ::testing::TestWithParam<FemCase> {};

// The slender cantilever's tip receptance with its first four modes in the band and eight above:
// the fit gives the modal solve's frequencies and the damping the response was computed with.
TEST_P(FemResponse, GivesTheModelsFrequenciesAndDamping) {
  const auto [quantity, rayleigh] = GetParam();
  static const test::SlenderCantilever beam;
  ASSERT_TRUE(beam.modes.ok());
  fem::ForcedResponseOptions options;
  options.damping = rayleigh ? fem::ModalDamping::proportional(2.0, 2e-6)
                             : fem::ModalDamping::per_mode_ratios({0.01, 0.02, 0.015, 0.03, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02,
                                                                   0.02, 0.02});
  const double f4 = beam.modes.frequencies_hz[3];
  std::vector<double> hz;
  for (double f = 1.0; f <= 1.15 * f4; f += 0.02) hz.push_back(f);
  const std::vector<std::complex<double>> h = fem::receptance(beam.model.mesh(), beam.modes, beam.tip_dof(), beam.tip_dof(), hz, options);
  MeasuredFrf frf;
  frf.quantity = quantity;
  frf.origin = "cantilever";
  frf.frequency_hz = hz;
  const int n = resonance::power_of_i_omega(quantity);
  for (std::size_t k = 0; k < hz.size(); ++k) frf.value.push_back(std::pow(std::complex<double>(0.0, kTwoPi * hz[k]), n) * h[k]);
  const resonance::ModalFitSummary r = resonance::fit_modes(frf, {});
  ASSERT_EQ(r.status, ModalFitStatus::kConverged) << r.message;
  // The in-plane modes below 1.15 f4: the four bending modes (the extension mode lies far above).
  ASSERT_EQ(r.modes.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const double lambda = std::pow(kTwoPi * beam.modes.frequencies_hz[i], 2);
    const double zeta = *options.damping.ratio_of(i, lambda);
    // The modes above the band are each window's background, a line in frequency: exact to
    // about 1e-9 for lightly damped modes (Rayleigh: zeta_4 = 0.24 %, narrow windows); mode 4
    // with 3 % damping, the window 9 % either side, spans enough of mode 5's curving tail to
    // be 2.0e-5 off (window 2: 1e-5; 4: 3.7e-5; 10: 6.5e-5; measured 2026-12-25).
    EXPECT_NEAR(r.modes[i].frequency_hz / beam.modes.frequencies_hz[i], 1.0, i < 3 ? 1e-6 : 5e-5) << "mode " << i + 1;
    EXPECT_NEAR(r.modes[i].damping_ratio / zeta, 1.0, i < 3 ? 1e-4 : 2e-3) << "mode " << i + 1;
    // A driving point: each constant is phi_i(tip)^2 of the M-normalised shape, real and positive.
    const double phi = beam.modes.mode_shapes(static_cast<Eigen::Index>(beam.tip_dof()), static_cast<Eigen::Index>(i));
    EXPECT_NEAR(r.modes[i].responses[0].modal_constant.real() / (phi * phi), 1.0, i < 3 ? 1e-4 : 3e-3) << "mode " << i + 1;
    EXPECT_LT(std::abs(r.modes[i].responses[0].modal_constant.imag()), (i < 3 ? 1e-4 : 3e-3) * phi * phi) << "mode " << i + 1;
  }
}

INSTANTIATE_TEST_SUITE_P(ModalFit, FemResponse,
                         ::testing::Values(FemCase{FrfQuantity::kReceptance, false}, FemCase{FrfQuantity::kAccelerance, false},
                                           FemCase{FrfQuantity::kMobility, true}, FemCase{FrfQuantity::kAccelerance, true}));

// --- peaks and statuses ---------------------------------------------------------------------------

TEST(ModalFit, ModeCountKeepsTheMostProminentPeaks) {
  std::vector<IdentifiedMode> truth = four_modes(0.02);
  truth[0].responses[0].modal_constant *= 0.05;  // a weak mode (a node near the accelerometer)
  const MeasuredFrf frf = synthetic(truth, {}, {}, FrfQuantity::kReceptance, 20.0, 2000.0, 0.5);
  const resonance::ModalFitSummary all = resonance::fit_modes(frf, {});
  ASSERT_EQ(all.status, ModalFitStatus::kConverged) << all.message;
  // Between the weak mode and the next, the tails of modes of opposite sign cancel twice, and
  // the response between those anti-resonances makes a hump at 311 Hz that stands out by 1.42:
  // fitted, it explains next to nothing of the response there, and is dropped.
  ASSERT_EQ(all.rejected_peaks_hz.size(), 1u);
  EXPECT_NEAR(all.rejected_peaks_hz[0], 311.5, 1.0);
  EXPECT_EQ(all.peaks_found, 5u);
  ASSERT_EQ(all.modes.size(), 4u);
  std::size_t weakest = 0;
  for (std::size_t i = 1; i < 4; ++i) {
    if (all.modes[i].prominence < all.modes[weakest].prominence) weakest = i;
  }
  ModalFitOptions options;
  options.mode_count = 3;
  const resonance::ModalFitSummary three = resonance::fit_modes(frf, options);
  ASSERT_EQ(three.status, ModalFitStatus::kConverged) << three.message;
  ASSERT_EQ(three.modes.size(), 3u);
  EXPECT_EQ(three.peaks_found, 5u);
  for (std::size_t i = 0, j = 0; i < 4; ++i) {
    if (i == weakest) continue;
    EXPECT_EQ(three.modes[j++].peak_hz, all.modes[i].peak_hz) << "the least prominent peak is the one left out";
  }
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(all.modes[i].frequency_hz / truth[i].frequency_hz, 1.0, 1e-9);
}

TEST(ModalFit, BandAndNoPeaks) {
  const MeasuredFrf frf = synthetic(four_modes(0.02), {}, {}, FrfQuantity::kReceptance, 20.0, 2000.0, 0.5);
  ModalFitOptions band;
  band.low_hz = 300.0;
  band.high_hz = 600.0;
  const resonance::ModalFitSummary r = resonance::fit_modes(frf, band);
  ASSERT_EQ(r.status, ModalFitStatus::kConverged) << r.message;
  // 410 and 451 Hz; the residuals stand for 120 and 1300 Hz, to first order: the mode at 120 Hz
  // is -A / omega^2 only as far as (120 / 300)^2 is small (measured 7e-5 and 1.1e-4 off).
  ASSERT_EQ(r.modes.size(), 2u);
  EXPECT_NEAR(r.modes[0].frequency_hz / 410.0, 1.0, 3e-4);
  EXPECT_NEAR(r.modes[1].frequency_hz / 451.0, 1.0, 3e-4);
  EXPECT_GE(r.low_hz, 300.0);
  EXPECT_LE(r.high_hz, 600.0);

  ModalFitOptions between;  // a band between resonances: nothing stands out
  between.low_hz = 600.0;
  between.high_hz = 1000.0;
  const resonance::ModalFitSummary none = resonance::fit_modes(frf, between);
  EXPECT_EQ(none.status, ModalFitStatus::kNoPeaks);
  EXPECT_NE(none.message.find("--min-prominence"), std::string::npos) << none.message;
  ModalFitOptions too_many;
  too_many.mode_count = 5;
  EXPECT_EQ(resonance::fit_modes(frf, too_many).status, ModalFitStatus::kNoPeaks);
}

TEST(ModalFit, InvalidOptionsAndTooFewPointsAreRefused) {
  const MeasuredFrf frf = synthetic(four_modes(0.02), {}, {}, FrfQuantity::kReceptance, 20.0, 2000.0, 0.5);
  const auto refused = [&](ModalFitOptions o) { return test::input_error_of([&] { resonance::fit_modes(frf, o); }); };
  ModalFitOptions o;
  o.low_hz = 500.0;
  o.high_hz = 400.0;
  EXPECT_NE(refused(o).find("--band"), std::string::npos);
  o = {};
  o.mode_count = -1;
  EXPECT_NE(refused(o).find("--modes"), std::string::npos);
  o = {};
  o.min_prominence = 1.0;
  EXPECT_NE(refused(o).find("--min-prominence"), std::string::npos);
  o = {};
  o.min_prominence = std::nan("");
  EXPECT_NE(refused(o).find("--min-prominence"), std::string::npos);
  o = {};
  o.max_iterations = 0;
  EXPECT_NE(refused(o).find("--max-iterations"), std::string::npos);
  o = {};
  o.low_hz = 100.0;
  o.high_hz = 102.0;  // 5 points
  EXPECT_NE(refused(o).find("usable points"), std::string::npos) << refused(o);
}

// Work and memory are bounded before the fit starts: twenty broad modes over 80 000 points
// would cost 4e9 operations an iteration; the five most prominent fit. Pure noise stands out
// everywhere: more peaks than one fit takes is a status that says what to do.
TEST(ModalFit, OversizedFitsAreRefusedUpFront) {
  std::vector<IdentifiedMode> twenty;
  for (int r = 0; r < 20; ++r) twenty.push_back(mode(100.0 * std::pow(1.25, r), 0.05, {1e4, 0.0}));
  const MeasuredFrf frf = synthetic(twenty, {}, {}, FrfQuantity::kReceptance, 50.0, 8000.0, 0.1);
  const std::string message = test::input_error_of([&] { resonance::fit_modes(frf, {}); });
  EXPECT_NE(message.find("operations an iteration"), std::string::npos) << message;
  EXPECT_NE(message.find("--modes"), std::string::npos) << message;
  ModalFitOptions five;
  five.mode_count = 5;
  EXPECT_EQ(resonance::fit_modes(frf, five).modes.size(), 5u);

  MeasuredFrf noise;
  noise.quantity = FrfQuantity::kReceptance;
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int k = 1; k <= 5000; ++k) {
    noise.frequency_hz.push_back(k);
    noise.value.emplace_back(gauss(rng), gauss(rng));
  }
  const resonance::ModalFitSummary r = resonance::fit_modes(noise, {});
  EXPECT_EQ(r.status, ModalFitStatus::kFailed);
  EXPECT_GT(r.peaks_found, static_cast<std::size_t>(resonance::kMaxFittedModes));
  EXPECT_NE(r.message.find("raise --min-prominence"), std::string::npos) << r.message;
}

// Each window's residual says how well the modes fitted describe it: near zero for the exact
// response of the modes fitted; with a mode left out (a weak one 6 % above the 1 300 Hz mode,
// kept out by fitting the four most prominent peaks), that window's residual stands far above
// the others', which is how a mode without a peak of its own shows in a fit.
TEST(ModalFit, WindowResidualsShowAModeTheFitLeftOut) {
  std::vector<IdentifiedMode> modes = four_modes(0.02);
  const resonance::ModalFitSummary exact =
      resonance::fit_modes(synthetic(modes, {}, {}, FrfQuantity::kReceptance, 20.0, 2000.0, 0.5), {});
  ASSERT_EQ(exact.modes.size(), 4u);
  for (const IdentifiedMode& m : exact.modes) EXPECT_LT(m.window_rms_relative_residual, 1e-8) << m.frequency_hz;

  modes.push_back(mode(1300.0 * 1.06, 0.02, {1.5e3, 0.0}));
  ModalFitOptions four;
  four.mode_count = 4;
  const resonance::ModalFitSummary r =
      resonance::fit_modes(synthetic(modes, {}, {}, FrfQuantity::kReceptance, 20.0, 2000.0, 0.5), four);
  ASSERT_EQ(r.status, ModalFitStatus::kConverged) << r.message;
  ASSERT_EQ(r.modes.size(), 4u);
  const IdentifiedMode& last = r.modes.back();
  ASSERT_NEAR(last.frequency_hz / 1300.0, 1.0, 0.02);
  for (std::size_t i = 0; i + 1 < r.modes.size(); ++i) {
    EXPECT_GT(last.window_rms_relative_residual, 10.0 * r.modes[i].window_rms_relative_residual) << "mode " << i + 1;
  }
  EXPECT_GT(last.window_rms_relative_residual, 1e-3);
}

// --- the reader ---------------------------------------------------------------------------------

// --- several responses at once (a roving accelerometer) ---------------------------------------

// The four modes seen at three points: each mode's constants differ from point to point (its
// shape), and the first point lies at a node of mode 1 and near one of mode 4.
std::vector<IdentifiedMode> four_modes_at_three_points(double zeta) {
  std::vector<IdentifiedMode> modes = four_modes(zeta);
  const std::complex<double> shapes[4][3] = {{0.0, 0.6, 1.0}, {1.0, -0.4, 0.8}, {0.5, 1.0, -0.7}, {0.02, -1.0, 0.6}};
  for (std::size_t r = 0; r < modes.size(); ++r) {
    const std::complex<double> a = modes[r].responses[0].modal_constant;
    modes[r].responses.clear();
    for (const std::complex<double> phi : shapes[r]) {
      modes[r].responses.emplace_back();
      modes[r].responses.back().modal_constant = a * phi;
    }
  }
  return modes;
}

std::vector<MeasuredFrf> responses_of(const std::vector<IdentifiedMode>& modes, FrfQuantity quantity, double noise = 0.0,
                                      unsigned seed = 1) {
  std::vector<MeasuredFrf> frfs;
  for (std::size_t j = 0; j < modes.front().responses.size(); ++j) {
    frfs.push_back(synthetic(modes, {}, {}, quantity, 20.0, 2000.0, 0.5, noise, seed + 100 * static_cast<unsigned>(j), j));
    frfs.back().origin = "point-" + std::to_string(j + 1) + ".csv";
  }
  return frfs;
}

class GlobalFit : public ::testing::TestWithParam<FrfQuantity> {};

// One frequency and damping per mode, a constant per mode and point: all of them recovered, and
// mode 1, at a node of the first point, found through the other two.
TEST_P(GlobalFit, RecoversSharedModesAndEveryPointsConstants) {
  const std::vector<IdentifiedMode> truth = four_modes_at_three_points(0.01);
  const std::vector<MeasuredFrf> frfs = responses_of(truth, GetParam());
  const resonance::ModalFitSummary r = resonance::fit_modes(frfs, {});
  ASSERT_EQ(r.status, ModalFitStatus::kConverged) << r.message;
  ASSERT_EQ(r.modes.size(), truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR(r.modes[i].frequency_hz / truth[i].frequency_hz, 1.0, 1e-9) << "mode " << i + 1;
    EXPECT_NEAR(r.modes[i].damping_ratio / truth[i].damping_ratio, 1.0, 1e-7) << "mode " << i + 1;
    ASSERT_EQ(r.modes[i].responses.size(), 3u);
    double largest = 0.0;
    for (const auto& a : truth[i].responses) largest = std::max(largest, std::abs(a.modal_constant));
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_LT(std::abs(r.modes[i].responses[j].modal_constant - truth[i].responses[j].modal_constant), 1e-7 * largest)
          << "mode " << i + 1 << ", point " << j + 1;
    }
    EXPECT_TRUE(r.modes[i].frequency_se_hz.has_value());
  }
  EXPECT_LT(r.rms_relative_residual, 1e-9);
  // The first point alone does not show mode 1: no peak near 120 Hz.
  const resonance::ModalFitSummary first = resonance::fit_modes(frfs[0], {});
  for (const IdentifiedMode& m : first.modes) EXPECT_GT(std::abs(m.frequency_hz / 120.0 - 1.0), 0.05) << m.frequency_hz;
}

INSTANTIATE_TEST_SUITE_P(ModalFit, GlobalFit,
                         ::testing::Values(FrfQuantity::kReceptance, FrfQuantity::kMobility, FrfQuantity::kAccelerance));

// With noise on every point, the shared frequencies and dampings stay within their standard
// errors, which are smaller than those of a fit of one point (three times the data).
TEST(ModalFit, GlobalFitWithNoiseIsWithinItsStandardErrors) {
  const std::vector<IdentifiedMode> truth = four_modes_at_three_points(0.02);
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const std::vector<MeasuredFrf> frfs = responses_of(truth, FrfQuantity::kAccelerance, 0.01, seed);
    const resonance::ModalFitSummary all = resonance::fit_modes(frfs, {});
    const resonance::ModalFitSummary last = resonance::fit_modes(frfs[2], {});
    ASSERT_EQ(all.status, ModalFitStatus::kConverged) << all.message;
    ASSERT_EQ(all.modes.size(), truth.size()) << "seed " << seed;
    ASSERT_EQ(last.modes.size(), truth.size()) << "seed " << seed;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      ASSERT_TRUE(all.modes[i].frequency_se_hz && all.modes[i].damping_ratio_se) << all.covariance_note;
      EXPECT_LT(std::abs(all.modes[i].frequency_hz - truth[i].frequency_hz), 4.5 * *all.modes[i].frequency_se_hz)
          << "seed " << seed << ", mode " << i + 1;
      EXPECT_LT(std::abs(all.modes[i].damping_ratio - truth[i].damping_ratio), 4.5 * *all.modes[i].damping_ratio_se)
          << "seed " << seed << ", mode " << i + 1;
      EXPECT_LT(*all.modes[i].frequency_se_hz, *last.modes[i].frequency_se_hz) << "seed " << seed << ", mode " << i + 1;
    }
  }
}

// The standard errors from the Jacobian's response blocks are Ceres' (sparse QR of the whole
// Jacobian), on noisy responses of every quantity, with and without backgrounds.
TEST(ModalFit, ResponseBlockCovarianceIsCeres) {
  const std::vector<IdentifiedMode> truth = four_modes_at_three_points(0.02);
  int compared = 0;
  for (const FrfQuantity quantity : {FrfQuantity::kReceptance, FrfQuantity::kMobility, FrfQuantity::kAccelerance}) {
    for (const bool background : {true, false}) {
      const std::vector<MeasuredFrf> frfs = responses_of(truth, quantity, 0.01, 7);
      resonance::ModalFitOptions blocks;
      blocks.background_terms = background;
      resonance::ModalFitOptions ceres_options = blocks;
      ceres_options.covariance = resonance::FitCovariance::kCeres;
      const resonance::ModalFitSummary a = resonance::fit_modes(frfs, blocks);
      const resonance::ModalFitSummary b = resonance::fit_modes(frfs, ceres_options);
      ASSERT_EQ(a.modes.size(), b.modes.size());
      EXPECT_NE(a.covariance_note.find("response blocks"), std::string::npos) << a.covariance_note;
      EXPECT_NE(b.covariance_note.find("Ceres covariance (sparse QR)"), std::string::npos) << b.covariance_note;
      for (std::size_t i = 0; i < a.modes.size(); ++i) {
        EXPECT_EQ(a.modes[i].frequency_hz, b.modes[i].frequency_hz);  // the fit itself is the same
        ASSERT_TRUE(a.modes[i].frequency_se_hz && b.modes[i].frequency_se_hz) << b.covariance_note;
        EXPECT_NEAR(*a.modes[i].frequency_se_hz / *b.modes[i].frequency_se_hz, 1.0, 1e-9) << "mode " << i + 1;
        EXPECT_NEAR(*a.modes[i].damping_ratio_se / *b.modes[i].damping_ratio_se, 1.0, 1e-9) << "mode " << i + 1;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 24);
}

// A fit of several responses is the same to the last digit whatever the heap's layout: Ceres
// orders the blocks it eliminates by their addresses, and blocks allocated one by one once made
// the last digits depend on where the allocator put them (the length of an output path changed
// them). Here the heap is churned differently before each of three fits.
TEST(ModalFit, GlobalFitDoesNotDependOnTheHeapsLayout) {
  const std::vector<MeasuredFrf> frfs = responses_of(four_modes_at_three_points(0.02), FrfQuantity::kAccelerance, 0.01, 5);
  std::vector<resonance::ModalFitSummary> fits;
  std::vector<std::vector<double>> kept;
  for (int churn = 0; churn < 3; ++churn) {
    // Blocks of a response's parameter size freed in an order that differs each time.
    std::vector<std::vector<double>> freed;
    for (int k = 0; k < 40 + 17 * churn; ++k) freed.emplace_back(24 + (k * 7 + churn) % 13, 1.0);
    for (std::size_t k = 0; k < freed.size(); k += 2) kept.push_back(std::move(freed[k]));
    freed.clear();
    fits.push_back(resonance::fit_modes(frfs, {}));
  }
  for (const resonance::ModalFitSummary& r : fits) {
    ASSERT_EQ(r.modes.size(), fits[0].modes.size());
    for (std::size_t i = 0; i < r.modes.size(); ++i) {
      EXPECT_EQ(r.modes[i].frequency_hz, fits[0].modes[i].frequency_hz);
      EXPECT_EQ(r.modes[i].damping_ratio, fits[0].modes[i].damping_ratio);
      for (std::size_t j = 0; j < 3; ++j) EXPECT_EQ(r.modes[i].responses[j].modal_constant, fits[0].modes[i].responses[j].modal_constant);
    }
  }
}

// A list of one response is the fit of that response, to the last digit.
TEST(ModalFit, OneResponseInAListIsTheSingleFit) {
  const MeasuredFrf frf = synthetic(four_modes(0.02), {1e-9, 0.0}, {}, FrfQuantity::kMobility, 20.0, 2000.0, 0.5, 0.01, 3);
  const resonance::ModalFitSummary one = resonance::fit_modes(frf, {});
  const resonance::ModalFitSummary list = resonance::fit_modes(std::vector<MeasuredFrf>{frf}, {});
  ASSERT_EQ(one.modes.size(), list.modes.size());
  for (std::size_t i = 0; i < one.modes.size(); ++i) {
    EXPECT_EQ(one.modes[i].frequency_hz, list.modes[i].frequency_hz);
    EXPECT_EQ(one.modes[i].responses[0].modal_constant, list.modes[i].responses[0].modal_constant);
    EXPECT_EQ(one.modes[i].frequency_se_hz, list.modes[i].frequency_se_hz);
  }
}

// Responses fitted together share one grid and one quantity: others are refused, naming the file.
TEST(ModalFit, ResponsesOfAnotherGridOrQuantityAreRefused) {
  const std::vector<IdentifiedMode> truth = four_modes_at_three_points(0.02);
  std::vector<MeasuredFrf> frfs = responses_of(truth, FrfQuantity::kReceptance);
  std::vector<MeasuredFrf> other_quantity = frfs;
  other_quantity[1].quantity = FrfQuantity::kAccelerance;
  EXPECT_NE(test::input_error_of([&] { resonance::fit_modes(other_quantity, {}); })
                .find("point-2.csv: quantity accelerance, and point-1.csv: receptance"),
            std::string::npos);
  std::vector<MeasuredFrf> other_grid = frfs;
  other_grid[2].frequency_hz.pop_back();
  other_grid[2].value.pop_back();
  EXPECT_NE(test::input_error_of([&] { resonance::fit_modes(other_grid, {}); })
                .find("point-3.csv: its frequencies are not those of point-1.csv"),
            std::string::npos);
  // The model's value of a response the fit does not have is a broken invariant of the caller.
  const resonance::ModalFitSummary r = resonance::fit_modes(frfs, {});
  EXPECT_THROW(resonance::modal_model_value(r.modes, FrfQuantity::kReceptance, 100.0, 3), std::invalid_argument);
}

TEST(MeasuredFrf, ReadsEvovoxsOwnTableAndAnalyserExports) {
  std::string own = "frequency_hz,magnitude_m_per_n,phase_deg,real_m_per_n,imag_m_per_n,accelerance_m_per_s2_per_n\n";
  std::string polar = "# an analyser's export\nFreq (Hz), Magnitude, Phase (deg)\n";
  std::string spaced = "Freq_Hz Magnitude Phase_deg\n";
  std::string radians = "f_hz,mag,phase_rad\n";
  for (int k = 0; k < 10; ++k) {
    const double hz = 10.0 * k;
    const std::complex<double> v = std::polar(1.0 + k, 0.1 * k);
    own += std::to_string(hz) + ",0,0," + std::to_string(v.real()) + "," + std::to_string(v.imag()) + ",0\n";
    const std::string degrees = std::to_string(0.1 * k * 180.0 / std::numbers::pi);
    polar += std::to_string(hz) + ", " + std::to_string(std::abs(v)) + ", " + degrees + "\r\n";
    spaced += std::to_string(hz) + "  " + std::to_string(std::abs(v)) + "\t" + degrees + "\n";
    radians += std::to_string(hz) + "," + std::to_string(std::abs(v)) + "," + std::to_string(0.1 * k) + "\n";
  }
  const MeasuredFrf a = resonance::parse_measured_frf(own, "own.csv", std::nullopt);
  EXPECT_EQ(a.quantity, FrfQuantity::kReceptance);  // read off real_m_per_n
  const MeasuredFrf b = resonance::parse_measured_frf(polar, "polar.csv", FrfQuantity::kAccelerance);
  EXPECT_EQ(b.quantity, FrfQuantity::kAccelerance);
  const MeasuredFrf c = resonance::parse_measured_frf(radians, "rad.csv", FrfQuantity::kMobility);
  const MeasuredFrf d = resonance::parse_measured_frf(spaced, "spaced.txt", FrfQuantity::kMobility);
  ASSERT_EQ(d.value.size(), 10u);
  ASSERT_EQ(a.value.size(), 10u);
  ASSERT_EQ(b.value.size(), 10u);
  ASSERT_EQ(c.value.size(), 10u);
  for (std::size_t k = 0; k < 10; ++k) {
    EXPECT_LT(std::abs(a.value[k] - b.value[k]), 1e-5 * std::abs(a.value[k]));
    EXPECT_LT(std::abs(a.value[k] - c.value[k]), 1e-5 * std::abs(a.value[k]));
    EXPECT_EQ(b.value[k], d.value[k]);
  }
  std::string accelerance = "frequency_hz,real_m_per_s2_per_n,imag_m_per_s2_per_n\n";
  std::string mobility = "frequency_hz,magnitude_m_per_s_per_n,phase_deg\n";
  for (int k = 1; k <= 8; ++k) {
    accelerance += std::to_string(k) + ",1,1\n";
    mobility += std::to_string(k) + ",1,0\n";
  }
  EXPECT_EQ(resonance::parse_measured_frf(accelerance, "a.csv", std::nullopt).quantity, FrfQuantity::kAccelerance);
  EXPECT_EQ(resonance::parse_measured_frf(mobility, "m.csv", std::nullopt).quantity, FrfQuantity::kMobility);
  // --quantity overrides the names.
  EXPECT_EQ(resonance::parse_measured_frf(mobility, "m.csv", FrfQuantity::kReceptance).quantity, FrfQuantity::kReceptance);
}

struct BadFrf {
  std::string text;
  std::string message;
};

class BadFrfFile : public ::testing::TestWithParam<BadFrf> {};

std::string rows(int count, const std::string& row = "1,1") {
  std::string text;
  for (int k = 0; k < count; ++k) text += std::to_string(k + 1) + "," + row + "\n";
  return text;
}

TEST_P(BadFrfFile, IsRefusedNamingTheProblem) {
  const std::string message =
      test::input_error_of([&] { resonance::parse_measured_frf(GetParam().text, "hammer.csv", std::nullopt); });
  EXPECT_NE(message.find("hammer.csv"), std::string::npos) << message;
  EXPECT_NE(message.find(GetParam().message), std::string::npos) << message;
}

INSTANTIATE_TEST_SUITE_P(
    MeasuredFrf, BadFrfFile,
    ::testing::Values(BadFrf{"", "no rows"}, BadFrf{"1,2,3\n", "expected a header"},
                      BadFrf{"a,real_m_per_n,imag_m_per_n\n" + rows(8, "1,1"), "no frequency column"},
                      BadFrf{"freq,hz,real_m_per_n,imag_m_per_n\n" + rows(8, "1,1,1"), "could each be the frequency"},
                      BadFrf{"frequency_hz,real_m_per_n,x\n" + rows(8, "1,1"), "has no imaginary partner"},
                      BadFrf{"frequency_hz,x,y\n" + rows(8, "1,1"), "no response columns"},
                      BadFrf{"frequency_hz,magnitude_m_per_n,phase\n" + rows(8, "1,1"), "degrees or radians"},
                      BadFrf{"frequency_hz,real,imag\n" + rows(8, "1,1"), "give --quantity"},
                      BadFrf{"frequency_hz,real_m_per_n,imag_m_per_n\n" + rows(7, "1,1"), "at least 8"},
                      BadFrf{"frequency_hz,real_m_per_n,imag_m_per_n\n" + rows(8, "1,1") + "3,1,1\n", "strictly ascending"},
                      BadFrf{"frequency_hz,real_m_per_n,imag_m_per_n\n-1,1,1\n" + rows(8, "1,1"), "negative"},
                      BadFrf{"frequency_hz,real_m_per_n,imag_m_per_n\n" + rows(8, "nan,1"), "not a finite number"},
                      BadFrf{"frequency_hz,real_m_per_n,imag_m_per_n\n" + rows(8, "1e999,1"), "not a finite number"},
                      BadFrf{"frequency_hz,real_m_per_n,imag_m_per_n\n" + rows(8, "1"), "2 fields, the header names 3"},
                      BadFrf{"frequency_hz,magnitude_m_per_n,phase_deg\n" + rows(8, "-1,0"), "negative"}));

}  // namespace
}  // namespace evovox
