#include "evovox/softbody/vxa_physics.h"

namespace evovox::softbody {

PhysicsOptions physics_from_vxa(const VxaEnvironment& environment, PhysicsOptions base) {
  base.gravity_m_per_s2 = environment.gravity_enabled ? environment.gravity_m_per_s2 : 0.0;
  base.floor = environment.floor_enabled;
  base.temperature_amplitude_k = environment.actuation_enabled ? environment.temperature_amplitude_k : 0.0;
  base.actuation_frequency_hz = environment.actuation_frequency_hz;
  base.time_step_safety = environment.time_step_fraction;
  base.bond_damping_ratio = environment.bond_damping_ratio;
  base.collision_damping_ratio = environment.collision_damping_ratio;
  base.global_damping_ratio = environment.global_damping_ratio;
  return base;
}

VxaEnvironment vxa_from_physics(const PhysicsOptions& physics, double stop_time_s) {
  VxaEnvironment env;
  env.gravity_enabled = physics.gravity_m_per_s2 > 0.0;
  if (env.gravity_enabled) env.gravity_m_per_s2 = physics.gravity_m_per_s2;
  env.floor_enabled = physics.floor;
  env.actuation_enabled = true;
  env.temperature_amplitude_k = physics.temperature_amplitude_k;
  env.actuation_frequency_hz = physics.actuation_frequency_hz;
  env.time_step_fraction = physics.time_step_safety;
  env.bond_damping_ratio = physics.bond_damping_ratio;
  env.collision_damping_ratio = physics.collision_damping_ratio;
  env.global_damping_ratio = physics.global_damping_ratio;
  env.stop_time_s = stop_time_s;
  return env;
}

}  // namespace evovox::softbody
