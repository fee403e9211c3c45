// Chapter 4's electrophysiology: the membrane model pinned down against section 4.2.2 (a wave
// front advances one cell per conduction delay, nothing fires while refractory, insulators stay
// silent, the pacemaker keeps its rate, a firing drives one sinusoid), the driven soft body, the
// two-traits decoder, and the electro task's robots and fitness (4.2.3).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <string>

#include "evovox/cppn/decoder.h"
#include "evovox/electro/electro_task.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "evovox/softbody/electrophysiology.h"
#include "evovox/softbody/soft_body.h"
#include "support/errors.h"

namespace evovox {
namespace {

// The action throws InputError and its message names `part`.
#define EXPECT_INPUT_ERROR(action, part)                                              \
  do {                                                                                \
    const std::string message = test::input_error_of([&] { (void)(action); });        \
    EXPECT_NE(message.find(part), std::string::npos) << "message: '" << message << "'"; \
  } while (false)

using softbody::Drive;
using softbody::ExcitableTissue;
using softbody::FirstStroke;
using softbody::MembraneOptions;
using softbody::MembranePhase;
using softbody::TissueCell;

// An n x n x n block of cells: conductive unless `insulating` says otherwise, all muscle, the
// pacemaker at `pacemaker` (if any).
template <typename Insulating>
std::vector<TissueCell> block(int n, std::optional<std::array<int, 3>> pacemaker, Insulating insulating) {
  std::vector<TissueCell> cells;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const std::array<int, 3> g{x, y, z};
        const bool is_pacemaker = pacemaker && *pacemaker == g;
        cells.push_back({g, !insulating(g) || is_pacemaker, true, is_pacemaker});
      }
  return cells;
}
std::vector<TissueCell> conductive_block(int n, std::optional<std::array<int, 3>> pacemaker) {
  return block(n, pacemaker, [](const std::array<int, 3>&) { return false; });
}

int chebyshev(const std::array<int, 3>& a, const std::array<int, 3>& b) {
  return std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])});
}

// Advances in steps of `dt` to `end`, recording every firing of every cell (times read back
// from last_firing_s whenever a cell's count grew: a cell cannot fire twice within one step
// of less than a refractory period).
std::vector<std::vector<double>> firing_times(ExcitableTissue& tissue, double dt, double end,
                                              const std::vector<std::uint8_t>& touching = {}) {
  std::vector<std::vector<double>> times(tissue.cell_count());
  for (double t = 0.0; t <= end + 1e-12; t += dt) {
    tissue.advance_to(t, touching);
    for (std::size_t c = 0; c < tissue.cell_count(); ++c) {
      if (static_cast<std::size_t>(tissue.firings(c)) > times[c].size()) times[c].push_back(*tissue.last_firing_s(c));
    }
  }
  return times;
}

// Section 4.2.2's seed numbers and a few others: the front is a cube growing one cell (Moore
// neighbourhood: Chebyshev distance) per conduction delay, whatever the step it is read at.
struct WaveCase {
  double depolarization_period_s;
  double conduction_delay_periods;
  double read_step_s;
};
class WaveFront : public ::testing::TestWithParam<WaveCase> {};

TEST_P(WaveFront, AdvancesOneCellPerConductionDelayInAUniformConductiveCube) {
  MembraneOptions o;
  o.depolarization_period_s = GetParam().depolarization_period_s;
  o.conduction_delay_periods = GetParam().conduction_delay_periods;
  const std::array<int, 3> centre{5, 5, 5};  // the seed's cell 555
  ExcitableTissue tissue(conductive_block(10, centre), o);
  tissue.advance_to(0.0);
  for (double t = 0.0; t < 0.9 * o.refractory_period_s(); t += GetParam().read_step_s) tissue.advance_to(t);
  tissue.advance_to(0.9 * o.refractory_period_s());
  for (std::size_t c = 0; c < tissue.cell_count(); ++c) {
    const int d = chebyshev(tissue.cell(c).grid, centre);
    const double expected = d * o.conduction_delay_s();
    if (expected < 0.9 * o.refractory_period_s()) {
      ASSERT_TRUE(tissue.first_firing_s(c).has_value()) << "cell at distance " << d;
      EXPECT_NEAR(*tissue.first_firing_s(c), expected, 1e-12) << "cell at distance " << d;
    } else {
      EXPECT_FALSE(tissue.first_firing_s(c).has_value()) << "cell at distance " << d << " fired before the front came";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seed, WaveFront,
                         ::testing::Values(WaveCase{2.5e-3, 0.5, 1e-5}, WaveCase{2.5e-3, 0.5, 7.3e-4},
                                           WaveCase{1e-3, 0.25, 3e-5}, WaveCase{4e-3, 1.0, 1e-3}));

TEST(Membrane, NothingFiresDuringTheRefractoryPeriodAndEveryBeatReachesEveryCell) {
  for (const double rate : {40.0, 80.0, 57.0}) {
    MembraneOptions o;
    o.pacemaker_rate_hz = rate;
    ExcitableTissue tissue(conductive_block(6, std::array<int, 3>{3, 3, 3}), o);
    const double end = 0.5;
    const auto times = firing_times(tissue, 1e-4, end);
    for (std::size_t c = 0; c < times.size(); ++c) {
      for (std::size_t k = 1; k < times[c].size(); ++k) {
        EXPECT_GE(times[c][k] - times[c][k - 1], o.refractory_period_s() * (1.0 - 1e-9))
            << "rate " << rate << ", cell " << c << ", firing " << k;
      }
      // Waves never run backwards into the cells behind them: one firing per beat that reached
      // the cell by the end.
      const double arrival = chebyshev(tissue.cell(c).grid, {3, 3, 3}) * o.conduction_delay_s();
      const long beats_arrived = static_cast<long>(std::floor((end - arrival) * rate + 1e-9)) + 1;
      EXPECT_EQ(tissue.firings(c), beats_arrived) << "rate " << rate << ", cell " << c;
    }
  }
}

TEST(Membrane, InsulatingCellsStaySilentAndStopTheWave) {
  // A wall of insulating cells at x = 3 splits a 7-cube: the pacemaker's half fires, the wall
  // and the far half never do.
  const auto wall = [](const std::array<int, 3>& g) { return g[0] == 3; };
  ExcitableTissue tissue(block(7, std::array<int, 3>{1, 3, 3}, wall), MembraneOptions{});
  firing_times(tissue, 2e-4, 0.3);
  for (std::size_t c = 0; c < tissue.cell_count(); ++c) {
    const int x = tissue.cell(c).grid[0];
    if (x < 3) {
      EXPECT_GT(tissue.firings(c), 0) << "x = " << x;
    } else {
      EXPECT_EQ(tissue.firings(c), 0) << "x = " << x;
    }
  }
  // The same wall with a one-cell gap: the wave passes through it (diagonal neighbours count).
  const auto wall_with_gap = [](const std::array<int, 3>& g) { return g[0] == 3 && !(g[1] == 6 && g[2] == 6); };
  ExcitableTissue leaky(block(7, std::array<int, 3>{1, 3, 3}, wall_with_gap), MembraneOptions{});
  firing_times(leaky, 2e-4, 0.3);
  for (std::size_t c = 0; c < leaky.cell_count(); ++c) {
    if (leaky.cell(c).grid[0] > 3) {
      EXPECT_GT(leaky.firings(c), 0);
    }
  }
}

TEST(Membrane, ThePacemakerBeatsAtItsRate) {
  for (const double rate : {10.0, 40.0, 80.0}) {
    MembraneOptions o;
    o.pacemaker_rate_hz = rate;
    ExcitableTissue tissue({{{0, 0, 0}, true, false, true}}, o);
    const auto times = firing_times(tissue, 1e-4, 0.5);
    ASSERT_EQ(times[0].size(), static_cast<std::size_t>(std::floor(0.5 * rate + 1e-9)) + 1) << rate;
    for (std::size_t k = 0; k < times[0].size(); ++k) EXPECT_NEAR(times[0][k], k / rate, 1e-12);
    EXPECT_EQ(tissue.pacemaker_beats(), static_cast<long>(times[0].size()));
  }
  std::string error;
  MembraneOptions too_fast;
  too_fast.pacemaker_rate_hz = 81.0;  // one beat per 12.5 ms refractory period at most
  EXPECT_FALSE(too_fast.IsValid(&error));
  EXPECT_NE(error.find("pacemaker_rate_hz"), std::string::npos) << error;
}

TEST(Membrane, TouchSensorsFireOnContactWhenRecovered) {
  MembraneOptions o;
  o.drive = Drive::kTouch;
  // A column of 3 conductive cells; only the bottom one touches the floor.
  std::vector<TissueCell> cells{{{0, 0, 0}, true, true, false}, {{0, 0, 1}, true, true, false}, {{0, 0, 2}, true, true, false}};
  ExcitableTissue tissue(cells, o);
  const auto times = firing_times(tissue, 1e-4, 0.1, {1, 0, 0});
  // Held on the floor it fires as soon as it recovers: every refractory period (to the step).
  ASSERT_GE(times[0].size(), 7u);
  for (std::size_t k = 1; k < times[0].size(); ++k) {
    EXPECT_NEAR(times[0][k] - times[0][k - 1], o.refractory_period_s(), 1.01e-4);
  }
  // Its neighbour above fires a conduction delay after it.
  EXPECT_NEAR(times[1][0] - times[0][0], o.conduction_delay_s(), 1e-12);
  // An insulating cell touching the floor never fires.
  ExcitableTissue insulating({{{0, 0, 0}, false, true, false}}, o);
  firing_times(insulating, 1e-4, 0.1, {1});
  EXPECT_EQ(insulating.total_firings(), 0);
}

TEST(Membrane, AFiringDrivesOneSinusoidContractionFirstOrExpansionFirst) {
  for (const FirstStroke first : {FirstStroke::kContraction, FirstStroke::kExpansion}) {
    MembraneOptions o;
    o.first_stroke = first;
    o.pacemaker_rate_hz = 20.0;  // beats 50 ms apart: a pause after each 12.5 ms actuation
    // The pacemaker (passive) next to a muscle cell and a passive conductive cell.
    std::vector<TissueCell> cells{{{0, 0, 0}, true, false, true}, {{1, 0, 0}, true, true, false}, {{2, 0, 0}, true, false, false}};
    ExcitableTissue tissue(cells, o);
    std::vector<double> strain;
    const double fired = o.conduction_delay_s();
    const double sign = first == FirstStroke::kContraction ? -1.0 : 1.0;
    double largest = 0.0;
    for (double t = 0.0; t < 0.05; t += 1e-4) {
      tissue.advance_to(t);
      tissue.strains(t, strain);
      EXPECT_EQ(strain[0], 0.0);
      EXPECT_EQ(strain[2], 0.0);
      const double since = t - fired;
      const double expected =
          since >= 0.0 && since < o.refractory_period_s()
              ? sign * o.strain_amplitude * std::sin(2.0 * std::numbers::pi * since / o.refractory_period_s())
              : 0.0;
      EXPECT_NEAR(strain[1], expected, 1e-9) << "t = " << t;
      largest = std::max(largest, std::abs(strain[1]));
      // The phases of figure 4.3 in order.
      if (since >= 0.0 && since < o.depolarization_period_s) {
        EXPECT_EQ(tissue.phase(1, t), MembranePhase::kDepolarizing);
      }
      if (since >= o.refractory_period_s()) {
        EXPECT_EQ(tissue.phase(1, t), MembranePhase::kResting);
      }
    }
    EXPECT_NEAR(largest, 0.39, 1e-3);
  }
}

TEST(Membrane, RefusesInconsistentCells) {
  MembraneOptions touch;
  touch.drive = Drive::kTouch;
  EXPECT_INPUT_ERROR(ExcitableTissue({{{0, 0, 0}, true, false, true}}, touch), "touch drive has no pacemaker");
  EXPECT_INPUT_ERROR(ExcitableTissue({{{0, 0, 0}, true, false, false}}, MembraneOptions{}), "needs a pacemaker");
  EXPECT_INPUT_ERROR(ExcitableTissue({{{0, 0, 0}, true, false, true}, {{1, 0, 0}, true, false, true}}, MembraneOptions{}),
                     "more than one pacemaker");
  EXPECT_INPUT_ERROR(ExcitableTissue({{{0, 0, 0}, true, false, true}, {{0, 0, 0}, true, false, false}}, MembraneOptions{}),
                     "two cells on grid cell");
}

// The soft body with driven muscles: the strain set is the strain the voxel takes, clipped to the
// amplitude, and passive voxels never take any.
TEST(DrivenSoftBody, AMuscleTakesTheStrainItIsGivenAndPassiveVoxelsNone) {
  const MaterialLibrary library = MaterialLibrary::builtin("electro");
  VoxelLayout bar(GridSize{2, 1, 1}, 1e-3, MaterialIndex{1});  // two conductive muscles
  bar.set(1, 0, 0, 3);                                         // the second passive (tissue)
  softbody::PhysicsOptions physics;
  physics.gravity_m_per_s2 = 0.0;
  physics.floor = false;
  physics.driven_strain_amplitude = 0.39;
  softbody::SoftBody body(bar, library, physics);
  body.set_actuation_strains({0.2, 0.3});  // the passive voxel's 0.3 is clipped to 0
  body.run_until(0.2, true);
  const double length = body.position(1)[0] - body.position(0)[0];
  // The link's rest length is the mean of its voxels' rest sizes: (1.2 + 1.0) / 2 L.
  EXPECT_NEAR(length / 1e-3, 1.1, 2e-3);
  body.set_actuation_strains({0.9, 0.0});  // clipped to the amplitude
  body.run_until(0.4, true);
  EXPECT_NEAR((body.position(1)[0] - body.position(0)[0]) / 1e-3, (1.39 + 1.0) / 2.0, 2e-3);
  EXPECT_INPUT_ERROR(body.set_actuation_strains({0.1}), "1 strains for 2 voxels");
  softbody::PhysicsOptions thermal = physics;
  thermal.driven_strain_amplitude.reset();
  softbody::SoftBody heated(bar, library, thermal);
  EXPECT_INPUT_ERROR(heated.set_actuation_strains({0.1, 0.0}), "follow the temperature");
}

TEST(TwoTraitsDecoder, PicksOneMaterialPerCombination) {
  cppn::DecoderSpec spec{cppn::DecoderKind::kTwoTraits, {4, 3, 2, 1}, std::nullopt};
  spec.validate();
  EXPECT_EQ(spec.outputs_needed(), 3);
  Eigen::ArrayXXd out(5, 3);
  out << -1, 1, 1,  // absent
      1, -1, -1,    // neither: insulating tissue
      1, 1, -1,     // conductive tissue
      1, -1, 1,     // insulating muscle
      1, 1, 1;      // conductive muscle
  const VoxelLayout layout = cppn::decode(spec, out, GridSize{5, 1, 1}, 1e-3);
  EXPECT_EQ(layout.materials(), (std::vector<MaterialIndex>{0, 4, 3, 2, 1}));
  cppn::DecoderSpec three{cppn::DecoderKind::kTwoTraits, {1, 2, 3}, std::nullopt};
  EXPECT_INPUT_ERROR(three.validate(), "exactly 4 materials");
}

TEST(ElectroPalette, FindsTheCellsByTheirPropertiesAndRefusesAPaletteWithout) {
  const MaterialLibrary library = MaterialLibrary::builtin("electro");
  const electro::CellPalette p = electro::cell_palette(library);
  EXPECT_TRUE(library.at(p.conductive_muscle).conductive);
  EXPECT_FALSE(library.at(p.insulating_muscle).conductive);
  EXPECT_TRUE(library.at(p.conductive_tissue).conductive);
  EXPECT_EQ(library.at(p.pacemaker).name, "pacemaker");
  // The property survives the file format.
  const MaterialLibrary again = MaterialLibrary::from_json_text(library.to_json_text(), "again.json");
  EXPECT_TRUE(again.at(p.conductive_tissue).conductive);
  EXPECT_FALSE(again.at(p.insulating_tissue).conductive);
  EXPECT_INPUT_ERROR(electro::cell_palette(MaterialLibrary::builtin("soft-robot")), "lacks chapter 4's cells");
  EXPECT_FALSE(electro::find_cell_palette(MaterialLibrary::builtin("soft-robot")));
  ASSERT_TRUE(electro::find_cell_palette(library));
  EXPECT_EQ(electro::find_cell_palette(library)->pacemaker, p.pacemaker);
  EXPECT_INPUT_ERROR(MaterialLibrary::from_json_text(
                         R"({"name": "x", "materials": [{"name": "a", "youngs_modulus_pa": 1, "poisson_ratio": 0.3,
                              "density_kg_per_m3": 1, "conductive": "yes"}]})",
                         "bad.json"),
                     "field 'conductive' must be true or false");
}

TEST(PacemakerPlacement, NamesTheSeedsCellsAndRefusesCellsOutsideTheGrid) {
  const GridSize g{10, 10, 10};
  // Cells 555, 955 and 999 of section 4.3.1 (index x + 10 y + 100 z).
  EXPECT_EQ(electro::pacemaker_cell("centre", g, "pacemaker"), (std::array<int, 3>{5, 5, 5}));
  EXPECT_EQ(electro::pacemaker_cell("top-centre", g, "pacemaker"), (std::array<int, 3>{5, 5, 9}));
  EXPECT_EQ(electro::pacemaker_cell("top-corner", g, "pacemaker"), (std::array<int, 3>{9, 9, 9}));
  EXPECT_EQ(electro::pacemaker_cell("1,2,3", g, "pacemaker"), (std::array<int, 3>{1, 2, 3}));
  EXPECT_INPUT_ERROR(electro::pacemaker_cell("5,5,10", g, "pacemaker"), "outside the 10x10x10 grid");
  EXPECT_INPUT_ERROR(electro::pacemaker_cell("middle", g, "pacemaker"), "allowed: centre, top-centre, top-corner");
  electro::ElectroOptions o;
  o.pacemaker = {5, 5, 5};
  EXPECT_INPUT_ERROR(electro::ElectroTask(MaterialLibrary::builtin("electro"), o, GridSize{4, 4, 4}),
                     "outside the 4x4x4 design grid");
}

// A 4 x 4 x 4 robot of one cell material with the pacemaker at its centre.
VoxelLayout uniform_robot(MaterialIndex material) { return VoxelLayout(GridSize{4, 4, 4}, 1e-3, material); }

electro::ElectroOptions small_options() {
  electro::ElectroOptions o;
  o.pacemaker = {2, 2, 2};
  o.evaluation_time_s = 0.2;
  return o;
}

TEST(ElectroTask, FitnessIsTheDisplacementTimesTheShareOfNonConductiveCells) {
  const MaterialLibrary library = MaterialLibrary::builtin("electro");
  const electro::CellPalette p = electro::cell_palette(library);
  // Conductive muscle on one side (x < 2), insulating muscle on the other: a lopsided robot.
  VoxelLayout robot = uniform_robot(p.insulating_muscle);
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 2; ++x) robot.set(x, y, z, p.conductive_muscle);
  const electro::ElectroResult r = electro::simulate_electro(robot, library, small_options());
  ASSERT_EQ(r.status, softbody::SimulationStatus::kCompleted) << r.message;
  ASSERT_TRUE(r.valid_robot);
  EXPECT_EQ(r.voxels, 64u);
  // 32 conductive cells less the one the pacemaker took over (2, 2, 2 is on the insulating side:
  // so all 32 stay).
  EXPECT_EQ(r.conductive_cells, 32u);
  EXPECT_GT(r.displacement_voxels, 0.05);
  EXPECT_NEAR(r.fitness, r.displacement_voxels * (1.0 - 32.0 / 64.0), 1e-12);
  EXPECT_EQ(r.beats, 8);  // 0.2 s at 40 per second: beats at 0, 25, ..., 175 ms
  EXPECT_GT(r.firings, r.beats);
  // All insulating: the pacemaker beats into nothing and the robot stays where it settled.
  const electro::ElectroResult still = electro::simulate_electro(uniform_robot(p.insulating_muscle), library, small_options());
  ASSERT_EQ(still.status, softbody::SimulationStatus::kCompleted);
  EXPECT_EQ(still.firings, still.beats);
  EXPECT_LT(still.displacement_voxels, 1e-3);
  EXPECT_EQ(still.conductive_cells, 0u);
}

// The seed's largest robot: the full 10 x 10 x 10 grid of conductive muscle with the pacemaker at
// cell 555. With nu = 0.35 Voxelyze's Poisson terms went non-finite 45 ms in at any step (the
// palette's nu = 0 is why); the waves must leave it whole.
TEST(ElectroTask, AFullGridOfConductiveMuscleRunsWithoutDiverging) {
  const MaterialLibrary library = MaterialLibrary::builtin("electro");
  const electro::CellPalette p = electro::cell_palette(library);
  electro::ElectroOptions o;
  o.evaluation_time_s = 0.1;
  const electro::ElectroResult r =
      electro::simulate_electro(VoxelLayout(GridSize{10, 10, 10}, 1e-3, p.conductive_muscle), library, o);
  EXPECT_EQ(r.status, softbody::SimulationStatus::kCompleted) << r.message;
  EXPECT_EQ(r.beats, 4);
  EXPECT_EQ(r.firings, 4 * 1000);
}

TEST(ElectroTask, ASimulationOfTooManyStepsIsRefusedBeforeItStarts) {
  electro::ElectroOptions o = small_options();
  o.physics.fixed_time_step_s = 1e-9;  // 0.25 s: 2.5e8 steps
  const MaterialLibrary library = MaterialLibrary::builtin("electro");
  EXPECT_INPUT_ERROR(electro::simulate_electro(uniform_robot(electro::cell_palette(library).conductive_muscle), library, o),
                     "more than the 1e+08 allowed");
}

TEST(ElectroTask, ThePacemakerIsAlwaysThereAndItsPatchIsTheRobot) {
  const MaterialLibrary library = MaterialLibrary::builtin("electro");
  const electro::CellPalette p = electro::cell_palette(library);
  // Two separate blocks: the larger far from the pacemaker, a small one holding its cell.
  VoxelLayout robot(GridSize{6, 6, 6}, 1e-3, kEmptyVoxel);
  for (int z = 0; z < 6; ++z)
    for (int y = 0; y < 6; ++y) robot.set(5, y, z, p.conductive_muscle);  // 36 cells
  robot.set(1, 1, 1, p.conductive_muscle);
  electro::ElectroOptions o = small_options();
  o.pacemaker = {1, 1, 0};  // empty in the phenotype: filled with the pacemaker
  const softbody::RobotBody body = electro::build_electro_robot(robot, library, o);
  EXPECT_EQ(body.voxels, 2u);
  EXPECT_EQ(body.body.at(1, 1, 0), p.pacemaker);
  EXPECT_EQ(body.body.at(5, 0, 0), kEmptyVoxel);
  // With touch sensors there is no pacemaker: the largest patch is the robot.
  o.membrane.drive = Drive::kTouch;
  EXPECT_EQ(electro::build_electro_robot(robot, library, o).voxels, 36u);
}

TEST(ElectroTask, EveryTreatmentRunsAndTouchSensorsNeedTheFloor) {
  const MaterialLibrary library = MaterialLibrary::builtin("electro");
  const electro::CellPalette p = electro::cell_palette(library);
  const VoxelLayout robot = uniform_robot(p.conductive_muscle);
  std::map<std::string, electro::ElectroResult> results;
  for (const std::string treatment : {"baseline", "fast", "expansion", "touch", "top-corner"}) {
    electro::ElectroOptions o = small_options();
    if (treatment == "fast") o.membrane.pacemaker_rate_hz = 80.0;
    if (treatment == "expansion") o.membrane.first_stroke = FirstStroke::kExpansion;
    if (treatment == "touch") o.membrane.drive = Drive::kTouch;
    if (treatment == "top-corner") o.pacemaker = {3, 3, 3};
    results[treatment] = electro::simulate_electro(robot, library, o);
    ASSERT_EQ(results[treatment].status, softbody::SimulationStatus::kCompleted) << treatment;
  }
  // Twice the beats, twice the firings: each beat reaches all 63 other cells within 2.5 ms.
  EXPECT_EQ(results["baseline"].firings, 8 * 64);
  EXPECT_EQ(results["fast"].firings, 16 * 64);
  EXPECT_GT(results["touch"].firings, 0);
  EXPECT_EQ(results["touch"].beats, 0);
  EXPECT_NE(results["expansion"].displacement_voxels, results["baseline"].displacement_voxels);
  // Touch sensors without a floor: nothing ever fires.
  electro::ElectroOptions floating = small_options();
  floating.membrane.drive = Drive::kTouch;
  floating.physics.floor = false;
  floating.physics.gravity_m_per_s2 = 0.0;
  EXPECT_EQ(electro::simulate_electro(robot, library, floating).firings, 0);
}

}  // namespace
}  // namespace evovox
