// The soft-body simulator's Voxelyze model against Voxelyze's own numbers: the scenes and
// results of ../shared/reference/voxelyze/README.md (Voxelyze 4287e365, g++ -O3), and, for the
// chaotic walker, a distribution over 16 time steps produced by the same library with
// scripts/voxelyze-reference/driver.cpp. Coordinates as there: voxel (x, y, z) starts centred at
// ((x + 0.5) L, (y + 0.5) L, (z + 0.5) L), the floor at z = 0.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <algorithm>
#include <functional>
#include <numbers>
#include <string>
#include <numeric>
#include <vector>

#include "evovox/softbody/soft_body.h"

namespace evovox::softbody {
namespace {

constexpr double kL = 0.01;
constexpr double kStep = 4.52963e-4;  // Voxelyze's recommendedTimeStep() at nu = 0.35

// The reference palette: 1 muscle (phase 0), 2 passive, 3 muscle in counter-phase; E 5e6 Pa,
// density 1e6 kg/m^3, CTE 0.01 / K (14 K: +-14 %), friction 1 / 0.5.
MaterialLibrary reference_palette(double nu, double e = 5e6, double rho = 1e6) {
  const std::array<std::string, 3> names{"A", "P", "B"};
  std::vector<Material> materials;
  for (int k = 0; k < 3; ++k) {
    Material m;
    m.name = names[static_cast<std::size_t>(k)];
    m.youngs_modulus_pa = e;
    m.poisson_ratio = nu;
    m.density_kg_per_m3 = rho;
    m.thermal_expansion_per_k = k == 1 ? 0.0 : 0.01;
    m.actuation_phase_rad = k == 2 ? std::numbers::pi : 0.0;
    m.static_friction = 1.0;
    m.kinetic_friction = 0.5;
    materials.push_back(m);
  }
  return MaterialLibrary("voxelyze-reference", "", materials);
}

VoxelLayout block(int nx, int ny, int nz, const std::function<MaterialIndex(int, int, int)>& material) {
  VoxelLayout layout(GridSize{nx, ny, nz}, kL);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) layout.set(x, y, z, material(x, y, z));
  return layout;
}

PhysicsOptions voxelyze_options(double step = kStep) {
  PhysicsOptions o;
  o.model = PhysicsModel::kVoxelyze;
  o.fixed_time_step_s = step;
  return o;
}

double mean_height_of_layer(const SoftBody& body, int z) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < body.voxel_count(); ++i) {
    if (body.grid_coordinates()[i][2] != z) continue;
    sum += body.position(i)[2];
    ++count;
  }
  return sum / count;
}

struct StaticCube {
  double nu;
  double sag_mm;                    // 20 mm minus the settled centre-of-mass height
  std::array<double, 4> layers_mm;  // mean height of each layer
};

class RestingCube : public ::testing::TestWithParam<StaticCube> {};

// Statics within 2 %: of the sag, and of each layer's settlement below its unloaded height.
TEST_P(RestingCube, SettlesAsVoxelyze) {
  const StaticCube& ref = GetParam();
  SoftBody body(block(4, 4, 4, [](int, int, int) { return MaterialIndex{2}; }), reference_palette(ref.nu),
                voxelyze_options());
  body.run_until(3.0, false);
  const double sag_mm = 20.0 - 1e3 * body.centre_of_mass()[2];
  EXPECT_NEAR(sag_mm / ref.sag_mm, 1.0, 0.02) << "sag " << sag_mm << " mm";
  for (int z = 0; z < 4; ++z) {
    const double unloaded_mm = (z + 0.5) * 10.0;
    const double settlement = unloaded_mm - 1e3 * mean_height_of_layer(body, z);
    EXPECT_NEAR(settlement / (unloaded_mm - ref.layers_mm[static_cast<std::size_t>(z)]), 1.0, 0.02) << "layer " << z;
  }
}

INSTANTIATE_TEST_SUITE_P(Voxelyze, RestingCube,
                         ::testing::Values(StaticCube{0.35, 0.928, {4.608, 14.179, 23.836, 33.667}},
                                           StaticCube{0.0, 1.079, {4.608, 14.019, 23.627, 33.431}}),
                         [](const auto& info) { return info.param.nu == 0.0 ? std::string("nu0") : std::string("nu035"); });

// Cantilevers within 0.5 %: 10 voxels along x, voxel 0 clamped, no floor, nu 0.35.
TEST(VoxelyzeReference, SmallDeflectionCantilever) {
  PhysicsOptions o = voxelyze_options(1.43239e-5);
  o.floor = false;
  SoftBody body(block(10, 1, 1, [](int, int, int) { return MaterialIndex{2}; }), reference_palette(0.35, 5e6, 1e3), o);
  body.set_fixed(0);
  const Vec3 start = body.position(9);
  body.run_until(20.0, false);
  const double tip_z_mm = 1e3 * (body.position(9)[2] - start[2]);
  const double tip_x_mm = 1e3 * (body.position(9)[0] - start[0]);
  EXPECT_NEAR(tip_z_mm / -2.2231, 1.0, 0.005) << tip_z_mm << " mm";
  // The axial shortening is 1.4 % of the deflection: compared on the deflection's scale.
  EXPECT_NEAR(tip_x_mm, -0.0310, 0.005 * 2.2231) << tip_x_mm << " mm";
}

TEST(VoxelyzeReference, LargeDeflectionCantilever) {
  PhysicsOptions o = voxelyze_options(4.52963e-5);
  o.floor = false;
  SoftBody body(block(10, 1, 1, [](int, int, int) { return MaterialIndex{2}; }), reference_palette(0.35, 5e8, 1e6), o);
  body.set_fixed(0);
  const Vec3 start = body.position(9);
  body.run_until(15.0, false);
  // The mean over the last 5 s (it still swings a little).
  double sum_z = 0.0, sum_x = 0.0;
  long samples = 0;
  while (body.time_s() < 20.0) {
    body.step(false);
    sum_z += body.position(9)[2] - start[2];
    sum_x += body.position(9)[0] - start[0];
    ++samples;
  }
  const double tip_z_mm = 1e3 * sum_z / samples, tip_x_mm = 1e3 * sum_x / samples;
  EXPECT_NEAR(tip_z_mm / -21.29, 1.0, 0.005) << tip_z_mm << " mm";
  // Voxelyze's mean over the same 5 s: -2.8982 mm (scripts/voxelyze-reference/cantilever.cpp;
  // the tip still swings, from -2.59 to -3.05 mm over those seconds, and -3.05 mm, once given
  // here, is Voxelyze's value at t = 20 s alone).
  EXPECT_NEAR(tip_x_mm / -2.8982, 1.0, 0.005) << tip_x_mm << " mm";
}

// The 4x4x4 walker: x < 2 counter-phase muscle, x >= 2 muscle; settle 0.5 s, 10 cycles at 4 Hz.
VoxelLayout walker() {
  return block(4, 4, 4, [](int x, int, int) { return x < 2 ? MaterialIndex{3} : MaterialIndex{1}; });
}

double walk_x_mm(double nu, double step) {
  SoftBody body(walker(), reference_palette(nu), voxelyze_options(step));
  body.run_until(0.5, false);
  const double start = body.centre_of_mass()[0];
  body.run_until(0.5 + 10 / 4.0, true);
  return 1e3 * (body.centre_of_mass()[0] - start);
}

TEST(VoxelyzeReference, WalkerWithoutPoissonWalksAsFar) {
  // Within 10 % of Voxelyze's +17.98 mm, and as converged in the time step as Voxelyze is
  // (+17.95 / +17.99 / +18.04 mm at 0.9 / 0.66 / 0.5 of the step).
  const double x = walk_x_mm(0.0, kStep);
  EXPECT_NEAR(x / 17.98, 1.0, 0.10) << x << " mm";
  for (const double f : {0.9, 0.66, 0.5}) EXPECT_NEAR(walk_x_mm(0.0, f * kStep) / x, 1.0, 0.03) << f;
}

TEST(VoxelyzeReference, ChaoticWalkerAsADistribution) {
  // With nu = 0.35 the same walker's gait is chaotic in Voxelyze: the direction and distance
  // change with the time step. Compared as a distribution of |x| over 16 time steps
  // (Voxelyze's values from scripts/voxelyze-reference/driver.cpp): mean within 15 %, and both
  // reach the ~40 mm and ~20 mm gaits.
  const std::vector<double> factors{1, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.66, 0.6, 0.55, 0.5, 0.45, 0.4, 0.35, 0.3, 0.25};
  const std::vector<double> voxelyze{39.80, 36.57, 38.59, 24.02, 16.15, 8.05, 38.40, 20.11,
                                     19.07, 20.29, 20.03, 21.21, 28.18, 29.33, 30.15, 30.30};
  std::vector<double> ours;
  for (const double f : factors) ours.push_back(std::abs(walk_x_mm(0.35, f * kStep)));
  const auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); };
  EXPECT_NEAR(mean(ours) / mean(voxelyze), 1.0, 0.15) << "ours " << mean(ours) << " mm, Voxelyze " << mean(voxelyze);
  EXPECT_GT(*std::max_element(ours.begin(), ours.end()), 35.0);
  EXPECT_LT(*std::min_element(ours.begin(), ours.end()), 25.0);
}

struct CounterPhaseScene {
  const char* name;
  int nx, ny, nz;
  const char* materials;   // x fastest, then y, then z
  Vec3 voxelyze_end_mm;    // Voxelyze's centre of mass after 4 cycles
};
class CounterPhaseRobot : public ::testing::TestWithParam<CounterPhaseScene> {};

TEST_P(CounterPhaseRobot, EndsWhereVoxelyzeEndsIt) {
  // Muscles beside counter-phase muscles (nu 0.35, on the floor, actuated from t = 0 at 0.45 of
  // the recommended step, 4 cycles at 4 Hz): the zigzag their links bend into is where the frame
  // a link is measured in shows. Voxelyze's values from scripts/voxelyze-reference/driver.cpp
  // (`vxdriver SCENE 0.35 -0.45 0 4`, scenes row1133.txt and its turns). In the mid frame (the
  // corrected model's) the rows end 0.18 mm and the stack 0.03 mm away; in Voxelyze's frames
  // within 0.005 mm.
  const CounterPhaseScene& scene = GetParam();
  const std::string digits = scene.materials;
  const VoxelLayout layout = block(scene.nx, scene.ny, scene.nz, [&](int x, int y, int z) {
    return MaterialIndex{static_cast<std::uint8_t>(digits[static_cast<std::size_t>(x + scene.nx * (y + scene.ny * z))] - '0')};
  });
  PhysicsOptions o;
  o.model = PhysicsModel::kVoxelyze;
  o.time_step_safety = 0.45;
  SoftBody body(layout, reference_palette(0.35), o);
  body.run_until(1.0, true);
  ASSERT_EQ(body.status(), SimulationStatus::kRunning);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(1e3 * body.centre_of_mass()[k], scene.voxelyze_end_mm[k], 0.01) << k;
}

INSTANTIATE_TEST_SUITE_P(Voxelyze, CounterPhaseRobot,
                         ::testing::Values(CounterPhaseScene{"row_x", 4, 1, 1, "1133", {19.628115, 5.0, 4.902274}},
                                           CounterPhaseScene{"row_y", 1, 4, 1, "1133", {5.0, 19.628115, 4.902274}},
                                           CounterPhaseScene{"stack_z", 1, 1, 4, "1133", {5.0, 5.0, 18.977848}},
                                           CounterPhaseScene{"stacked_pairs", 2, 1, 2, "1313", {9.898073, 5.0, 9.753752}}),
                         [](const auto& info) { return std::string(info.param.name); });

// Time-step convergence on small robots: the displacement at the default step and at half of it.
double displacement_mm(const VoxelLayout& robot, const MaterialLibrary& library, PhysicsModel model,
                       double step_fraction) {
  PhysicsOptions o;
  o.model = model;
  o.time_step_safety = step_fraction;
  SoftBody body(robot, library, o);
  body.run_until(0.5, false);
  const Vec3 start = body.centre_of_mass();
  body.run_until(0.5 + 10 / 4.0, true);
  EXPECT_EQ(body.status(), SimulationStatus::kRunning);
  const Vec3 end = body.centre_of_mass();
  return 1e3 * std::hypot(end[0] - start[0], end[1] - start[1]);
}

// The best robot of `evovox robot --seed 1` (4x4x4, soft-robot palette, Voxelyze model).
VoxelLayout evolved_robot() {
  return VoxelLayout::from_json_text(R"({"format": "evovox-layout", "version": 1, "size": [4, 4, 4],
    "voxel_size_m": 0.01, "materials": "soft-robot", "layers": [
    ["0000", "1000", "1000", "1133"], ["1000", "1000", "1303", "1133"],
    ["1133", "1333", "1333", "1133"], ["1113", "1113", "1113", "1111"]]})",
                                     "evolved robot");
}

double default_fraction(PhysicsModel model) {
  PhysicsOptions o;
  o.model = model;
  return o.time_step_fraction();
}

TEST(TimeStepConvergence, HalvingTheDefaultStepChangesSmallRobotsByUnderTwoPercent) {
  // A gait that is not chaotic (the reference walker without Poisson), in both Voxelyze models.
  for (const PhysicsModel model : {PhysicsModel::kVoxelyze, PhysicsModel::kVoxelyzeCorrected}) {
    const double f = default_fraction(model);
    const double coarse = displacement_mm(walker(), reference_palette(0.0), model, f);
    const double fine = displacement_mm(walker(), reference_palette(0.0), model, f / 2);
    EXPECT_NEAR(coarse / fine, 1.0, 0.02) << to_string(model) << ": " << coarse << " mm, " << fine << " mm";
  }
  // An evolved robot in the corrected model. (The `voxelyze` model's friction kicks scatter this
  // robot's displacement by +-10 % with the step, as Voxelyze's do: docs/soft-robots.md.)
  const MaterialLibrary palette = MaterialLibrary::builtin("soft-robot");
  const double f = default_fraction(PhysicsModel::kVoxelyzeCorrected);
  const double coarse = displacement_mm(evolved_robot(), palette, PhysicsModel::kVoxelyzeCorrected, f);
  const double fine = displacement_mm(evolved_robot(), palette, PhysicsModel::kVoxelyzeCorrected, f / 2);
  EXPECT_NEAR(coarse / fine, 1.0, 0.02) << coarse << " mm, " << fine << " mm";
}

struct Bounce {
  double nu;
  double peak_to_peak_mm;
};
class BouncingCube : public ::testing::TestWithParam<Bounce> {};

TEST_P(BouncingCube, SwingsAsVoxelyze) {
  // 10x10x10 muscle, settle 0.5 s, then the centre of mass's height over cycles 3 and 4; within 15 %.
  const Bounce& ref = GetParam();
  SoftBody body(block(10, 10, 10, [](int, int, int) { return MaterialIndex{1}; }), reference_palette(ref.nu),
                voxelyze_options());
  body.run_until(0.5, false);
  body.run_until(1.0, true);
  double low = 1e9, high = -1e9;
  while (body.time_s() < 1.5) {
    body.step(true);
    low = std::min(low, body.centre_of_mass()[2]);
    high = std::max(high, body.centre_of_mass()[2]);
  }
  ASSERT_EQ(body.status(), SimulationStatus::kRunning);
  EXPECT_NEAR(1e3 * (high - low) / ref.peak_to_peak_mm, 1.0, 0.15) << 1e3 * (high - low) << " mm";
}

INSTANTIATE_TEST_SUITE_P(Voxelyze, BouncingCube, ::testing::Values(Bounce{0.35, 24.0}, Bounce{0.0, 26.5}),
                         [](const auto& info) { return info.param.nu == 0.0 ? std::string("nu0") : std::string("nu035"); });

}  // namespace
}  // namespace evovox::softbody
