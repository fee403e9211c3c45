#pragma once
// A named quantity a task reports: an objective (what the fitness is built from) or a
// measurement (what is observed alongside). Run files, reports and `evovox stats` find values by
// these names, never by position.

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/core/enum_names.h"

namespace evovox::core {

// Which values of a quantity are better.
enum class Goal {
  kMaximize,    // larger is better (distance walked)
  kMinimize,    // smaller is better (mass)
  kTowardZero,  // smaller magnitude is better (a signed relative error)
  kReport,      // no preference: a measurement reported alongside
};
template <>
struct EnumNames<Goal> {
  static constexpr std::array<std::pair<Goal, std::string_view>, 4> pairs{{{Goal::kMaximize, "maximize"},
                                                                           {Goal::kMinimize, "minimize"},
                                                                           {Goal::kTowardZero, "toward_zero"},
                                                                           {Goal::kReport, "report"}}};
};

struct Quantity {
  std::string name;   // key in run files, e.g. "error_mode_3", "displacement_voxels"
  std::string label;  // for tables, e.g. "error", "displacement"
  std::string unit;   // SI or the task's own unit: "1" (a dimensionless ratio), "Hz", "voxel lengths"
  Goal goal = Goal::kReport;
  // A member of a numbered series (the resonance task's modes) names it and its 1-based place;
  // reports group a series into one table. Empty for a quantity of its own.
  std::string series;
  int series_index = 0;

  bool operator==(const Quantity&) const = default;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(Quantity, name, label, unit, goal, series, series_index)

// {name: value} for quantities and values of equal length (a broken invariant otherwise).
nlohmann::json named_values(const std::vector<Quantity>& quantities, const std::vector<double>& values);

}  // namespace evovox::core
