#include "evovox/core/statistics.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <random>

namespace evovox::core {

double median(std::vector<double> values) {
  assert(!values.empty());
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

ConfidenceInterval bootstrap_median_ci(const std::vector<double>& values, double confidence, int resamples,
                                       std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> medians;
  medians.reserve(static_cast<std::size_t>(resamples));
  std::vector<double> sample(values.size());
  for (int r = 0; r < resamples; ++r) {
    for (double& s : sample) s = values[static_cast<std::size_t>(rng() % values.size())];
    medians.push_back(median(sample));
  }
  std::sort(medians.begin(), medians.end());
  const double alpha = (1.0 - confidence) / 2.0;
  auto at = [&](double q) {
    const std::size_t k = std::min(medians.size() - 1, static_cast<std::size_t>(std::floor(q * (medians.size() - 1) + 0.5)));
    return medians[k];
  };
  return {at(alpha), at(1.0 - alpha)};
}

namespace {

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

}  // namespace

MannWhitneyResult mann_whitney_u(const std::vector<double>& first, const std::vector<double>& second) {
  const std::size_t n1 = first.size(), n2 = second.size();
  MannWhitneyResult result;
  if (n1 == 0 || n2 == 0) return result;
  // Ranks of the pooled sample, ties sharing their mean rank.
  std::vector<std::pair<double, int>> pooled;
  for (double v : first) pooled.push_back({v, 0});
  for (double v : second) pooled.push_back({v, 1});
  std::sort(pooled.begin(), pooled.end());
  const std::size_t n = pooled.size();
  std::vector<double> rank(n);
  double tie_term = 0.0;
  bool ties = false;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && pooled[j + 1].first == pooled[i].first) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) rank[k] = mean_rank;
    const double t = static_cast<double>(j - i + 1);
    if (t > 1) ties = true;
    tie_term += t * t * t - t;
    i = j + 1;
  }
  double rank_sum = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (pooled[k].second == 0) rank_sum += rank[k];
  }
  const double u = rank_sum - static_cast<double>(n1 * (n1 + 1)) / 2.0;
  result.u = u;
  const double mean_u = static_cast<double>(n1 * n2) / 2.0;
  if (!ties && n1 * n2 <= 10000) {
    // Number of arrangements with each U value: f(i, j, u) = f(i-1, j, u-j) + f(i, j-1, u).
    const std::size_t max_u = n1 * n2;
    std::vector<std::vector<double>> counts(n2 + 1, std::vector<double>(max_u + 1, 0.0));
    // counts[j][u] for the current i, rolled over i.
    for (std::size_t j = 0; j <= n2; ++j) counts[j][0] = 1.0;
    for (std::size_t i = 1; i <= n1; ++i) {
      std::vector<std::vector<double>> next(n2 + 1, std::vector<double>(max_u + 1, 0.0));
      next[0][0] = 1.0;
      for (std::size_t j = 1; j <= n2; ++j)
        for (std::size_t v = 0; v <= i * j; ++v) next[j][v] = (v >= j ? counts[j][v - j] : 0.0) + next[j - 1][v];
      counts = std::move(next);
    }
    const std::vector<double>& dist = counts[n2];
    double total = 0.0;
    for (double c : dist) total += c;
    const std::size_t u_floor = static_cast<std::size_t>(std::llround(u));
    double le = 0.0;
    for (std::size_t v = 0; v <= u_floor; ++v) le += dist[v];
    result.p_less = le / total;
    const double distance = std::abs(u - mean_u);
    double extreme = 0.0;
    for (std::size_t v = 0; v <= max_u; ++v) {
      if (std::abs(static_cast<double>(v) - mean_u) >= distance - 1e-9) extreme += dist[v];
    }
    result.p_two_sided = std::min(1.0, extreme / total);
    result.exact = true;
    return result;
  }
  const double variance = static_cast<double>(n1 * n2) / 12.0 *
                          (static_cast<double>(n + 1) - tie_term / (static_cast<double>(n) * static_cast<double>(n - 1)));
  const double sd = std::sqrt(std::max(variance, 1e-300));
  result.p_less = normal_cdf((u - mean_u + 0.5) / sd);
  result.p_two_sided = std::min(1.0, 2.0 * normal_cdf(-(std::abs(u - mean_u) - 0.5) / sd));
  return result;
}

}  // namespace evovox::core
