#include "evovox/locomotion/locomotion_task.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>

#include "evovox/locomotion/step_check.h"
#include "evovox/materials/input_error.h"
#include "evovox/softbody/muscle_networks.h"

namespace evovox::locomotion {

bool LocomotionOptions::IsValid(std::string* error) const {
  if (!physics.IsValid(error)) return false;
  if (!rules.IsValid(error)) return false;
  if (!(settle_time_s >= 0.0 && settle_time_s <= kMaxSimulatedTimeS)) {
    if (error) *error = "settle_time_s must lie in 0.." + std::to_string(static_cast<int>(kMaxSimulatedTimeS)) + " s";
    return false;
  }
  if (actuation_cycles < 1 || actuation_cycles > 100000) {
    if (error) *error = "actuation_cycles must lie in 1..100000";
    return false;
  }
  if (!(initial_velocity_jitter_m_per_s >= 0.0 && initial_velocity_jitter_m_per_s <= kMaxVelocityJitterMPerS)) {
    if (error) *error = "initial_velocity_jitter_m_per_s must lie in 0..1 m/s";
    return false;
  }
  if (step_tolerance && !(*step_tolerance > 0.0 && *step_tolerance <= 1.0)) {
    if (error) *error = "step_tolerance must lie in (0, 1] (a relative change on halving the step; 0.02 is 2 %)";
    return false;
  }
  // Bounded work: the run's simulated time, known before any step (a frequency of 1e-300 Hz
  // would otherwise ask for an endless simulation).
  const double total = settle_time_s + actuation_cycles / physics.actuation_frequency_hz;
  if (!(total <= kMaxSimulatedTimeS)) {
    if (error) {
      char text[200];
      std::snprintf(text, sizeof text,
                    "settle time + cycles / frequency = %.6g s of simulated time, more than the %.0f s allowed (the seed "
                    "simulates about 3 s per robot)",
                    total, kMaxSimulatedTimeS);
      *error = text;
    }
    return false;
  }
  return true;
}

namespace {

void record(const softbody::SoftBody& body, Recording& rec, double& next_sample) {
  if (body.time_s() + 1e-12 >= next_sample) {
    rec.trajectory.push_back({body.time_s(), body.centre_of_mass(), body.kinetic_energy_j(), body.potential_energy_j()});
    next_sample += rec.sample_interval_s;
  }
  rec.record_frame_if_due(body);
}

// Uniform in +-jitter from the top 53 bits of each draw, so that an ensemble is the same on every
// standard library (std::uniform_real_distribution is not).
void perturb_velocities(softbody::SoftBody& body, const LocomotionOptions& options) {
  std::mt19937_64 rng(options.perturbation_seed);
  const double jitter = options.initial_velocity_jitter_m_per_s;
  const auto draw = [&]() { return jitter * (2.0 * static_cast<double>(rng() >> 11) * 0x1.0p-53 - 1.0); };
  for (std::size_t i = 0; i < body.voxel_count(); ++i) {
    const softbody::Vec3 v = body.velocity(i);
    const double dx = draw(), dy = draw(), dz = draw();
    body.set_velocity(i, {v[0] + dx, v[1] + dy, v[2] + dz});
  }
}

}  // namespace

LocomotionResult simulate_locomotion(const VoxelLayout& phenotype, const MaterialLibrary& library,
                                     const LocomotionOptions& options, Recording* recording) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("locomotion options: " + error);
  LocomotionResult result;
  const softbody::RobotBody robot = softbody::build_robot(phenotype, library, options.rules);
  result.voxels = robot.voxels;
  result.actuated_voxels = robot.actuated_voxels;
  result.links = robot.links;
  result.valid_robot = robot.valid;
  if (!robot.valid) {
    result.status = softbody::SimulationStatus::kCompleted;
    result.message = "invalid robot: " + robot.reason;
    return result;
  }
  // A robot that carries its own open-loop controller (chapters 5-6) actuates at its frequency,
  // each voxel at its phase; the cycles counted are its own.
  softbody::PhysicsOptions physics = options.physics;
  std::vector<double> voxel_phases;
  if (const auto& control = phenotype.control()) {
    physics.actuation_frequency_hz = control->frequency_hz;
    voxel_phases = control->phase_offsets_rad;
  }
  // A closed-loop controller (6.2.5) drives each muscle's strain itself; the cycles counted are
  // its clock's.
  const auto& closed = phenotype.closed_loop();
  if (closed) {
    physics.driven_strain_amplitude = closed->strain_amplitude;
    physics.actuation_frequency_hz = closed->clock_frequency_hz;
  }
  softbody::SoftBody body(robot.body, library, physics, voxel_phases);
  std::optional<softbody::MuscleNetworks> networks;
  if (closed) {
    std::vector<softbody::MuscleCell> cells(body.voxel_count());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const auto& c = body.grid_coordinates()[i];
      cells[i] = {c, softbody::is_actuated(library.at(robot.body.at(c[0], c[1], c[2])))};
    }
    networks.emplace(*closed, robot.body.size(), std::move(cells));
  }
  result.time_step_s = body.time_step_s();
  body.require_step_budget(options.settle_time_s + options.actuation_cycles / physics.actuation_frequency_hz);
  if (recording) {
    recording->trajectory.clear();
    recording->start_frames(body);
  }
  double next_sample = 0.0;
  // The networks' clock starts with actuation; each update k happens at clock time k x interval,
  // applied at the first step at or after it.
  const double clock_zero = options.physics.clock_from_zero ? 0.0 : options.settle_time_s;
  long updates = 0;
  std::vector<std::uint8_t> touching;
  std::vector<double> strains;
  const auto drive_muscles = [&]() {
    const long due = networks->updates_until(body.time_s() - clock_zero + 1e-12);
    if (updates >= due) return;
    touching.resize(body.voxel_count());
    for (std::size_t i = 0; i < touching.size(); ++i) touching[i] = body.touches_floor(i) ? 1 : 0;
    for (; updates < due; ++updates) networks->update(static_cast<double>(updates) * closed->update_interval_s, touching);
    networks->strains(strains);
    body.set_actuation_strains(strains);
  };
  const auto advance = [&](double until, bool actuate) {
    while (body.status() != softbody::SimulationStatus::kDiverged && body.time_s() + 0.5 * body.time_step_s() < until) {
      if (recording) record(body, *recording, next_sample);
      if (networks && actuate) drive_muscles();
      body.step(actuate);
    }
  };
  // With VoxCad's clock (from t = 0) the temperature follows its rule from the start and the
  // settling time only delays the measurement; otherwise the body settles unactuated.
  advance(options.settle_time_s, options.physics.clock_from_zero);
  result.start_m = body.centre_of_mass();
  if (options.initial_velocity_jitter_m_per_s > 0.0) perturb_velocities(body, options);
  const double end = options.settle_time_s + options.actuation_cycles / physics.actuation_frequency_hz;
  advance(end, true);
  body.check_divergence();
  if (recording && body.status() != softbody::SimulationStatus::kDiverged) {
    record(body, *recording, next_sample);
    recording->record_final_frame(body);
  }
  result.simulated_time_s = body.time_s();
  result.steps = body.steps();
  result.end_m = body.centre_of_mass();
  if (body.status() == softbody::SimulationStatus::kDiverged) {
    result.status = softbody::SimulationStatus::kDiverged;
    result.message = body.divergence_message();
    return result;
  }
  result.status = softbody::SimulationStatus::kCompleted;
  result.message = "ok";
  const double dx = result.end_m[0] - result.start_m[0];
  const double dy = result.end_m[1] - result.start_m[1];
  result.displacement_voxels = std::hypot(dx, dy) / phenotype.voxel_size_m();
  const double grid = static_cast<double>(phenotype.size().count());
  double factor = 1.0;
  switch (options.penalty) {
    case Penalty::kNone: break;
    case Penalty::kVoxels: factor = 1.0 - static_cast<double>(robot.voxels) / grid; break;
    case Penalty::kActuatedVoxels: factor = 1.0 - static_cast<double>(robot.actuated_voxels) / grid; break;
    case Penalty::kLinks: {
      // The most links a full grid has: (nx-1) ny nz + nx (ny-1) nz + nx ny (nz-1).
      const GridSize g = phenotype.size();
      const double most = static_cast<double>((g.nx - 1) * g.ny * g.nz + g.nx * (g.ny - 1) * g.nz + g.nx * g.ny * (g.nz - 1));
      factor = most > 0 ? 1.0 - static_cast<double>(robot.links) / most : 1.0;
      break;
    }
  }
  result.fitness = result.displacement_voxels * std::max(0.0, factor);
  return result;
}

namespace {

class LocomotionEvaluator : public core::TaskEvaluator {
 public:
  LocomotionEvaluator(const MaterialLibrary& library, const LocomotionOptions& options)
      : library_(library), options_(options) {}
  core::Evaluation evaluate(const VoxelLayout& phenotype) override {
    const LocomotionResult r = simulate_locomotion(phenotype, library_, options_);
    core::Evaluation e;
    e.valid = r.valid_robot && r.status == softbody::SimulationStatus::kCompleted;
    e.fitness = e.valid ? r.fitness : 0.0;
    e.status = r.message;
    e.objectives = {r.displacement_voxels};
    e.measurements = {static_cast<double>(r.voxels), static_cast<double>(r.actuated_voxels), r.simulated_time_s};
    if (options_.step_tolerance) {
      double change = 0.0;
      if (e.valid) {
        const StepCheck check = check_time_step(phenotype, library_, options_, r);
        if (check.completed) {
          change = check.relative_change;
          if (change > *options_.step_tolerance) e.fitness *= *options_.step_tolerance / change;
        } else {
          // Diverging at half the step: what the run's step gave is not a measurement.
          e.valid = false;
          e.fitness = 0.0;
          change = 1.0;
          e.status = "diverged at half the time step";
        }
      }
      e.measurements.push_back(change);
    }
    return e;
  }

 private:
  const MaterialLibrary& library_;
  const LocomotionOptions& options_;
};

}  // namespace

LocomotionTask::LocomotionTask(MaterialLibrary library, LocomotionOptions options)
    : library_(std::move(library)), options_(std::move(options)) {
  std::string error;
  if (!options_.IsValid(&error)) throw InputError("locomotion options: " + error);
  description_.name = "locomotion";
  description_.phenotype = "any layout with materials of '" + library_.name() +
                           "'; its largest face-connected patch is the robot, which needs an actuated voxel";
  description_.objectives = {{"displacement_voxels", "displacement", "voxel lengths", core::Goal::kMaximize, "", 0}};
  description_.measurements = {{"voxels", "voxels", "1", core::Goal::kReport, "", 0},
                               {"actuated_voxels", "actuated voxels", "1", core::Goal::kReport, "", 0},
                               {"simulated_time_s", "simulated time", "s", core::Goal::kReport, "", 0}};
  if (options_.step_tolerance) {
    description_.measurements.push_back(
        {"step_change_on_halving", "change of the displacement at half the step", "1", core::Goal::kReport, "", 0});
  }
}

nlohmann::json LocomotionTask::report(const core::Evaluation& evaluation) const {
  nlohmann::json r{{"displacement_voxels", evaluation.objectives.at(0)},
                   {"voxels", static_cast<long>(evaluation.measurements.at(0))},
                   {"actuated_voxels", static_cast<long>(evaluation.measurements.at(1))}};
  if (options_.step_tolerance) r["step_change_on_halving"] = evaluation.measurements.at(3);
  return r;
}

double LocomotionTask::relative_cost(const VoxelLayout& phenotype) const {
  return softbody::relative_simulation_cost(phenotype, library_);
}

std::unique_ptr<core::TaskEvaluator> LocomotionTask::make_evaluator() const {
  return std::make_unique<LocomotionEvaluator>(library_, options_);
}

}  // namespace evovox::locomotion
