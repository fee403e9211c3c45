// Medians, bootstrap intervals and the Mann-Whitney U test against hand-computed values.

#include <gtest/gtest.h>

#include "evovox/core/statistics.h"

namespace evovox::core {
namespace {

TEST(Statistics, Median) {
  EXPECT_DOUBLE_EQ(median({3, 1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(median({4, 1, 3, 2}), 2.5);
}

TEST(Statistics, MannWhitneyExactSmallSamples) {
  // Complete separation of 3 and 3: U = 0, P(U <= 0) = 1 / C(6, 3) = 0.05.
  const auto separated = mann_whitney_u({1, 2, 3}, {4, 5, 6});
  EXPECT_TRUE(separated.exact);
  EXPECT_DOUBLE_EQ(separated.u, 0.0);
  EXPECT_NEAR(separated.p_less, 0.05, 1e-12);
  EXPECT_NEAR(separated.p_two_sided, 0.10, 1e-12);
  // The other direction is as unlikely as can be.
  EXPECT_NEAR(mann_whitney_u({4, 5, 6}, {1, 2, 3}).p_less, 1.0, 1e-12);
  // n1 = n2 = 2, ranks {1, 4} vs {2, 3}: U = 2, the null's centre; P(U <= 2) = 4 / 6.
  const auto centred = mann_whitney_u({1, 4}, {2, 3});
  EXPECT_DOUBLE_EQ(centred.u, 2.0);
  EXPECT_NEAR(centred.p_less, 4.0 / 6.0, 1e-12);
  EXPECT_NEAR(centred.p_two_sided, 1.0, 1e-12);
}

TEST(Statistics, MannWhitneySixteenAgainstSixteen) {
  std::vector<double> low, high;
  for (int i = 0; i < 16; ++i) {
    low.push_back(0.01 * (i + 1));
    high.push_back(1.0 + 0.01 * i);
  }
  const auto r = mann_whitney_u(low, high);
  EXPECT_TRUE(r.exact);
  // 1 / C(32, 16) = 1 / 601080390.
  EXPECT_NEAR(r.p_less, 1.0 / 601080390.0, 1e-18);
  EXPECT_LT(r.p_less, 0.001);
}

TEST(Statistics, MannWhitneyWithTiesUsesTheNormalApproximation) {
  const auto r = mann_whitney_u({1, 1, 2, 2, 3}, {2, 3, 3, 4, 4});
  EXPECT_FALSE(r.exact);
  EXPECT_GT(r.p_less, 0.0);
  EXPECT_LT(r.p_less, 0.1);
  EXPECT_LE(r.p_two_sided, 1.0);
  const auto same = mann_whitney_u({1, 2, 3}, {1, 2, 3});
  EXPECT_NEAR(same.p_two_sided, 1.0, 1e-12);
}

TEST(Statistics, BootstrapIntervalHoldsTheMedianAndIsDeterministic) {
  std::vector<double> v;
  for (int i = 0; i < 31; ++i) v.push_back(i * i % 17);
  const auto ci = bootstrap_median_ci(v, 0.95, 2000, 3);
  const double m = median(v);
  EXPECT_LE(ci.low, m);
  EXPECT_GE(ci.high, m);
  EXPECT_LT(ci.low, ci.high);
  const auto again = bootstrap_median_ci(v, 0.95, 2000, 3);
  EXPECT_EQ(ci.low, again.low);
  EXPECT_EQ(ci.high, again.high);
}

}  // namespace
}  // namespace evovox::core
