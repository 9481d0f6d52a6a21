#include "view/view_data.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "io/csv.hpp"
#include "sim/recording.hpp"

namespace bracelet::hostsim::view {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string where(const CsvReader& csv) {
  return csv.path() + ":" + std::to_string(csv.line()) + ": ";
}

// Column indices of `names` in the header, or false (error names the missing column).
bool find_columns(const CsvReader& csv, const std::vector<std::string>& names,
                  std::vector<int>& cols, std::string& error) {
  cols.clear();
  for (const std::string& n : names) {
    const int c = csv.column(n);
    if (c < 0) {
      error = csv.path() + ":1: no column '" + n + "'";
      return false;
    }
    cols.push_back(c);
  }
  return true;
}

// The row's values of `cols`, from `first` on; infinities are errors, NaN (an empty field) is
// allowed only where `nan_ok`.
bool take(const CsvReader& csv, const std::vector<double>& row, const std::vector<int>& cols,
          std::size_t first, std::size_t count, bool nan_ok, double* out, std::string& error) {
  for (std::size_t i = 0; i < count; ++i) {
    const int c = cols[first + i];
    const double v = row[static_cast<std::size_t>(c)];
    if (std::isinf(v) || (std::isnan(v) && !nan_ok)) {
      error = where(csv) + "column '" + csv.header()[static_cast<std::size_t>(c)] +
              "': not a finite number";
      return false;
    }
    out[i] = v;
  }
  return true;
}

bool check_time(const CsvReader& csv, double t, double prev, std::string& error) {
  if (!std::isfinite(t)) {
    error = where(csv) + "column 't_s': not a finite number";
    return false;
  }
  if (!(t > prev)) {
    error = where(csv) + "t_s " + std::to_string(t) + " does not increase";
    return false;
  }
  return true;
}

const std::vector<std::string> kArmColumns = {"t_s",  "ua_x", "ua_y", "ua_z",
                                              "fa_x", "fa_y", "fa_z"};
const std::vector<std::string> kTagColumns = {"t_s", "x", "y", "z", "qw", "qx", "qy", "qz"};

bool read_tag_anchors(const std::string& path, std::vector<ViewAnchor>& out, std::string& error) {
  CsvReader csv;
  std::vector<int> c;
  if (!csv.open(path, error) || !find_columns(csv, {"id", "x_m", "y_m", "z_m"}, c, error))
    return false;
  std::vector<double> row;
  while (csv.next(row, error)) {
    double v[4];
    if (!take(csv, row, c, 0, 4, false, v, error)) return false;
    ViewAnchor a;
    a.id = std::lround(v[0]);
    if (v[0] != static_cast<double>(a.id) || a.id < 0 || a.id > 65535) {
      error = where(csv) + "column 'id': not a 16-bit anchor id";
      return false;
    }
    a.p_nav_m = Eigen::Vector3d(v[1], v[2], v[3]);
    out.push_back(a);
  }
  if (!error.empty()) return false;
  if (out.empty()) {
    error = path + ": no anchors";
    return false;
  }
  return true;
}

bool read_tag_reference(const std::string& path, ViewTrack& out, std::string& error) {
  CsvReader csv;
  std::vector<int> c;
  if (!csv.open(path, error) || !find_columns(csv, {"t_s", "x_m", "y_m", "z_m"}, c, error))
    return false;
  std::vector<double> row;
  double prev = -std::numeric_limits<double>::infinity();
  while (csv.next(row, error)) {
    double v[4];
    // A row without a position (empty fields) is a tracking gap.
    if (!take(csv, row, c, 0, 4, true, v, error) || !check_time(csv, v[0], prev, error))
      return false;
    prev = v[0];
    if (std::isnan(v[1]) || std::isnan(v[2]) || std::isnan(v[3])) continue;
    out.t_s.push_back(v[0]);
    out.a.emplace_back(v[1], v[2], v[3]);
  }
  return error.empty();
}

}  // namespace

const char* to_string(ViewMode m) {
  return m == ViewMode::kArm ? "arm" : "tag";
}

bool read_view_estimate(const std::string& path, ViewInput& in, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  in.estimate_path = path;
  in.estimate = ViewTrack{};
  std::vector<int> c;
  std::string unused;
  if (find_columns(csv, kArmColumns, c, unused)) {
    in.mode = ViewMode::kArm;
  } else if (find_columns(csv, kTagColumns, c, unused)) {
    in.mode = ViewMode::kTag;
  } else {
    error = path + ":1: neither an arm estimate (t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z) nor a tag " +
            "estimate (t_s,x,y,z,qw,qx,qy,qz)";
    return false;
  }
  ViewTrack& e = in.estimate;
  std::vector<double> row;
  double prev = -std::numeric_limits<double>::infinity();
  while (csv.next(row, error)) {
    double v[8];
    if (!take(csv, row, c, 0, c.size(), true, v, error) || !check_time(csv, v[0], prev, error))
      return false;
    prev = v[0];
    e.t_s.push_back(v[0]);
    e.a.emplace_back(v[1], v[2], v[3]);
    if (in.mode == ViewMode::kArm) {
      e.b.emplace_back(v[4], v[5], v[6]);
    } else {
      e.q.emplace_back(v[4], v[5], v[6], v[7]);
    }
  }
  if (!error.empty()) return false;
  if (e.t_s.empty()) {
    error = path + ": no rows";
    return false;
  }
  return true;
}

bool read_view_recording(const std::string& dir, ViewInput& in, std::string& error) {
  in.recording_dir = dir;
  in.anchors.clear();
  in.reference = ViewTrack{};
  if (!std::filesystem::is_directory(dir)) {
    error = dir + ": not a directory";
    return false;
  }
  if (in.mode == ViewMode::kArm) {
    Recording rec;
    if (!read_recording_meta(dir, rec, error)) return false;
    for (const RecAnchor& a : rec.anchors) in.anchors.push_back(ViewAnchor{a.id, a.p_nav_m});
    in.has_shoulder = true;
    in.shoulder_nav_m = rec.arm.shoulder_nav_m;
    for (const RecRefRow& r : rec.reference) {
      in.reference.t_s.push_back(r.t_s);
      in.reference.a.push_back(r.p_ua_m);
      in.reference.b.push_back(r.p_fa_m);
    }
    return true;
  }
  if (!read_tag_anchors(dir + "/anchors.csv", in.anchors, error)) return false;
  const std::string ref = dir + "/reference.csv";
  return !std::filesystem::exists(ref) || read_tag_reference(ref, in.reference, error);
}

bool interpolate_track(const ViewTrack& tr, double t, double max_gap_s, Eigen::Vector3d& a,
                       Eigen::Vector3d& b) {
  const std::vector<double>& ts = tr.t_s;
  if (ts.empty() || t < ts.front() || t > ts.back()) return false;
  std::size_t j1 = static_cast<std::size_t>(std::lower_bound(ts.begin(), ts.end(), t) - ts.begin());
  if (ts[j1] == t) {
    a = tr.a[j1];
    if (!tr.b.empty()) b = tr.b[j1];
    return true;
  }
  const std::size_t j0 = j1 - 1;  // t > ts.front(), so j1 >= 1
  const double span = ts[j1] - ts[j0];
  if (span > max_gap_s) return false;
  const double w = (t - ts[j0]) / span;
  a = tr.a[j0] * (1 - w) + tr.a[j1] * w;
  if (!tr.b.empty()) b = tr.b[j0] * (1 - w) + tr.b[j1] * w;
  return true;
}

ViewFrames make_frames(const ViewInput& in, const ViewOptions& opt) {
  ViewFrames f;
  const ViewTrack& e = in.estimate;
  if (e.t_s.empty()) return f;
  const double t0 = e.t_s.front(), span = e.t_s.back() - t0;
  double rate = opt.rate_hz;
  const std::size_t max_frames = std::max<std::size_t>(opt.max_frames, 2);
  if (span * rate + 1 > static_cast<double>(max_frames))
    rate = static_cast<double>(max_frames - 1) / span;
  f.t0_s = t0;
  f.dt_s = 1.0 / rate;
  f.count = span > 0 ? static_cast<std::size_t>(std::floor(span * rate + 1e-9)) + 1 : 1;
  const bool arm = in.mode == ViewMode::kArm;
  const Eigen::Vector3d none = Eigen::Vector3d::Constant(kNaN);
  std::size_t j = 0;  // the last estimate row at or before the frame
  for (std::size_t k = 0; k < f.count; ++k) {
    const double t = t0 + static_cast<double>(k) * f.dt_s;
    while (j + 1 < e.t_s.size() && e.t_s[j + 1] <= t + 1e-9) ++j;
    f.est_a.push_back(e.a[j]);
    if (arm) f.est_b.push_back(e.b[j]);
    if (!arm) f.est_q.push_back(e.q[j]);
    // The reference at that row's own time: the ghost and the error are of the same instant.
    Eigen::Vector3d ra = none, rb = none;
    if (!interpolate_track(in.reference, e.t_s[j], opt.ref_max_gap_s, ra, rb)) ra = rb = none;
    f.ref_a.push_back(ra);
    if (arm) f.ref_b.push_back(rb);
  }
  return f;
}

ViewRmse view_rmse(const ViewInput& in, double ref_max_gap_s) {
  ViewRmse r;
  const ViewTrack& e = in.estimate;
  const bool arm = in.mode == ViewMode::kArm;
  double sa[3] = {0, 0, 0}, sb[3] = {0, 0, 0};
  for (std::size_t i = 0; i < e.t_s.size(); ++i) {
    Eigen::Vector3d ra, rb = Eigen::Vector3d::Zero();
    if (!e.a[i].allFinite() || (arm && !e.b[i].allFinite())) continue;
    if (!interpolate_track(in.reference, e.t_s[i], ref_max_gap_s, ra, rb)) continue;
    for (int c = 0; c < 3; ++c) {
      sa[c] += std::pow(e.a[i](c) - ra(c), 2);
      if (arm) sb[c] += std::pow(e.b[i](c) - rb(c), 2);
    }
    ++r.samples;
  }
  if (r.samples == 0) return r;
  const double n = static_cast<double>(r.samples);
  for (int c = 0; c < 3; ++c) {
    r.a_cm[c] = 100.0 * std::sqrt(sa[c] / n);
    r.b_cm[c] = 100.0 * std::sqrt(sb[c] / n);
  }
  return r;
}

}  // namespace bracelet::hostsim::view
