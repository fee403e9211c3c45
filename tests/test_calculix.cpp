// Agreement with CalculiX (ccx) on identical meshes: the first 10 frequencies within 0.01%, the
// effective modal masses of those modes, the transmissibility under base excitation and the
// receptance to a point force.
//
// ccx expands 2-D plane-stress elements (CPS8) into one layer of bricks, which is not textbook
// plane stress when nu > 0: plane stress is compared at nu = 0, plane strain (CPE8) and 3-D
// (C3D20, 27-point integration) at nu = 0.3.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdlib>
#include <numbers>
#include <filesystem>
#include <fstream>
#include <random>
#include <tuple>

#include "evovox/fem/base_excitation.h"
#include "evovox/fem/calculix.h"
#include "evovox/fem/forced_response.h"
#include "evovox/fem/modal_model.h"
#include "evovox/fem/modal_participation.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "support/layouts.h"

namespace evovox::fem {
namespace {

// ccx's .dat output for this deck (empty when ccx failed).
std::string run_ccx(const std::string& deck, const std::string& job) {
  const auto dir = std::filesystem::temp_directory_path() / ("evovox_ccx_" + job);
  std::filesystem::create_directories(dir);
  write_file_atomically(dir / (job + ".inp"), deck);
  const std::string command = "cd '" + dir.string() + "' && OMP_NUM_THREADS=1 ccx -i " + job + " > ccx.log 2>&1";
  const int status = std::system(command.c_str());
  EXPECT_EQ(status, 0) << "ccx failed (is calculix-ccx installed? scripts/setup.sh installs it); see " << dir / "ccx.log";
  if (status != 0) return {};
  std::string dat = read_text_file(dir / (job + ".dat"));
  std::filesystem::remove_all(dir);
  return dat;
}

// Within 2 % of a natural frequency, where the seven digits ccx prints of a frequency do not fix
// the steady-state response: such rows are not compared.
bool near_a_resonance(double frequency_hz, const ModalResult& modes) {
  for (const double natural : modes.frequencies_hz)
    if (std::abs(frequency_hz / natural - 1.0) < 0.02) return true;
  return false;
}

// ccx's .dat output of the frequency deck of the model's mesh and these materials.
std::string run_calculix(const ModalModel& model, const VoxelLayout& layout, const std::string& job) {
  return run_ccx(write_calculix_frequency_deck(model.mesh(), model.clamped_node_flags(), model.library(),
                                               layout.materials(), 10),
                 job);
}

void expect_agreement(const VoxelLayout& layout, const MaterialLibrary& library, PlaneModel plane_model,
                      const std::string& job) {
  MeshOptions mesh_options;
  mesh_options.plane_model = plane_model;
  ModalModel model(layout, library, mesh_options);
  const ModalResult ours = model.solve(layout);
  ASSERT_TRUE(ours.ok()) << ours.message;
  const std::string dat = run_calculix(model, layout, job);
  ASSERT_FALSE(dat.empty());
  const std::vector<double> reference = parse_calculix_frequencies(dat);
  ASSERT_GE(reference.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(ours.frequencies_hz[i] / reference[i], 1.0, 1e-4)
        << job << " mode " << i + 1 << ": evovox " << ours.frequencies_hz[i] << " Hz, ccx " << reference[i] << " Hz";
  }

  // Effective modal masses: ccx's columns x, y, z, rx, ry, rz (rotations about the origin); a
  // 2-D model moves in x, y and rz only. ccx prints seven digits, and values far below the total
  // are rounding noise there, so each is compared to its direction's total.
  const ModalParticipation participation = modal_participation(model, layout.materials(), ours);
  const CalculixEffectiveMasses masses = parse_calculix_effective_masses(dat);
  ASSERT_GE(masses.modes.size(), 10u);
  for (std::size_t j = 0; j < participation.motions.size(); ++j) {
    const RigidMotion motion = participation.motions[j];
    const auto column = static_cast<std::size_t>(motion);
    const auto jj = static_cast<Eigen::Index>(j);
    EXPECT_NEAR(participation.totals[jj] / masses.totals[column], 1.0, 1e-6) << job << " total " << to_string(motion);
    for (int i = 0; i < 10; ++i) {
      EXPECT_NEAR(participation.effective_masses(i, jj), masses.modes[static_cast<std::size_t>(i)][column],
                  1e-5 * masses.totals[column])
          << job << " mode " << i + 1 << " " << to_string(motion);
    }
  }
}

TEST(CalculiX, AllSoftBeamPlaneStress) {
  expect_agreement(VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1}), test::two_materials(0.0), PlaneModel::kPlaneStress,
                   "soft");
}

TEST(CalculiX, AllStiffBeamPlaneStress) {
  expect_agreement(VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{2}), test::two_materials(0.0), PlaneModel::kPlaneStress,
                   "stiff");
}

TEST(CalculiX, RandomTwoMaterialBeamPlaneStress) {
  expect_agreement(test::random_layout({40, 10, 1}, 1), test::two_materials(0.0), PlaneModel::kPlaneStress, "random_cps8");
}

TEST(CalculiX, RandomTwoMaterialBeamPlaneStrain) {
  expect_agreement(test::random_layout({40, 10, 1}, 2), test::two_materials(0.3), PlaneModel::kPlaneStrain, "random_cpe8");
}

TEST(CalculiX, RandomTwoMaterial3dBeam) {
  expect_agreement(test::random_layout({8, 3, 2}, 3), test::two_materials(0.3), PlaneModel::kPlaneStress, "random_c3d20");
}

TEST(CalculiX, ParsesTheEigenvalueTable) {
  const std::string dat =
      "\n     E I G E N V A L U E   O U T P U T\n\n MODE NO    EIGENVALUE                       FREQUENCY\n"
      "                                     REAL PART            IMAGINARY PART\n"
      "                           (RAD/TIME)      (CYCLES/TIME     (RAD/TIME)\n\n"
      "      1   0.3688363E+09   0.1920511E+05   0.3056607E+04   0.0000000E+00\n"
      "      2   0.9520226E+10   0.9757164E+05   0.1552894E+05   0.0000000E+00\n\n"
      "     P A R T I C I P A T I O N   F A C T O R S\n";
  const auto f = parse_calculix_frequencies(dat);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_DOUBLE_EQ(f[0], 3056.607);
  EXPECT_DOUBLE_EQ(f[1], 15528.94);
}

// The masses must weigh each material by its density, which two_materials() does not test.
TEST(CalculiX, EffectiveMassesOfTwoDensities3d) {
  expect_agreement(test::random_layout({6, 3, 3}, 9), test::two_densities(), PlaneModel::kPlaneStress,
                   "densities_c3d20");
}

// Base excitation (base_excitation.h) against ccx's *STEADY STATE DYNAMICS with *BASE MOTION on
// the identical 3-D mesh and the same 10 modes. Nearly undamped the two agree; damped (2 % in
// every mode, a ratio per mode, Rayleigh) they differ by ccx's convention alone: it damps the
// absolute velocity (the supports' rigid motion too), which adds -phi Gamma i c_i omega / D_i
// to each mode's term (c_i = 2 zeta_i omega_i, or alpha + beta omega_i^2).
TEST(CalculiX, BaseExcitationAgreesUpToCcxsDampingConvention) {
  const VoxelLayout layout = test::random_layout({10, 3, 2}, 17);
  ModalModel model(layout, test::two_densities());
  const ModalResult modes = model.solve(layout);
  ASSERT_TRUE(modes.ok()) << modes.message;
  const ModalParticipation p = modal_participation(model, layout.materials(), modes);
  const std::size_t node = nearest_node(model.mesh(), {0.010, 0.0015, 0.001});
  const std::size_t dof = node * 3 + 1;
  const auto y = static_cast<Eigen::Index>(1);
  const double w1 = std::sqrt(modes.eigenvalues[0]);
  const std::vector<double> ratios{0.01, 0.03, 0.005, 0.02, 0.04, 0.01, 0.02, 0.03, 0.01, 0.02};
  for (const auto& [damping, job] : {std::pair{ModalDamping::uniform(1e-4), "base_undamped"},
                                     std::pair{ModalDamping::uniform(0.02), "base_damped"},
                                     std::pair{ModalDamping::per_mode_ratios(ratios), "base_per_mode"},
                                     std::pair{ModalDamping::proportional(0.02 * w1, 0.005 / w1), "base_rayleigh"}}) {
    const bool nearly_undamped = !damping.rayleigh && damping.per_mode.empty() && damping.ratio < 1e-3;
    CalculixBaseMotion motion;
    motion.sweep = {.modes = 10, .low_hz = 0.2 * modes.frequencies_hz[0], .high_hz = modes.frequencies_hz[5],
                    .damping = damping};
    motion.direction = 1;
    motion.node = node;
    const std::string dat = run_ccx(write_calculix_base_motion_deck(model.mesh(), model.clamped_node_flags(),
                                                                    model.library(), layout.materials(), motion),
                                    job);
    ASSERT_FALSE(dat.empty());
    const auto ccx = parse_calculix_steady_state(dat, 1);
    int compared = 0;
    for (const auto& [f, u] : ccx) {
      if (near_a_resonance(f, modes)) continue;
      BaseExcitationOptions options;
      options.damping = damping;
      const std::complex<double> ours = base_transmissibility(model.mesh(), modes, p, dof, std::span(&f, 1), options)[0];
      const double omega = 2.0 * std::numbers::pi * f;
      std::complex<double> ccx_convention = ours;
      for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(modes.eigenvalues.size()); ++i) {
        const double lambda = modes.eigenvalues[static_cast<std::size_t>(i)];
        const double c = damping.coefficient(static_cast<std::size_t>(i), lambda);
        const std::complex<double> d(lambda - omega * omega, c * omega);
        ccx_convention -= modes.mode_shapes(static_cast<Eigen::Index>(dof), i) * p.participation_factors(i, y) *
                          std::complex<double>(0.0, c * omega) / d;
      }
      // ccx prints seven digits, the frequencies too: measured differences 2e-7 to 1.5e-5.
      const double scale = std::max(1.0, std::abs(u));
      EXPECT_NEAR(ccx_convention.real(), u.real(), 3e-5 * scale) << job << " at " << f << " Hz";
      EXPECT_NEAR(ccx_convention.imag(), u.imag(), 3e-5 * scale) << job << " at " << f << " Hz";
      if (nearly_undamped) {
        EXPECT_NEAR(ours.real(), u.real(), 3e-5 * scale) << "nearly undamped, at " << f << " Hz";
      }
      ++compared;
    }
    EXPECT_GE(compared, 15) << job;
  }
}

// A point force (forced_response.h) against ccx's *STEADY STATE DYNAMICS with *CLOAD on the
// identical 3-D mesh and the same 10 modes, damped and nearly undamped: with the supports still,
// ccx's damping of absolute velocities is modal damping, so the two agree either way. A driving
// point (the tip) and a transfer (tip force, mid-span response); one ratio per mode; Rayleigh
// damping (ccx's *MODAL DAMPING, RAYLEIGH).
TEST(CalculiX, PointForceReceptanceAgrees) {
  const VoxelLayout layout = test::random_layout({10, 3, 2}, 17);
  ModalModel model(layout, test::two_densities());
  const ModalResult modes = model.solve(layout);
  ASSERT_TRUE(modes.ok()) << modes.message;
  const std::size_t tip = nearest_node(model.mesh(), {0.010, 0.0015, 0.001});
  const std::size_t middle = nearest_node(model.mesh(), {0.005, 0.0015, 0.001});
  const double w1 = std::sqrt(modes.eigenvalues[0]);
  const std::vector<double> ratios{0.01, 0.03, 0.005, 0.02, 0.04, 0.01, 0.02, 0.03, 0.01, 0.02};
  for (const auto& [response, damping, job] :
       {std::tuple{tip, ModalDamping::uniform(0.02), "force_tip"}, std::tuple{middle, ModalDamping::uniform(0.02), "force_mid"},
        std::tuple{middle, ModalDamping::uniform(1e-4), "force_mid_undamped"},
        std::tuple{tip, ModalDamping::per_mode_ratios(ratios), "force_tip_per_mode"},
        std::tuple{middle, ModalDamping::proportional(0.02 * w1, 0.005 / w1), "force_mid_rayleigh"}}) {
    CalculixPointForce force;
    force.sweep = {.modes = 10, .low_hz = 0.0, .high_hz = modes.frequencies_hz[5], .damping = damping};
    force.direction = 1;
    force.force_node = tip;
    force.response_node = response;
    const std::string dat = run_ccx(write_calculix_point_force_deck(model.mesh(), model.clamped_node_flags(),
                                                                    model.library(), layout.materials(), force),
                                    job);
    ASSERT_FALSE(dat.empty());
    const auto ccx = parse_calculix_steady_state(dat, 1);
    double largest = 0.0;
    for (const auto& [f, u] : ccx) largest = std::max(largest, std::abs(u));
    int compared = 0;
    for (const auto& [f, u] : ccx) {
      if (near_a_resonance(f, modes)) continue;
      const std::complex<double> ours = receptance(model.mesh(), modes, response * 3 + 1, tip * 3 + 1, std::span(&f, 1),
                                                   ForcedResponseOptions{.damping = damping})[0];
      // ccx prints seven digits, the frequencies too: measured differences up to 2.5e-6 of |H|.
      EXPECT_NEAR(std::abs(ours - u), 0.0, 1e-5 * std::abs(u) + 1e-6 * largest) << job << " at " << f << " Hz";
      ++compared;
    }
    EXPECT_GE(compared, 15) << job;
  }
}

TEST(CalculiX, ParsesTheEffectiveMassTables) {
  const std::string dat =
      "     E F F E C T I V E   M O D A L   M A S S\n\n"
      "MODE NO.   X-COMPONENT     Y-COMPONENT     Z-COMPONENT     X-ROTATION      Y-ROTATION      Z-ROTATION\n\n"
      "      1   0.1465093E-35   0.2119352E-28   0.9766136E-04   0.3906454E-09   0.2074591E-07   0.4612632E-32\n"
      "      2   0.3774872E-31   0.9789176E-04   0.2454345E-28   0.9789176E-10   0.4808790E-32   0.2094071E-07\n"
      "TOTAL     0.1289525E-03   0.1304270E-03   0.1284560E-03   0.8563091E-09   0.2141764E-07   0.2197839E-07\n\n"
      "     T O T A L   E F F E C T I V E   M A S S\n\n"
      "MODE NO.   X-COMPONENT     Y-COMPONENT     Z-COMPONENT     X-ROTATION      Y-ROTATION      Z-ROTATION\n\n"
      "          0.1584000E-03   0.1584000E-03   0.1584000E-03   0.1056000E-08   0.2154453E-07   0.2217813E-07\n";
  const CalculixEffectiveMasses m = parse_calculix_effective_masses(dat);
  ASSERT_EQ(m.modes.size(), 2u);
  EXPECT_DOUBLE_EQ(m.modes[0][2], 0.9766136e-4);
  EXPECT_DOUBLE_EQ(m.modes[1][5], 0.2094071e-7);
  EXPECT_DOUBLE_EQ(m.totals[0], 0.1584e-3);
  EXPECT_DOUBLE_EQ(m.totals[5], 0.2217813e-7);
  EXPECT_THROW(parse_calculix_effective_masses("no table"), InputError);
}

}  // namespace
}  // namespace evovox::fem
