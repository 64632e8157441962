// Per-controller summaries of a sweep's metrics (summary.csv and the printed table).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace tracklab::session {

// One metric over the runs of one controller. Without values every statistic is NaN; with one,
// sd is NaN (the sample sd needs two); an infinite value makes mean and worst inf, sd NaN.
struct Summary {
  std::size_t count = 0;     // values summarised (NaN values are left out)
  std::size_t failures = 0;  // runs that produced no value, as the caller counted them
  double mean = 0;
  double sd = 0;  // sample standard deviation, divisor n - 1
  double median = 0;
  double p5 = 0, p95 = 0;  // 5th and 95th percentiles
  double worst = 0;        // the largest value: every tracklab metric is an error, lower is better
};

// The p-quantile (0 <= p <= 1) of ascending `sorted`, by linear interpolation between closest
// ranks: h = (n - 1) p, x[floor h] + (h - floor h) (x[floor h + 1] - x[floor h]) ("R type 7",
// the default of R and NumPy). NaN when `sorted` is empty.
double quantile(const std::vector<double>& sorted, double p);

// Summarises `values`, ignoring NaNs. Sums run over the sorted values, so the result does not
// depend on the order the runs finished in.
Summary summarize(std::vector<double> values, std::size_t failures);

// A two-sided confidence interval.
struct Interval {
  double lo = 0, hi = 0;
};

// The percentile bootstrap interval of the mean of `values` at `level` (0.95: 2.5th to 97.5th
// percentile of `resamples` resampled means), seeded: the same values and seed give the same
// interval on every machine (mt19937_64 and indices drawn from its bits, no library
// distribution). Non-finite values make it infinite; an empty `values` gives NaN.
Interval bootstrap_mean(const std::vector<double>& values, std::uint64_t seed,
                        std::size_t resamples = 2000, double level = 0.95);

// The same for the mean of group means, resampling within each group (a stratified bootstrap:
// the tasks of a benchmark stay fixed, their runs are resampled).
Interval bootstrap_mean_of_means(const std::vector<std::vector<double>>& groups, std::uint64_t seed,
                                 std::size_t resamples = 2000, double level = 0.95);

// The Wilcoxon signed-rank test of paired differences `d` (x - y) against a median of zero.
// Zeros are dropped (Wilcoxon's convention), the rest ranked by |d| with tied values given their
// mean rank; +-inf (a failed run against a complete one) ranks beyond every finite difference.
// Exact for n <= kWilcoxonExactMax: the distribution of W+ over all 2^n sign assignments of the
// (mid)ranks, counted by dynamic programming on doubled ranks, which stays exact with ties. For
// larger n the normal approximation with the tie correction of the variance,
// var = n(n+1)(2n+1)/24 - sum(t^3 - t)/48, and a continuity correction of 1/2 (Boost.Math's
// normal distribution).
inline constexpr std::size_t kWilcoxonExactMax = 30;
struct SignedRankTest {
  std::size_t n = 0;   // differences that are not zero
  double w_plus = 0;   // sum of the ranks of the positive differences
  double p = 1;        // two-sided p-value; 1 when n = 0
  bool exact = false;  // p from the exact distribution
};
SignedRankTest wilcoxon_signed_rank(const std::vector<double>& d);

// Holm's step-down adjustment of `p` (in any order, returned in the same order): the k-th
// smallest becomes max over j <= k of min(1, (m - j + 1) p_(j)). Controls the family-wise error
// rate at the level the adjusted values are compared with.
std::vector<double> holm(const std::vector<double>& p);

}  // namespace tracklab::session
