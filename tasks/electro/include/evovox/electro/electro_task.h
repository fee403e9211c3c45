#pragma once
// Chapter 4's task: electrophysiological robots walking on flat ground. The robot's cells are
// conductive or insulating muscle or tissue (softbody::ExcitableTissue); a pacemaker cell (or,
// as a treatment, touch sensors) starts waves of action potentials that travel through the
// conductive cells, and each firing muscle cell contracts and expands once. Fitness (4.2.3): the
// horizontal displacement of the centre of mass in voxel lengths after the evaluation time,
// times 1 - conductive cells / grid cells. Objectives: the displacement (the seed's plots) and
// the conductive cells (minimized), for a multi-objective engine.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "evovox/core/task.h"
#include "evovox/softbody/electrophysiology.h"
#include "evovox/softbody/robot.h"
#include "evovox/softbody/soft_body.h"

namespace evovox::electro {

// The pacemaker's cell in a grid from its name (4.3.1): "centre" (the seed's cell 555 of 10 x 10
// x 10: (n/2, n/2, n/2)), "top-centre" (955: (n/2, n/2, n-1)), "top-corner" (999: the far top
// corner), or "X,Y,Z". Throws InputError naming `field` for other text or a cell outside the grid.
std::array<int, 3> pacemaker_cell(const std::string& placement, const GridSize& grid, const std::string& field);

// The palette's materials by role, found by their properties (conductive, actuated) and the
// pacemaker by its name "pacemaker". Throws InputError naming what the palette lacks.
struct CellPalette {
  MaterialIndex insulating_tissue = kEmptyVoxel;
  MaterialIndex conductive_tissue = kEmptyVoxel;
  MaterialIndex insulating_muscle = kEmptyVoxel;
  MaterialIndex conductive_muscle = kEmptyVoxel;
  MaterialIndex pacemaker = kEmptyVoxel;
};
CellPalette cell_palette(const MaterialLibrary& library);
// The same, or nothing when the palette lacks a role (whether a library is chapter 4's).
std::optional<CellPalette> find_cell_palette(const MaterialLibrary& library);

struct ElectroOptions {
  // The soft-body model. The task drives the muscles itself: it sets driven_strain_amplitude to
  // the membrane's strain amplitude and the actuation frequency to one contraction per
  // refractory period (so the step resolves each contraction), whatever these fields hold.
  softbody::PhysicsOptions physics;
  softbody::MembraneOptions membrane;
  // Settling under gravity before the tissue's clock starts (s); the robots are 1 mm voxels.
  double settle_time_s = 0.05;
  // The evaluation (s): 4.2.3's 20 beats of the 40 beats-per-second pacemaker take 0.5 s.
  double evaluation_time_s = 0.5;
  softbody::RobotRules rules;
  // The pacemaker's grid cell (drive = pacemaker): always filled with the palette's pacemaker
  // material, and the robot is the patch holding it.
  std::array<int, 3> pacemaker{5, 5, 5};

  bool IsValid(std::string* error) const;
};

struct ElectroResult {
  softbody::SimulationStatus status = softbody::SimulationStatus::kRunning;
  std::string message;  // "ok", why the robot is invalid, or how it diverged
  bool valid_robot = false;
  double displacement_voxels = 0.0;  // horizontal centre-of-mass displacement / voxel size
  double fitness = 0.0;              // displacement x (1 - conductive cells / grid cells)
  std::size_t conductive_cells = 0;  // the body's, the pacemaker not counted
  std::size_t voxels = 0;
  std::size_t actuated_voxels = 0;
  long firings = 0;  // action potentials of all cells
  long beats = 0;    // the pacemaker's
  softbody::Vec3 start_m{}, end_m{};
  double simulated_time_s = 0.0;
  long steps = 0;
  double time_step_s = 0.0;
};

// Frames for pictures: every voxel's position and membrane phase at `frame_interval_s` of the
// tissue's clock.
struct ElectroRecording {
  double frame_interval_s = 0.0;
  std::vector<double> frame_times_s;  // on the tissue's clock (0 = end of settling)
  std::vector<std::vector<softbody::Vec3>> frames;
  std::vector<std::vector<softbody::MembranePhase>> phases;
  std::vector<std::array<int, 3>> voxel_grid_coordinates;
};

// The robot the phenotype makes: the pacemaker cell filled (drive = pacemaker) and the patch kept
// by the rules. For pictures and files.
softbody::RobotBody build_electro_robot(const VoxelLayout& phenotype, const MaterialLibrary& library,
                                        const ElectroOptions& options);

// Builds the robot, settles it, runs the tissue and the body together and scores it. Numerical
// trouble is a status; invalid options or a palette without the cell roles throw InputError.
ElectroResult simulate_electro(const VoxelLayout& phenotype, const MaterialLibrary& library,
                               const ElectroOptions& options, ElectroRecording* recording = nullptr);

class ElectroTask : public core::Task {
 public:
  // Throws InputError for invalid options, a pacemaker outside `design_grid`, or a palette
  // without the cell roles.
  ElectroTask(MaterialLibrary library, ElectroOptions options, GridSize design_grid);
  // Objectives displacement_voxels (maximized) and conductive_cells (minimized); measurements
  // firings, actuated_voxels, simulated_time_s.
  const core::TaskDescription& description() const override { return description_; }
  std::unique_ptr<core::TaskEvaluator> make_evaluator() const override;
  nlohmann::json report(const core::Evaluation& evaluation) const override;
  double relative_cost(const VoxelLayout& phenotype) const override;
  const ElectroOptions& options() const { return options_; }
  const MaterialLibrary& library() const { return library_; }

 private:
  MaterialLibrary library_;
  ElectroOptions options_;
  core::TaskDescription description_;
};

}  // namespace evovox::electro
