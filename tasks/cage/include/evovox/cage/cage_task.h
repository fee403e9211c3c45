#pragma once
// Chapter 3's task: a soft robot inside a rigid cage with a round aperture in each side, scored
// after a number of actuation cycles by how far it reaches out ("reach": the horizontal distance
// of its farthest voxel from the cage's centre axis) or how much of it got out ("move": its
// voxels outside the cage's footprint). The robot's size (voxels) is a second objective, for a
// multi-objective engine; fitness is the behaviour alone.
//
// The cage (section 3.3.1): walls one voxel thick around a square footprint (15 x 15 voxels in
// the seed), `height` voxels tall (11), open at the top, standing on the floor; in each wall a
// hole of about `aperture_diameter` voxels (10): the wall cells whose centres lie within the
// circle, placed `aperture_above` voxels below the top (1) and `aperture_side` voxels from the
// wall's lower end (2, so 3 on the other side). The robot's grid stands centred inside on the
// floor, one voxel of gap between an 11 x 11 grid and the walls. Cage voxels are the robot's
// size, rigid, immobile; every robot voxel collides with them (softbody::Obstacle: penalty,
// damping and kinetic friction).

#include <memory>
#include <string>

#include "evovox/core/enum_names.h"
#include "evovox/core/task.h"
#include "evovox/materials/vxa.h"
#include "evovox/softbody/frame_recording.h"
#include "evovox/softbody/robot.h"
#include "evovox/softbody/soft_body.h"

namespace evovox::cage {

enum class Behaviour { kReach, kMove };

}  // namespace evovox::cage

template <>
struct evovox::core::EnumNames<evovox::cage::Behaviour> {
  using B = evovox::cage::Behaviour;
  static constexpr std::array<std::pair<B, std::string_view>, 2> pairs{{{B::kReach, "reach"}, {B::kMove, "move"}}};
};

namespace evovox::cage {

struct CageGeometry {
  int footprint = 15;          // voxels along x and y, walls included
  int height = 11;             // voxels
  int aperture_diameter = 10;  // voxels
  int aperture_above = 1;      // wall voxels above the hole
  int aperture_side = 2;       // wall voxels on the hole's lower-coordinate side

  // Sizes 3..200; the hole inside each wall; a robot grid of nx x ny fits with a voxel of gap.
  bool IsValid(std::string* error) const;
  bool fits(const GridSize& robot, std::string* error) const;
};

// The cage as a layout of footprint x footprint x height voxels (material 1 = wall).
VoxelLayout cage_layout(const CageGeometry& geometry, double voxel_size_m);

// The robot's grid standing in the cage, as one layout for pictures and files: the cage's voxels
// hold `cage_material`, the robot's its own (a grid whose centring is a half voxel off is put
// half a voxel towards the origin). Taller robots make the layout taller.
VoxelLayout robot_in_cage(const VoxelLayout& robot, const CageGeometry& geometry, MaterialIndex cage_material);

// The cage's walls as VoxCad boundary conditions for a .vxa of `scene` (robot_in_cage's layout):
// one fixed box per wall, a quarter voxel inside its cells, so VoxCad clamps exactly the wall
// voxels (materials::voxels_in_fixed_boxes).
std::vector<VxaEnvironment::FixedBox> cage_fixed_boxes(const CageGeometry& geometry, const GridSize& scene);

struct CageOptions {
  softbody::PhysicsOptions physics;
  double settle_time_s = 0.1;
  int actuation_cycles = 20;  // section 3.3.1
  softbody::RobotRules rules;
  CageGeometry geometry;
  Behaviour behaviour = Behaviour::kMove;
  double wall_youngs_modulus_pa = 5e8;  // stiff against any robot material: rigid in effect

  bool IsValid(std::string* error) const;
};

struct CageResult {
  softbody::SimulationStatus status = softbody::SimulationStatus::kRunning;
  std::string message;
  bool valid_robot = false;
  double reach_voxels = 0.0;     // farthest voxel's horizontal distance from the centre axis / voxel
  long voxels_outside = 0;       // voxels whose centre is outside the cage's footprint
  std::size_t voxels = 0;
  std::size_t actuated_voxels = 0;
  bool spans_full_face = false;  // see spans_full_face()
  double simulated_time_s = 0.0;
  long steps = 0;
  double time_step_s = 0.0;
  std::vector<softbody::Vec3> final_positions_m;  // per robot voxel
};

// Section 3.3.5's size rule for champions: some axis-aligned slice of the robot spans the whole
// design grid in both of its directions (the robot has a full 11 x 11 "face" somewhere).
bool spans_full_face(const VoxelLayout& robot);

// The scores of voxel positions (world frame, as the simulator places a robot of `grid`): the
// farthest horizontal distance from the cage's centre axis in voxel lengths, and the voxels
// whose centres lie outside its footprint.
struct CageScore {
  double reach_voxels = 0.0;
  long voxels_outside = 0;
};
CageScore score_positions(const std::vector<softbody::Vec3>& positions_m, const CageGeometry& geometry, GridSize grid,
                          double voxel_size_m);

// Builds the robot (largest patch, rules), puts it in the cage, simulates and scores it; with a
// recording, every voxel's position at its frame interval as well (the result is the same).
// Numerical trouble is a status; invalid options throw InputError.
CageResult simulate_cage(const VoxelLayout& phenotype, const MaterialLibrary& library, const CageOptions& options,
                         softbody::FrameRecording* recording = nullptr);

// Where the cage stands in the simulator's frame for a robot grid of `grid` (the walls' voxel
// (0, 0, 0) has its lower corner there): centred on the grid's centre axis, on the floor.
softbody::Vec3 cage_origin_m(const CageGeometry& geometry, GridSize grid, double voxel_size_m);

class CageTask : public core::Task {
 public:
  // Throws InputError for invalid options or a design grid that does not fit the cage.
  CageTask(MaterialLibrary library, CageOptions options, GridSize design_grid);
  // Objectives: the behaviour (reach_voxels or voxels_outside, maximized) and size_voxels
  // (maximized); measurements spans_full_face (0/1), actuated_voxels, simulated_time_s.
  const core::TaskDescription& description() const override { return description_; }
  std::unique_ptr<core::TaskEvaluator> make_evaluator() const override;
  nlohmann::json report(const core::Evaluation& evaluation) const override;
  double relative_cost(const VoxelLayout& phenotype) const override;
  const CageOptions& options() const { return options_; }
  const MaterialLibrary& library() const { return library_; }

 private:
  MaterialLibrary library_;
  CageOptions options_;
  core::TaskDescription description_;
};

}  // namespace evovox::cage
