#include "evovox/cppn/inputs.h"

#include <cmath>
#include <numbers>

#include "evovox/materials/input_error.h"

namespace evovox::cppn {
namespace {

const std::pair<CppnInput, const char*> kNames[] = {
    {CppnInput::kX, "x"},       {CppnInput::kY, "y"},           {CppnInput::kZ, "z"},
    {CppnInput::kD, "d"},       {CppnInput::kRxy, "r_xy"},      {CppnInput::kThetaXy, "theta_xy"},
    {CppnInput::kRyz, "r_yz"},  {CppnInput::kThetaYz, "theta_yz"}, {CppnInput::kRxz, "r_xz"},
    {CppnInput::kThetaXz, "theta_xz"}, {CppnInput::kBias, "bias"}};

// Voxel centre i of n, scaled so the grid spans [-1, 1]; a single layer sits at 0.
double scaled(int i, int n) { return n <= 1 ? 0.0 : 2.0 * (i + 0.5) / n - 1.0; }

}  // namespace

std::string to_string(CppnInput input) {
  for (const auto& [value, name] : kNames) {
    if (value == input) return name;
  }
  return "?";
}

CppnInput parse_input(const std::string& name, const std::string& field) {
  for (const auto& [value, text] : kNames) {
    if (name == text) return value;
  }
  throw InputError(field + " = '" + name +
                   "' is not a CPPN input (x, y, z, d, r_xy, theta_xy, r_yz, theta_yz, r_xz, theta_xz, bias)");
}

std::vector<CppnInput> chapter7_inputs() {
  return {CppnInput::kX,   CppnInput::kY,       CppnInput::kZ,   CppnInput::kD,
          CppnInput::kRxy, CppnInput::kThetaXy, CppnInput::kRyz, CppnInput::kThetaYz,
          CppnInput::kRxz, CppnInput::kThetaXz, CppnInput::kBias};
}

std::vector<CppnInput> chapter2_inputs() {
  return {CppnInput::kX, CppnInput::kY, CppnInput::kZ, CppnInput::kD, CppnInput::kBias};
}

Eigen::ArrayXXd input_table(const GridSize& grid, const std::vector<CppnInput>& inputs) {
  Eigen::ArrayXXd table(static_cast<Eigen::Index>(grid.count()), static_cast<Eigen::Index>(inputs.size()));
  Eigen::Index row = 0;
  const double pi = std::numbers::pi;
  for (int k = 0; k < grid.nz; ++k)
    for (int j = 0; j < grid.ny; ++j)
      for (int i = 0; i < grid.nx; ++i, ++row) {
        const double x = scaled(i, grid.nx), y = scaled(j, grid.ny), z = scaled(k, grid.nz);
        for (std::size_t c = 0; c < inputs.size(); ++c) {
          double v = 0.0;
          switch (inputs[c]) {
            case CppnInput::kX: v = x; break;
            case CppnInput::kY: v = y; break;
            case CppnInput::kZ: v = z; break;
            case CppnInput::kD: v = 2.0 * std::sqrt(x * x + y * y + z * z) / std::sqrt(3.0) - 1.0; break;
            case CppnInput::kRxy: v = 2.0 * std::sqrt(x * x + y * y) / std::sqrt(2.0) - 1.0; break;
            case CppnInput::kThetaXy: v = std::atan2(y, x) / pi; break;
            case CppnInput::kRyz: v = 2.0 * std::sqrt(y * y + z * z) / std::sqrt(2.0) - 1.0; break;
            case CppnInput::kThetaYz: v = std::atan2(z, y) / pi; break;
            case CppnInput::kRxz: v = 2.0 * std::sqrt(x * x + z * z) / std::sqrt(2.0) - 1.0; break;
            case CppnInput::kThetaXz: v = std::atan2(z, x) / pi; break;
            case CppnInput::kBias: v = 1.0; break;
          }
          table(row, static_cast<Eigen::Index>(c)) = v;
        }
      }
  return table;
}

}  // namespace evovox::cppn
