#include "evovox/core/objective_comparison.h"

#include <cassert>
#include <cmath>

namespace evovox::core {

double compared_value(const Quantity& q, double value) { return q.goal == Goal::kTowardZero ? std::abs(value) : value; }

std::vector<ObjectiveComparison> compare_objectives(const std::vector<Quantity>& objectives,
                                                    const std::vector<std::vector<double>>& a,
                                                    const std::vector<std::vector<double>>& b) {
  std::vector<ObjectiveComparison> rows;
  for (std::size_t k = 0; k < objectives.size(); ++k) {
    std::vector<double> va, vb;
    for (const auto& run : a) {
      assert(run.size() == objectives.size() && "a run without a value per objective");
      va.push_back(compared_value(objectives[k], run[k]));
    }
    for (const auto& run : b) {
      assert(run.size() == objectives.size() && "a run without a value per objective");
      vb.push_back(compared_value(objectives[k], run[k]));
    }
    ObjectiveComparison row;
    row.objective = k;
    row.median_a = median(va);
    row.median_b = median(vb);
    // Seeds as `evovox stats` has always used them, so its tables stay as they were.
    row.ci_a = bootstrap_median_ci(va, 0.95, 10000, 1 + k);
    row.ci_b = bootstrap_median_ci(vb, 0.95, 10000, 101 + k);
    row.test = objectives[k].goal == Goal::kMaximize ? mann_whitney_u(vb, va) : mann_whitney_u(va, vb);
    rows.push_back(row);
  }
  return rows;
}

}  // namespace evovox::core
