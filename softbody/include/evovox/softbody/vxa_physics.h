#pragma once
// The one mapping between the simulator's settings and a VoxCad file's environment, used by
// every command that reads or writes .vxa files (so that a robot saved by `evovox robot` or
// exported by `evovox export` simulates the same when read back).

#include "evovox/materials/vxa.h"
#include "evovox/softbody/soft_body.h"

namespace evovox::softbody {

// `base` with everything the environment says: gravity (0 when disabled), floor, temperature
// amplitude (0 when actuation is disabled), actuation frequency, time-step fraction and the
// three damping ratios.
PhysicsOptions physics_from_vxa(const VxaEnvironment& environment, PhysicsOptions base = {});

// The environment that reproduces `physics`, actuation enabled, with a stop condition after
// `stop_time_s` (0: none).
VxaEnvironment vxa_from_physics(const PhysicsOptions& physics, double stop_time_s = 0.0);

}  // namespace evovox::softbody
