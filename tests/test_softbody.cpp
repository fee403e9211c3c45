// The soft-body simulator against physics it must obey: thermal expansion, statics of a column
// and a cantilever (beam theory), Coulomb friction, conservation laws, symmetry, divergence
// reporting and determinism.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <set>

#include "evovox/cppn/inputs.h"
#include "evovox/materials/input_error.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/locomotion/ensemble.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/locomotion/step_check.h"
#include "evovox/locomotion/step_convergence.h"
#include <Eigen/Geometry>

#include "evovox/softbody/rotation.h"
#include "evovox/softbody/soft_body.h"
#include "evovox/softbody/vxa_physics.h"
#include "support/errors.h"
#include "support/layouts.h"

namespace evovox::softbody {
namespace {

// The locomotion task is tested here with the simulator it runs on.
using namespace evovox::locomotion;

constexpr double kL = 0.01;  // 1 cm voxels

Material material(const std::string& name, double e, double rho, double cte = 0.0) {
  Material m;
  m.name = name;
  m.youngs_modulus_pa = e;
  m.poisson_ratio = 0.35;
  m.density_kg_per_m3 = rho;
  m.thermal_expansion_per_k = cte;
  return m;
}

MaterialLibrary library_of(std::vector<Material> materials) { return MaterialLibrary("test", "", std::move(materials)); }

PhysicsOptions free_space() {
  PhysicsOptions o;
  o.gravity_m_per_s2 = 0.0;
  o.floor = false;
  return o;
}

VoxelLayout bar(int n, MaterialIndex m, int axis = 0) {
  GridSize g{1, 1, 1};
  (axis == 0 ? g.nx : axis == 1 ? g.ny : g.nz) = n;
  return VoxelLayout(g, kL, m);
}

TEST(SoftBody, FreeThermalExpansionEqualsCteTimesTemperatureChange) {
  // A muscle bar actuated slowly (0.25 Hz, far below its ~100 Hz first mode) at the crest of
  // the temperature wave: every link's length is L (1 + CTE dT).
  const MaterialLibrary lib = library_of({material("muscle", 5e6, 1e3, 0.01)});
  PhysicsOptions o = free_space();
  o.actuation_frequency_hz = 0.25;
  o.temperature_amplitude_k = 14.0;
  SoftBody body(bar(4, 1), lib, o);
  body.run_until(1.0, true);  // a quarter period: sin = 1
  const double length = body.position(3)[0] - body.position(0)[0];
  EXPECT_NEAR(length / (3 * kL), 1.0 + 0.01 * 14.0, 2e-4);
  // Perpendicular to the bar nothing moves.
  EXPECT_NEAR(body.position(3)[1], body.position(0)[1], 1e-12);
}

// Every physics model, for the laws all of them must obey.
class SoftBodyModel : public ::testing::TestWithParam<PhysicsModel> {
 protected:
  PhysicsOptions options() const {
    PhysicsOptions o;
    o.model = GetParam();
    return o;
  }
  bool voxelyze() const { return GetParam() != PhysicsModel::kClassic; }
};

std::string model_name(const ::testing::TestParamInfo<PhysicsModel>& info) {
  std::string name(to_string(info.param));
  std::erase(name, '-');
  return name;
}

INSTANTIATE_TEST_SUITE_P(Models, SoftBodyModel,
                         ::testing::Values(PhysicsModel::kVoxelyze, PhysicsModel::kVoxelyzeMidFrame,
                                           PhysicsModel::kVoxelyzeCorrected, PhysicsModel::kClassic),
                         model_name);

TEST_P(SoftBodyModel, ColumnUnderGravityCompressesAsYoungsModulusPredicts) {
  // Voxelyze's Poisson rule stiffens a column's end links (an end voxel has one link along the
  // column, so none of its axes counts as constrained and its transverse strain is zero: the link
  // to it sees half the transverse relief, E_hat (1 - nu - nu^2) instead of E); its nu = 0
  // column is E's. Voxelyze's own numbers with nu = 0.35 are checked in test_voxelyze_reference.
  Material soft = material("soft", 5e6, 1e5);
  if (voxelyze()) soft.poisson_ratio = 0.0;
  const MaterialLibrary lib = library_of({soft});
  const PhysicsOptions o = options();
  const int n = 5;
  SoftBody body(bar(n, 1, 2), lib, o);
  body.run_until(1.0, false);
  const double m = 1e5 * kL * kL * kL;
  const double g = o.gravity_m_per_s2;
  const double k = 5e6 * kL;  // link stiffness E L (a free column: Poisson's terms cancel to first order)
  // Voxelyze's floor spring is E A / (L / 2) = 2 E L; the classic model's E L.
  const double k_floor = voxelyze() ? 2.0 * k : k;
  // Bottom voxel rests on the floor spring under the whole weight; link j carries the voxels above.
  double expected = 0.5 * kL - n * m * g / k_floor;
  for (int j = 0; j < n - 1; ++j) expected += kL - (n - 1 - j) * m * g / k;
  const double compression = (n - 0.5) * kL - expected;
  const double measured = (n - 0.5) * kL - body.position(n - 1)[2];
  EXPECT_NEAR(measured / compression, 1.0, 0.01) << "compression " << compression << " m";
  EXPECT_NEAR(body.velocity(n - 1)[2], 0.0, 1e-6);
}

TEST(SoftBody, HorizontalCantileverSagsAsBeamTheoryPredicts) {
  // Five stiff voxels along x, the first held; nodal weights on an Euler-Bernoulli beam with
  // I = L^4 / 12: tip deflection = sum_j P x_j^2 (3 x_tip - x_j) / (6 E I).
  const double e = 5e8, rho = 1e4;
  const MaterialLibrary lib = library_of({material("stiff", e, rho)});
  PhysicsOptions o;
  o.floor = false;
  SoftBody body(bar(5, 1), lib, o);
  body.set_fixed(0);
  const double z0 = body.position(4)[2];
  body.run_until(0.3, false);
  const double p = rho * kL * kL * kL * o.gravity_m_per_s2;
  const double ei = e * std::pow(kL, 4) / 12.0;
  const double tip = 4 * kL;
  double expected = 0.0;
  for (int j = 1; j <= 4; ++j) expected += p * std::pow(j * kL, 2) * (3 * tip - j * kL) / (6 * ei);
  const double sag = z0 - body.position(4)[2];
  EXPECT_NEAR(sag / expected, 1.0, 0.02) << "sag " << sag << " m, beam theory " << expected << " m";
}

TEST(SoftBody, CoulombFrictionHoldsBelowStaticLimitAndSlidesAbove) {
  const MaterialLibrary lib = library_of({material("block", 5e6, 1e5)});
  const double m = 1e5 * kL * kL * kL;
  PhysicsOptions o;
  o.global_damping_ratio = 0.0;  // Coulomb friction alone
  const double weight = m * o.gravity_m_per_s2;
  const auto push = [&](double fraction_of_static) {
    SoftBody body(VoxelLayout(GridSize{1, 1, 1}, kL, MaterialIndex{1}), lib, o);
    body.run_until(0.2, false);  // settle on the floor
    const double x0 = body.position(0)[0];
    body.set_external_force(0, {fraction_of_static * 1.0 * weight, 0.0, 0.0});  // mu_s = 1
    body.run_until(0.4, false);
    return std::pair{body.position(0)[0] - x0, body.velocity(0)[0]};
  };
  const auto [held, held_speed] = push(0.9);
  EXPECT_EQ(held, 0.0);
  EXPECT_EQ(held_speed, 0.0);
  const auto [slid, speed] = push(1.2);
  // Sliding against kinetic friction mu_k = 0.5: a = (1.2 - 0.5) g for 0.2 s.
  const double a = (1.2 - 0.5) * o.gravity_m_per_s2;
  EXPECT_NEAR(speed / (a * 0.2), 1.0, 0.02);
  EXPECT_NEAR(slid / (0.5 * a * 0.04), 1.0, 0.03);
}

TEST_P(SoftBodyModel, FreeBodyConservesMomentumWithoutDamping) {
  // Momentum with the palette as it is (nu = 0.35); energy also at nu = 0 for the Voxelyze
  // models, whose Poisson terms (stress from the neighbours' strains of the last step) are not
  // derived from a potential, so only their nu = 0 energy is exact.
  const MaterialLibrary palette = MaterialLibrary::builtin("soft-robot");
  std::vector<Material> without_poisson;
  for (std::size_t k = 1; k <= palette.size(); ++k) {
    without_poisson.push_back(palette.at(k));
    without_poisson.back().poisson_ratio = 0.0;
  }
  for (const bool poisson : {true, false}) {
    SCOPED_TRACE(poisson ? "nu 0.35" : "nu 0");
    const MaterialLibrary lib = poisson ? palette : library_of(without_poisson);
    PhysicsOptions o = free_space();
    o.model = GetParam();
    o.bond_damping_ratio = o.global_damping_ratio = o.collision_damping_ratio = 0.0;
    SoftBody body(test::random_layout({4, 3, 3}, 5, {4, 0.0, kL}), lib, o);
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    for (std::size_t i = 0; i < body.voxel_count(); ++i) {
      body.set_velocity(i, {u(rng), u(rng), u(rng)});
      body.set_angular_velocity(i, {10 * u(rng), 10 * u(rng), 10 * u(rng)});
    }
    const Vec3 p0 = body.linear_momentum();
    const Vec3 h0 = body.angular_momentum();
    const double e0 = body.kinetic_energy_j() + body.potential_energy_j();
    double e_min = e0, e_max = e0;
    for (int s = 0; s < 4000; ++s) {
      body.step(s > 2000);  // the second half actuated: internal forces only
      if (s < 2000 && s % 10 == 0) {
        const double e = body.kinetic_energy_j() + body.potential_energy_j();
        e_min = std::min(e_min, e);
        e_max = std::max(e_max, e);
      }
    }
    ASSERT_EQ(body.status(), SimulationStatus::kRunning);
    const Vec3 p1 = body.linear_momentum();
    const Vec3 h1 = body.angular_momentum();
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(p1[k], p0[k], 1e-12) << k;
      // Voxelyze's frames do not balance their moments exactly (VoxelyzeFramesLoseAngularMomentum...).
      if (GetParam() != PhysicsModel::kVoxelyze) {
        EXPECT_NEAR(h1[k], h0[k], 1e-12) << k;
      }
    }
    // Symplectic Euler keeps the energy of the unactuated body within a small band.
    if (!poisson || !voxelyze()) {
      EXPECT_LT((e_max - e_min) / e0, 0.02);
    }
  }
}

TEST_P(SoftBodyModel, LargeRelativeRotationsKeepMomentumAndEnergy) {
  // Two voxels twisted and bent against each other by a fast spin of one (amplitude about 1 rad
  // of relative rotation, far beyond the small-angle series of the Voxelyze models' vectorised
  // link loop, so their exact path runs too): momentum exactly, energy bounded.
  Material m = material("soft", 5e6, 1e6);
  m.poisson_ratio = 0.0;
  const MaterialLibrary lib = library_of({m});
  PhysicsOptions o = free_space();
  o.model = GetParam();
  o.bond_damping_ratio = o.global_damping_ratio = 0.0;
  SoftBody body(bar(2, 1), lib, o);
  body.set_angular_velocity(1, {200.0, 60.0, -40.0});
  const Vec3 p0 = body.linear_momentum();
  const Vec3 h0 = body.angular_momentum();
  const double e0 = body.kinetic_energy_j() + body.potential_energy_j();
  double e_min = e0, e_max = e0;
  for (int s = 0; s < 3000; ++s) {
    body.step(false);
    const double e = body.kinetic_energy_j() + body.potential_energy_j();
    e_min = std::min(e_min, e);
    e_max = std::max(e_max, e);
  }
  ASSERT_EQ(body.status(), SimulationStatus::kRunning) << body.divergence_reason();
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(body.linear_momentum()[k], p0[k], 1e-12) << k;
    if (GetParam() != PhysicsModel::kVoxelyze) {
      EXPECT_NEAR(body.angular_momentum()[k], h0[k], 1e-12) << k;
    }
  }
  // potential_energy_j uses the small-deflection beam formulas, so at 1 rad the total swings by
  // 12-15 % (every model alike); a wrong sign or factor in a large-rotation term would let it grow.
  EXPECT_LT(e_max / e0, 1.2);
  EXPECT_GT(e_min / e0, 0.8);
}

TEST(SoftBody, VoxelyzeFramesLoseAngularMomentumOnlyAtSecondOrder) {
  // The `voxelyze` model measures links as Voxelyze does, in the first voxel's frame or along the
  // centre line, where the beam's moments leave out second-order terms (the stretch times a
  // rotation): angular momentum drifts by the square of the motion's amplitude, not at first
  // order (which a wrong term would give), and linear momentum stays exact. The corrected
  // model's mid frame conserves both.
  Material m = material("soft", 5e6, 1e6);
  m.poisson_ratio = 0.0;
  const MaterialLibrary lib = library_of({m});
  const auto drift = [&](PhysicsModel model, double amplitude, Vec3* momentum) {
    PhysicsOptions o = free_space();
    o.model = model;
    o.bond_damping_ratio = o.global_damping_ratio = 0.0;
    o.fixed_time_step_s = 2e-5;
    SoftBody body(VoxelLayout(GridSize{3, 2, 1}, kL, MaterialIndex{1}), lib, o);
    body.set_angular_velocity(1, {20.0 * amplitude, 6.0 * amplitude, -4.0 * amplitude});
    body.set_velocity(4, {0.0, 0.0, 0.03 * amplitude});
    const Vec3 p0 = body.linear_momentum(), h0 = body.angular_momentum();
    double largest = 0.0;
    for (int s = 0; s < 2000; ++s) {
      body.step(false);
      const Vec3 h = body.angular_momentum();
      largest = std::max(largest, std::hypot(h[0] - h0[0], h[1] - h0[1], h[2] - h0[2]));
    }
    for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(body.linear_momentum()[k], p0[k], 1e-15);
    *momentum = h0;
    return largest;
  };
  Vec3 h_full, h_half;
  const double full = drift(PhysicsModel::kVoxelyze, 1.0, &h_full);
  const double half = drift(PhysicsModel::kVoxelyze, 0.5, &h_half);
  const double size = std::hypot(h_full[0], h_full[1], h_full[2]);
  EXPECT_GT(full, 1e-6 * size);  // it is not conserved...
  EXPECT_LT(full, 1e-2 * size);  // ...but nearly
  EXPECT_NEAR(full / half, 4.0, 0.4) << full << " " << half;
  EXPECT_LT(drift(PhysicsModel::kVoxelyzeCorrected, 1.0, &h_full), 1e-12 * size);
}

TEST(SoftBody, VoxelyzeLinksEqualClassicLinksWithoutPoissonOrDamping) {
  // With nu = 0, no damping, no floor and no actuation the corrected Voxelyze model's link forces
  // are the classic ones (E L^2 (x - rest) / rest with rest = L is E L (x - rest), both in the mid
  // frame): the same large twisting and bending motion, through the vectorised loop and its exact
  // path (relative rotations up to about 1 rad), follows the classic kernel's to rounding.
  Material m = material("soft", 5e6, 1e6);
  m.poisson_ratio = 0.0;
  const MaterialLibrary lib = library_of({m});
  const auto run = [&](PhysicsModel model) {
    PhysicsOptions o = free_space();
    o.model = model;
    o.bond_damping_ratio = o.global_damping_ratio = 0.0;
    o.fixed_time_step_s = 2e-5;
    SoftBody body(VoxelLayout(GridSize{3, 2, 1}, kL, MaterialIndex{1}), lib, o);
    body.set_angular_velocity(1, {200.0, 60.0, -40.0});
    body.set_velocity(4, {0.0, 0.0, 0.3});
    for (int s = 0; s < 2000; ++s) body.step(false);
    std::vector<Vec3> positions;
    for (std::size_t i = 0; i < body.voxel_count(); ++i) positions.push_back(body.position(i));
    return positions;
  };
  const std::vector<Vec3> classic = run(PhysicsModel::kClassic);
  const std::vector<Vec3> ours = run(PhysicsModel::kVoxelyzeCorrected);
  for (std::size_t i = 0; i < ours.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(ours[i][k], classic[i][k], 1e-9) << i;
}

TEST_P(SoftBodyModel, DampedBodyOnlyLosesEnergy) {
  // Soft materials only (muscle, soft, counter-phase muscle, unactuated here): with the stiff
  // one, tumbling voxels show the time-integration error of the energy, a band of about 1 %.
  // The Voxelyze models at nu = 0, where potential_energy_j is exact (see the conservation test).
  const MaterialLibrary builtin = MaterialLibrary::builtin("soft-robot");
  std::vector<Material> palette;
  for (const Material& m : builtin.materials()) {
    palette.push_back(m);
    if (voxelyze()) palette.back().poisson_ratio = 0.0;
  }
  const MaterialLibrary lib = library_of(palette);
  const PhysicsOptions o = options();
  SoftBody body(test::random_layout({4, 3, 3}, 6, {3, 0.0, kL}), lib, o);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (std::size_t i = 0; i < body.voxel_count(); ++i) body.set_velocity(i, {u(rng), u(rng), u(rng) + 0.3});
  const double e0 = body.kinetic_energy_j() + body.potential_energy_j();
  double previous = e0;
  for (int s = 0; s < 200; ++s) {
    for (int k = 0; k < 50; ++k) body.step(false);
    const double e = body.kinetic_energy_j() + body.potential_energy_j();
    EXPECT_LE(e, previous + 1e-6 * e0) << "sample " << s;
    previous = std::min(previous, e);
  }
  EXPECT_LT(previous, e0);
}

// Two legs (muscle in front, counter-phase muscle behind) under a soft deck, mirror symmetric
// across y.
VoxelLayout walker(int n) {
  VoxelLayout layout(GridSize{2 * n, n, n}, kL);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < 2 * n; ++x) {
        MaterialIndex m = 0;
        if (z >= n / 2) m = 2;
        else if (x < n / 2) m = 1;
        else if (x >= 2 * n - n / 2) m = 3;
        layout.set(x, y, z, m);
      }
  return layout;
}

// The walker's settings in the corrected model, and an ensemble of it on two threads (the
// ensemble tests below).
LocomotionOptions corrected_walk(int cycles) {
  LocomotionOptions o;
  o.physics.model = PhysicsModel::kVoxelyzeCorrected;
  o.actuation_cycles = cycles;
  return o;
}
EnsembleOptions two_thread_ensemble(int members, std::uint64_t first_seed) {
  EnsembleOptions e;
  e.members = members;
  e.first_seed = first_seed;
  e.threads = 2;
  return e;
}

TEST_P(SoftBodyModel, MirrorSymmetricRobotDoesNotDriftSideways) {
  LocomotionOptions o;
  o.physics = options();
  Recording rec;
  const LocomotionResult r = simulate_locomotion(walker(4), MaterialLibrary::builtin("soft-robot"), o, &rec);
  ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
  // Rounding differs between mirrored voxels (1e-17 N of lateral force). Voxelyze's friction
  // turns such noise into full-size forces: a voxel touching the floor with zero normal force
  // leaves static friction for any lateral force, and kinetic friction mu_k N then acts along
  // the direction of a velocity of 1e-17 m/s. Under kVoxelyze the walker therefore drifts
  // sideways by a millimetre or two, as Voxelyze itself does (1.6 mm on the reference walker of
  // ../shared/reference/voxelyze/README.md); the corrected model's friction never reverses a
  // voxel, and the noise stays noise.
  if (GetParam() == PhysicsModel::kVoxelyze || GetParam() == PhysicsModel::kVoxelyzeMidFrame) {
    EXPECT_LT(std::abs(r.end_m[1] - 2 * kL), 3e-3);
  } else {
    for (const TrajectorySample& s : rec.trajectory) ASSERT_NEAR(s.centre_of_mass_m[1], 2 * kL, 1e-12) << s.time_s;
  }
  EXPECT_GT(std::abs(r.end_m[0] - r.start_m[0]), 1e-4);  // it does move along x
}

// Ensembles (locomotion/ensemble.h): a member is the robot simulated with its own nudge, the
// statistics are those of the members, and neither depends on the thread count.
TEST(Ensemble, MembersAreNudgedRunsAndTheSummaryIsTheirs) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  const LocomotionOptions o = corrected_walk(4);
  EnsembleOptions e = two_thread_ensemble(5, 11);
  const EnsembleSummary two = simulate_ensemble(walker(3), lib, o, e);
  e.threads = 1;
  const EnsembleSummary one = simulate_ensemble(walker(3), lib, o, e);
  ASSERT_EQ(two.displacements_voxels.size(), 5u);
  EXPECT_EQ(two.displacements_voxels, one.displacements_voxels);

  const LocomotionResult plain = simulate_locomotion(walker(3), lib, o);
  std::vector<double> ys;
  for (int k = 0; k < e.members; ++k) {
    LocomotionOptions member = o;
    member.initial_velocity_jitter_m_per_s = e.velocity_jitter_m_per_s;
    member.perturbation_seed = 11 + static_cast<std::uint64_t>(k);
    const LocomotionResult r = simulate_locomotion(walker(3), lib, member);
    EXPECT_EQ(r.displacement_voxels, two.displacements_voxels[static_cast<std::size_t>(k)]);
    // The nudge is applied after settling: the settled pose is the plain run's, and the nudge
    // breaks the mirror symmetry that keeps the plain run on its line.
    EXPECT_EQ(r.start_m, plain.start_m);
    EXPECT_NE(r.end_m[1], plain.end_m[1]);
    ys.push_back(r.end_m[1]);
  }
  EXPECT_NE(ys[0], ys[1]);  // different seeds, different nudges

  const std::vector<double>& d = two.displacements_voxels;
  double mean = 0.0;
  for (double x : d) mean += x / 5.0;
  double ss = 0.0;
  for (double x : d) ss += (x - mean) * (x - mean);
  EXPECT_NEAR(two.mean_voxels, mean, 1e-12);
  EXPECT_NEAR(two.standard_deviation_voxels, std::sqrt(ss / 4.0), 1e-12);
  EXPECT_NEAR(two.mean_ci_high_voxels - two.mean_voxels, 1.96 * std::sqrt(ss / 4.0) / std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(two.relative_spread, two.standard_deviation_voxels / mean, 1e-12);
  EXPECT_EQ(two.min_voxels, *std::min_element(d.begin(), d.end()));
  EXPECT_EQ(two.max_voxels, *std::max_element(d.begin(), d.end()));
  EXPECT_LE(two.median_ci.low, two.median_voxels);
  EXPECT_GE(two.median_ci.high, two.median_voxels);
  // A symmetric two-legged walker is a stable gait: nudged by 1 mm/s it walks as far, within 1 %.
  EXPECT_LT(two.relative_spread, 0.01);
  EXPECT_NEAR(two.mean_voxels, plain.displacement_voxels, 0.01 * plain.displacement_voxels);
}

TEST(StepCheck, HalvesTheStepTheRobotWasScoredWith) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  LocomotionOptions o;
  o.actuation_cycles = 3;
  const LocomotionResult scored = simulate_locomotion(walker(3), lib, o);
  const StepCheck check = check_time_step(walker(3), lib, o, scored);
  ASSERT_TRUE(check.completed);
  EXPECT_EQ(check.time_step_s, scored.time_step_s);
  EXPECT_EQ(check.displacement_voxels, scored.displacement_voxels);
  LocomotionOptions half = o;
  half.physics.fixed_time_step_s = scored.time_step_s / 2;
  const LocomotionResult fine = simulate_locomotion(walker(3), lib, half);
  EXPECT_EQ(fine.time_step_s, scored.time_step_s / 2);
  EXPECT_EQ(check.half_step_displacement_voxels, fine.displacement_voxels);
  EXPECT_NE(check.half_step_displacement_voxels, check.displacement_voxels);  // another step, another result
  EXPECT_DOUBLE_EQ(check.relative_change,
                   std::abs(scored.displacement_voxels - fine.displacement_voxels) / fine.displacement_voxels);
  // A robot the rules refuse is not simulated again.
  LocomotionOptions strict = o;
  strict.rules.min_muscle_fraction = 1.0;  // the walker's deck is passive
  const LocomotionResult refused = simulate_locomotion(walker(3), lib, strict);
  ASSERT_FALSE(refused.valid_robot);
  EXPECT_FALSE(check_time_step(walker(3), lib, strict, refused).completed);
}

// A run that searches its best robot's step reads the check off the search's first halving:
// the same numbers as simulating at half the step, and incomplete for a refused robot.
TEST(StepCheck, IsTheFirstHalvingOfAStepSearch) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  LocomotionOptions o;
  o.actuation_cycles = 3;
  const StepConvergence search = converge_time_step(walker(3), lib, o, StepConvergenceOptions{});
  const StepCheck read = first_halving(search);
  const StepCheck check = check_time_step(walker(3), lib, o, simulate_locomotion(walker(3), lib, o));
  ASSERT_TRUE(check.completed);
  EXPECT_TRUE(read.completed);
  EXPECT_EQ(read.time_step_s, check.time_step_s);
  EXPECT_EQ(read.displacement_voxels, check.displacement_voxels);
  EXPECT_EQ(read.half_step_displacement_voxels, check.half_step_displacement_voxels);
  EXPECT_EQ(read.relative_change, check.relative_change);
  LocomotionOptions strict = o;
  strict.rules.min_muscle_fraction = 1.0;
  EXPECT_FALSE(first_halving(converge_time_step(walker(3), lib, strict, StepConvergenceOptions{})).completed);
  EXPECT_FALSE(first_halving(StepConvergence{}).completed);
}

// --step-tolerance: the task's fitness is the displacement divided by change / tolerance when
// halving the step changes it by more than the tolerance, the change computed from the two
// simulations themselves; a robot within the tolerance keeps its fitness. Swept over two walkers
// and four random robots of the palette's four materials (bone among them, holes in them).
class StepToleranceFitness : public ::testing::TestWithParam<int> {};

VoxelLayout step_tolerance_robot(int k) {
  if (k < 2) return walker(3 + k);
  test::RandomLayoutOptions random;
  random.materials = 4;
  random.empty_fraction = 0.3;
  random.voxel_size_m = kL;
  return test::random_layout(GridSize{4, 4, 3}, static_cast<unsigned>(k), random);
}

TEST_P(StepToleranceFitness, DividesTheFitnessOfARobotWhoseDistanceOwesItselfToTheStep) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  const VoxelLayout robot = step_tolerance_robot(GetParam());
  LocomotionOptions o;
  o.actuation_cycles = 2;
  const LocomotionResult full = simulate_locomotion(robot, lib, o);
  LocomotionOptions half = o;
  half.physics.fixed_time_step_s = 0.5 * full.time_step_s;
  const LocomotionResult fine = simulate_locomotion(robot, lib, half);
  const double change = std::abs(full.displacement_voxels - fine.displacement_voxels) / std::abs(fine.displacement_voxels);

  const LocomotionTask plain(lib, o);
  const core::Evaluation unchecked = plain.make_evaluator()->evaluate(robot);
  EXPECT_EQ(unchecked.measurements.size(), plain.description().measurements.size());
  for (const double tolerance : {1e-6, 0.02, 1.0}) {
    LocomotionOptions checked = o;
    checked.step_tolerance = tolerance;
    const LocomotionTask task(lib, checked);
    ASSERT_EQ(task.description().measurements.size(), plain.description().measurements.size() + 1);
    EXPECT_EQ(task.description().measurements.back().name, "step_change_on_halving");
    const core::Evaluation e = task.make_evaluator()->evaluate(robot);
    ASSERT_EQ(e.measurements.size(), task.description().measurements.size());
    EXPECT_EQ(e.objectives, unchecked.objectives);  // the objective stays the run step's displacement
    EXPECT_EQ(e.valid, unchecked.valid);
    if (!unchecked.valid) {
      EXPECT_EQ(e.fitness, 0.0);
      EXPECT_EQ(e.measurements.back(), 0.0);
      continue;
    }
    EXPECT_DOUBLE_EQ(e.measurements.back(), change);
    const double expected = change > tolerance ? full.fitness * tolerance / change : full.fitness;
    EXPECT_DOUBLE_EQ(e.fitness, expected) << "tolerance " << tolerance << ", change " << change;
    EXPECT_LE(e.fitness, unchecked.fitness);
  }
  if (unchecked.valid) {
    EXPECT_GT(change, 1e-6);  // two steps never agree to the last digits
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, StepToleranceFitness, ::testing::Range(0, 6));

TEST(StepToleranceOption, IsValidatedAtTheBoundary) {
  LocomotionOptions o;
  std::string error;
  for (const double bad : {0.0, -0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    o.step_tolerance = bad;
    EXPECT_FALSE(o.IsValid(&error)) << bad;
    EXPECT_NE(error.find("step_tolerance"), std::string::npos) << error;
    EXPECT_THROW(LocomotionTask(MaterialLibrary::builtin("soft-robot"), o), InputError);
  }
  o.step_tolerance = 0.02;
  EXPECT_TRUE(o.IsValid(&error)) << error;
}

// The search simulates at the first step and at exact halvings of it, each trial the run
// simulate_locomotion gives at that fixed step, and stops at the coarsest step from which the
// required halvings in a row stayed within the tolerance.
TEST(StepConvergence, ChoosesTheCoarsestStepWhoseHalvingsAgree) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  LocomotionOptions o;
  o.actuation_cycles = 3;
  // Every halving recorded: a tolerance no change meets.
  StepConvergenceOptions all;
  all.tolerance = 1e-12;
  all.max_halvings = 4;
  all.agreeing_halvings = 1;
  const StepConvergence full = converge_time_step(walker(3), lib, o, all);
  ASSERT_EQ(full.trials.size(), 5u);
  EXPECT_FALSE(full.converged);
  EXPECT_NE(full.message.find("no step converged in 4 halvings"), std::string::npos) << full.message;
  const LocomotionResult first = simulate_locomotion(walker(3), lib, o);
  EXPECT_EQ(full.trials[0].time_step_s, first.time_step_s);
  EXPECT_EQ(full.trials[0].displacement_voxels, first.displacement_voxels);
  LocomotionOptions eighth = o;
  eighth.physics.fixed_time_step_s = first.time_step_s / 8;
  EXPECT_EQ(full.trials[3].displacement_voxels, simulate_locomotion(walker(3), lib, eighth).displacement_voxels);
  std::vector<double> changes;
  for (std::size_t k = 0; k + 1 < full.trials.size(); ++k) {
    EXPECT_EQ(full.trials[k + 1].time_step_s, full.trials[0].time_step_s / std::ldexp(1.0, static_cast<int>(k) + 1));
    EXPECT_DOUBLE_EQ(full.trials[k].change_on_halving,
                     relative_change_on_halving(full.trials[k].displacement_voxels, full.trials[k + 1].displacement_voxels));
    changes.push_back(full.trials[k].change_on_halving);
  }
  EXPECT_EQ(full.trials.back().change_on_halving, 0.0);
  // For a tolerance just above each recorded change, and one or two agreeing halvings, the
  // choice is the first k with the next `agreeing` changes all below it.
  for (int agreeing = 1; agreeing <= 2; ++agreeing) {
    for (const double change : changes) {
      StepConvergenceOptions search = all;
      search.tolerance = change * (1 + 1e-9);
      search.agreeing_halvings = agreeing;
      std::optional<std::size_t> expected;
      for (std::size_t k = 0; !expected && k + agreeing <= changes.size(); ++k) {
        if (std::all_of(changes.begin() + k, changes.begin() + k + agreeing,
                        [&](double c) { return c < search.tolerance; })) {
          expected = k;
        }
      }
      const StepConvergence found = converge_time_step(walker(3), lib, o, search);
      ASSERT_EQ(found.converged, expected.has_value()) << "tolerance " << search.tolerance << ", " << agreeing;
      if (!expected) continue;
      EXPECT_EQ(found.chosen, *expected);
      EXPECT_EQ(found.chosen_time_step_s(), full.trials[*expected].time_step_s);
      // It stops as soon as it knows.
      EXPECT_EQ(found.trials.size(), *expected + agreeing + 1);
      EXPECT_NE(found.message.find("converged: from"), std::string::npos) << found.message;
      // The search's run at the chosen step is the one it returns.
      EXPECT_EQ(found.result.time_step_s, found.chosen_time_step_s());
      EXPECT_EQ(found.result.displacement_voxels, full.trials[*expected].displacement_voxels);
    }
  }
  // None converged: the starting step's run.
  EXPECT_EQ(full.result.time_step_s, first.time_step_s);
  EXPECT_EQ(full.result.displacement_voxels, first.displacement_voxels);
}

TEST(StepConvergence, ItsRecordingIsThePlainSimulationsAtTheChosenStep) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  LocomotionOptions o;
  o.actuation_cycles = 2;
  const auto intervals = [] {
    Recording r;
    r.frame_interval_s = 0.05;
    r.sample_interval_s = 0.02;
    return r;
  };
  const auto recorded = [&](const LocomotionOptions& at) {
    Recording r = intervals();
    simulate_locomotion(walker(3), lib, at, &r);
    return r;
  };
  const auto expect_same = [](const Recording& a, const Recording& b) {
    ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
    ASSERT_GT(a.trajectory.size(), 10u);
    for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
      EXPECT_EQ(a.trajectory[i].time_s, b.trajectory[i].time_s);
      EXPECT_EQ(a.trajectory[i].centre_of_mass_m, b.trajectory[i].centre_of_mass_m);
    }
    ASSERT_EQ(a.frames.size(), b.frames.size());
    EXPECT_EQ(a.frame_times_s, b.frame_times_s);
    EXPECT_EQ(a.frames.back(), b.frames.back());
  };
  // Tolerances just above each recorded change, with one or two agreeing halvings, choose the
  // first trial or one inside the kept window (the last agreeing + 1); a tolerance no change meets
  // chooses none (the first trial's recording).
  StepConvergenceOptions every;
  every.max_halvings = 4;
  every.agreeing_halvings = 1;
  every.tolerance = 1e-12;
  const StepConvergence all = converge_time_step(walker(3), lib, o, every);
  ASSERT_EQ(all.trials.size(), 5u);
  std::vector<StepConvergenceOptions> searches;
  for (int agreeing = 1; agreeing <= 2; ++agreeing) {
    for (std::size_t k = 0; k + 1 < all.trials.size(); ++k) {
      StepConvergenceOptions s = every;
      s.agreeing_halvings = agreeing;
      s.tolerance = all.trials[k].change_on_halving * (1 + 1e-9);
      searches.push_back(s);
    }
  }
  searches.push_back(every);
  std::set<std::size_t> chosen_steps;
  for (const StepConvergenceOptions& s : searches) {
    Recording r = intervals();
    const StepConvergence c = converge_time_step(walker(3), lib, o, s, &r);
    LocomotionOptions at = o;
    if (c.converged && c.chosen > 0) at.physics.fixed_time_step_s = c.chosen_time_step_s();
    SCOPED_TRACE("tolerance " + std::to_string(s.tolerance) + ", chosen " + std::to_string(c.chosen));
    expect_same(r, recorded(at));
    if (c.converged) chosen_steps.insert(c.chosen);
  }
  // The sweep did reach chosen steps inside the window, not only the first trial.
  ASSERT_GE(chosen_steps.size(), 2u);
  EXPECT_GT(*chosen_steps.rbegin(), 0u);
}

// With an ensemble, each trial also simulates it at the trial's step and the search compares the
// ensembles' means (a tipping gait's single run is one sample of a distribution); what it returns
// is the run and the ensemble at the chosen step, as simulated at that step directly.
TEST(StepConvergence, WithAnEnsembleComparesTheMeans) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  const LocomotionOptions o = corrected_walk(2);
  const EnsembleOptions e = two_thread_ensemble(3, 5);
  StepConvergenceOptions every;
  every.tolerance = 1e-12;
  every.max_halvings = 2;
  every.agreeing_halvings = 1;
  every.ensemble = e;
  const StepConvergence all = converge_time_step(walker(3), lib, o, every);
  ASSERT_EQ(all.trials.size(), 3u);
  std::vector<EnsembleSummary> direct;
  for (std::size_t k = 0; k < all.trials.size(); ++k) {
    LocomotionOptions at = o;
    if (k > 0) at.physics.fixed_time_step_s = all.trials[0].time_step_s / std::ldexp(1.0, static_cast<int>(k));
    direct.push_back(simulate_ensemble(walker(3), lib, at, e));
    const StepTrial& t = all.trials[k];
    EXPECT_EQ(t.displacement_voxels, simulate_locomotion(walker(3), lib, at).displacement_voxels);
    EXPECT_EQ(t.ensemble_mean_voxels, direct[k].mean_voxels);
    EXPECT_DOUBLE_EQ(t.ensemble_standard_error_voxels, direct[k].standard_deviation_voxels / std::sqrt(3.0));
    EXPECT_EQ(t.ensemble_relative_spread, direct[k].relative_spread);
    EXPECT_EQ(t.compared_voxels, direct[k].mean_voxels);
    // The nudged runs are not the plain one, so comparing runs would give other changes.
    EXPECT_NE(t.ensemble_mean_voxels, t.displacement_voxels);
  }
  for (std::size_t k = 0; k + 1 < all.trials.size(); ++k) {
    EXPECT_DOUBLE_EQ(all.trials[k].change_on_halving,
                     relative_change_on_halving(direct[k].mean_voxels, direct[k + 1].mean_voxels));
    EXPECT_DOUBLE_EQ(all.trials[k].change_standard_error,
                     std::hypot(all.trials[k].ensemble_standard_error_voxels,
                                all.trials[k + 1].ensemble_standard_error_voxels) /
                         direct[k + 1].mean_voxels);
  }
  // None converged: the starting step's run and ensemble.
  ASSERT_TRUE(all.ensemble.has_value());
  EXPECT_EQ(all.ensemble->displacements_voxels, direct[0].displacements_voxels);
  // A tolerance no change meets: the means still move.
  EXPECT_NE(all.message.find("the ensemble's mean still changes by more than the tolerance at the finest halvings"),
            std::string::npos)
      << all.message;
  // A halving agrees when its change's 95 % interval is within the tolerance: a tolerance just
  // above the second change's upper bound chooses the second step, with its ensemble; one just
  // below it, or just above the change alone, does not.
  const auto upper = [&](std::size_t k) {
    return all.trials[k].change_on_halving + 1.96 * all.trials[k].change_standard_error;
  };
  ASSERT_GT(all.trials[1].change_standard_error, 0.0);
  StepConvergenceOptions second = every;
  second.tolerance = upper(1) * (1 + 1e-9);
  ASSERT_GT(upper(0), second.tolerance) << "the test needs the first change to be the larger";
  StepConvergenceOptions short_of_it = every;
  short_of_it.tolerance = upper(1) * (1 - 1e-9);
  EXPECT_FALSE(converge_time_step(walker(3), lib, o, short_of_it).converged);
  short_of_it.tolerance = all.trials[1].change_on_halving * (1 + 1e-9);
  const StepConvergence unresolved = converge_time_step(walker(3), lib, o, short_of_it);
  EXPECT_FALSE(unresolved.converged);
  // The finest halving is within that tolerance, but its interval is not.
  EXPECT_NE(unresolved.message.find("change the ensemble's mean by less than the tolerance, but not with 95 % confidence"),
            std::string::npos)
      << unresolved.message;
  const StepConvergence found = converge_time_step(walker(3), lib, o, second);
  ASSERT_TRUE(found.converged);
  EXPECT_EQ(found.chosen, 1u);
  ASSERT_TRUE(found.ensemble.has_value());
  EXPECT_EQ(found.ensemble->displacements_voxels, direct[1].displacements_voxels);
  EXPECT_EQ(found.result.displacement_voxels, all.trials[1].displacement_voxels);
  EXPECT_NE(found.message.find("changed the ensemble's mean displacement by less than"), std::string::npos)
      << found.message;
  // Without one, no ensemble is simulated.
  StepConvergenceOptions plain = second;
  plain.ensemble.reset();
  EXPECT_FALSE(converge_time_step(walker(3), lib, o, plain).ensemble.has_value());
}

TEST(StepConvergence, RefusesInvalidSearchesAndStopsAtAnInvalidRobot) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  const auto message = [&](StepConvergenceOptions search) {
    return test::input_error_of([&] { converge_time_step(walker(2), lib, LocomotionOptions{}, search); });
  };
  StepConvergenceOptions s;
  s.tolerance = 0.0;
  EXPECT_NE(message(s).find("tolerance must lie in (0, 1]"), std::string::npos);
  s.tolerance = std::nan("");
  EXPECT_NE(message(s).find("tolerance must lie in (0, 1]"), std::string::npos);
  s = StepConvergenceOptions{};
  s.max_halvings = 11;
  EXPECT_NE(message(s).find("max_halvings must lie in 1..10"), std::string::npos);
  s = StepConvergenceOptions{};
  s.max_halvings = 3;
  s.agreeing_halvings = 4;
  EXPECT_NE(message(s).find("agreeing_halvings must lie in 1..max_halvings (3)"), std::string::npos);
  s = StepConvergenceOptions{};
  s.ensemble = EnsembleOptions{};
  s.ensemble->members = 0;
  EXPECT_NE(message(s).find("time-step convergence options: ensemble: members must lie in 1..100000"),
            std::string::npos)
      << message(s);
  s.ensemble->members = 1;
  EXPECT_NE(message(s).find("ensemble: members must be at least 2 for the search"), std::string::npos) << message(s);
  LocomotionOptions strict;
  strict.actuation_cycles = 1;
  strict.rules.min_muscle_fraction = 1.0;  // the walker's deck is passive
  const StepConvergence refused = converge_time_step(walker(3), lib, strict, StepConvergenceOptions{});
  EXPECT_FALSE(refused.converged);
  EXPECT_EQ(refused.trials.size(), 1u);
  EXPECT_FALSE(refused.trials[0].valid_robot);
  EXPECT_NE(refused.message.find("no step converged: the robot is invalid ("), std::string::npos) << refused.message;
}

TEST(Ensemble, InvalidOptionsNameTheField) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  const auto message = [&](EnsembleOptions e) {
    return test::input_error_of([&] { simulate_ensemble(walker(2), lib, LocomotionOptions{}, e); });
  };
  EnsembleOptions e;
  e.members = 0;
  EXPECT_NE(message(e).find("members must lie in 1..100000"), std::string::npos);
  e = EnsembleOptions{};
  e.velocity_jitter_m_per_s = 0.0;
  EXPECT_NE(message(e).find("velocity_jitter_m_per_s must lie in (0, 1] m/s"), std::string::npos);
  e.velocity_jitter_m_per_s = std::nan("");
  EXPECT_NE(message(e).find("velocity_jitter_m_per_s"), std::string::npos);
  // An error found only when a member simulates (too many steps) reaches the caller as itself,
  // from whichever thread met it.
  LocomotionOptions tiny_step;
  tiny_step.physics.fixed_time_step_s = 1e-9;
  EnsembleOptions two_threads;
  two_threads.members = 4;
  two_threads.threads = 2;
  EXPECT_THROW(simulate_ensemble(walker(2), lib, tiny_step, two_threads), InputError);
  LocomotionOptions o;
  o.initial_velocity_jitter_m_per_s = -1.0;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("initial_velocity_jitter_m_per_s must lie in 0..1 m/s"), std::string::npos);
}

TEST(SoftBody, DivergenceIsAStatusNotACrash) {
  // Far too large a step.
  LocomotionOptions big_step;
  big_step.physics.fixed_time_step_s = 5e-3;
  const LocomotionResult r = simulate_locomotion(walker(4), MaterialLibrary::builtin("soft-robot"), big_step);
  EXPECT_EQ(r.status, SimulationStatus::kDiverged);
  EXPECT_NE(r.message.find("diverged"), std::string::npos);
  EXPECT_NE(r.message.find("at t ="), std::string::npos);
  EXPECT_EQ(r.fitness, 0.0);
  // An absurd material: nearly no stiffness, enormous weight; it collapses under gravity.
  const MaterialLibrary absurd = library_of({material("goo", 1.0, 1e9, 0.01)});
  const LocomotionResult collapse =
      simulate_locomotion(VoxelLayout(GridSize{3, 3, 3}, kL, MaterialIndex{1}), absurd, LocomotionOptions{});
  EXPECT_EQ(collapse.status, SimulationStatus::kDiverged) << collapse.message;
  // Through the task interface: invalid, fitness 0, never NaN.
  const LocomotionTask task(absurd, LocomotionOptions{});
  const core::Evaluation e = task.make_evaluator()->evaluate(VoxelLayout(GridSize{3, 3, 3}, kL, MaterialIndex{1}));
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.fitness, 0.0);
}

TEST(SoftBody, SameRobotGivesBitIdenticalResults) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  const VoxelLayout robot = test::random_layout({4, 4, 3}, 9, {4, 0.0, kL});
  const LocomotionResult a = simulate_locomotion(robot, lib, LocomotionOptions{});
  const LocomotionResult b = simulate_locomotion(robot, lib, LocomotionOptions{});
  EXPECT_EQ(a.displacement_voxels, b.displacement_voxels);
  EXPECT_EQ(a.end_m, b.end_m);
  EXPECT_EQ(a.steps, b.steps);
}

// The simulator's own quaternion arithmetic against Eigen's, over random rotations of every
// size (the rotation vector has a series branch below 0.05 rad of half-angle sine).
class RotationsAgainstEigen : public ::testing::TestWithParam<unsigned> {};

TEST_P(RotationsAgainstEigen, ProductRotationAndRotationVector) {
  std::mt19937 rng(GetParam());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    const double scale = k % 2 == 0 ? 1.0 : 1e-3 * (1 + k % 7);  // large and small rotations
    Eigen::Quaterniond ea(1.0, scale * u(rng), scale * u(rng), scale * u(rng));
    Eigen::Quaterniond eb(u(rng), u(rng), u(rng), u(rng));
    ea.normalize();
    eb.normalize();
    const rotation::Quat a{ea.w(), ea.x(), ea.y(), ea.z()}, b{eb.w(), eb.x(), eb.y(), eb.z()};
    const Eigen::Vector3d v(u(rng), u(rng), u(rng));

    const Vec3 r = rotation::rotate(a, {v[0], v[1], v[2]});
    const Eigen::Vector3d er = ea * v;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r[c], er[c], 1e-14);

    const rotation::Quat ab = rotation::mul(a, b);
    const Eigen::Quaterniond eab = ea * eb;
    EXPECT_NEAR(ab.w, eab.w(), 1e-14);
    EXPECT_NEAR(ab.x, eab.x(), 1e-14);
    EXPECT_NEAR(ab.y, eab.y(), 1e-14);
    EXPECT_NEAR(ab.z, eab.z(), 1e-14);

    const Vec3 rv = rotation::rotation_vector(a);
    const Eigen::AngleAxisd aa(ea.w() < 0 ? Eigen::Quaterniond(-ea.coeffs()) : ea);
    const Eigen::Vector3d erv = aa.angle() * aa.axis();
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(rv[c], erv[c], 1e-12) << "half-angle sine " << ea.vec().norm();

    const Vec3 x = rotation::cross({v[0], v[1], v[2]}, r);
    const Eigen::Vector3d ex = v.cross(er);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(x[c], ex[c], 1e-14);
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, RotationsAgainstEigen, ::testing::Values(1u, 2u, 3u, 4u));

TEST(SoftBody, VoxCadEnvironmentMapsBothWaysWithOneSetOfDefaults) {
  // A .vxa file without a field means what evovox simulates by default.
  const VxaEnvironment file_defaults;
  const VxaEnvironment ours = vxa_from_physics(PhysicsOptions{});
  EXPECT_EQ(ours.temperature_amplitude_k, file_defaults.temperature_amplitude_k);
  EXPECT_EQ(ours.actuation_frequency_hz, file_defaults.actuation_frequency_hz);
  EXPECT_EQ(ours.gravity_m_per_s2, file_defaults.gravity_m_per_s2);
  // DtFrac absent means the model's default; evovox writes the one it uses.
  EXPECT_FALSE(file_defaults.time_step_fraction.has_value());
  EXPECT_EQ(ours.time_step_fraction, kVoxelyzeTimeStepSafety);
  EXPECT_EQ(physics_from_vxa(file_defaults).time_step_fraction(), kVoxelyzeTimeStepSafety);
  EXPECT_EQ(ours.bond_damping_ratio, file_defaults.bond_damping_ratio);
  EXPECT_EQ(ours.collision_damping_ratio, file_defaults.collision_damping_ratio);
  EXPECT_EQ(ours.global_damping_ratio, file_defaults.global_damping_ratio);
  EXPECT_TRUE(ours.actuation_enabled);

  PhysicsOptions p;
  p.gravity_m_per_s2 = 3.7;
  p.floor = false;
  p.temperature_amplitude_k = 9.0;
  p.actuation_frequency_hz = 2.5;
  p.time_step_safety = 0.5;
  p.bond_damping_ratio = 0.4;
  p.collision_damping_ratio = 0.3;
  p.global_damping_ratio = 1e-3;
  // Through the file's text and back.
  const VxaDocument doc = read_vxa_text(
      write_vxa_text(VoxelLayout({1, 1, 1}, kL, MaterialIndex{1}), MaterialLibrary::builtin("soft-robot"),
                     vxa_from_physics(p, 1.5)),
      "round trip");
  const PhysicsOptions back = physics_from_vxa(doc.environment);
  EXPECT_DOUBLE_EQ(back.gravity_m_per_s2, 3.7);
  EXPECT_FALSE(back.floor);
  EXPECT_DOUBLE_EQ(back.temperature_amplitude_k, 9.0);
  EXPECT_DOUBLE_EQ(back.actuation_frequency_hz, 2.5);
  EXPECT_DOUBLE_EQ(back.time_step_fraction(), 0.5);
  EXPECT_DOUBLE_EQ(back.bond_damping_ratio, 0.4);
  EXPECT_DOUBLE_EQ(back.collision_damping_ratio, 0.3);
  EXPECT_DOUBLE_EQ(back.global_damping_ratio, 1e-3);
  EXPECT_DOUBLE_EQ(doc.environment.stop_time_s, 1.5);
  // Actuation and gravity switched off in the file switch them off in the simulator.
  VxaEnvironment still;
  still.gravity_enabled = false;
  still.actuation_enabled = false;
  EXPECT_EQ(physics_from_vxa(still).gravity_m_per_s2, 0.0);
  EXPECT_EQ(physics_from_vxa(still).temperature_amplitude_k, 0.0);
  // evovox's own file: its model and settling time come back, and the clock starts with actuation.
  p.model = PhysicsModel::kVoxelyzeCorrected;
  const VxaEnvironment written = vxa_from_physics(p, 1.5, 0.25);
  const VxaDocument own = read_vxa_text(
      write_vxa_text(VoxelLayout({1, 1, 1}, kL, MaterialIndex{1}), MaterialLibrary::builtin("soft-robot"), written),
      "own file");
  ASSERT_TRUE(own.environment.evovox_settle_time_s.has_value());
  EXPECT_DOUBLE_EQ(*own.environment.evovox_settle_time_s, 0.25);
  EXPECT_EQ(physics_from_vxa(own.environment).model, PhysicsModel::kVoxelyzeCorrected);
  EXPECT_FALSE(physics_from_vxa(own.environment).clock_from_zero);
  EXPECT_TRUE(physics_from_vxa(own.environment).temperature_varies);
  // The file records what its model names meant: voxelyze written today is Voxelyze's frames;
  // voxelyze in a file from before physics revision 2 (no PhysicsRevision) is voxelyze-mid-frame.
  p.model = PhysicsModel::kVoxelyze;
  VxaDocument today = read_vxa_text(write_vxa_text(VoxelLayout({1, 1, 1}, kL, MaterialIndex{1}),
                                                   MaterialLibrary::builtin("soft-robot"), vxa_from_physics(p, 1.5, 0.25)),
                                    "today's file");
  EXPECT_EQ(today.environment.evovox_physics_revision, kPhysicsRevision);
  EXPECT_EQ(physics_from_vxa(today.environment).model, PhysicsModel::kVoxelyze);
  today.environment.evovox_physics_revision.reset();
  EXPECT_EQ(physics_from_vxa(today.environment).model, PhysicsModel::kVoxelyzeMidFrame);
  today.environment.evovox_physics_revision = 3;
  EXPECT_THROW(physics_from_vxa(today.environment), InputError);
  // Another tool's file (no Evovox element): VoxCad's clock from t = 0; with TempEnabled on and
  // VaryTempEnabled off the temperature is held at T_base + A.
  VxaEnvironment voxcad;
  voxcad.temperature_enabled = true;
  voxcad.actuation_enabled = false;
  const PhysicsOptions held = physics_from_vxa(voxcad);
  EXPECT_TRUE(held.clock_from_zero);
  EXPECT_FALSE(held.temperature_varies);
  EXPECT_EQ(held.temperature_amplitude_k, voxcad.temperature_amplitude_k);
  EXPECT_THROW(physics_from_vxa([] {
                 VxaEnvironment e;
                 e.evovox_physics = "verlet";
                 return e;
               }()),
               InputError);
}

TEST(SoftBody, HeldTemperatureExpandsMusclesOnceAndForAll) {
  // VaryTempEnabled off: a muscle bar at T_base + A is 1 + CTE A times its length at all times.
  const MaterialLibrary lib = library_of({material("muscle", 5e6, 1e3, 0.01)});
  PhysicsOptions o = free_space();
  o.temperature_varies = false;
  SoftBody body(bar(4, 1), lib, o);
  for (const double t : {0.5, 0.8}) {
    body.run_until(t, true);
    EXPECT_NEAR((body.position(3)[0] - body.position(0)[0]) / (3 * kL), 1.0 + 0.01 * 14.0, 1e-3) << t;
  }
}

TEST(SoftBody, EvolutionIsIdenticalWhateverTheThreadCount) {
  LocomotionOptions o;
  o.actuation_cycles = 2;
  o.settle_time_s = 0.1;
  const LocomotionTask task(MaterialLibrary::builtin("soft-robot"), o);
  const cppn::DecoderSpec decoder{cppn::DecoderKind::kPresenceArgmax, {1, 2, 3, 4}, std::nullopt};
  engines::NeatOptions neat;
  neat.population_size = 6;
  std::vector<std::vector<double>> fitness;
  for (int threads : {1, 2}) {
    core::EvaluationPool pool(task, threads);
    engines::CppnEvolution evolution(neat, cppn::chapter7_inputs(), decoder, {3, 3, 3}, kL, pool, 11);
    evolution.step();
    evolution.step();
    std::vector<double> f;
    for (const auto& g : evolution.history()) f.push_back(g.best_fitness);
    fitness.push_back(f);
  }
  EXPECT_EQ(fitness[0], fitness[1]);
}

TEST(Robot, KeepsTheLargestPatchAndChecksRules) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  VoxelLayout layout(GridSize{5, 1, 1}, kL);
  layout.set(0, 0, 0, 1);                     // a single muscle voxel
  layout.set(2, 0, 0, 2);
  layout.set(3, 0, 0, 1);
  layout.set(4, 0, 0, 2);                     // a patch of three
  const RobotBody robot = build_robot(layout, lib);
  EXPECT_TRUE(robot.valid);
  EXPECT_EQ(robot.voxels, 3u);
  EXPECT_EQ(robot.actuated_voxels, 1u);
  EXPECT_EQ(robot.links, 2u);
  EXPECT_EQ(robot.body.at(0, 0, 0), kEmptyVoxel);
  // Ties go to the most central patch.
  VoxelLayout tie(GridSize{5, 1, 1}, kL);
  tie.set(0, 0, 0, 1);
  tie.set(2, 0, 0, 3);
  EXPECT_EQ(build_robot(tie, lib).body.at(2, 0, 0), 3);
  EXPECT_EQ(build_robot(tie, lib).body.at(0, 0, 0), kEmptyVoxel);
  // No muscle: not a robot.
  VoxelLayout passive(GridSize{2, 1, 1}, kL, MaterialIndex{2});
  EXPECT_FALSE(build_robot(passive, lib).valid);
  RobotRules fill;
  fill.min_fill_fraction = 0.7;  // the patch fills 3 of 5
  EXPECT_FALSE(build_robot(layout, lib, fill).valid);
  // Chapters 5-6 count muscle against the grid (5 % of the available voxels), not the body: a
  // body all muscle is still refused when it is small beside its grid.
  VoxelLayout grid(GridSize{5, 4, 1}, kL);  // 20 cells
  grid.set(0, 0, 0, 1);                     // one muscle voxel: 5 % of the grid, 100 % of the body
  RobotRules of_grid;
  of_grid.min_muscle_grid_fraction = 0.05;
  EXPECT_TRUE(build_robot(grid, lib, of_grid).valid);
  of_grid.min_muscle_grid_fraction = 0.06;
  const RobotBody refused = build_robot(grid, lib, of_grid);
  EXPECT_FALSE(refused.valid);
  EXPECT_NE(refused.reason.find("1 actuated voxels of a grid of 20"), std::string::npos) << refused.reason;
  of_grid.min_muscle_grid_fraction = 1.5;
  EXPECT_THROW(build_robot(grid, lib, of_grid), InputError);
}

TEST(Locomotion, PenaltiesScaleTheDisplacement) {
  const MaterialLibrary lib = MaterialLibrary::builtin("soft-robot");
  LocomotionOptions o;
  o.actuation_cycles = 3;
  const VoxelLayout robot = walker(4);
  const LocomotionResult plain = simulate_locomotion(robot, lib, o);
  o.penalty = Penalty::kVoxels;
  const LocomotionResult penalised = simulate_locomotion(robot, lib, o);
  EXPECT_DOUBLE_EQ(penalised.fitness,
                   plain.displacement_voxels * (1.0 - static_cast<double>(plain.voxels) / robot.size().count()));
  EXPECT_THROW(parse_penalty("weight", "--penalty"), InputError);
}

TEST(SoftBody, SelfCollisionKeepsSeparateVoxelsApart) {
  // Two voxels two cells apart (not linked, not grid neighbours) flying at each other.
  const MaterialLibrary lib = library_of({material("soft", 5e6, 1e5)});
  VoxelLayout pair(GridSize{3, 1, 1}, kL);
  pair.set(0, 0, 0, 1);
  pair.set(2, 0, 0, 1);
  const auto closest = [&](bool collide) {
    PhysicsOptions o = free_space();
    o.self_collision = collide;
    SoftBody body(pair, lib, o);
    body.set_velocity(0, {0.5, 0, 0});
    body.set_velocity(1, {-0.5, 0, 0});
    double gap = 1.0;
    for (int s = 0; s < 4000; ++s) {
      body.step(false);
      gap = std::min(gap, body.position(1)[0] - body.position(0)[0]);
    }
    EXPECT_NEAR(body.linear_momentum()[0], 0.0, 1e-12);
    return std::pair{gap, body.velocity(0)[0]};
  };
  const auto [gap_without, v_without] = closest(false);
  EXPECT_LT(gap_without, 0.0);  // they pass through each other
  const auto [gap_with, v_with] = closest(true);
  EXPECT_GT(gap_with, 0.5 * kL);  // they bounce: no deeper than half a voxel
  EXPECT_LT(v_with, 0.0);         // voxel 0 now moves back
}

TEST(SoftBody, ObstaclesHoldRobotsUp) {
  // A voxel dropped onto a fixed obstacle block (no floor) comes to rest on top of it.
  const MaterialLibrary lib = library_of({material("soft", 5e6, 1e5)});
  PhysicsOptions o;
  o.floor = false;
  SoftBody body(VoxelLayout(GridSize{1, 1, 1}, kL, MaterialIndex{1}), lib, o);
  Obstacle block;
  block.layout = VoxelLayout(GridSize{3, 3, 1}, kL, MaterialIndex{1});
  block.origin_m = {-kL, -kL, -2 * kL};  // top face at z = -L, centred under the voxel
  body.add_obstacle(block);
  EXPECT_EQ(body.obstacle_voxel_count(), 9u);
  body.run_until(1.0, false);
  EXPECT_EQ(body.status(), SimulationStatus::kRunning);
  // Resting on the sphere below it: centre about one voxel above the obstacle's centre (-1.5 L).
  EXPECT_NEAR(body.position(0)[2], -0.5 * kL, 0.1 * kL);
  EXPECT_NEAR(body.velocity(0)[2], 0.0, 1e-4);
}

}  // namespace
}  // namespace evovox::softbody
