#include "tag/tag_recording.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "io/csv.hpp"
#include "uwb/anchor_check.hpp"

namespace bracelet::hostsim {

namespace {

constexpr double kMaxRangeM = 1000.0;  // the readers' physical bound (README: at most 1 km)

std::string fmt(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

std::string where(const CsvReader& csv) {
  return csv.path() + ":" + std::to_string(csv.line()) + ": ";
}

// The header must hold every column of `required`, optionally the group `optional` (all of it or
// none), nothing else, and no column twice. idx receives the index of each required column, then
// of each optional one (-1 when the group is absent).
bool check_header(const CsvReader& csv, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional, std::vector<int>& idx,
                  std::string& error) {
  const std::vector<std::string>& h = csv.header();
  for (std::size_t i = 0; i < h.size(); ++i) {
    bool known = false;
    for (const std::string& n : required) known = known || h[i] == n;
    for (const std::string& n : optional) known = known || h[i] == n;
    if (!known) {
      error = where(csv) + "column '" + h[i] + "' (" + std::to_string(i + 1) +
              ") is not a column of this file";
      return false;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (h[j] == h[i]) {
        error = where(csv) + "column '" + h[i] + "' appears twice";
        return false;
      }
    }
  }
  idx.clear();
  for (const std::string& n : required) {
    const int c = csv.column(n);
    if (c < 0) {
      error = where(csv) + "header has no column '" + n + "'";
      return false;
    }
    idx.push_back(c);
  }
  int present = 0;
  for (const std::string& n : optional) present += csv.column(n) >= 0 ? 1 : 0;
  if (present != 0 && present != static_cast<int>(optional.size())) {
    for (const std::string& n : optional) {
      if (csv.column(n) < 0) {
        error =
            where(csv) + "header has no column '" + n + "' (the optional columns come together)";
        return false;
      }
    }
  }
  for (const std::string& n : optional) idx.push_back(csv.column(n));
  return true;
}

bool finite_fields(const CsvReader& csv, const std::vector<double>& row,
                   const std::vector<int>& idx, std::size_t count, std::string& error) {
  for (std::size_t i = 0; i < count; ++i) {
    if (idx[i] < 0) continue;
    if (!std::isfinite(row[static_cast<std::size_t>(idx[i])])) {
      error = where(csv) + "column '" + csv.header()[static_cast<std::size_t>(idx[i])] +
              "' is not a finite number";
      return false;
    }
  }
  return true;
}

bool check_time(const CsvReader& csv, double t, double& prev, bool strict, std::string& error) {
  if (strict ? !(t > prev) : !(t >= prev)) {
    error = where(csv) + "column 't_s': " + fmt(t) + (strict ? " is not after" : " is before") +
            " the previous row's " + fmt(prev);
    return false;
  }
  prev = t;
  return true;
}

bool read_anchors(const std::string& path, std::vector<TagAnchor>& out, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  std::vector<int> c;
  if (!check_header(csv, {"id", "x_m", "y_m", "z_m"}, {}, c, error)) return false;
  std::vector<double> row;
  out.clear();
  while (csv.next(row, error)) {
    if (!finite_fields(csv, row, c, 4, error)) return false;
    const double idv = row[static_cast<std::size_t>(c[0])];
    TagAnchor a;
    a.id = static_cast<int>(std::lround(idv));
    if (idv != static_cast<double>(a.id) || a.id < 0 || a.id > 65535) {
      error = where(csv) + "column 'id': '" + fmt(idv) + "' is not a 16-bit anchor id (0..65535)";
      return false;
    }
    for (const TagAnchor& b : out) {
      if (b.id == a.id) {
        error = where(csv) + "column 'id': anchor id " + std::to_string(a.id) + " appears twice";
        return false;
      }
    }
    if (static_cast<int>(out.size()) >= kTagMaxAnchors) {
      error = where(csv) + "more than " + std::to_string(kTagMaxAnchors) + " anchors";
      return false;
    }
    a.p_nav_m =
        Eigen::Vector3d(row[static_cast<std::size_t>(c[1])], row[static_cast<std::size_t>(c[2])],
                        row[static_cast<std::size_t>(c[3])]);
    out.push_back(a);
  }
  if (!error.empty()) return false;
  if (static_cast<int>(out.size()) < kTagMinAnchors) {
    error = path + ": " + std::to_string(out.size()) + " anchors, at least " +
            std::to_string(kTagMinAnchors) + " needed";
    return false;
  }
  std::vector<Eigen::Vector3d> p;
  for (const TagAnchor& a : out) p.push_back(a.p_nav_m);
  return check_anchor_geometry(p, path, error);
}

bool read_imu(const std::string& path, TagRecording& rec, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  std::vector<int> c;
  if (!check_header(csv, {"t_s", "gx", "gy", "gz", "ax", "ay", "az"}, {"mx", "my", "mz"}, c, error))
    return false;
  rec.has_mag = c[7] >= 0;
  std::vector<double> row;
  double prev = -std::numeric_limits<double>::infinity();
  rec.imu.clear();
  auto at = [&](int k) { return row[static_cast<std::size_t>(c[static_cast<std::size_t>(k)])]; };
  while (csv.next(row, error)) {
    if (!finite_fields(csv, row, c, c.size(), error)) return false;
    TagImuRow r;
    r.t_s = at(0);
    if (!check_time(csv, r.t_s, prev, true, error)) return false;
    r.gyr_rad_s = Eigen::Vector3d(at(1), at(2), at(3));
    r.acc_m_s2 = Eigen::Vector3d(at(4), at(5), at(6));
    if (rec.has_mag) r.mag_uT = Eigen::Vector3d(at(7), at(8), at(9));
    rec.imu.push_back(r);
  }
  if (!error.empty()) return false;
  if (rec.imu.size() < 2) {
    error = path + ": " + std::to_string(rec.imu.size()) + " data rows, at least 2 needed";
    return false;
  }
  return true;
}

bool read_uwb(const std::string& path, TagRecording& rec, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  std::vector<int> c;
  if (!check_header(csv, {"t_s", "anchor", "range_m"}, {}, c, error)) return false;
  std::vector<double> row;
  double prev = -std::numeric_limits<double>::infinity();
  rec.uwb.clear();
  while (csv.next(row, error)) {
    if (!finite_fields(csv, row, c, 3, error)) return false;
    TagRange r;
    r.t_s = row[static_cast<std::size_t>(c[0])];
    if (!check_time(csv, r.t_s, prev, false, error)) return false;
    const double idv = row[static_cast<std::size_t>(c[1])];
    const long id = std::lround(idv);
    r.anchor = (idv == static_cast<double>(id) && id >= 0 && id <= 65535)
                   ? tag_anchor_index(rec.anchors, static_cast<int>(id))
                   : -1;
    if (r.anchor < 0) {
      error = where(csv) + "column 'anchor': '" + fmt(idv) + "' is not an id of anchors.csv";
      return false;
    }
    r.range_m = row[static_cast<std::size_t>(c[2])];
    if (r.range_m < 0) {
      error = where(csv) + "column 'range_m': " + fmt(r.range_m) + " is negative";
      return false;
    }
    if (r.range_m > kMaxRangeM) {
      error = where(csv) + "column 'range_m': " + fmt(r.range_m) + " is beyond 1 km";
      return false;
    }
    rec.uwb.push_back(r);
  }
  if (!error.empty()) return false;
  if (rec.uwb.empty()) {
    error = path + ": no data rows";
    return false;
  }
  return true;
}

bool read_reference(const std::string& path, TagRecording& rec, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  std::vector<int> c;
  if (!check_header(csv, {"t_s", "x_m", "y_m", "z_m"}, {}, c, error)) return false;
  std::vector<double> row;
  double prev = -std::numeric_limits<double>::infinity();
  rec.reference.clear();
  while (csv.next(row, error)) {
    if (!finite_fields(csv, row, c, 1, error)) return false;
    TagRefRow r;
    r.t_s = row[static_cast<std::size_t>(c[0])];
    if (!check_time(csv, r.t_s, prev, true, error)) return false;
    int missing = 0;
    for (int k = 1; k < 4; ++k) {
      const double v = row[static_cast<std::size_t>(c[static_cast<std::size_t>(k)])];
      if (std::isnan(v)) ++missing;
      r.p_nav_m(k - 1) = v;
    }
    if (missing == 3) continue;  // a tracking gap
    if (!finite_fields(csv, row, c, 4, error)) return false;
    rec.reference.push_back(r);
  }
  if (!error.empty()) return false;
  rec.has_reference = true;
  return true;
}

bool read_tag_json(const std::string& path, TagRecording& rec, std::string& error) {
  if (!Json::parse_file(path, rec.tag_json, error)) return false;
  if (!rec.tag_json.is_object()) {
    error = path + ": not a JSON object";
    return false;
  }
  rec.has_tag_json = true;
  const Json* reg = rec.tag_json.find("registration");
  const Json* rb = reg != nullptr ? reg->find("range_bias_m") : nullptr;
  if (rb == nullptr) return true;
  if (!rb->is_object()) {
    error = path + ": 'registration.range_bias_m' must be an object {\"ID\": bias_m}";
    return false;
  }
  rec.range_bias_m.assign(rec.anchors.size(), 0.0);
  for (const auto& [key, val] : rb->members()) {
    long long id = -1;
    int k = -1;
    if (!key.empty() && key.size() <= 5 &&
        key.find_first_not_of("0123456789") == std::string::npos &&
        (key.size() == 1 || key[0] != '0')) {
      id = std::stoll(key);
      if (id <= 65535) k = tag_anchor_index(rec.anchors, static_cast<int>(id));
    }
    if (k < 0) {
      error = path + ": 'registration.range_bias_m': '" + key + "' is not an id of anchors.csv";
      return false;
    }
    if (!val.is_number() || !std::isfinite(val.as_number()) || std::abs(val.as_number()) > 10.0) {
      error = path + ": 'registration.range_bias_m." + key + "' must be a number within 10 m";
      return false;
    }
    rec.range_bias_m[static_cast<std::size_t>(k)] = val.as_number();
  }
  rec.has_range_bias = true;
  return true;
}

}  // namespace

int tag_anchor_index(const std::vector<TagAnchor>& anchors, int id) {
  for (std::size_t i = 0; i < anchors.size(); ++i)
    if (anchors[i].id == id) return static_cast<int>(i);
  return -1;
}

bool read_tag_recording(const std::string& dir, TagRecording& rec, std::string& error) {
  rec = TagRecording{};
  error.clear();
  if (!read_anchors(dir + "/anchors.csv", rec.anchors, error) ||
      !read_imu(dir + "/imu_tag.csv", rec, error) || !read_uwb(dir + "/uwb_tag.csv", rec, error))
    return false;
  const std::string ref = dir + "/reference.csv";
  if (std::filesystem::exists(ref) && !read_reference(ref, rec, error)) return false;
  const std::string js = dir + "/tag.json";
  if (std::filesystem::exists(js) && !read_tag_json(js, rec, error)) return false;
  return true;
}

}  // namespace bracelet::hostsim
