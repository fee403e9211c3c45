#include "evovox/runs/clamp_spec.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "evovox/materials/input_error.h"

namespace evovox::runs {
namespace {

struct Box {
  std::array<double, 3> lo{};
  std::array<double, 3> hi{};
};

Box parse_box(const std::string& spec, const std::array<double, 3>& origin_m, const std::string& field) {
  const std::string usage = field + " = '" + spec + "': a box is box:X0,Y0,Z0,X1,Y1,Z1 (or box:X0,Y0,X1,Y1 in 2-D), in metres";
  std::vector<double> values;
  std::stringstream in(spec.substr(4));
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size() || !std::isfinite(values.back())) throw std::invalid_argument("trailing");
    } catch (const std::logic_error&) {
      throw InputError(usage + "; '" + item + "' is not a number");
    }
  }
  Box box;
  if (values.size() == 4) {
    // 2-D: the box spans every z.
    box.lo = {values[0], values[1], -std::numeric_limits<double>::infinity()};
    box.hi = {values[2], values[3], std::numeric_limits<double>::infinity()};
  } else if (values.size() == 6) {
    box.lo = {values[0], values[1], values[2]};
    box.hi = {values[3], values[4], values[5]};
  } else {
    throw InputError(usage + "; got " + std::to_string(values.size()) + " numbers");
  }
  for (std::size_t k = 0; k < 3; ++k) {
    if (box.lo[k] > box.hi[k]) throw InputError(usage + "; each lower corner coordinate must not exceed the upper one");
    box.lo[k] -= origin_m[k];
    box.hi[k] -= origin_m[k];
  }
  return box;
}

}  // namespace

fem::BoundaryConditions parse_clamps(const std::vector<std::string>& specs, const std::array<double, 3>& origin_m,
                                     const std::string& field) {
  fem::BoundaryConditions conditions = fem::BoundaryConditions::free_free();
  std::vector<Box> boxes;
  for (const std::string& spec : specs) {
    if (spec == "none") continue;
    if (spec.rfind("box:", 0) == 0) {
      boxes.push_back(parse_box(spec, origin_m, field));
    } else {
      conditions.clamped_faces.push_back(fem::parse_grid_face(spec, field));
    }
  }
  if (!boxes.empty()) {
    conditions.clamp_region_name.clear();
    for (const std::string& spec : specs) {
      if (spec.rfind("box:", 0) == 0) conditions.clamp_region_name += (conditions.clamp_region_name.empty() ? "" : ", ") + spec;
    }
    conditions.clamp_region_name = field + " " + conditions.clamp_region_name;
    conditions.clamp_region_origin_m = origin_m;
    conditions.clamp_node_if = [boxes](const std::array<double, 3>& p) {
      for (const Box& b : boxes) {
        // A relative tolerance keeps nodes exactly on a box face inside despite rounding.
        bool inside = true;
        for (std::size_t k = 0; k < 3; ++k) {
          const double tol = 1e-9 * std::max({1e-3, std::abs(b.lo[k]), std::abs(b.hi[k])});
          inside = inside && p[k] >= b.lo[k] - tol && p[k] <= b.hi[k] + tol;
        }
        if (inside) return true;
      }
      return false;
    };
  }
  return conditions;
}

bool clamps_anything(const fem::BoundaryConditions& conditions) {
  return !conditions.clamped_faces.empty() || static_cast<bool>(conditions.clamp_node_if);
}

}  // namespace evovox::runs
