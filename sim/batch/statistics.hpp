// Per-controller summaries of a sweep's metrics (summary.csv and the printed table).
#pragma once

#include <cstddef>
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

}  // namespace tracklab::session
