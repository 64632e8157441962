// Sweep summaries: R type 7 quantiles, sample sd, NaNs left out; every expected value by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "sim/batch/statistics.hpp"

namespace tracklab::session {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Quantile, InterpolatesBetweenClosestRanks) {
  // n = 5: h = 4p. p = 0.05 -> h = 0.2 -> 1 + 0.2 (2 - 1); p = 0.95 -> h = 3.8 -> 4 + 0.8 (10 - 4).
  const std::vector<double> x{1, 2, 3, 4, 10};
  EXPECT_DOUBLE_EQ(quantile(x, 0.05), 1.2);
  EXPECT_DOUBLE_EQ(quantile(x, 0.5), 3);
  EXPECT_DOUBLE_EQ(quantile(x, 0.95), 8.8);
  EXPECT_DOUBLE_EQ(quantile(x, 0), 1);
  EXPECT_DOUBLE_EQ(quantile(x, 1), 10);
  // n = 4: the median is halfway between the middle two (h = 1.5).
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
  EXPECT_THROW(quantile(x, 1.5), std::invalid_argument);
}

TEST(Quantile, InfiniteNeighbourDoesNotPoisonExactRanks) {
  // n = 3, h = 2p: p = 0.5 is rank 1 exactly, so 2, not 2 + 0 * (inf - 2) = NaN.
  EXPECT_DOUBLE_EQ(quantile({1, 2, kInf}, 0.5), 2);
  EXPECT_EQ(quantile({1, 2, kInf}, 0.75), kInf);
}

TEST(Summarize, HandComputedValues) {
  // {2, 4, 4, 4, 5, 5, 7, 9} given shuffled: mean 40/8 = 5; squared deviations
  // 9+1+1+1+0+0+4+16 = 32; sample sd = sqrt(32/7). h = 7p: p5 -> h = 0.35 -> 2 + 0.35*2 = 2.7;
  // median h = 3.5 -> 4.5; p95 -> h = 6.65 -> 7 + 0.65*2 = 8.3.
  const Summary s = summarize({5, 9, 2, 4, 7, 4, 5, 4}, 3);
  EXPECT_EQ(s.count, 8u);
  EXPECT_EQ(s.failures, 3u);
  EXPECT_DOUBLE_EQ(s.mean, 5);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(32.0 / 7.0));
  EXPECT_DOUBLE_EQ(s.median, 4.5);
  EXPECT_DOUBLE_EQ(s.p5, 2.7);
  EXPECT_DOUBLE_EQ(s.p95, 8.3);
  EXPECT_DOUBLE_EQ(s.worst, 9);
}

TEST(Summarize, IgnoresNanValues) {
  const Summary s = summarize({kNan, 1, kNan, 3}, 2);
  EXPECT_EQ(s.count, 2u);
  EXPECT_EQ(s.failures, 2u);  // NaNs are not failures either: the caller counts those
  EXPECT_DOUBLE_EQ(s.mean, 2);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(2.0));  // (1 + 1) / (2 - 1)
  EXPECT_DOUBLE_EQ(s.median, 2);
  EXPECT_DOUBLE_EQ(s.worst, 3);
}

TEST(Summarize, OneValueAndNone) {
  const Summary one = summarize({4}, 0);
  EXPECT_EQ(one.count, 1u);
  EXPECT_DOUBLE_EQ(one.mean, 4);
  EXPECT_TRUE(std::isnan(one.sd));  // n - 1 = 0
  EXPECT_DOUBLE_EQ(one.median, 4);
  EXPECT_DOUBLE_EQ(one.p5, 4);
  EXPECT_DOUBLE_EQ(one.p95, 4);
  EXPECT_DOUBLE_EQ(one.worst, 4);

  const Summary none = summarize({kNan}, 5);
  EXPECT_EQ(none.count, 0u);
  EXPECT_EQ(none.failures, 5u);
  for (double v : {none.mean, none.sd, none.median, none.p5, none.p95, none.worst})
    EXPECT_TRUE(std::isnan(v));
}

TEST(Summarize, OrderDoesNotChangeAnyBit) {
  // Sums run over sorted values, so a sweep's summary is the same however its runs finished.
  std::vector<double> a, b;
  for (int i = 0; i < 1000; ++i) a.push_back(1.0 / (i + 1) + 1e8 * (i % 7));
  b.assign(a.rbegin(), a.rend());
  const Summary x = summarize(a, 0), y = summarize(b, 0);
  EXPECT_EQ(x.mean, y.mean);
  EXPECT_EQ(x.sd, y.sd);
  EXPECT_EQ(x.p95, y.p95);
}

}  // namespace
}  // namespace tracklab::session
