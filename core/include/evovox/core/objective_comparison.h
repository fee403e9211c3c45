#pragma once
// Two treatments compared objective by objective, as Cheney 2017 (7.4) compares them: per
// objective the median of each treatment's runs with a bootstrapped 95 % confidence interval,
// and the Mann-Whitney U test, one-sided in the direction the objective's goal calls better.
// `evovox stats` prints these rows; the run viewer (`evovox serve`) shows the same rows.

#include <cstddef>
#include <vector>

#include "evovox/core/quantity.h"
#include "evovox/core/statistics.h"

namespace evovox::core {

struct ObjectiveComparison {
  std::size_t objective = 0;  // index into the objectives
  double median_a = 0.0;
  double median_b = 0.0;
  ConfidenceInterval ci_a;
  ConfidenceInterval ci_b;
  // U of a; p_one_sided: a better than b (larger for kMaximize, smaller otherwise, where an
  // objective toward zero compares magnitudes); p_two_sided; exact or the normal approximation.
  MannWhitneyResult test;
};

// `a` and `b` hold one row per run, each with a value per objective (the same objectives for
// every run: a broken invariant otherwise). Bootstraps take 10 000 resamples with a fixed seed
// per objective, so the same runs always give the same intervals.
std::vector<ObjectiveComparison> compare_objectives(const std::vector<Quantity>& objectives,
                                                    const std::vector<std::vector<double>>& a,
                                                    const std::vector<std::vector<double>>& b);

// The value compared for objective q: its magnitude for a goal toward zero, itself otherwise.
double compared_value(const Quantity& q, double value);

}  // namespace evovox::core
