#include "io/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <fstream>

namespace bracelet::hostsim {
namespace {

// Layout [px]: margins around each panel's plot area, title and legend rows, tick length.
constexpr double kLeftPx = 66.0, kRightPx = 16.0;
constexpr double kPanelTopPx = 22.0, kPanelBottomPx = 40.0;
constexpr double kTitleRowPx = 28.0, kLegendRowPx = 20.0, kTickPx = 4.0;
constexpr double kCharPx = 6.5;        // estimated width of one 11 px sans-serif character
constexpr double kRangeMargin = 0.04;  // fraction of the data span added on each side
constexpr int kMaxTicksX = 10, kMaxTicksY = 6;
const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};

void appendf(std::string& out, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
void appendf(std::string& out, const char* fmt, ...) {
  char buf[256];
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (n > 0) out.append(buf, std::min<std::size_t>(static_cast<std::size_t>(n), sizeof buf - 1));
}

}  // namespace

std::string xml_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&':
        r += "&amp;";
        break;
      case '<':
        r += "&lt;";
        break;
      case '>':
        r += "&gt;";
        break;
      case '"':
        r += "&quot;";
        break;
      default:
        r += c;
    }
  }
  return r;
}

namespace {

std::string colour_of(const PlotSeries& s, std::size_t index) {
  return s.colour.empty() ? kPalette[index % (sizeof kPalette / sizeof kPalette[0])] : s.colour;
}

std::string tick_label(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::fabs(v) < 1e-9 * step) v = 0.0;  // no "-0"
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// Data range of a panel's finite points, widened by the margin (a flat range gets +-0.5 or 5 %).
struct Range {
  double lo = INFINITY, hi = -INFINITY;
  void widen() {
    const double span = hi - lo;
    const double pad = span > 0.0 ? kRangeMargin * span : std::max(0.5, 0.05 * std::fabs(lo));
    lo -= pad;
    hi += pad;
  }
};

}  // namespace

PlotTicks nice_ticks(double lo, double hi, int max_ticks) {
  PlotTicks t;
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi <= lo || max_ticks < 2) return t;
  const double span = hi - lo;
  double decade = std::pow(10.0, std::floor(std::log10(span / max_ticks)));
  for (int i = 0; i < 12 && t.step == 0.0; ++i, decade *= 10.0) {
    for (double m : {1.0, 2.0, 5.0}) {
      const double step = m * decade;
      const double first = std::ceil(lo / step - 1e-9), last = std::floor(hi / step + 1e-9);
      if (last - first + 1.0 <= max_ticks) {
        t.step = step;
        for (double k = first; k <= last; k += 1.0) t.values.push_back(k * step);
        break;
      }
    }
  }
  return t;
}

std::vector<PlotRun> decimate_series(const std::vector<double>& x, const std::vector<double>& y,
                                     double x_lo, double x_hi, int columns) {
  std::vector<PlotRun> runs;
  const std::size_t n = std::min(x.size(), y.size());
  const double scale = x_hi > x_lo ? columns / (x_hi - x_lo) : 0.0;
  PlotRun run;
  std::size_t i_min = 0, i_max = 0;
  long col = -1;
  auto flush_bin = [&] {
    if (col < 0) return;
    const std::size_t a = std::min(i_min, i_max), b = std::max(i_min, i_max);
    run.emplace_back(x[a], y[a]);
    if (b != a) run.emplace_back(x[b], y[b]);
    col = -1;
  };
  auto end_run = [&] {
    flush_bin();
    if (!run.empty()) runs.push_back(std::move(run));
    run.clear();
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      end_run();
      continue;
    }
    const long c = std::clamp(static_cast<long>(std::floor((x[i] - x_lo) * scale)), 0L,
                              static_cast<long>(std::max(columns, 1)) - 1);
    if (c != col) {
      flush_bin();
      col = c;
      i_min = i_max = i;
    } else if (y[i] < y[i_min]) {
      i_min = i;
    } else if (y[i] > y[i_max]) {
      i_max = i;
    }
  }
  end_run();
  return runs;
}

bool write_svg_plot(const std::string& path, const std::vector<PlotPanel>& panels,
                    const PlotOptions& opt, std::string& error) {
  error.clear();
  if (panels.empty()) return error = path + ": no panel to plot", false;
  if (opt.width_px < 200 || opt.panel_height_px < 100)
    return error = path + ": plot too small (width >= 200 px, panel height >= 100 px)", false;
  const double W = opt.width_px, plot_w = W - kLeftPx - kRightPx;

  // Shared legend: distinct labels in order of first appearance, laid out in rows.
  struct Entry {
    std::string label, colour;
    bool dashed;
    double x, y;
  };
  std::vector<Entry> legend;
  double top = opt.title.empty() ? 8.0 : kTitleRowPx, lx = kLeftPx;
  for (const PlotPanel& p : panels) {
    for (std::size_t k = 0; k < p.series.size(); ++k) {
      const PlotSeries& s = p.series[k];
      if (s.x.size() != s.y.size()) {
        appendf(error, "%s: panel \"%s\" series \"%s\": x has %zu values, y has %zu", path.c_str(),
                p.title.c_str(), s.label.c_str(), s.x.size(), s.y.size());
        return false;
      }
      if (s.label.empty() || std::any_of(legend.begin(), legend.end(),
                                         [&](const Entry& e) { return e.label == s.label; }))
        continue;
      const double w = 34.0 + kCharPx * static_cast<double>(s.label.size());
      if (lx > kLeftPx && lx + w > W - kRightPx) lx = kLeftPx, top += kLegendRowPx;
      legend.push_back({s.label, colour_of(s, k), s.dashed, lx, top + 10.0});
      lx += w;
    }
  }
  if (!legend.empty()) top += kLegendRowPx;
  const double H = top + static_cast<double>(panels.size()) * opt.panel_height_px;

  std::string svg;
  appendf(svg,
          "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%.0f\" viewBox=\"0 0 %d "
          "%.0f\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%%\" "
          "height=\"100%%\" fill=\"white\"/>\n",
          opt.width_px, H, opt.width_px, H);
  if (!opt.title.empty())
    appendf(svg, "<text x=\"%.1f\" y=\"19\" font-size=\"15\" text-anchor=\"middle\">%s</text>\n",
            W / 2, xml_escape(opt.title).c_str());
  svg += "<g class=\"legend\">\n";
  for (const Entry& e : legend)
    appendf(
        svg,
        "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"2\"%s/>"
        "<text x=\"%.1f\" y=\"%.1f\">%s</text>\n",
        e.x, e.y - 4, e.x + 24, e.y - 4, xml_escape(e.colour).c_str(),
        e.dashed ? " stroke-dasharray=\"6,3\"" : "", e.x + 28, e.y, xml_escape(e.label).c_str());
  svg += "</g>\n";

  const int columns = std::min(static_cast<int>(plot_w), kPlotMaxPointsPerSeries / 2);
  for (std::size_t pi = 0; pi < panels.size(); ++pi) {
    const PlotPanel& p = panels[pi];
    Range rx, ry;
    for (const PlotSeries& s : p.series)
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
          rx.lo = std::min(rx.lo, s.x[i]), rx.hi = std::max(rx.hi, s.x[i]);
          ry.lo = std::min(ry.lo, s.y[i]), ry.hi = std::max(ry.hi, s.y[i]);
        }
    if (!(rx.lo <= rx.hi)) {
      appendf(error, "%s: panel %zu \"%s\" has no finite point", path.c_str(), pi, p.title.c_str());
      return false;
    }
    rx.widen();
    ry.widen();
    const double y0 = top + static_cast<double>(pi) * opt.panel_height_px + kPanelTopPx;
    const double plot_h = opt.panel_height_px - kPanelTopPx - kPanelBottomPx, y1 = y0 + plot_h;
    auto px = [&](double v) { return kLeftPx + (v - rx.lo) / (rx.hi - rx.lo) * plot_w; };
    auto py = [&](double v) { return y1 - (v - ry.lo) / (ry.hi - ry.lo) * plot_h; };

    appendf(svg,
            "<g class=\"panel\">\n<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n",
            kLeftPx + plot_w / 2, y0 - 7, xml_escape(p.title).c_str());
    svg += "<g stroke=\"#ddd\">\n";  // grid
    const PlotTicks tx = nice_ticks(rx.lo, rx.hi, kMaxTicksX),
                    ty = nice_ticks(ry.lo, ry.hi, kMaxTicksY);
    for (double v : tx.values)
      appendf(svg, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", px(v), y0, px(v),
              y1);
    for (double v : ty.values)
      appendf(svg, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", kLeftPx, py(v),
              kLeftPx + plot_w, py(v));
    svg += "</g>\n<g class=\"axes\">\n";
    appendf(svg,
            "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
            "stroke=\"black\"/>\n",
            kLeftPx, y0, plot_w, plot_h);
    for (double v : tx.values)
      appendf(svg,
              "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\"/>"
              "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n",
              px(v), y1, px(v), y1 + kTickPx, px(v), y1 + 15, tick_label(v, tx.step).c_str());
    for (double v : ty.values)
      appendf(svg,
              "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\"/>"
              "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%s</text>\n",
              kLeftPx - kTickPx, py(v), kLeftPx, py(v), kLeftPx - 6, py(v) + 4,
              tick_label(v, ty.step).c_str());
    appendf(svg, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n",
            kLeftPx + plot_w / 2, y1 + 31, xml_escape(p.x_label).c_str());
    appendf(svg,
            "<text transform=\"translate(14,%.1f) rotate(-90)\" text-anchor=\"middle\">%s</text>\n",
            (y0 + y1) / 2, xml_escape(p.y_label).c_str());
    svg += "</g>\n";

    for (std::size_t k = 0; k < p.series.size(); ++k) {
      const PlotSeries& s = p.series[k];
      appendf(svg,
              "<g class=\"series\" fill=\"none\" stroke=\"%s\" stroke-width=\"1.2\" "
              "stroke-linecap=\"round\" stroke-linejoin=\"round\"%s>\n",
              xml_escape(colour_of(s, k)).c_str(), s.dashed ? " stroke-dasharray=\"6,3\"" : "");
      for (const PlotRun& run : decimate_series(s.x, s.y, rx.lo, rx.hi, columns)) {
        if (run.size() == 1) {  // an isolated point: a dot, a 1-point polyline would not show
          appendf(svg, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"1.5\" fill=\"%s\"/>\n",
                  px(run[0].first), py(run[0].second), xml_escape(colour_of(s, k)).c_str());
          continue;
        }
        svg += "<polyline points=\"";
        char last[48] = "", cur[48];
        for (const auto& [xv, yv] : run) {
          std::snprintf(cur, sizeof cur, "%.1f,%.1f ", px(xv), py(yv));
          if (std::string(cur) != last) svg += cur;  // same pixel as before: skip
          std::snprintf(last, sizeof last, "%s", cur);
        }
        svg.back() = '"';
        svg += "/>\n";
      }
      svg += "</g>\n";
    }
    svg += "</g>\n";
  }
  svg += "</svg>\n";

  std::ofstream out(path, std::ios::binary);
  out << svg;
  out.close();
  if (!out) return error = path + ": cannot write the SVG file", false;
  return true;
}

}  // namespace bracelet::hostsim
