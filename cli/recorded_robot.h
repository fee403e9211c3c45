#pragma once
// What a run's robot file (best_robot.json) records of how its run simulated the robot, for the
// commands that write the robot elsewhere.

#include <optional>
#include <string>

#include "evovox/materials/vxa.h"

namespace evovox::cli {

// The VoxCad environment the run of `robot_file` simulated its robot in (its physics model,
// frequency, cycles and settling, from its `simulation` record), so that a .vxa of the robot
// simulates as the run measured it; none when the file records no run (a layout, a .vxa).
// Throws InputError naming the file and field for a damaged record, and for a run whose task
// VoxCad cannot model (electro).
std::optional<VxaEnvironment> recorded_vxa_environment(const std::string& robot_file);

}  // namespace evovox::cli
