#include "evovox/cage/cage_task.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "evovox/materials/input_error.h"

namespace evovox::cage {

bool CageGeometry::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (footprint < 5 || footprint > 200) return fail("cage footprint = " + std::to_string(footprint) + " is outside 5..200 voxels");
  if (height < 2 || height > 200) return fail("cage height = " + std::to_string(height) + " is outside 2..200 voxels");
  if (aperture_diameter < 1) return fail("aperture diameter must be >= 1 voxel");
  if (aperture_above < 0 || aperture_side < 0) return fail("aperture offsets must be >= 0");
  if (aperture_above + aperture_diameter > height) {
    return fail("an aperture of " + std::to_string(aperture_diameter) + " voxels " + std::to_string(aperture_above) +
                " below the top does not fit a cage " + std::to_string(height) + " tall");
  }
  if (aperture_side + aperture_diameter > footprint - 1) {
    return fail("an aperture of " + std::to_string(aperture_diameter) + " voxels " + std::to_string(aperture_side) +
                " from the wall's end does not fit a wall of " + std::to_string(footprint) + " (the corner stays solid)");
  }
  return true;
}

bool CageGeometry::fits(const GridSize& robot, std::string* error) const {
  if (robot.nx + 4 > footprint || robot.ny + 4 > footprint) {
    if (error) {
      *error = "a design grid of " + std::to_string(robot.nx) + " x " + std::to_string(robot.ny) +
               " does not fit a cage of footprint " + std::to_string(footprint) +
               " (walls and a voxel of gap on each side: at most " + std::to_string(footprint - 4) + ")";
    }
    return false;
  }
  return true;
}

VoxelLayout cage_layout(const CageGeometry& g, double voxel_size_m) {
  std::string error;
  if (!g.IsValid(&error)) throw InputError(error);
  const int F = g.footprint;
  VoxelLayout cage(GridSize{F, F, g.height}, voxel_size_m);
  // The hole in a wall's own coordinates: u along the wall, z up; cells whose centre is within
  // the circle.
  const double radius = 0.5 * g.aperture_diameter;
  const double uc = g.aperture_side + radius;
  const double zc = g.height - g.aperture_above - radius;
  const auto open = [&](int u, int z) {
    const double du = u + 0.5 - uc, dz = z + 0.5 - zc;
    return du * du + dz * dz <= radius * radius;
  };
  for (int z = 0; z < g.height; ++z)
    for (int u = 0; u < F; ++u) {
      const MaterialIndex wall = open(u, z) ? kEmptyVoxel : MaterialIndex{1};
      // The wall at y = 0 and y = F - 1 (u along x), and at x = 0 and x = F - 1 (u along y).
      if (cage.at(u, 0, z) == kEmptyVoxel) cage.set(u, 0, z, wall);
      if (cage.at(u, F - 1, z) == kEmptyVoxel) cage.set(u, F - 1, z, wall);
      if (cage.at(0, u, z) == kEmptyVoxel) cage.set(0, u, z, wall);
      if (cage.at(F - 1, u, z) == kEmptyVoxel) cage.set(F - 1, u, z, wall);
    }
  // Corners belong to two walls: solid unless both walls are open there (they never are: the
  // hole leaves the wall's ends).
  for (int z = 0; z < g.height; ++z) {
    for (const auto& [x, y] : {std::pair{0, 0}, std::pair{0, F - 1}, std::pair{F - 1, 0}, std::pair{F - 1, F - 1}}) {
      cage.set(x, y, z, 1);
    }
  }
  return cage;
}

VoxelLayout robot_in_cage(const VoxelLayout& robot, const CageGeometry& geometry, MaterialIndex cage_material) {
  std::string error;
  if (!geometry.fits(robot.size(), &error)) throw InputError("cage: " + error);
  const VoxelLayout cage = cage_layout(geometry, robot.voxel_size_m());
  const GridSize g = robot.size();
  const int F = geometry.footprint;
  VoxelLayout scene(GridSize{F, F, std::max(geometry.height, g.nz)}, robot.voxel_size_m());
  for (int z = 0; z < geometry.height; ++z)
    for (int y = 0; y < F; ++y)
      for (int x = 0; x < F; ++x) {
        if (cage.at(x, y, z) != kEmptyVoxel) scene.set(x, y, z, cage_material);
      }
  const int ox = (F - g.nx) / 2, oy = (F - g.ny) / 2;
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        if (robot.at(x, y, z) != kEmptyVoxel) scene.set(x + ox, y + oy, z, robot.at(x, y, z));
      }
  return scene;
}

bool CageOptions::IsValid(std::string* error) const {
  if (!physics.IsValid(error) || !rules.IsValid(error) || !geometry.IsValid(error)) return false;
  const auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(settle_time_s >= 0.0 && settle_time_s <= 600.0)) return fail("settle_time_s must lie in 0..600 s");
  if (actuation_cycles < 1 || actuation_cycles > 100000) return fail("actuation_cycles must lie in 1..100000");
  if (!(settle_time_s + actuation_cycles / physics.actuation_frequency_hz <= 600.0)) {
    return fail("settle time + cycles / frequency is more than the 600 s of simulated time allowed");
  }
  if (!(wall_youngs_modulus_pa > 0.0) || !std::isfinite(wall_youngs_modulus_pa)) {
    return fail("wall_youngs_modulus_pa must be > 0");
  }
  return true;
}

bool spans_full_face(const VoxelLayout& robot) {
  const GridSize g = robot.size();
  // For each axis, each slice: does the robot reach both ends of the slice's two directions?
  const auto spans = [&](int axis, int slice) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    const std::array<int, 3> n{g.nx, g.ny, g.nz};
    std::array<int, 2> lo{n[a], n[b]}, hi{-1, -1};
    for (int i = 0; i < n[a]; ++i)
      for (int j = 0; j < n[b]; ++j) {
        std::array<int, 3> c{};
        c[axis] = slice;
        c[a] = i;
        c[b] = j;
        if (robot.at(c[0], c[1], c[2]) == kEmptyVoxel) continue;
        lo = {std::min(lo[0], i), std::min(lo[1], j)};
        hi = {std::max(hi[0], i), std::max(hi[1], j)};
      }
    return lo[0] == 0 && hi[0] == n[a] - 1 && lo[1] == 0 && hi[1] == n[b] - 1;
  };
  const std::array<int, 3> n{g.nx, g.ny, g.nz};
  for (int axis = 0; axis < 3; ++axis)
    for (int s = 0; s < n[axis]; ++s)
      if (spans(axis, s)) return true;
  return false;
}

softbody::Vec3 cage_origin_m(const CageGeometry& geometry, GridSize grid, double voxel_size_m) {
  // The simulator puts the grid's voxel (x, y) at ((x + 1/2) L, (y + 1/2) L): the cage is centred
  // on the grid, so its centre axis is the grid's.
  const double L = voxel_size_m, F = geometry.footprint;
  return {0.5 * grid.nx * L - 0.5 * F * L, 0.5 * grid.ny * L - 0.5 * F * L, 0.0};
}

CageResult simulate_cage(const VoxelLayout& phenotype, const MaterialLibrary& library, const CageOptions& options,
                         softbody::FrameRecording* recording) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("cage options: " + error);
  if (!options.geometry.fits(phenotype.size(), &error)) throw InputError("cage: " + error);
  CageResult result;
  const softbody::RobotBody robot = softbody::build_robot(phenotype, library, options.rules);
  result.voxels = robot.voxels;
  result.actuated_voxels = robot.actuated_voxels;
  result.valid_robot = robot.valid;
  result.spans_full_face = robot.valid && spans_full_face(robot.body);
  if (!robot.valid) {
    result.status = softbody::SimulationStatus::kCompleted;
    result.message = "invalid robot: " + robot.reason;
    return result;
  }
  softbody::SoftBody body(robot.body, library, options.physics);
  result.time_step_s = body.time_step_s();
  const double L = phenotype.voxel_size_m();
  const GridSize g = phenotype.size();
  softbody::Obstacle walls{cage_layout(options.geometry, L), cage_origin_m(options.geometry, g, L),
                           options.wall_youngs_modulus_pa};
  body.add_obstacle(walls);
  const double end = options.settle_time_s + options.actuation_cycles / options.physics.actuation_frequency_hz;
  body.require_step_budget(end);
  // Step by step as SoftBody::run_until does, a frame recorded before each step when due.
  const auto advance = [&](double until, bool actuate) {
    while (body.status() != softbody::SimulationStatus::kDiverged && body.time_s() + 0.5 * body.time_step_s() < until) {
      if (recording) recording->record_frame_if_due(body);
      body.step(actuate);
    }
  };
  if (recording) recording->start_frames(body);
  advance(options.settle_time_s, options.physics.clock_from_zero);
  advance(end, true);
  body.check_divergence();
  if (recording && body.status() != softbody::SimulationStatus::kDiverged) recording->record_final_frame(body);
  result.simulated_time_s = body.time_s();
  result.steps = body.steps();
  if (body.status() == softbody::SimulationStatus::kDiverged) {
    result.status = softbody::SimulationStatus::kDiverged;
    result.message = body.divergence_message();
    return result;
  }
  result.status = softbody::SimulationStatus::kCompleted;
  result.message = "ok";
  for (std::size_t i = 0; i < body.voxel_count(); ++i) result.final_positions_m.push_back(body.position(i));
  const CageScore score = score_positions(result.final_positions_m, options.geometry, g, L);
  result.reach_voxels = score.reach_voxels;
  result.voxels_outside = score.voxels_outside;
  return result;
}

std::vector<VxaEnvironment::FixedBox> cage_fixed_boxes(const CageGeometry& geometry, const GridSize& scene) {
  const double f = geometry.footprint;
  const std::array<double, 3> n{double(scene.nx), double(scene.ny), double(scene.nz)};
  // In voxels: the wall's cells from `lo` to `hi` along each axis, shrunk by a quarter voxel.
  const auto box = [&](std::array<double, 3> lo, std::array<double, 3> hi) {
    VxaEnvironment::FixedBox b;
    for (std::size_t k = 0; k < 3; ++k) {
      b.min_fraction[k] = (lo[k] + 0.25) / n[k];
      b.max_fraction[k] = (hi[k] - 0.25) / n[k];
    }
    return b;
  };
  const double h = geometry.height;
  return {box({0, 0, 0}, {1, f, h}), box({f - 1, 0, 0}, {f, f, h}), box({0, 0, 0}, {f, 1, h}),
          box({0, f - 1, 0}, {f, f, h})};
}

CageScore score_positions(const std::vector<softbody::Vec3>& positions_m, const CageGeometry& geometry, GridSize grid,
                          double voxel_size_m) {
  const double L = voxel_size_m;
  const double centre_x = 0.5 * grid.nx * L, centre_y = 0.5 * grid.ny * L;
  const double half = 0.5 * geometry.footprint * L;
  CageScore score;
  for (const softbody::Vec3& p : positions_m) {
    const double dx = p[0] - centre_x, dy = p[1] - centre_y;
    score.reach_voxels = std::max(score.reach_voxels, std::hypot(dx, dy) / L);
    if (std::abs(dx) > half || std::abs(dy) > half) ++score.voxels_outside;
  }
  return score;
}

namespace {

class CageEvaluator : public core::TaskEvaluator {
 public:
  CageEvaluator(const MaterialLibrary& library, const CageOptions& options) : library_(library), options_(options) {}
  core::Evaluation evaluate(const VoxelLayout& phenotype) override {
    const CageResult r = simulate_cage(phenotype, library_, options_);
    core::Evaluation e;
    e.valid = r.valid_robot && r.status == softbody::SimulationStatus::kCompleted;
    const double behaviour = options_.behaviour == Behaviour::kReach ? r.reach_voxels : static_cast<double>(r.voxels_outside);
    e.fitness = e.valid ? behaviour : 0.0;
    e.status = r.message;
    e.objectives = {behaviour, static_cast<double>(r.voxels)};
    e.measurements = {r.spans_full_face ? 1.0 : 0.0, static_cast<double>(r.actuated_voxels), r.simulated_time_s};
    return e;
  }

 private:
  const MaterialLibrary& library_;
  const CageOptions& options_;
};

}  // namespace

CageTask::CageTask(MaterialLibrary library, CageOptions options, GridSize design_grid)
    : library_(std::move(library)), options_(std::move(options)) {
  std::string error;
  if (!options_.IsValid(&error)) throw InputError("cage options: " + error);
  if (!options_.geometry.fits(design_grid, &error)) throw InputError("cage: " + error);
  const bool reach = options_.behaviour == Behaviour::kReach;
  description_.name = reach ? "cage-reach" : "cage-move";
  description_.phenotype = "any layout with materials of '" + library_.name() +
                           "' inside the cage; its largest face-connected patch is the robot, which needs an actuated voxel";
  description_.objectives = {
      reach ? core::Quantity{"reach_voxels", "reach", "voxel lengths", core::Goal::kMaximize, "", 0}
            : core::Quantity{"voxels_outside", "voxels outside", "1", core::Goal::kMaximize, "", 0},
      {"size_voxels", "size", "1", core::Goal::kMaximize, "", 0}};
  description_.measurements = {{"spans_full_face", "spans a full face", "1", core::Goal::kReport, "", 0},
                               {"actuated_voxels", "actuated voxels", "1", core::Goal::kReport, "", 0},
                               {"simulated_time_s", "simulated time", "s", core::Goal::kReport, "", 0}};
}

nlohmann::json CageTask::report(const core::Evaluation& evaluation) const {
  return {{description_.objectives[0].name, evaluation.objectives.at(0)},
          {"size_voxels", static_cast<long>(evaluation.objectives.at(1))},
          {"spans_full_face", evaluation.measurements.at(0) != 0.0}};
}

double CageTask::relative_cost(const VoxelLayout& phenotype) const {
  return softbody::relative_simulation_cost(phenotype, library_);
}

std::unique_ptr<core::TaskEvaluator> CageTask::make_evaluator() const {
  return std::make_unique<CageEvaluator>(library_, options_);
}

}  // namespace evovox::cage
