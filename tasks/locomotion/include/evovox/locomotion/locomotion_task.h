#pragma once
// The locomotion task of chapter 2: a robot settles under gravity without actuation, then
// actuates for a number of cycles; its fitness is how far its centre of mass moved horizontally,
// in voxel lengths, optionally multiplied by a penalty (section 2.4.2).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "evovox/core/task.h"
#include "evovox/softbody/robot.h"
#include "evovox/softbody/frame_recording.h"
#include "evovox/softbody/soft_body.h"

namespace evovox::locomotion {

enum class Penalty {
  kNone,
  kVoxels,          // number of voxels out of the grid's
  kActuatedVoxels,  // number of actuated voxels out of the grid's
  kLinks,           // number of adjoining faces out of the grid's
};
}  // namespace evovox::locomotion

template <>
struct evovox::core::EnumNames<evovox::locomotion::Penalty> {
  using P = evovox::locomotion::Penalty;
  static constexpr std::array<std::pair<P, std::string_view>, 4> pairs{
      {{P::kNone, "none"}, {P::kVoxels, "voxels"}, {P::kActuatedVoxels, "actuated"}, {P::kLinks, "links"}}};
};

namespace evovox::locomotion {

// Throws InputError naming `field` and the allowed names.
inline Penalty parse_penalty(const std::string& text, const std::string& field) {
  return core::parse_enum<Penalty>(text, field);
}

// The longest simulation one evaluation may ask for (settling plus actuation), in seconds.
inline constexpr double kMaxSimulatedTimeS = 600.0;
// Largest ensemble perturbation (LocomotionOptions::initial_velocity_jitter_m_per_s): beyond
// this it is a push, not a perturbation.
inline constexpr double kMaxVelocityJitterMPerS = 1.0;
// (and at most softbody::kMaxSimulationSteps integration steps).

struct LocomotionOptions {
  softbody::PhysicsOptions physics;
  // Settling before actuation starts (s): the robot drops onto the floor and comes to rest, so
  // the measurement starts from its resting pose. With physics.clock_from_zero (VoxCad's
  // semantics) actuation runs from t = 0 and this only delays the start of the measurement.
  double settle_time_s = 0.5;
  // Actuation cycles measured (chapter 2: 10).
  int actuation_cycles = 10;
  softbody::RobotRules rules;
  Penalty penalty = Penalty::kNone;
  // Ensembles of one robot (locomotion/ensemble.h): when actuation starts, each component of every
  // voxel's velocity gets a nudge drawn uniformly from +-this speed (m/s) by perturbation_seed.
  // 0 (the default) simulates the robot as it is.
  double initial_velocity_jitter_m_per_s = 0.0;
  std::uint64_t perturbation_seed = 0;
  // Fitness that does not owe itself to the integration step (docs/soft-robots.md, "Selecting
  // for a converged step"): set, the task also simulates each valid robot at exactly half its
  // step, and a robot whose displacement changes by a relative `change` > this tolerance on
  // halving has its fitness multiplied by tolerance / change (a robot within it keeps its
  // fitness). The objective stays the displacement at the run's step. Unset (the default): one
  // simulation per robot, fitness as measured. In (0, 1]; a valid robot then costs three times
  // as much (the half step's run twice the first's).
  std::optional<double> step_tolerance;

  bool IsValid(std::string* error) const;
};

struct TrajectorySample {
  double time_s = 0.0;
  softbody::Vec3 centre_of_mass_m{};
  double kinetic_energy_j = 0.0;
  double potential_energy_j = 0.0;
};

struct LocomotionResult {
  softbody::SimulationStatus status = softbody::SimulationStatus::kRunning;
  std::string message;                 // "ok", why the robot is invalid, or how it diverged
  bool valid_robot = false;
  double displacement_voxels = 0.0;    // horizontal centre-of-mass displacement / voxel size
  double fitness = 0.0;                // displacement times the penalty factor
  softbody::Vec3 start_m{}, end_m{};             // centre of mass after settling and at the end
  double simulated_time_s = 0.0;
  long steps = 0;
  std::size_t voxels = 0;
  std::size_t actuated_voxels = 0;
  std::size_t links = 0;
  double time_step_s = 0.0;
};

// The trajectory, and with frame_interval_s > 0 every voxel's position (the frames).
struct Recording : softbody::FrameRecording {
  double sample_interval_s = 0.01;  // trajectory rows (centre of mass, energy)
  std::vector<TrajectorySample> trajectory;
};

// Builds the robot (largest patch, rules), simulates it and scores it. Never throws for
// numerical trouble: divergence is a status and scores 0. Throws InputError for invalid options.
LocomotionResult simulate_locomotion(const VoxelLayout& phenotype, const MaterialLibrary& library,
                                     const LocomotionOptions& options, Recording* recording = nullptr);

class LocomotionTask : public core::Task {
 public:
  // Throws InputError for invalid options.
  LocomotionTask(MaterialLibrary library, LocomotionOptions options);
  // Objective displacement_voxels (maximized); measurements voxels, actuated_voxels and
  // simulated_time_s, and with options.step_tolerance step_change_on_halving.
  const core::TaskDescription& description() const override { return description_; }
  std::unique_ptr<core::TaskEvaluator> make_evaluator() const override;
  nlohmann::json report(const core::Evaluation& evaluation) const override;
  // Voxels times steps: the step shrinks with sqrt(density / modulus) of the stiffest, lightest
  // material the phenotype uses (a stiff voxel makes a robot about ten times as costly).
  double relative_cost(const VoxelLayout& phenotype) const override;
  const MaterialLibrary& library() const { return library_; }
  const LocomotionOptions& options() const { return options_; }

 private:
  MaterialLibrary library_;
  LocomotionOptions options_;
  core::TaskDescription description_;
};

}  // namespace evovox::locomotion
