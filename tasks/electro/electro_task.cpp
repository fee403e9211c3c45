#include "evovox/electro/electro_task.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "evovox/materials/input_error.h"

namespace evovox::electro {

std::array<int, 3> pacemaker_cell(const std::string& placement, const GridSize& grid, const std::string& field) {
  std::array<int, 3> cell{};
  if (placement == "centre" || placement == "center") {
    cell = {grid.nx / 2, grid.ny / 2, grid.nz / 2};
  } else if (placement == "top-centre" || placement == "top-center") {
    cell = {grid.nx / 2, grid.ny / 2, grid.nz - 1};
  } else if (placement == "top-corner") {
    cell = {grid.nx - 1, grid.ny - 1, grid.nz - 1};
  } else {
    std::istringstream in(placement);
    char c1 = 0, c2 = 0;
    if (!(in >> cell[0] >> c1 >> cell[1] >> c2 >> cell[2]) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof()) {
      throw InputError(field + " = '" + placement + "' (allowed: centre, top-centre, top-corner, or a cell X,Y,Z)");
    }
  }
  if (cell[0] < 0 || cell[1] < 0 || cell[2] < 0 || cell[0] >= grid.nx || cell[1] >= grid.ny || cell[2] >= grid.nz) {
    throw InputError(field + " = '" + placement + "': cell (" + std::to_string(cell[0]) + ", " + std::to_string(cell[1]) +
                     ", " + std::to_string(cell[2]) + ") is outside the " + std::to_string(grid.nx) + "x" +
                     std::to_string(grid.ny) + "x" + std::to_string(grid.nz) + " grid (each coordinate in 0..n-1)");
  }
  return cell;
}

namespace {

// The palette's roles, and what it lacks (empty when nothing).
std::pair<CellPalette, std::string> palette_roles(const MaterialLibrary& library) {
  CellPalette p;
  for (std::size_t m = 1; m <= library.size(); ++m) {
    const Material& material = library.at(m);
    const auto index = static_cast<MaterialIndex>(m);
    MaterialIndex* role = nullptr;
    if (material.name == "pacemaker") {
      role = &p.pacemaker;
    } else if (softbody::is_actuated(material)) {
      role = material.conductive ? &p.conductive_muscle : &p.insulating_muscle;
    } else {
      role = material.conductive ? &p.conductive_tissue : &p.insulating_tissue;
    }
    if (*role == kEmptyVoxel) *role = index;  // the first of each role
  }
  std::string missing;
  const auto need = [&](MaterialIndex m, const char* what) {
    if (m == kEmptyVoxel) missing += std::string(missing.empty() ? "" : ", ") + what;
  };
  need(p.insulating_tissue, "insulating tissue (passive, not conductive)");
  need(p.conductive_tissue, "conductive tissue (passive, \"conductive\": true)");
  need(p.insulating_muscle, "insulating muscle (a thermal expansion, not conductive)");
  need(p.conductive_muscle, "conductive muscle (a thermal expansion, \"conductive\": true)");
  need(p.pacemaker, "a material named \"pacemaker\"");
  return {p, missing};
}

}  // namespace

CellPalette cell_palette(const MaterialLibrary& library) {
  const auto [palette, missing] = palette_roles(library);
  if (!missing.empty()) {
    throw InputError("material library '" + library.name() + "' lacks chapter 4's cells: " + missing +
                     " (the built-in 'electro' palette has them)");
  }
  return palette;
}

std::optional<CellPalette> find_cell_palette(const MaterialLibrary& library) {
  const auto [palette, missing] = palette_roles(library);
  if (!missing.empty()) return std::nullopt;
  return palette;
}

bool ElectroOptions::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (!physics.IsValid(error)) return false;
  if (!rules.IsValid(error)) return false;
  if (!membrane.IsValid(error)) return false;
  if (!(settle_time_s >= 0.0 && settle_time_s <= 60.0)) return fail("settle_time_s must lie in 0..60 s");
  if (!(evaluation_time_s > 0.0 && evaluation_time_s <= 60.0)) return fail("evaluation_time_s must lie in (0, 60] s");
  return true;
}

namespace {

// The physics the task runs: muscles driven by the membrane, each contraction resolved.
softbody::PhysicsOptions driven_physics(const ElectroOptions& options) {
  softbody::PhysicsOptions physics = options.physics;
  physics.driven_strain_amplitude = options.membrane.strain_amplitude;
  physics.actuation_frequency_hz = 1.0 / options.membrane.refractory_period_s();
  return physics;
}

bool has_pacemaker(const ElectroOptions& options) { return options.membrane.drive == softbody::Drive::kPacemaker; }

}  // namespace

softbody::RobotBody build_electro_robot(const VoxelLayout& phenotype, const MaterialLibrary& library,
                                        const ElectroOptions& options) {
  const CellPalette palette = cell_palette(library);
  if (!has_pacemaker(options)) return softbody::build_robot(phenotype, library, options.rules);
  const auto& [x, y, z] = options.pacemaker;
  if (!phenotype.contains(x, y, z)) {
    throw InputError("electro: the pacemaker's cell (" + std::to_string(x) + ", " + std::to_string(y) + ", " +
                     std::to_string(z) + ") is outside the robot's grid");
  }
  VoxelLayout with_pacemaker = phenotype;
  with_pacemaker.materials()[phenotype.linear_index(x, y, z)] = palette.pacemaker;
  softbody::RobotRules rules = options.rules;
  rules.keep_patch_of = options.pacemaker;
  return softbody::build_robot(with_pacemaker, library, rules);
}

ElectroResult simulate_electro(const VoxelLayout& phenotype, const MaterialLibrary& library,
                               const ElectroOptions& options, ElectroRecording* recording) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("electro options: " + error);
  ElectroResult result;
  const softbody::RobotBody robot = build_electro_robot(phenotype, library, options);
  const bool pacemaker = has_pacemaker(options);
  const auto is_pacemaker_cell = [&](int x, int y, int z) {
    return pacemaker && std::array<int, 3>{x, y, z} == options.pacemaker;
  };
  const GridSize g = robot.body.size();
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const MaterialIndex m = robot.body.at(x, y, z);
        if (m != kEmptyVoxel && library.at(m).conductive && !is_pacemaker_cell(x, y, z)) ++result.conductive_cells;
      }
  result.voxels = robot.voxels;
  result.actuated_voxels = robot.actuated_voxels;
  result.valid_robot = robot.valid;
  if (!robot.valid) {
    result.status = softbody::SimulationStatus::kCompleted;
    result.message = "invalid robot: " + robot.reason;
    return result;
  }
  softbody::SoftBody body(robot.body, library, driven_physics(options));
  result.time_step_s = body.time_step_s();
  body.require_step_budget(options.settle_time_s + options.evaluation_time_s);
  std::vector<softbody::TissueCell> cells(body.voxel_count());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& c = body.grid_coordinates()[i];
    const Material& material = library.at(robot.body.at(c[0], c[1], c[2]));
    cells[i] = {c, material.conductive, softbody::is_actuated(material), is_pacemaker_cell(c[0], c[1], c[2])};
  }
  softbody::ExcitableTissue tissue(std::move(cells), options.membrane);
  if (recording) {
    recording->frame_times_s.clear();
    recording->frames.clear();
    recording->phases.clear();
    recording->voxel_grid_coordinates = body.grid_coordinates();
  }
  body.run_until(options.settle_time_s, false);
  result.start_m = body.centre_of_mass();
  const double clock_zero = body.time_s();
  std::vector<std::uint8_t> touching;
  std::vector<double> strains;
  double next_frame = 0.0;
  const bool touch = options.membrane.drive == softbody::Drive::kTouch;
  while (body.status() != softbody::SimulationStatus::kDiverged &&
         body.time_s() - clock_zero + 0.5 * body.time_step_s() < options.evaluation_time_s) {
    const double t = body.time_s() - clock_zero;
    if (touch) {
      touching.resize(body.voxel_count());
      for (std::size_t i = 0; i < touching.size(); ++i) touching[i] = body.touches_floor(i) ? 1 : 0;
    }
    tissue.advance_to(t, touching);
    tissue.strains(t, strains);
    body.set_actuation_strains(strains);
    if (recording && recording->frame_interval_s > 0.0 && t + 1e-12 >= next_frame) {
      std::vector<softbody::Vec3> frame(body.voxel_count());
      std::vector<softbody::MembranePhase> phases(body.voxel_count());
      for (std::size_t i = 0; i < frame.size(); ++i) {
        frame[i] = body.position(i);
        phases[i] = tissue.phase(i, t);
      }
      recording->frame_times_s.push_back(t);
      recording->frames.push_back(std::move(frame));
      recording->phases.push_back(std::move(phases));
      next_frame += recording->frame_interval_s;
    }
    body.step(true);
  }
  body.check_divergence();
  result.simulated_time_s = body.time_s();
  result.steps = body.steps();
  result.end_m = body.centre_of_mass();
  result.firings = tissue.total_firings();
  result.beats = tissue.pacemaker_beats();
  if (body.status() == softbody::SimulationStatus::kDiverged) {
    result.status = softbody::SimulationStatus::kDiverged;
    result.message = body.divergence_message();
    return result;
  }
  result.status = softbody::SimulationStatus::kCompleted;
  result.message = "ok";
  result.displacement_voxels =
      std::hypot(result.end_m[0] - result.start_m[0], result.end_m[1] - result.start_m[1]) / phenotype.voxel_size_m();
  const double grid = static_cast<double>(phenotype.size().count());
  result.fitness = result.displacement_voxels * std::max(0.0, 1.0 - static_cast<double>(result.conductive_cells) / grid);
  return result;
}

namespace {

class ElectroEvaluator : public core::TaskEvaluator {
 public:
  ElectroEvaluator(const MaterialLibrary& library, const ElectroOptions& options) : library_(library), options_(options) {}
  core::Evaluation evaluate(const VoxelLayout& phenotype) override {
    const ElectroResult r = simulate_electro(phenotype, library_, options_);
    core::Evaluation e;
    e.valid = r.valid_robot && r.status == softbody::SimulationStatus::kCompleted;
    e.fitness = e.valid ? r.fitness : 0.0;
    e.status = r.message;
    e.objectives = {r.displacement_voxels, static_cast<double>(r.conductive_cells)};
    e.measurements = {static_cast<double>(r.firings), static_cast<double>(r.actuated_voxels), r.simulated_time_s};
    return e;
  }

 private:
  const MaterialLibrary& library_;
  const ElectroOptions& options_;
};

}  // namespace

ElectroTask::ElectroTask(MaterialLibrary library, ElectroOptions options, GridSize design_grid)
    : library_(std::move(library)), options_(std::move(options)) {
  std::string error;
  if (!options_.IsValid(&error)) throw InputError("electro options: " + error);
  cell_palette(library_);  // refuses a palette without the cells now, not at the first evaluation
  if (has_pacemaker(options_)) {
    const auto& [x, y, z] = options_.pacemaker;
    if (x < 0 || y < 0 || z < 0 || x >= design_grid.nx || y >= design_grid.ny || z >= design_grid.nz) {
      throw InputError("electro: the pacemaker's cell (" + std::to_string(x) + ", " + std::to_string(y) + ", " +
                       std::to_string(z) + ") is outside the " + std::to_string(design_grid.nx) + "x" +
                       std::to_string(design_grid.ny) + "x" + std::to_string(design_grid.nz) + " design grid");
    }
  }
  description_.name = "electro";
  description_.phenotype = "a layout of the cells of '" + library_.name() +
                           "' (conductive or insulating muscle or tissue); the pacemaker's cell is filled and the patch "
                           "holding it is the robot, which needs an actuated voxel";
  description_.objectives = {{"displacement_voxels", "displacement", "voxel lengths", core::Goal::kMaximize, "", 0},
                             {"conductive_cells", "conductive cells", "1", core::Goal::kMinimize, "", 0}};
  description_.measurements = {{"firings", "action potentials", "1", core::Goal::kReport, "", 0},
                               {"actuated_voxels", "actuated voxels", "1", core::Goal::kReport, "", 0},
                               {"simulated_time_s", "simulated time", "s", core::Goal::kReport, "", 0}};
}

nlohmann::json ElectroTask::report(const core::Evaluation& evaluation) const {
  return {{"displacement_voxels", evaluation.objectives.at(0)},
          {"conductive_cells", static_cast<long>(evaluation.objectives.at(1))},
          {"firings", static_cast<long>(evaluation.measurements.at(0))}};
}

double ElectroTask::relative_cost(const VoxelLayout& phenotype) const {
  return softbody::relative_simulation_cost(phenotype, library_);
}

std::unique_ptr<core::TaskEvaluator> ElectroTask::make_evaluator() const {
  return std::make_unique<ElectroEvaluator>(library_, options_);
}

}  // namespace evovox::electro
