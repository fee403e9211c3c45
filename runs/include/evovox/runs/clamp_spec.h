#pragma once
// Clamp specifications on the command line: grid faces ("x-min") or boxes in metres
// ("box:X0,Y0,Z0,X1,Y1,Z1", or "box:X0,Y0,X1,Y1" for 2-D layouts), or "none".

#include <array>
#include <string>
#include <vector>

#include "evovox/fem/boundary_conditions.h"

namespace evovox::runs {

// Box corners are in the frame of the part: a voxelised mesh's own coordinates, given its grid
// origin `origin_m`; (0, 0, 0) for shapes and layout files, whose grid starts at the origin.
// Nodes inside or on a box are clamped. Throws InputError naming `field` for malformed entries.
fem::BoundaryConditions parse_clamps(const std::vector<std::string>& specs, const std::array<double, 3>& origin_m,
                                     const std::string& field);

// Whether the conditions clamp anything (a free structure has rigid-body modes to skip).
bool clamps_anything(const fem::BoundaryConditions& conditions);

}  // namespace evovox::runs
