// The SVG line-plot writer: well-formed output, 1-2-5 ticks, decimation that bounds the size and
// keeps spikes, NaN gaps, clear errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "io/svg_plot.hpp"

namespace hs = bracelet::hostsim;

namespace {

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

// The points="..." lists of every polyline, as number of points each.
std::vector<std::size_t> polyline_sizes(const std::string& svg) {
  std::vector<std::size_t> sizes;
  const std::string key = "<polyline points=\"";
  for (std::size_t p = svg.find(key); p != std::string::npos; p = svg.find(key, p + 1)) {
    const std::size_t b = p + key.size(), e = svg.find('"', b);
    sizes.push_back(count(svg.substr(b, e - b), ","));
  }
  return sizes;
}

hs::PlotSeries sine(const std::string& label, double phase, std::size_t n = 6000) {
  hs::PlotSeries s;
  s.label = label;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 0.01 * static_cast<double>(i);
    s.x.push_back(t);
    s.y.push_back(0.3 * std::sin(t + phase) + 0.01 * std::sin(37.0 * t));
  }
  return s;
}

std::string tmp(const char* name) {
  return testing::TempDir() + name;
}

}  // namespace

TEST(NiceTicks, StepsAre125AndCoverTheRange) {
  const double ranges[][2] = {{0.0, 60.0},    {-0.37, 0.41},  {-1.8, 61.8},      {1e-4, 3.3e-4},
                              {-250.0, -3.0}, {0.999, 1.001}, {12345.0, 67890.0}};
  for (const auto& r : ranges) {
    for (int max_ticks : {2, 5, 6, 10}) {
      const hs::PlotTicks t = hs::nice_ticks(r[0], r[1], max_ticks);
      SCOPED_TRACE(testing::Message() << r[0] << ".." << r[1] << " max " << max_ticks);
      ASSERT_GT(t.step, 0.0);
      const double e = std::floor(std::log10(t.step));
      const double mant = t.step / std::pow(10.0, e);
      EXPECT_TRUE(std::fabs(mant - 1) < 1e-9 || std::fabs(mant - 2) < 1e-9 ||
                  std::fabs(mant - 5) < 1e-9)
          << "step " << t.step;
      ASSERT_FALSE(t.values.empty());
      EXPECT_LE(t.values.size(), static_cast<std::size_t>(max_ticks));
      const double eps = 1e-9 * t.step;
      EXPECT_GE(t.values.front(), r[0] - eps);
      EXPECT_LE(t.values.back(), r[1] + eps);
      EXPECT_LT(t.values.front() - r[0], t.step);  // no uncovered gap wider than one step
      EXPECT_LT(r[1] - t.values.back(), t.step);
      for (std::size_t i = 1; i < t.values.size(); ++i)
        EXPECT_NEAR(t.values[i] - t.values[i - 1], t.step, eps);
      for (double v : t.values) EXPECT_NEAR(v / t.step, std::round(v / t.step), 1e-6);
    }
  }
  // The smallest step that fits: 0..60 with at most 7 ticks is 10 (0, 10, .., 60), not 20.
  EXPECT_DOUBLE_EQ(hs::nice_ticks(0.0, 60.0, 7).step, 10.0);
  EXPECT_DOUBLE_EQ(hs::nice_ticks(0.0, 60.0, 6).step, 20.0);
  EXPECT_TRUE(hs::nice_ticks(1.0, 1.0, 5).values.empty());
  EXPECT_TRUE(hs::nice_ticks(0.0, NAN, 5).values.empty());
}

TEST(Decimate, BoundsPointsAndKeepsAnIsolatedSpike) {
  hs::PlotSeries s = sine("s", 0.0);
  s.y[3001] = 5.0;  // one-sample spikes, up and down
  s.y[4500] = -4.0;
  const auto runs = hs::decimate_series(s.x, s.y, 0.0, 60.0, 500);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_LE(runs[0].size(), 1000u);
  EXPECT_GE(runs[0].size(), 500u);
  bool up = false, down = false;
  for (const auto& [x, y] : runs[0]) {
    up = up || (y == 5.0 && x == s.x[3001]);
    down = down || (y == -4.0 && x == s.x[4500]);
  }
  EXPECT_TRUE(up);
  EXPECT_TRUE(down);
  for (std::size_t i = 1; i < runs[0].size(); ++i)
    EXPECT_GT(runs[0][i].first, runs[0][i - 1].first);
}

TEST(Decimate, NonFiniteSplitsRuns) {
  std::vector<double> x{0, 1, 2, 3, 4, 5, 6}, y{0, 1, NAN, 3, 4, INFINITY, 6};
  const auto runs = hs::decimate_series(x, y, 0.0, 6.0, 100);
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0].size(), 2u);
  EXPECT_EQ(runs[1].size(), 2u);
  EXPECT_EQ(runs[2].size(), 1u);
}

TEST(SvgPlot, WellFormedSmallAndBounded) {
  std::vector<hs::PlotPanel> panels;
  for (const char* axis : {"forearm x", "forearm y", "forearm z"}) {
    hs::PlotPanel p{axis, "t [s]", "position [m]", {}};
    for (int k = 0; k < 6; ++k) p.series.push_back(sine("method " + std::to_string(k), 0.2 * k));
    p.series[0].label = "reference";
    p.series[1].dashed = true;
    panels.push_back(p);
  }
  hs::PlotOptions opt;
  opt.title = "trial <1> & co";
  std::string err;
  const std::string path = tmp("plot_ok.svg");
  ASSERT_TRUE(hs::write_svg_plot(path, panels, opt, err)) << err;
  const std::string svg = read_all(path);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  ASSERT_GE(svg.size(), 7u);
  EXPECT_EQ(svg.substr(svg.find_last_not_of("\n") - 5, 6), "</svg>");
  EXPECT_EQ(count(svg, "<svg"), 1u);
  EXPECT_EQ(count(svg, "<g"), count(svg, "</g>"));
  EXPECT_EQ(count(svg, "<text"), count(svg, "</text>"));
  EXPECT_NE(svg.find("trial &lt;1&gt; &amp; co"), std::string::npos);
  EXPECT_EQ(svg.find("<1>"), std::string::npos);
  EXPECT_EQ(count(svg, "<g class=\"panel\">"), 3u);
  EXPECT_EQ(count(svg, ">reference</text>"), 1u);  // shared legend: one entry per label
  EXPECT_EQ(count(svg, ">method 5</text>"), 1u);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
  EXPECT_LT(svg.size(), 300u * 1024u) << "bytes";
  const auto sizes = polyline_sizes(svg);
  ASSERT_EQ(sizes.size(), 18u);
  for (std::size_t n : sizes) {
    EXPECT_LE(n, static_cast<std::size_t>(hs::kPlotMaxPointsPerSeries));
    EXPECT_GE(n, 200u);
  }
  EXPECT_NE(svg.find(">t [s]</text>"), std::string::npos);
  EXPECT_NE(svg.find(">40</text>"), std::string::npos);  // a 1-2-5 tick label of the time axis
}

TEST(SvgPlot, NanBreaksTheLineIntoTwoPolylines) {
  hs::PlotPanel p{"gap", "t", "y", {sine("est", 0.0, 400)}};
  for (std::size_t i = 150; i < 170; ++i) p.series[0].y[i] = NAN;
  std::string err;
  const std::string path = tmp("plot_gap.svg");
  ASSERT_TRUE(hs::write_svg_plot(path, {p}, {}, err)) << err;
  EXPECT_EQ(polyline_sizes(read_all(path)).size(), 2u);
}

TEST(SvgPlot, ErrorsNameTheProblem) {
  std::string err;
  hs::PlotPanel ok{"p", "t", "y", {sine("a", 0.0, 10)}};
  EXPECT_FALSE(hs::write_svg_plot(tmp("e0.svg"), {}, {}, err));
  EXPECT_NE(err.find("no panel"), std::string::npos) << err;

  hs::PlotPanel bad = ok;
  bad.series[0].y.pop_back();
  EXPECT_FALSE(hs::write_svg_plot(tmp("e1.svg"), {ok, bad}, {}, err));
  EXPECT_NE(err.find("x has 10 values, y has 9"), std::string::npos) << err;

  hs::PlotPanel empty{"all nan", "t", "y", {sine("a", 0.0, 10)}};
  for (double& v : empty.series[0].y) v = NAN;
  EXPECT_FALSE(hs::write_svg_plot(tmp("e2.svg"), {ok, empty}, {}, err));
  EXPECT_NE(err.find("panel 1 \"all nan\" has no finite point"), std::string::npos) << err;
  EXPECT_FALSE(std::ifstream(tmp("e2.svg")).good());  // nothing written on error

  EXPECT_FALSE(hs::write_svg_plot("/nonexistent-dir/x.svg", {ok}, {}, err));
  EXPECT_NE(err.find("/nonexistent-dir/x.svg: cannot write"), std::string::npos) << err;

  hs::PlotOptions tiny;
  tiny.width_px = 50;
  EXPECT_FALSE(hs::write_svg_plot(tmp("e3.svg"), {ok}, tiny, err));
  EXPECT_NE(err.find("too small"), std::string::npos) << err;
}
