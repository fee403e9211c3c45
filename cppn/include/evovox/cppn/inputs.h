#pragma once
// The coordinates a CPPN sees for each voxel, each scaled to [-1, 1] over the design grid.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "evovox/materials/voxel_layout.h"

namespace evovox::cppn {

enum class CppnInput {
  kX,       // x of the voxel centre, -1 at the grid's x-min face, +1 at x-max
  kY,       // likewise for y
  kZ,       // likewise for z (0 for a one-layer grid)
  kD,       // distance from the grid centre sqrt(x^2 + y^2 + z^2), mapped from [0, sqrt 3] to [-1, 1]
  kRxy,     // polar radius in the xy plane sqrt(x^2 + y^2), mapped from [0, sqrt 2] to [-1, 1]
  kThetaXy, // polar angle atan2(y, x) / pi
  kRyz,
  kThetaYz,
  kRxz,
  kThetaXz,
  kBias,    // constant 1
};

std::string to_string(CppnInput input);
CppnInput parse_input(const std::string& name, const std::string& field);

// Chapter 7: x, y, z, d, the three planes' r and theta, and a bias.
std::vector<CppnInput> chapter7_inputs();
// Chapter 2: x, y, z, d and a bias.
std::vector<CppnInput> chapter2_inputs();

// One row per voxel (VoxelLayout order), one column per input.
Eigen::ArrayXXd input_table(const GridSize& grid, const std::vector<CppnInput>& inputs);

}  // namespace evovox::cppn
