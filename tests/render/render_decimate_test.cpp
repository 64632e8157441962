// Figures draw what their pixels can show, not every sample: a 30-minute run's speeds.svg was
// 39 MB (10x its log). Decimation keeps each pixel column's extremes, so a one-sample spike in
// 18000 survives; a path retracing its laps adds nothing once drawn.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "render/plots.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace tracklab::render;

namespace {

// A speed with a 2 Hz ripple (what LACr's inner loop leaves on v), sampled at 10 Hz for `seconds`,
// and one sample at t = spike_t far above the rest.
PlotLine rippled(double seconds, double spike_t) {
  PlotLine l;
  for (int k = 0; k * 0.1 <= seconds + 1e-9; ++k) {
    const double t = k * 0.1;
    l.x.push_back(t);
    l.y.push_back(
        std::abs(t - spike_t) < 1e-9 ? 2.0 : 0.3 + 0.05 * std::sin(2 * std::numbers::pi * 2.3 * t));
  }
  return l;
}

RunLog long_run(double seconds) {
  RunLog r;
  r.label = "lacr";
  const PlotLine v = rippled(seconds, 1000.0);
  for (std::size_t k = 0; k < v.x.size(); ++k) {
    const double t = v.x[k], a = 0.3 * t / 2.0;  // a 2 m circle at 0.3 m/s
    r.t.push_back(t);
    r.x_ref.push_back(2 * std::sin(a));
    r.y_ref.push_back(2 - 2 * std::cos(a));
    r.x.push_back(r.x_ref.back() + 0.01 * std::sin(7 * t));
    r.y.push_back(r.y_ref.back());
    r.theta.push_back(a);
    r.v.push_back(v.y[k]);
    r.w.push_back(0.15 + 0.05 * std::sin(2 * std::numbers::pi * 1.7 * t));
    r.v_ref.push_back(0.3);
    r.w_ref.push_back(0.15);
    r.v_cmd.push_back(0.3 + 0.1 * std::sin(2 * std::numbers::pi * 3.1 * t));
    r.w_cmd.push_back(0.15 + 0.1 * std::sin(2 * std::numbers::pi * 2.9 * t));
  }
  return r;
}

}  // namespace

TEST(Decimate, SeriesKeepsAOneSampleSpikeAndAtMostFourPointsAColumn) {
  const PlotLine l = rippled(1800, 1000.0);  // 18001 samples
  const int columns = 1200;
  const PlotLine d = decimate_series(l, 0, 1800, columns);
  EXPECT_LE(d.x.size(), 4u * (columns + 1));
  bool spike = false;
  for (std::size_t i = 0; i < d.x.size(); ++i) spike |= d.x[i] == 1000.0 && d.y[i] == 2.0;
  EXPECT_TRUE(spike) << "the spike is its column's highest point";
  // The band's extremes survive too: the ripple's min and max (0.25, 0.35) within 1 % of its
  // amplitude, since each column holds several ripple periods.
  double lo = 1e9, hi = -1e9;
  for (std::size_t i = 0; i < d.x.size(); ++i)
    if (d.y[i] < 1) lo = std::min(lo, d.y[i]), hi = std::max(hi, d.y[i]);
  EXPECT_NEAR(lo, 0.25, 5e-4);
  EXPECT_NEAR(hi, 0.35, 5e-4);
  // In time order, first and last samples kept: the line spans the same time.
  EXPECT_TRUE(std::is_sorted(d.x.begin(), d.x.end()));
  EXPECT_EQ(d.x.front(), 0.0);
  EXPECT_EQ(d.x.back(), l.x.back());
}

TEST(Decimate, ShortSeriesIsUntouched) {
  const PlotLine l = rippled(10, -1);  // 101 samples across 1200 columns: one per column at most
  const PlotLine d = decimate_series(l, 0, 10, 1200);
  EXPECT_EQ(d.x, l.x);
  EXPECT_EQ(d.y, l.y);
}

TEST(Decimate, PathRetracingItsLapsAddsNothing) {
  // Ten laps of the same unit circle, 1000 points a lap, on a 100 x 100 pixel grid.
  PlotLine lap, ten;
  for (int lapn = 0; lapn < 10; ++lapn)
    for (int k = 0; k < 1000; ++k) {
      const double a = 2 * std::numbers::pi * k / 1000;
      (lapn == 0 ? lap : ten).x.push_back(std::cos(a));
      (lapn == 0 ? lap : ten).y.push_back(std::sin(a));
      if (lapn == 0) ten.x.push_back(std::cos(a)), ten.y.push_back(std::sin(a));
    }
  auto points = [](const std::vector<PlotLine>& parts) {
    std::size_t n = 0;
    for (const auto& p : parts) n += p.x.size();
    return n;
  };
  const std::size_t one = points(decimate_path(lap, -1.1, 1.1, -1.1, 1.1, 100, 100));
  const std::size_t all = points(decimate_path(ten, -1.1, 1.1, -1.1, 1.1, 100, 100));
  // A circle of radius ~45 px crosses about 2 pi 45 * 1.3 ~ 370 pixels: far fewer than 1000.
  EXPECT_LT(one, 600u);
  EXPECT_GT(one, 200u);
  // The nine retraced laps add at most a few restart points, not 9 x 370.
  EXPECT_LT(all, one + 50);
}

TEST(Decimate, LongRunFigureStaysSmall) {
  tracklab::test::TempDir dir("tracklab_decimate");
  write_figures({long_run(180)}, dir.path() / "short");
  write_figures({long_run(1800)}, dir.path() / "long");
  const auto s = fs::file_size(dir.path() / "short" / "speeds.svg");
  const auto l = fs::file_size(dir.path() / "long" / "speeds.svg");
  // Ten times the samples; undecimated the figure grew with them (39 MB at 30 minutes). Now it
  // is bounded by the pixels: the long one fills its bands but stays within 3x the short one and
  // under 5 MB.
  EXPECT_LT(l, 3 * s) << s << " -> " << l;
  EXPECT_LT(l, 5'000'000u);
  const auto xy = fs::file_size(dir.path() / "long" / "xy.svg");
  EXPECT_LT(xy, 3 * fs::file_size(dir.path() / "short" / "xy.svg"));
}
