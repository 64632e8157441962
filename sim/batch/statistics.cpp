#include "sim/batch/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace tracklab::session {

double quantile(const std::vector<double>& sorted, double p) {
  if (!(p >= 0 && p <= 1)) throw std::invalid_argument("quantile: p must be in [0, 1]");
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const double frac = h - static_cast<double>(lo);
  // Without the early returns an infinite neighbour would turn 0 * inf into NaN.
  if (frac == 0 || lo + 1 >= sorted.size()) return sorted[lo];
  const double a = sorted[lo], b = sorted[lo + 1];
  if (a == b) return a;
  return a + frac * (b - a);
}

Summary summarize(std::vector<double> values, std::size_t failures) {
  std::erase_if(values, [](double v) { return std::isnan(v); });
  std::sort(values.begin(), values.end());
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  Summary s;
  s.count = values.size();
  s.failures = failures;
  if (values.empty()) {
    s.mean = s.sd = s.median = s.p5 = s.p95 = s.worst = nan;
    return s;
  }
  const double n = static_cast<double>(values.size());
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / n;
  // Two passes: the textbook sum-of-squares formula cancels badly when sd << mean.
  double squares = 0;
  for (double v : values) squares += (v - s.mean) * (v - s.mean);
  s.sd = values.size() > 1 ? std::sqrt(squares / (n - 1)) : nan;
  s.median = quantile(values, 0.5);
  s.p5 = quantile(values, 0.05);
  s.p95 = quantile(values, 0.95);
  s.worst = values.back();
  return s;
}

}  // namespace tracklab::session
