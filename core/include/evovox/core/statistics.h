#pragma once
// Statistics for comparing treatments (Cheney 2017, 7.4.1): medians with bootstrapped
// confidence intervals and the Mann-Whitney U test, which assumes no normality.

#include <cstdint>
#include <vector>

namespace evovox::core {

double median(std::vector<double> values);

struct ConfidenceInterval {
  double low = 0.0;
  double high = 0.0;
};
// Percentile bootstrap of the median: `resamples` resamples with replacement, deterministic
// for a given seed.
ConfidenceInterval bootstrap_median_ci(const std::vector<double>& values, double confidence = 0.95,
                                       int resamples = 10000, std::uint64_t seed = 1);

struct MannWhitneyResult {
  double u = 0.0;                // U statistic of the first sample
  double p_less = 1.0;           // one-sided: the first sample tends to be smaller
  double p_two_sided = 1.0;
  bool exact = false;            // exact null distribution (no ties, small samples) or normal approximation
};
// Exact p-values when there are no ties and n1 * n2 <= 10000; otherwise the normal
// approximation with tie and continuity corrections.
MannWhitneyResult mann_whitney_u(const std::vector<double>& first, const std::vector<double>& second);

}  // namespace evovox::core
