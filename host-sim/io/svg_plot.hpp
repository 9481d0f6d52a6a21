// A tiny dependency-free SVG line-plot writer: panels stacked vertically, shared legend, "nice"
// 1-2-5 ticks, polylines decimated (min/max per column) so long recordings stay small.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace bracelet::hostsim {

/// `s` with &, <, > and " as entities: text for SVG and HTML (host-sim view's page title too).
std::string xml_escape(const std::string& s);

struct PlotSeries {
  std::string label;         ///< legend text, e.g. "reference", "imu_uwb_corrected"
  std::vector<double> x, y;  ///< same length; a non-finite x or y breaks the line (gap)
  std::string colour;  ///< CSS colour; empty = fixed palette by the series' index in its panel
  bool dashed = false;
};

struct PlotPanel {                      ///< one subplot (e.g. the x axis of the forearm unit)
  std::string title, x_label, y_label;  ///< e.g. "forearm x", "t [s]", "position [m]"
  std::vector<PlotSeries> series;
};

struct PlotOptions {
  int width_px = 900;         ///< whole picture width [px], >= 200
  int panel_height_px = 220;  ///< height of one panel incl. its title and x labels [px], >= 100
  std::string title;          ///< picture title (empty = none)
};

/// Each series is reduced to at most this many points (2 per column: min and max, so spikes
/// survive); 6 series x 3 panels then stay near 200 kB.
constexpr int kPlotMaxPointsPerSeries = 1000;

/// Panels stacked vertically, shared legend (one entry per distinct label, first look wins). False
/// with `error` set when: no panel, sizes too small, a series with x/y of different length, a panel
/// without any finite point, or the file cannot be written. Nothing is written on error.
bool write_svg_plot(const std::string& path, const std::vector<PlotPanel>& panels,
                    const PlotOptions& opt, std::string& error);

/// Ticks for an axis over [lo, hi]: the smallest step 1, 2 or 5 x 10^k giving at most `max_ticks`
/// multiples of it inside [lo, hi] (max_ticks >= 2). Values are multiples of `step`, no gap at
/// either end wider than one step. Empty for a non-finite or empty (hi <= lo) range.
struct PlotTicks {
  double step = 0.0;
  std::vector<double> values;
};
PlotTicks nice_ticks(double lo, double hi, int max_ticks);

/// The decimated lines of one series: runs of finite points (split at non-finite x or y), each
/// reduced to the min and max y (in their original order) of every one of `columns` equal x bins
/// over [x_lo, x_hi]. Points outside are put in the edge bins.
using PlotRun = std::vector<std::pair<double, double>>;  // (x, y)
std::vector<PlotRun> decimate_series(const std::vector<double>& x, const std::vector<double>& y,
                                     double x_lo, double x_hi, int columns);

}  // namespace bracelet::hostsim
