// Chapter 3's cage: its geometry against section 3.3.1, robots held by its walls (every voxel,
// with friction), the reach and move scores, and the full-face rule of section 3.3.5.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "evovox/cage/cage_task.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/vxa.h"
#include "support/errors.h"

namespace evovox::cage {
namespace {

constexpr double kL = 0.01;

TEST(CageGeometry, TheSeedsCageHasItsApertureWhereSection331PutsIt) {
  const CageGeometry g;  // 15 x 15 x 11, hole 10, one voxel above, 2 and 3 to the sides
  const VoxelLayout cage = cage_layout(g, kL);
  EXPECT_EQ(cage.size(), (GridSize{15, 15, 11}));
  // The wall at y = 0 in its own coordinates (u = x, z): the top row solid, the hole's widest
  // row open from u = 2 to 11, two solid voxels on one side and three on the other.
  for (int u = 0; u < 15; ++u) EXPECT_NE(cage.at(u, 0, 10), kEmptyVoxel) << "top row, u = " << u;
  for (int u = 0; u < 15; ++u) EXPECT_EQ(cage.at(u, 0, 5) == kEmptyVoxel, u >= 2 && u <= 11) << "middle row, u = " << u;
  long open = 0;
  for (int z = 0; z < 11; ++z)
    for (int u = 0; u < 15; ++u) open += cage.at(u, 0, z) == kEmptyVoxel ? 1 : 0;
  // A circle of diameter 10 has an area of 78.5 voxels; its cells with centres inside: 80.
  EXPECT_NEAR(static_cast<double>(open), 25.0 * std::numbers::pi, 4.0);
  // All four walls alike, the interior empty, the top open, the corners solid.
  for (int z = 0; z < 11; ++z)
    for (int u = 0; u < 15; ++u) {
      const bool wall = cage.at(u, 0, z) != kEmptyVoxel;
      EXPECT_EQ(cage.at(u, 14, z) != kEmptyVoxel, wall);
      EXPECT_EQ(cage.at(0, u, z) != kEmptyVoxel, wall || u == 0 || u == 14);
      EXPECT_EQ(cage.at(14, u, z) != kEmptyVoxel, wall || u == 0 || u == 14);
    }
  for (int z = 0; z < 11; ++z)
    for (int y = 1; y < 14; ++y)
      for (int x = 1; x < 14; ++x) EXPECT_EQ(cage.at(x, y, z), kEmptyVoxel);
  // An 11 x 11 grid fits with a voxel of gap; a 12 x 12 one does not.
  std::string error;
  EXPECT_TRUE(g.fits({11, 11, 11}, &error));
  EXPECT_FALSE(g.fits({12, 11, 11}, &error));
  EXPECT_NE(error.find("at most 11"), std::string::npos) << error;
  CageGeometry tall_hole = g;
  tall_hole.aperture_diameter = 11;
  EXPECT_FALSE(tall_hole.IsValid(&error));
}

// The cage in a VoxCad file: its walls as boundary-condition boxes that clamp exactly the wall
// voxels by VoxCad's rule (a box touching a voxel's centre +- half a voxel), never a robot voxel
// nor the holes' edges, and the boxes survive the file.
TEST(CageVxa, TheWallsAreFixedBoxesThatClampExactlyTheCageVoxels) {
  for (const auto& [geometry, robot_size] :
       {std::pair{CageGeometry{}, GridSize{11, 11, 11}}, std::pair{CageGeometry{9, 6, 4, 1, 2}, GridSize{5, 5, 7}}}) {
    const MaterialIndex wall = 3;
    const VoxelLayout robot(robot_size, kL, MaterialIndex{1});
    const VoxelLayout scene = robot_in_cage(robot, geometry, wall);
    VxaEnvironment env;
    env.self_collision = true;
    env.fixed_boxes = cage_fixed_boxes(geometry, scene.size());
    ASSERT_EQ(env.fixed_boxes.size(), 4u);
    std::vector<Material> materials = MaterialLibrary::builtin("soft-robot").materials();
    const MaterialLibrary library("scene", "robot and cage", materials);
    const VxaDocument back = read_vxa_text(write_vxa_text(scene, library, env), "cage.vxa");
    EXPECT_EQ(back.environment.fixed_boxes, env.fixed_boxes);
    EXPECT_TRUE(back.environment.self_collision);
    const std::vector<bool> fixed = voxels_in_fixed_boxes(back.layout, back.environment);
    long walls = 0;
    for (std::size_t v = 0; v < fixed.size(); ++v) {
      const MaterialIndex m = back.layout.materials()[v];
      if (m == kEmptyVoxel) continue;
      EXPECT_EQ(fixed[v], m == wall) << "voxel " << v;
      walls += m == wall ? 1 : 0;
    }
    EXPECT_GT(walls, 0);
  }
}

MaterialLibrary block_library(double kinetic_friction) {
  const MaterialLibrary robot = MaterialLibrary::builtin("soft-robot");
  std::vector<Material> materials = robot.materials();
  for (Material& m : materials) m.kinetic_friction = kinetic_friction;
  return MaterialLibrary("friction-test", "soft-robot with another mu_k", materials);
}

TEST(CageWalls, EveryVoxelOfAFastRobotStaysInsideAClosedCage) {
  // A 3 x 3 x 3 passive block thrown at 2 m/s against a wall of a cage without holes (aperture of
  // one voxel, above the block): no voxel gets past the wall's inner face.
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");
  softbody::PhysicsOptions physics;
  softbody::SoftBody body(VoxelLayout(GridSize{3, 3, 3}, kL, MaterialIndex{2}), library, physics);
  CageGeometry g;
  g.footprint = 9;
  g.height = 6;
  g.aperture_diameter = 1;
  g.aperture_side = 4;
  body.add_obstacle({cage_layout(g, kL), {1.5 * kL - 4.5 * kL, 1.5 * kL - 4.5 * kL, 0.0}, 5e8});
  for (std::size_t i = 0; i < body.voxel_count(); ++i) body.set_velocity(i, {2.0, 0.0, 0.0});
  body.run_until(0.5, false);
  ASSERT_NE(body.status(), softbody::SimulationStatus::kDiverged) << body.divergence_reason();
  const double inner_face = 1.5 * kL + 3.5 * kL;  // the wall at cage x = 8 begins at 8 L - 4.5 L + 1.5 L
  for (std::size_t i = 0; i < body.voxel_count(); ++i) EXPECT_LT(body.position(i)[0], inner_face) << "voxel " << i;
}

TEST(CageWalls, FrictionBringsAVoxelSlidingAlongAWallToRest) {
  // A voxel pushed into a wall (20 N, gravity and floor off) and launched along it at 0.5 m/s.
  // Walls are lattices of spheres, as in VoxCad, so even without friction the voxel loses speed
  // in the wall's hollows, but it keeps rattling; with mu_k 0.5 it comes to rest. Measured: the
  // largest speed between 0.05 and 0.1 s.
  const auto rattle = [](double mu) {
    const MaterialLibrary library = block_library(mu);
    softbody::PhysicsOptions physics;
    physics.gravity_m_per_s2 = 0.0;
    physics.floor = false;
    softbody::SoftBody body(VoxelLayout(GridSize{1, 1, 1}, kL, MaterialIndex{2}), library, physics);
    VoxelLayout wall(GridSize{1, 40, 3}, kL, MaterialIndex{1});
    body.add_obstacle({wall, {kL, -20 * kL, -kL}, 5e8});  // a wall just beyond x = L
    body.set_external_force(0, {20.0, 0.0, 0.0});
    body.set_velocity(0, {0.0, 0.5, 0.0});
    body.run_until(0.05, false);
    double fastest = 0.0;
    while (body.time_s() < 0.1 && body.status() != softbody::SimulationStatus::kDiverged) {
      body.step(false);
      const softbody::Vec3 v = body.velocity(0);
      fastest = std::max(fastest, std::hypot(v[0], v[1], v[2]));
    }
    EXPECT_LT(body.position(0)[0], kL) << "the voxel passed into the wall";
    return fastest;
  };
  const double frictionless = rattle(0.0), rubbing = rattle(0.5);
  EXPECT_GT(frictionless, 0.1);
  EXPECT_LT(rubbing, 0.1 * frictionless);
}

TEST(CageScores, ASimulationOfTooManyStepsIsRefusedBeforeItStarts) {
  CageOptions options;
  options.physics.fixed_time_step_s = 1e-9;  // 2.1 s of settling and cycles: 2e9 steps
  const std::string message = test::input_error_of(
      [&] { simulate_cage(VoxelLayout(GridSize{5, 5, 3}, kL, MaterialIndex{1}), MaterialLibrary::builtin("soft-robot"), options); });
  EXPECT_NE(message.find("more than the 1e+08 allowed"), std::string::npos) << message;
}

TEST(CageScores, APassiveRobotStaysInsideAndReachesItsOwnCorner) {
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");
  CageOptions options;
  options.rules.min_muscle_fraction = 0.0;  // a passive block: nothing moves it
  options.actuation_cycles = 2;
  const VoxelLayout robot(GridSize{5, 5, 3}, kL, MaterialIndex{2});
  const CageResult r = simulate_cage(robot, library, options);
  ASSERT_EQ(r.status, softbody::SimulationStatus::kCompleted) << r.message;
  EXPECT_EQ(r.voxels_outside, 0);
  // The farthest voxel centre: (2, 2) voxels from the axis, 2.83 voxel lengths (bulged slightly).
  EXPECT_NEAR(r.reach_voxels, 2.0 * std::sqrt(2.0), 0.1);
  EXPECT_TRUE(r.spans_full_face);
  EXPECT_EQ(r.voxels, 75u);
  // A grid too wide for the cage is refused, naming the cage.
  const std::string message = test::input_error_of([&] {
    simulate_cage(VoxelLayout(GridSize{12, 5, 3}, kL, MaterialIndex{2}), library, options);
  });
  EXPECT_NE(message.find("footprint 15"), std::string::npos) << message;
}

// The replay of a cage run: frames at the asked interval from t = 0 to the end, the first the
// robot as built, the last its final positions; recording takes the same steps, so the result
// is bit for bit the one without it.
TEST(CageScores, RecordingFramesLeavesTheResultUnchanged) {
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");
  CageOptions options;
  options.actuation_cycles = 2;
  VoxelLayout robot(GridSize{4, 4, 3}, kL, MaterialIndex{3});
  for (int x = 0; x < 2; ++x)
    for (int y = 0; y < 4; ++y) robot.set(x, y, 0, 1);  // a muscle layer, so it moves
  const CageResult plain = simulate_cage(robot, library, options);
  softbody::FrameRecording frames;
  frames.frame_interval_s = 1.0 / 30.0;
  const CageResult recorded = simulate_cage(robot, library, options, &frames);
  ASSERT_EQ(plain.status, softbody::SimulationStatus::kCompleted) << plain.message;
  EXPECT_EQ(recorded.steps, plain.steps);
  EXPECT_EQ(recorded.final_positions_m, plain.final_positions_m);
  EXPECT_EQ(recorded.reach_voxels, plain.reach_voxels);
  const double end = options.settle_time_s + options.actuation_cycles / options.physics.actuation_frequency_hz;
  // One frame every 1/30 s from 0 (0.6 s: 18 of them before the end, the last step landing just
  // short of 0.6 s), and the final state.
  ASSERT_EQ(frames.frames.size(), 19u);
  EXPECT_EQ(frames.frame_times_s.front(), 0.0);
  EXPECT_NEAR(frames.frame_times_s.back(), end, plain.time_step_s);
  EXPECT_EQ(frames.voxel_grid_coordinates.size(), recorded.voxels);
  EXPECT_EQ(frames.frames.back(), recorded.final_positions_m);
  EXPECT_NE(frames.frames.front(), frames.frames.back()) << "the robot moved";
  // The walls stand centred on the grid's axis: a 15-voxel footprint around a 4-voxel grid.
  const softbody::Vec3 origin = cage_origin_m(options.geometry, robot.size(), kL);
  EXPECT_NEAR(origin[0], (2.0 - 7.5) * kL, 1e-15);
  EXPECT_NEAR(origin[1], (2.0 - 7.5) * kL, 1e-15);
  EXPECT_EQ(origin[2], 0.0);
}

TEST(CageScores, ReachIsTheFarthestHorizontalDistanceAndOutsideCountsPastTheFootprint) {
  // A 11 x 11 grid in the seed's cage: its axis at (5.5, 5.5) voxels, the footprint's faces 7.5
  // voxels from it.
  const CageGeometry g;
  const GridSize grid{11, 11, 11};
  const auto at = [](double x, double y, double z) { return softbody::Vec3{x * kL, y * kL, z * kL}; };
  const CageScore s = score_positions({at(5.5, 5.5, 3), at(12.9, 5.5, 0.5), at(13.1, 5.5, 0.5), at(5.5, -2.5, 0.5),
                                       at(-1.0, 12.0, 7)},
                                      g, grid, kL);
  // Outside: x = 13.1 (7.6 from the axis) and y = -2.5 (8.0); inside: x = 12.9 (7.4) and the
  // corner point (6.5, 6.5), which is the farthest (9.19).
  EXPECT_EQ(s.voxels_outside, 2);
  EXPECT_NEAR(s.reach_voxels, std::hypot(-6.5, 6.5), 1e-9);
  EXPECT_EQ(score_positions({}, g, grid, kL).voxels_outside, 0);
}

TEST(CageRules, AFullFaceIsASliceSpanningTheGridBothWays) {
  VoxelLayout cross(GridSize{5, 5, 5}, kL);
  for (int i = 0; i < 5; ++i) {
    cross.set(i, 2, 2, 1);  // a plus sign in the slice z = 2: spans x and y
    cross.set(2, i, 2, 1);
  }
  EXPECT_TRUE(spans_full_face(cross));
  VoxelLayout bar(GridSize{5, 5, 5}, kL);
  for (int i = 0; i < 5; ++i) bar.set(i, 2, 2, 1);  // spans x only, in every slice
  EXPECT_FALSE(spans_full_face(bar));
  VoxelLayout wall(GridSize{5, 5, 5}, kL);
  for (int i = 0; i < 5; ++i)
    for (int k = 0; k < 5; ++k) wall.set(3, i, k, 1);  // the slice x = 3 spans y and z
  EXPECT_TRUE(spans_full_face(wall));
}

TEST(CageScenes, TheRobotStandsCentredInItsCage) {
  const CageGeometry g;
  const VoxelLayout robot(GridSize{11, 11, 11}, kL, MaterialIndex{2});
  const VoxelLayout scene = robot_in_cage(robot, g, 5);
  const VoxelLayout cage = cage_layout(g, kL);
  EXPECT_EQ(scene.size(), (GridSize{15, 15, 11}));
  long robot_voxels = 0, cage_voxels = 0;
  for (MaterialIndex m : scene.materials()) {
    robot_voxels += m == 2 ? 1 : 0;
    cage_voxels += m == 5 ? 1 : 0;
  }
  EXPECT_EQ(robot_voxels, 1331);
  EXPECT_EQ(static_cast<std::size_t>(cage_voxels), cage.occupied_count());
  EXPECT_EQ(scene.at(2, 2, 0), 2);   // the robot's corner: one voxel of gap inside the wall
  EXPECT_EQ(scene.at(1, 2, 0), kEmptyVoxel);
  EXPECT_EQ(scene.at(12, 12, 10), 2);
}

TEST(CageTasks, ObjectivesAreTheBehaviourAndTheSize) {
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");
  CageOptions options;
  options.behaviour = Behaviour::kReach;
  const CageTask reach(library, options, {11, 11, 11});
  EXPECT_EQ(reach.name(), "cage-reach");
  ASSERT_EQ(reach.description().objectives.size(), 2u);
  EXPECT_EQ(reach.description().objectives[0].name, "reach_voxels");
  EXPECT_EQ(reach.description().objectives[1].name, "size_voxels");
  options.behaviour = Behaviour::kMove;
  const CageTask move(library, options, {4, 4, 4});
  EXPECT_EQ(move.description().objectives[0].name, "voxels_outside");
  // The fitness is the behaviour; an invalid robot (no muscle) scores 0 with the reason.
  const core::Evaluation e = move.make_evaluator()->evaluate(VoxelLayout(GridSize{4, 4, 4}, kL, MaterialIndex{2}));
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.fitness, 0.0);
  EXPECT_NE(e.status.find("invalid robot"), std::string::npos) << e.status;
  EXPECT_THROW(CageTask(library, options, {12, 12, 11}), InputError);
}

}  // namespace
}  // namespace evovox::cage
