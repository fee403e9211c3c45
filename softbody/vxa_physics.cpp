#include "evovox/softbody/vxa_physics.h"

#include <string>

#include "evovox/materials/input_error.h"

namespace evovox::softbody {

PhysicsOptions physics_from_vxa(const VxaEnvironment& environment, PhysicsOptions base) {
  base.gravity_m_per_s2 = environment.gravity_enabled ? environment.gravity_m_per_s2 : 0.0;
  base.floor = environment.floor_enabled;
  // VoxCad: TempEnabled off means no thermal expansion; VaryTempEnabled off holds T_base + A.
  base.temperature_amplitude_k =
      environment.temperature_enabled || environment.actuation_enabled ? environment.temperature_amplitude_k : 0.0;
  base.temperature_varies = environment.actuation_enabled;
  // evovox's own files settle first and start the clock with actuation; VoxCad's run it from 0.
  base.clock_from_zero = !environment.evovox_settle_time_s.has_value();
  // A file evovox wrote before kPhysicsRevision replays in the model it was made with.
  if (environment.evovox_physics_revision && *environment.evovox_physics_revision != kPhysicsRevision) {
    throw InputError("VXA/Simulator/Evovox/PhysicsRevision = " + std::to_string(*environment.evovox_physics_revision) +
                     ": this evovox reads revision " + std::to_string(kPhysicsRevision) +
                     " (a file without one is read as evovox wrote it before 2026-12-24)");
  }
  if (environment.evovox_physics) {
    base.model = parse_physics_model(
        recorded_physics_name(*environment.evovox_physics, environment.evovox_physics_revision.has_value()),
        "VXA/Simulator/Evovox/Physics");
  }
  base.actuation_frequency_hz = environment.actuation_frequency_hz;
  if (environment.time_step_fraction) base.time_step_safety = environment.time_step_fraction;
  base.bond_damping_ratio = environment.bond_damping_ratio;
  base.collision_damping_ratio = environment.collision_damping_ratio;
  base.global_damping_ratio = environment.global_damping_ratio;
  return base;
}

VxaEnvironment vxa_from_physics(const PhysicsOptions& physics, double stop_time_s, std::optional<double> settle_time_s) {
  VxaEnvironment env;
  env.gravity_enabled = physics.gravity_m_per_s2 > 0.0;
  if (env.gravity_enabled) env.gravity_m_per_s2 = physics.gravity_m_per_s2;
  env.floor_enabled = physics.floor;
  env.temperature_enabled = true;
  env.actuation_enabled = physics.temperature_varies;
  env.evovox_physics = std::string(to_string(physics.model));
  env.evovox_physics_revision = kPhysicsRevision;
  env.temperature_amplitude_k = physics.temperature_amplitude_k;
  env.actuation_frequency_hz = physics.actuation_frequency_hz;
  env.time_step_fraction = physics.time_step_fraction();
  env.bond_damping_ratio = physics.bond_damping_ratio;
  env.collision_damping_ratio = physics.collision_damping_ratio;
  env.global_damping_ratio = physics.global_damping_ratio;
  env.stop_time_s = stop_time_s;
  if (!physics.clock_from_zero) env.evovox_settle_time_s = settle_time_s.value_or(0.0);
  return env;
}

}  // namespace evovox::softbody
