// Sweep summaries: R type 7 quantiles, sample sd, NaNs left out; the benchmark's paired tests:
// Wilcoxon signed-rank exact and approximate, Holm, the bootstrap, and their error rates on
// synthetic paired samples. Every expected value by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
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

TEST(Wilcoxon, ExactSmallSampleByHand) {
  // |d| 0.5 .. 4.0 get ranks 1 .. 8; the negatives -0.5 and -1.0 hold ranks 1 and 2, so
  // W- = 3 and W+ = 36 - 3 = 33. Of the 2^8 = 256 sign assignments, those with W- <= 3 are the
  // subsets of {1..8} summing to at most 3: {}, {1}, {2}, {3}, {1,2}: 5. Two-sided p = 10/256.
  const SignedRankTest t = wilcoxon_signed_rank({1.5, -0.5, 2.0, 3.0, -1.0, 2.5, 4.0, 3.5});
  EXPECT_EQ(t.n, 8u);
  EXPECT_DOUBLE_EQ(t.w_plus, 33);
  EXPECT_TRUE(t.exact);
  EXPECT_DOUBLE_EQ(t.p, 10.0 / 256);
  // The mirror image: the same p.
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank({-1.5, 0.5, -2.0, -3.0, 1.0, -2.5, -4.0, -3.5}).p,
                   10.0 / 256);
}

TEST(Wilcoxon, ExactWithTiesAndZerosByHand) {
  // Zeros are dropped: n = 5. |d| = 1, 1, 1 share ranks 1-3 (mid-rank 2), then 2 -> 4, 3 -> 5.
  // W+ = 2 + 2 + 4 + 5 = 13, W- = 2. Sign assignments with W- <= 2: none negative, or exactly
  // one of the three rank-2 values: 4 of 32. Two-sided p = 8/32.
  const SignedRankTest t = wilcoxon_signed_rank({1, 0, 1, -1, 2, 0, 3});
  EXPECT_EQ(t.n, 5u);
  EXPECT_DOUBLE_EQ(t.w_plus, 13);
  EXPECT_DOUBLE_EQ(t.p, 0.25);
  // All zero: nothing to test.
  const SignedRankTest z = wilcoxon_signed_rank({0, 0, 0});
  EXPECT_EQ(z.n, 0u);
  EXPECT_EQ(z.p, 1);
  // Every difference positive, n = 6: only 1 of 64 assignments is as extreme each way: 2/64.
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank({1, 2, 3, 4, 5, 6}).p, 2.0 / 64);
}

TEST(Wilcoxon, FailuresRankBeyondEveryFiniteDifference) {
  // +inf (a failed run against a complete one) is the largest |d|: with -1, -2 and one +inf,
  // W+ = 3 (the top rank), the same as with any finite value above 2.
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank({-1, -2, kInf}).w_plus, 3);
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank({-1, -2, kInf}).p, wilcoxon_signed_rank({-1, -2, 5}).p);
  EXPECT_THROW(wilcoxon_signed_rank({1, kNan}), std::invalid_argument);
}

TEST(Wilcoxon, NormalApproximationWithTieCorrectionByHand) {
  // n = 40 > 30, all positive and distinct: W+ = 40 * 41 / 2 = 820, mean n(n+1)/4 = 410,
  // var = n(n+1)(2n+1)/24 = 40 * 41 * 81 / 24 = 5535; z = (820 - 410 - 1/2) / sqrt(5535).
  std::vector<double> d;
  for (int i = 1; i <= 40; ++i) d.push_back(i);
  SignedRankTest t = wilcoxon_signed_rank(d);
  EXPECT_FALSE(t.exact);
  EXPECT_DOUBLE_EQ(t.w_plus, 820);
  const double z = 409.5 / std::sqrt(5535.0);
  const double p = std::erfc(z / std::sqrt(2.0));  // 2 (1 - Phi(z)), not through Boost
  EXPECT_NEAR(t.p, p, 1e-9 * p);
  // Two tied groups of 20 (|d| = 1 and 2): sum(t^3 - t) = 2 (8000 - 20) = 15960, so
  // var = 5535 - 15960 / 48 = 5202.5; W+ is still 820 (mid-ranks 10.5 and 30.5, 20 each).
  std::vector<double> tied(20, 1.0);
  tied.insert(tied.end(), 20, 2.0);
  t = wilcoxon_signed_rank(tied);
  EXPECT_DOUBLE_EQ(t.w_plus, 820);
  const double p_tied = std::erfc(409.5 / std::sqrt(5202.5) / std::sqrt(2.0));
  EXPECT_NEAR(t.p, p_tied, 1e-9 * p_tied);
}

TEST(Holm, StepDownByHand) {
  // m = 4, sorted 0.005, 0.01, 0.03, 0.04 -> x4, x3, x2, x1 = 0.02, 0.03, 0.06, 0.04; made
  // monotone: 0.02, 0.03, 0.06, 0.06; back in the given order.
  const std::vector<double> a = holm({0.01, 0.04, 0.03, 0.005});
  ASSERT_EQ(a.size(), 4u);
  EXPECT_DOUBLE_EQ(a[0], 0.03);
  EXPECT_DOUBLE_EQ(a[1], 0.06);
  EXPECT_DOUBLE_EQ(a[2], 0.06);
  EXPECT_DOUBLE_EQ(a[3], 0.02);
  // m = 2: 0.6 x 2 = 1.2 capped at 1; then 0.9 x 1 = 0.9, raised to 1 to stay monotone.
  EXPECT_EQ(holm({0.6, 0.9}), (std::vector<double>{1.0, 1.0}));
}

TEST(Bootstrap, SeededAndAsWideAsTheStandardError) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(3, 1);
  std::vector<double> v(100);
  for (double& x : v) x = normal(rng);
  const Interval a = bootstrap_mean(v, 42), b = bootstrap_mean(v, 42);
  EXPECT_EQ(a.lo, b.lo);  // bit for bit
  EXPECT_EQ(a.hi, b.hi);
  double mean = 0, sq = 0;
  for (double x : v) mean += x / 100;
  for (double x : v) sq += (x - mean) * (x - mean);
  const double se = std::sqrt(sq / 99 / 100);
  EXPECT_LT(a.lo, mean);
  EXPECT_GT(a.hi, mean);
  // The percentile interval of a mean of 100 is close to mean +- 1.96 se; 2000 resamples put
  // each end within a few per cent of it.
  EXPECT_NEAR(a.hi - a.lo, 2 * 1.96 * se, 0.15 * 2 * 1.96 * se);
  const Interval c = bootstrap_mean({2, 2, 2}, 1);
  EXPECT_EQ(c.lo, 2);
  EXPECT_EQ(c.hi, 2);
  EXPECT_TRUE(std::isnan(bootstrap_mean({}, 1).lo));
}

// Paired samples from one distribution, many times: the tests reject at their stated level and
// not more. The exact test's largest size at or under 5 % for n = 10 is P(W+ <= 8) * 2 = 0.049.
TEST(PairedTests, FalsePositiveRateAtTheStatedLevel) {
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> normal(0, 1);
  const auto draw = [&](std::size_t n) {
    std::vector<double> d(n);
    for (double& x : d) x = normal(rng) - normal(rng);  // x - y, both from N(0, 1)
    return d;
  };
  constexpr int kTrials = 4000;
  for (std::size_t n : {10u, 40u}) {
    int rejected = 0;
    for (int i = 0; i < kTrials; ++i) rejected += wilcoxon_signed_rank(draw(n)).p < 0.05;
    // Binomial sd of the rate at 0.05 over 4000 trials: 0.0034; 4 sd either side.
    const double rate = double(rejected) / kTrials;
    EXPECT_LT(rate, 0.05 + 4 * 0.0034) << "n = " << n;
    EXPECT_GT(rate, 0.049 - 4 * 0.0034) << "n = " << n;
  }
  // A suite of 20 tasks, Holm across them: any false rejection in a family is one error; the
  // family-wise rate stays at or under 5 % (binomial sd over 1000 families: 0.007).
  int families_wrong = 0;
  for (int f = 0; f < 1000; ++f) {
    std::vector<double> p;
    for (int task = 0; task < 20; ++task) p.push_back(wilcoxon_signed_rank(draw(10)).p);
    bool any = false;
    for (double q : holm(p)) any = any || q < 0.05;
    families_wrong += any;
  }
  EXPECT_LT(families_wrong / 1000.0, 0.05 + 3 * 0.007);
}

TEST(PairedTests, DetectAShiftOfOneStandardDeviation) {
  // d ~ N(1, sqrt 2) (the difference of two N(0,1), x shifted by 1), n = 10: effect size
  // 1 / sqrt 2 = 0.71, so the t-test's noncentrality is 0.71 sqrt 10 = 2.24 against its critical
  // t(9) = 2.26: power about 0.5; Wilcoxon's is near it (asymptotic efficiency 0.955).
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal(0, 1);
  int rejected = 0;
  for (int i = 0; i < 1000; ++i) {
    std::vector<double> d(10);
    for (double& x : d) x = 1 + normal(rng) - normal(rng);
    rejected += wilcoxon_signed_rank(d).p < 0.05;
  }
  EXPECT_GT(rejected / 1000.0, 0.35);
  EXPECT_LT(rejected / 1000.0, 0.70);
}

}  // namespace
}  // namespace tracklab::session
