#include "sim/batch/statistics.hpp"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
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

namespace {

// An index in [0, n) from the generator's top 53 bits: the same on every platform, unlike
// std::uniform_int_distribution, whose algorithm the standard leaves to the library.
std::size_t draw_index(std::mt19937_64& rng, std::size_t n) {
  const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return std::min(n - 1, static_cast<std::size_t>(u * static_cast<double>(n)));
}

Interval percentile_interval(std::vector<double> means, double level) {
  std::sort(means.begin(), means.end());
  const double tail = (1 - level) / 2;
  return {quantile(means, tail), quantile(means, 1 - tail)};
}

double mean_of(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

}  // namespace

Interval bootstrap_mean(const std::vector<double>& values, std::uint64_t seed,
                        std::size_t resamples, double level) {
  return bootstrap_mean_of_means({values}, seed, resamples, level);
}

Interval bootstrap_mean_of_means(const std::vector<std::vector<double>>& groups, std::uint64_t seed,
                                 std::size_t resamples, double level) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  if (!(level > 0 && level < 1)) throw std::invalid_argument("bootstrap: level must be in (0, 1)");
  if (groups.empty() || resamples == 0) return {nan, nan};
  for (const auto& g : groups)
    if (g.empty()) return {nan, nan};
  for (const auto& g : groups)
    for (double v : g)
      if (!std::isfinite(v)) {
        const double m = mean_of(g);
        return std::isnan(m) ? Interval{nan, nan} : Interval{m, m};
      }
  std::mt19937_64 rng(seed);
  std::vector<double> means(resamples);
  for (double& m : means) {
    double total = 0;
    for (const auto& g : groups) {
      double sum = 0;
      for (std::size_t i = 0; i < g.size(); ++i) sum += g[draw_index(rng, g.size())];
      total += sum / static_cast<double>(g.size());
    }
    m = total / static_cast<double>(groups.size());
  }
  return percentile_interval(std::move(means), level);
}

SignedRankTest wilcoxon_signed_rank(const std::vector<double>& d) {
  std::vector<double> nz;
  for (double x : d) {
    if (std::isnan(x)) throw std::invalid_argument("wilcoxon_signed_rank: a difference is NaN");
    if (x != 0) nz.push_back(x);
  }
  SignedRankTest t;
  t.n = nz.size();
  if (t.n == 0) return t;
  std::sort(nz.begin(), nz.end(), [](double a, double b) { return std::abs(a) < std::abs(b); });
  // Mid-ranks, doubled so that they stay integers: a tie over ranks i+1..j gets i + j + 1.
  std::vector<long> rank2(t.n);
  double tie_sum = 0;  // sum of t^3 - t over the tied groups
  for (std::size_t i = 0; i < t.n;) {
    std::size_t j = i;
    while (j < t.n && std::abs(nz[j]) == std::abs(nz[i])) ++j;
    for (std::size_t k = i; k < j; ++k) rank2[k] = static_cast<long>(i + j + 1);
    const double size = static_cast<double>(j - i);
    tie_sum += size * size * size - size;
    i = j;
  }
  long w2 = 0;  // 2 W+
  for (std::size_t i = 0; i < t.n; ++i)
    if (nz[i] > 0) w2 += rank2[i];
  t.w_plus = static_cast<double>(w2) / 2;
  const double n = static_cast<double>(t.n);
  if (t.n <= kWilcoxonExactMax) {
    // count[s]: sign assignments whose doubled positive rank sum is s (doubles: 2^30 is exact).
    const long total = std::accumulate(rank2.begin(), rank2.end(), 0L);
    std::vector<double> count(static_cast<std::size_t>(total) + 1, 0);
    count[0] = 1;
    long reach = 0;
    for (long r : rank2) {
      for (long s = reach; s >= 0; --s)
        if (count[static_cast<std::size_t>(s)] != 0)
          count[static_cast<std::size_t>(s + r)] += count[static_cast<std::size_t>(s)];
      reach += r;
    }
    double below = 0, above = 0;  // P(W+ <= w), P(W+ >= w), in counts
    for (long s = 0; s <= total; ++s) {
      if (s <= w2) below += count[static_cast<std::size_t>(s)];
      if (s >= w2) above += count[static_cast<std::size_t>(s)];
    }
    const double all = std::ldexp(1.0, static_cast<int>(t.n));
    t.p = std::min(1.0, 2 * std::min(below, above) / all);
    t.exact = true;
    return t;
  }
  const double mean = n * (n + 1) / 4;
  const double var = n * (n + 1) * (2 * n + 1) / 24 - tie_sum / 48;
  if (!(var > 0)) return t;  // every difference tied at one |d| of mixed sign: no information
  const double z = (std::abs(t.w_plus - mean) - 0.5) / std::sqrt(var);
  const boost::math::normal_distribution<double> normal;
  t.p = z <= 0 ? 1.0 : std::min(1.0, 2 * boost::math::cdf(boost::math::complement(normal, z)));
  return t;
}

std::vector<double> holm(const std::vector<double>& p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> out(m);
  double running = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const double adjusted = std::min(1.0, static_cast<double>(m - k) * p[order[k]]);
    running = std::max(running, adjusted);
    out[order[k]] = running;
  }
  return out;
}

}  // namespace tracklab::session
