#pragma once
// The one mapping between the simulator's settings and a VoxCad file's environment, used by
// every command that reads or writes .vxa files (so that a robot saved by `evovox robot` or
// exported by `evovox export` simulates the same when read back).

#include <optional>

#include "evovox/materials/vxa.h"
#include "evovox/softbody/soft_body.h"

namespace evovox::softbody {

// `base` with everything the environment says: gravity (0 when disabled), floor, temperature
// (amplitude 0 when TempEnabled and VaryTempEnabled are off; held at T_base + A when only
// VaryTempEnabled is off), actuation frequency, time-step fraction, the three damping ratios,
// and the clock: from t = 0 (VoxCad) unless the file is evovox's own (Evovox/SettleTime), whose
// physics model (Evovox/Physics) also applies. Throws InputError for an unknown model name or a
// PhysicsRevision other than kPhysicsRevision.
PhysicsOptions physics_from_vxa(const VxaEnvironment& environment, PhysicsOptions base = {});

// The environment that reproduces `physics`, temperature on, with a stop condition after
// `stop_time_s` (0: none), the model's name and, unless the clock runs from t = 0, the settling
// time before actuation (`settle_time_s`, 0 if not given).
VxaEnvironment vxa_from_physics(const PhysicsOptions& physics, double stop_time_s = 0.0,
                                std::optional<double> settle_time_s = std::nullopt);

}  // namespace evovox::softbody
