#include "sim/recording.hpp"

#include "io/text_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "bracelet/dw1000/twr.hpp"
#include "io/csv.hpp"
#include "uwb/anchor_check.hpp"

namespace bracelet::hostsim {

namespace {

std::string fmt(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

Json vec_json(const Eigen::Vector3d& v) {
  Json a = Json::array();
  for (int i = 0; i < 3; ++i) a.push(Json::number(v(i)));
  return a;
}

bool write_text(const std::string& path, const std::string& text, std::string& error) {
  std::ofstream f(path, std::ios::binary);
  if (!f) {
    error = path + ": cannot write";
    return false;
  }
  f << text;
  if (!f) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

bool write_imu(const std::string& path, const std::vector<RecImuRow>& rows, std::string& error) {
  std::string s = "t_s,gx,gy,gz,ax,ay,az,mx,my,mz\n";
  s.reserve(rows.size() * 120);
  for (const RecImuRow& r : rows) {
    s += fmt(r.t_s);
    for (const Eigen::Vector3d* v : {&r.gyr_rad_s, &r.acc_m_s2, &r.mag_uT})
      for (int i = 0; i < 3; ++i) s += "," + fmt((*v)(i));
    s += "\n";
  }
  return write_text(path, s, error);
}

bool write_uwb(const std::string& path, const std::vector<RecRangeRow>& rows, std::string& error) {
  std::string s = "t_s,anchor,range_m\n";
  for (const RecRangeRow& r : rows)
    s += fmt(r.t_s) + "," + std::to_string(r.anchor) + "," + fmt(r.range_m) + "\n";
  return write_text(path, s, error);
}

// Column indices of `names` in the reader's header; error names the file and the missing column.
bool columns(const CsvReader& csv, const std::vector<std::string>& names, std::vector<int>& idx,
             std::string& error) {
  idx.clear();
  for (const std::string& n : names) {
    const int c = csv.column(n);
    if (c < 0) {
      error = csv.path() + ":" + std::to_string(csv.line()) + ": header has no column '" + n + "'";
      return false;
    }
    idx.push_back(c);
  }
  return true;
}

std::string where(const CsvReader& csv) {
  return csv.path() + ":" + std::to_string(csv.line()) + ": ";
}

bool finite_row(const CsvReader& csv, const std::vector<double>& row, const std::vector<int>& idx,
                const std::vector<std::string>& names, std::string& error) {
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (!std::isfinite(row[idx[i]])) {
      error = where(csv) + "column '" + names[i] + "' is not a finite number";
      return false;
    }
  }
  return true;
}

// Time stamps strictly increasing (IMU, reference) or non-decreasing (ranges).
bool check_time(const CsvReader& csv, double t, double& prev, bool strict, std::string& error) {
  if (strict ? !(t > prev) : !(t >= prev)) {
    error = where(csv) + "t_s " + fmt(t) + " is not after the previous row's " + fmt(prev);
    return false;
  }
  prev = t;
  return true;
}

bool read_imu(const std::string& path, std::vector<RecImuRow>& out, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  const std::vector<std::string> names = {"t_s", "gx", "gy", "gz", "ax",
                                          "ay",  "az", "mx", "my", "mz"};
  std::vector<int> c;
  if (!columns(csv, names, c, error)) return false;
  std::vector<double> row;
  double prev = -INFINITY;
  out.clear();
  while (csv.next(row, error)) {
    if (!finite_row(csv, row, c, names, error)) return false;
    RecImuRow r;
    r.t_s = row[c[0]];
    if (!check_time(csv, r.t_s, prev, true, error)) return false;
    r.gyr_rad_s = Eigen::Vector3d(row[c[1]], row[c[2]], row[c[3]]);
    r.acc_m_s2 = Eigen::Vector3d(row[c[4]], row[c[5]], row[c[6]]);
    r.mag_uT = Eigen::Vector3d(row[c[7]], row[c[8]], row[c[9]]);
    out.push_back(r);
  }
  if (!error.empty()) return false;
  if (out.empty()) {
    error = path + ": no data rows";
    return false;
  }
  return true;
}

bool read_uwb(const std::string& path, const std::vector<RecAnchor>& anchors,
              std::vector<RecRangeRow>& out, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  const std::vector<std::string> names = {"t_s", "anchor", "range_m"};
  std::vector<int> c;
  if (!columns(csv, names, c, error)) return false;
  std::vector<double> row;
  double prev = -INFINITY;
  out.clear();
  while (csv.next(row, error)) {
    if (!finite_row(csv, row, c, names, error)) return false;
    RecRangeRow r;
    r.t_s = row[c[0]];
    if (!check_time(csv, r.t_s, prev, false, error)) return false;
    const double a = row[c[1]];
    r.anchor = static_cast<int>(std::lround(a));
    bool known = false;
    for (const RecAnchor& an : anchors) known = known || an.id == r.anchor;
    if (a != static_cast<double>(r.anchor) || !known) {
      error = where(csv) + "anchor '" + fmt(a) + "' is not an id of anchors.csv";
      return false;
    }
    r.range_m = row[c[2]];
    if (r.range_m < 0) {
      error = where(csv) + "range_m " + fmt(r.range_m) + " is negative";
      return false;
    }
    if (r.range_m > dw1000::TagParams{}.max_range_m) {  // what the DS-TWR tag would take
      error = where(csv) + "range_m " + fmt(r.range_m) + " is beyond " +
              fmt(dw1000::TagParams{}.max_range_m) + " m";
      return false;
    }
    out.push_back(r);
  }
  return error.empty();
}

bool read_anchors(const std::string& path, std::vector<RecAnchor>& out, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  const std::vector<std::string> names = {"id", "x_m", "y_m", "z_m"};
  std::vector<int> c;
  if (!columns(csv, names, c, error)) return false;
  std::vector<double> row;
  out.clear();
  while (csv.next(row, error)) {
    if (!finite_row(csv, row, c, names, error)) return false;
    RecAnchor a;
    a.id = static_cast<int>(std::lround(row[c[0]]));
    if (row[c[0]] != static_cast<double>(a.id) || a.id < 1) {
      error = where(csv) + "id '" + fmt(row[c[0]]) + "' is not a positive integer";
      return false;
    }
    for (const RecAnchor& b : out) {
      if (b.id == a.id) {
        error = where(csv) + "anchor id " + std::to_string(a.id) + " appears twice";
        return false;
      }
    }
    a.p_nav_m = Eigen::Vector3d(row[c[1]], row[c[2]], row[c[3]]);
    out.push_back(a);
  }
  if (!error.empty()) return false;
  if (out.size() < 4) {
    error = path + ": " + std::to_string(out.size()) + " anchors, at least 4 needed";
    return false;
  }
  std::vector<Eigen::Vector3d> p;
  for (const RecAnchor& a : out) p.push_back(a.p_nav_m);
  return check_anchor_geometry(p, path, error);
}

bool read_reference(const std::string& path, std::vector<RecRefRow>& out, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  const std::vector<std::string> names = {"t_s",   "ua_x",  "ua_y",  "ua_z",  "ua_qw",
                                          "ua_qx", "ua_qy", "ua_qz", "fa_x",  "fa_y",
                                          "fa_z",  "fa_qw", "fa_qx", "fa_qy", "fa_qz"};
  std::vector<int> c;
  if (!columns(csv, names, c, error)) return false;
  std::vector<double> row;
  double prev = -INFINITY;
  out.clear();
  while (csv.next(row, error)) {
    if (!finite_row(csv, row, c, names, error)) return false;
    RecRefRow r;
    r.t_s = row[c[0]];
    if (!check_time(csv, r.t_s, prev, true, error)) return false;
    r.p_ua_m = Eigen::Vector3d(row[c[1]], row[c[2]], row[c[3]]);
    r.q_nav_ua = Eigen::Vector4d(row[c[4]], row[c[5]], row[c[6]], row[c[7]]);
    r.p_fa_m = Eigen::Vector3d(row[c[8]], row[c[9]], row[c[10]]);
    r.q_nav_fa = Eigen::Vector4d(row[c[11]], row[c[12]], row[c[13]], row[c[14]]);
    for (const Eigen::Vector4d* q : {&r.q_nav_ua, &r.q_nav_fa}) {
      if (std::abs(q->norm() - 1.0) > 1e-3) {
        error = where(csv) + "quaternion norm " + fmt(q->norm()) + " is not 1";
        return false;
      }
    }
    out.push_back(r);
  }
  return error.empty();
}

bool json_vec3(const Json& obj, const std::string& key, const std::string& ctx, Eigen::Vector3d& v,
               std::string& error) {
  const Json* j = obj.find(key);
  if (!j || !j->is_array() || j->items().size() != 3) {
    error = ctx + ": '" + key + "' must be an array of 3 numbers";
    return false;
  }
  for (int i = 0; i < 3; ++i) {
    const Json& e = j->items()[static_cast<std::size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.as_number())) {
      error = ctx + ": '" + key + "'[" + std::to_string(i) + "] is not a finite number";
      return false;
    }
    v(i) = e.as_number();
  }
  return true;
}

bool json_positive(const Json& obj, const std::string& key, const std::string& ctx, double& v,
                   std::string& error) {
  const Json* j = obj.find(key);
  if (!j || !j->is_number() || !(j->as_number() > 0) || !std::isfinite(j->as_number())) {
    error = ctx + ": '" + key + "' must be a positive number";
    return false;
  }
  v = j->as_number();
  return true;
}

// arm.json's numbers against the body they describe (segment lengths 0.05-1 m, a unit or tag at
// most 0.5 m from its joint or unit, the shoulder within 1 km of the origin): a length of 1e300
// gave an infinite RMSE. The error names the file and the key.
bool check_arm_ranges(const kernels::ArmParams<double>& a, const std::string& path,
                      std::string& error) {
  auto bad = [&](const std::string& key, const std::string& value, const char* range) {
    error = path + ": '" + key + "' = " + value + " is outside " + range;
    return false;
  };
  for (const auto& [key, v] :
       {std::pair<const char*, double>{"upper_arm_length_m", a.upper_arm_length_m},
        {"forearm_length_m", a.forearm_length_m}})
    if (!(v >= 0.05 && v <= 1.0)) return bad(key, fmt(v), "0.05..1 m");
  const std::pair<const char*, const Eigen::Vector3d*> offsets[] = {
      {"units.upper_arm.offset_m", &a.upper_arm.offset_m},
      {"units.upper_arm.tag_offset_m", &a.upper_arm.tag_offset_m},
      {"units.forearm.offset_m", &a.forearm.offset_m},
      {"units.forearm.tag_offset_m", &a.forearm.tag_offset_m}};
  auto vec = [](const Eigen::Vector3d& v) {
    return "[" + fmt(v.x()) + ", " + fmt(v.y()) + ", " + fmt(v.z()) + "]";
  };
  for (const auto& [key, v] : offsets)
    if (!(v->norm() <= 0.5)) return bad(key, vec(*v), "a length of 0.5 m");
  if (!(a.shoulder_nav_m.norm() <= 1000.0))
    return bad("shoulder_nominal_m", vec(a.shoulder_nav_m), "1 km of the origin");
  return true;
}

bool read_arm(const std::string& path, Recording& rec, std::string& error) {
  Json j;
  if (!Json::parse_file(path, j, error)) return false;
  if (!j.is_object()) {
    error = path + ": top level must be an object";
    return false;
  }
  auto& a = rec.arm;
  if (!json_vec3(j, "shoulder_nominal_m", path, a.shoulder_nav_m, error) ||
      !json_positive(j, "upper_arm_length_m", path, a.upper_arm_length_m, error) ||
      !json_positive(j, "forearm_length_m", path, a.forearm_length_m, error))
    return false;
  const Json* units = j.find("units");
  if (!units || !units->is_object()) {
    error = path + ": 'units' must be an object with 'upper_arm' and 'forearm'";
    return false;
  }
  for (const char* name : {"upper_arm", "forearm"}) {
    const Json* u = units->find(name);
    const std::string ctx = path + ": units." + name;
    if (!u || !u->is_object()) {
      error = ctx + " is missing";
      return false;
    }
    auto& m = std::string(name) == "upper_arm" ? a.upper_arm : a.forearm;
    if (!json_vec3(*u, "offset_m", ctx, m.offset_m, error) ||
        !json_vec3(*u, "tag_offset_m", ctx, m.tag_offset_m, error))
      return false;
  }
  if (!check_arm_ranges(a, path, error)) return false;
  const bool has_j1 = j.find("elbow_axis_ua") != nullptr,
             has_j2 = j.find("pronation_axis_fa") != nullptr;
  if (has_j1 != has_j2) {
    error = path + ": 'elbow_axis_ua' and 'pronation_axis_fa' go together (one is missing)";
    return false;
  }
  if (has_j1) {
    for (const char* key : {"elbow_axis_ua", "pronation_axis_fa"}) {
      Eigen::Vector3d v;
      if (!json_vec3(j, key, path, v, error)) return false;
      if (!(v.norm() > 0.5 && v.norm() < 2.0)) {
        error = path + ": '" + key + "' must be a unit vector (its norm is " + fmt(v.norm()) + ")";
        return false;
      }
      (std::string(key) == "elbow_axis_ua" ? rec.elbow_axis_ua : rec.pronation_axis_fa) =
          v.normalized();
    }
    rec.has_axes = true;
  }
  const Json* still = j.find("still_s");
  if (still != nullptr &&
      (!still->is_number() || !(still->as_number() >= 0) || !(still->as_number() < 3600))) {
    error = path + ": 'still_s' must be a number of seconds in [0, 3600)";
    return false;
  }
  rec.arm_extra = Json::object();
  for (const auto& kv : j.members()) {
    if (kv.first != "shoulder_nominal_m" && kv.first != "upper_arm_length_m" &&
        kv.first != "forearm_length_m" && kv.first != "units" && kv.first != "elbow_axis_ua" &&
        kv.first != "pronation_axis_fa")
      rec.arm_extra.set(kv.first, kv.second);
  }
  return true;
}

bool write_anchors_arm(const std::string& dir, const Recording& rec, std::string& error) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    error = dir + ": cannot create directory: " + ec.message();
    return false;
  }
  std::string s = "id,x_m,y_m,z_m\n";
  for (const RecAnchor& a : rec.anchors)
    s += std::to_string(a.id) + "," + fmt(a.p_nav_m.x()) + "," + fmt(a.p_nav_m.y()) + "," +
         fmt(a.p_nav_m.z()) + "\n";
  if (!write_text(dir + "/anchors.csv", s, error)) return false;

  Json arm = Json::object();
  arm.set("shoulder_nominal_m", vec_json(rec.arm.shoulder_nav_m));
  arm.set("upper_arm_length_m", Json::number(rec.arm.upper_arm_length_m));
  arm.set("forearm_length_m", Json::number(rec.arm.forearm_length_m));
  Json units = Json::object();
  for (const char* name : {"upper_arm", "forearm"}) {
    const auto& m = std::string(name) == "upper_arm" ? rec.arm.upper_arm : rec.arm.forearm;
    Json u = Json::object();
    u.set("offset_m", vec_json(m.offset_m));
    u.set("tag_offset_m", vec_json(m.tag_offset_m));
    units.set(name, u);
  }
  arm.set("units", units);
  if (rec.has_axes) {
    arm.set("elbow_axis_ua", vec_json(rec.elbow_axis_ua));
    arm.set("pronation_axis_fa", vec_json(rec.pronation_axis_fa));
  }
  if (rec.arm_extra.is_object())
    for (const auto& kv : rec.arm_extra.members()) arm.set(kv.first, kv.second);
  return write_text(dir + "/arm.json", arm.dump(2) + "\n", error);
}

bool write_reference(const std::string& path, const Recording& rec, std::string& error) {
  std::string r =
      "t_s,ua_x,ua_y,ua_z,ua_qw,ua_qx,ua_qy,ua_qz,fa_x,fa_y,fa_z,fa_qw,fa_qx,fa_qy,fa_qz\n";
  r.reserve(rec.reference.size() * 200);
  for (const RecRefRow& x : rec.reference) {
    r += fmt(x.t_s);
    for (int i = 0; i < 3; ++i) r += "," + fmt(x.p_ua_m(i));
    for (int i = 0; i < 4; ++i) r += "," + fmt(x.q_nav_ua(i));
    for (int i = 0; i < 3; ++i) r += "," + fmt(x.p_fa_m(i));
    for (int i = 0; i < 4; ++i) r += "," + fmt(x.q_nav_fa(i));
    r += "\n";
  }
  return write_text_file(path, r, error);
}

}  // namespace

bool write_recording(const std::string& dir, const Recording& rec, std::string& error) {
  if (!write_anchors_arm(dir, rec, error)) return false;
  if (!write_imu(dir + "/imu_upper_arm.csv", rec.imu_ua, error) ||
      !write_imu(dir + "/imu_forearm.csv", rec.imu_fa, error) ||
      !write_uwb(dir + "/uwb_upper_arm.csv", rec.uwb_ua, error) ||
      !write_uwb(dir + "/uwb_forearm.csv", rec.uwb_fa, error))
    return false;
  return rec.reference.empty() || write_reference(dir + "/reference.csv", rec, error);
}

bool write_recording_meta(const std::string& dir, const Recording& rec, std::string& error) {
  return write_anchors_arm(dir, rec, error) &&
         (rec.reference.empty() || write_reference(dir + "/reference.csv.xz", rec, error));
}

bool read_recording(const std::string& dir, Recording& rec, std::string& error) {
  rec = Recording{};
  if (!read_anchors(dir + "/anchors.csv", rec.anchors, error) ||
      !read_arm(dir + "/arm.json", rec, error) ||
      !read_imu(dir + "/imu_upper_arm.csv", rec.imu_ua, error) ||
      !read_imu(dir + "/imu_forearm.csv", rec.imu_fa, error) ||
      !read_uwb(dir + "/uwb_upper_arm.csv", rec.anchors, rec.uwb_ua, error) ||
      !read_uwb(dir + "/uwb_forearm.csv", rec.anchors, rec.uwb_fa, error))
    return false;
  return read_reference_if_there(dir, rec, error);
}

bool read_reference_if_there(const std::string& dir, Recording& rec, std::string& error) {
  for (const char* name : {"/reference.csv", "/reference.csv.xz"}) {
    const std::string ref = dir + name;
    if (std::filesystem::exists(ref)) return read_reference(ref, rec.reference, error);
  }
  return true;
}

bool read_recording_meta(const std::string& dir, Recording& rec, std::string& error) {
  rec = Recording{};
  return read_anchors(dir + "/anchors.csv", rec.anchors, error) &&
         read_arm(dir + "/arm.json", rec, error) && read_reference_if_there(dir, rec, error);
}

bool check_imu_streams_paired(const Recording& rec, std::string& error) {
  if (rec.imu_ua.empty() || rec.imu_ua.size() != rec.imu_fa.size()) {
    error = "imu_upper_arm.csv and imu_forearm.csv must have the same, non-zero number of rows";
    return false;
  }
  for (std::size_t i = 0; i < rec.imu_ua.size(); ++i) {
    if (std::abs(rec.imu_ua[i].t_s - rec.imu_fa[i].t_s) > 1e-6) {
      error =
          "imu_forearm.csv:" + std::to_string(i + 2) + ": t_s differs from imu_upper_arm.csv's row";
      return false;
    }
  }
  return true;
}

Eigen::Vector3d imu_start_mean(const std::vector<RecImuRow>& rows, double window_s,
                               ImuField field) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  int n = 0;
  for (const RecImuRow& r : rows) {
    if (r.t_s - rows.front().t_s > window_s && n > 0) break;
    s += field == ImuField::kGyr ? r.gyr_rad_s : field == ImuField::kAcc ? r.acc_m_s2 : r.mag_uT;
    ++n;
  }
  return s / std::max(n, 1);
}

}  // namespace bracelet::hostsim
