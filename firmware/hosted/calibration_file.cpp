#include "bracelet/hosted/calibration_file.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <set>

#include "bracelet/hosted/json.hpp"

namespace bracelet::hosted {

namespace {

constexpr const char* kFormatName = "bracelet-calibration";

/// Reads one JSON object's members against a list of known keys; errors name `path.key`.
class Fields {
 public:
  Fields(const Json& obj, std::string path, const std::string& name, std::string& error)
      : obj_(obj), path_(std::move(path)), name_(name), error_(error) {}

  bool only(std::initializer_list<const char*> known) {
    if (!obj_.is_object()) return fail(path_, "is not an object");
    std::set<std::string> k(known.begin(), known.end());
    for (const auto& m : obj_.members()) {
      if (!k.count(m.first)) {
        std::string list;
        for (const char* s : known) list += std::string(list.empty() ? "" : ", ") + s;
        return fail(key(m.first), "unknown key (known: " + list + ")");
      }
    }
    return true;
  }
  bool has(const char* k) const { return obj_.find(k) != nullptr; }
  bool number(const char* k, double& out, bool required, double lo = -INFINITY,
              double hi = INFINITY) {
    const Json* v = obj_.find(k);
    if (!v) return !required || fail(key(k), "missing");
    if (!v->is_number() || !std::isfinite(v->as_number())) return fail(key(k), "is not a number");
    if (!(v->as_number() >= lo && v->as_number() <= hi)) {
      return fail(key(k),
                  "is " + fmt(v->as_number()) + ", outside [" + fmt(lo) + ", " + fmt(hi) + "]");
    }
    out = v->as_number();
    return true;
  }
  bool count(const char* k, std::uint64_t& out) {
    double d = 0;
    if (!number(k, d, false, 0, 1e15)) return false;
    if (!has(k)) return true;
    if (d != std::floor(d)) return fail(key(k), "is not a whole number");
    out = static_cast<std::uint64_t>(d);
    return true;
  }
  bool vec3(const char* k, double (&out)[3], bool required) {
    const Json* v = obj_.find(k);
    if (!v) return !required || fail(key(k), "missing");
    return row(*v, key(k), out);
  }
  bool mat3(const char* k, double (&out)[3][3], bool required) {
    const Json* v = obj_.find(k);
    if (!v) return !required || fail(key(k), "missing");
    if (!v->is_array() || v->items().size() != 3) {
      return fail(key(k), "is not three rows of three numbers");
    }
    for (int i = 0; i < 3; ++i) {
      if (!row(v->items()[static_cast<std::size_t>(i)], key(k) + " row " + std::to_string(i + 1),
               out[i])) {
        return false;
      }
    }
    return true;
  }
  bool text(const char* k, std::string& out) {
    const Json* v = obj_.find(k);
    if (!v) return true;
    if (!v->is_string()) return fail(key(k), "is not a string");
    out = v->as_string();
    return true;
  }
  const Json* get(const char* k) const { return obj_.find(k); }
  bool fail(const std::string& where, const std::string& what) {
    error_ = name_ + ": " + where + ": " + what;
    return false;
  }
  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }

 private:
  static std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
  }
  bool row(const Json& v, const std::string& where, double (&out)[3]) {
    if (!v.is_array() || v.items().size() != 3) {
      return fail(where, "has " + std::to_string(v.is_array() ? v.items().size() : 0) +
                             " numbers, 3 needed");
    }
    for (int i = 0; i < 3; ++i) {
      const Json& x = v.items()[static_cast<std::size_t>(i)];
      if (!x.is_number() || !std::isfinite(x.as_number())) {
        return fail(where, "item " + std::to_string(i + 1) + " is not a number");
      }
      out[i] = x.as_number();
    }
    return true;
  }
  const Json& obj_;
  std::string path_;
  const std::string& name_;
  std::string& error_;
};

double det3(const double (&m)[3][3]) {
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

Json arr3(const double (&v)[3]) {
  Json a = Json::array();
  for (double x : v) a.push(Json::number(x));
  return a;
}

std::string join3(const float* v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.9g,%.9g,%.9g", static_cast<double>(v[0]), static_cast<double>(v[1]),
                static_cast<double>(v[2]));
  return b;
}

bool parse_floats(const std::string& s, float* out, int n) {
  std::size_t pos = 0;
  for (int i = 0; i < n; ++i) {
    const std::size_t end = s.find(',', pos);
    const bool last = i == n - 1;
    if (last != (end == std::string::npos)) return false;
    const std::string item = s.substr(pos, last ? std::string::npos : end - pos);
    if (item.empty()) return false;
    char* e = nullptr;
    const double v = std::strtod(item.c_str(), &e);
    if (*e != '\0' || !std::isfinite(v)) return false;
    out[i] = static_cast<float>(v);
    pos = end + 1;
  }
  return true;
}

}  // namespace

bool parse_calibration(const std::string& text, const std::string& name, CalibrationFile& out,
                       std::string& error) {
  Json root;
  if (!Json::parse(text, name, root, error)) return false;
  CalibrationFile c;
  Fields top(root, "", name, error);
  if (!top.only({"format", "version", "sensor", "date", "source", "frame", "mag", "gyro", "acc"})) {
    return false;
  }
  std::string format;
  if (!top.text("format", format)) return false;
  if (top.has("format") && format != kFormatName) {
    return top.fail("format", "'" + format + "' is not " + kFormatName);
  }
  double version = 0;
  if (!top.number("version", version, true)) return false;
  if (version != kCalibrationVersion) {
    char v[32];
    std::snprintf(v, sizeof v, "%g", version);
    return top.fail("version", std::string("version ") + v + " not supported (this build reads " +
                                   std::to_string(kCalibrationVersion) + ")");
  }
  std::string frame;
  if (!top.text("sensor", c.sensor) || !top.text("date", c.date) || !top.text("source", c.source) ||
      !top.text("frame", frame)) {
    return false;
  }
  if (const Json* m = top.get("mag")) {
    Fields f(*m, "mag", name, error);
    MagCalibrationEntry& e = c.mag;
    if (!f.only({"hard_iron_uT", "soft_iron", "field_uT", "residual_uT", "coverage", "samples",
                 "used"}) ||
        !f.vec3("hard_iron_uT", e.hard_iron_uT, true) || !f.mat3("soft_iron", e.soft_iron, true) ||
        !f.number("field_uT", e.field_uT, true, 1e-3, 1e4) ||
        !f.number("residual_uT", e.residual_uT, true, 0, 1e4) ||
        !f.number("coverage", e.coverage, false, 0, 1) || !f.count("samples", e.samples) ||
        !f.count("used", e.used)) {
      return false;
    }
    if (!(det3(e.soft_iron) > 1e-6)) {
      return f.fail("mag.soft_iron", "determinant " + std::to_string(det3(e.soft_iron)) +
                                         " (a soft iron has a positive determinant)");
    }
    c.has_mag = true;
  }
  if (const Json* g = top.get("gyro")) {
    Fields f(*g, "gyro", name, error);
    if (!f.only({"bias_rad_s", "std_rad_s", "samples"}) ||
        !f.vec3("bias_rad_s", c.gyro.bias_rad_s, true) ||
        !f.vec3("std_rad_s", c.gyro.std_rad_s, false) || !f.count("samples", c.gyro.samples)) {
      return false;
    }
    c.has_gyro = true;
  }
  if (const Json* a = top.get("acc")) {
    Fields f(*a, "acc", name, error);
    double poses = 0;
    if (!f.only({"offset_m_s2", "scale", "residual_m_s2", "poses"}) ||
        !f.vec3("offset_m_s2", c.acc.offset_m_s2, true) || !f.vec3("scale", c.acc.scale, true) ||
        !f.number("residual_m_s2", c.acc.residual_m_s2, false, 0, 1e3) ||
        !f.number("poses", poses, false, 0, 1e6)) {
      return false;
    }
    for (double s : c.acc.scale) {
      if (!(s > 0)) return f.fail("acc.scale", "a scale is not positive");
    }
    c.acc.poses = static_cast<int>(poses);
    c.has_acc = true;
  }
  out = c;
  return true;
}

bool load_calibration(const std::string& path, CalibrationFile& out, std::string& error) {
  std::ifstream f(path);
  if (!f) {
    error = path + ": cannot open";
    return false;
  }
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return parse_calibration(text, path, out, error);
}

std::string format_calibration(const CalibrationFile& c) {
  Json root = Json::object();
  root.set("format", Json::string(kFormatName));
  root.set("version", Json::number(kCalibrationVersion));
  root.set("sensor", Json::string(c.sensor));
  root.set("date", Json::string(c.date));
  root.set("source", Json::string(c.source));
  root.set("frame", Json::string("MPU-9250 accel/gyro frame (magnetometer remapped into it), SI"));
  if (c.has_mag) {
    const MagCalibrationEntry& e = c.mag;
    Json m = Json::object();
    m.set("hard_iron_uT", arr3(e.hard_iron_uT));
    Json w = Json::array();
    for (const auto& r : e.soft_iron) w.push(arr3(r));
    m.set("soft_iron", std::move(w));
    m.set("field_uT", Json::number(e.field_uT));
    m.set("residual_uT", Json::number(e.residual_uT));
    if (e.coverage >= 0) m.set("coverage", Json::number(e.coverage));
    m.set("samples", Json::number(static_cast<double>(e.samples)));
    m.set("used", Json::number(static_cast<double>(e.used)));
    root.set("mag", std::move(m));
  }
  if (c.has_gyro) {
    Json g = Json::object();
    g.set("bias_rad_s", arr3(c.gyro.bias_rad_s));
    g.set("std_rad_s", arr3(c.gyro.std_rad_s));
    g.set("samples", Json::number(static_cast<double>(c.gyro.samples)));
    root.set("gyro", std::move(g));
  }
  if (c.has_acc) {
    Json a = Json::object();
    a.set("offset_m_s2", arr3(c.acc.offset_m_s2));
    a.set("scale", arr3(c.acc.scale));
    a.set("residual_m_s2", Json::number(c.acc.residual_m_s2));
    a.set("poses", Json::number(c.acc.poses));
    root.set("acc", std::move(a));
  }
  return root.dump(2) + "\n";
}

bool save_calibration(const std::string& path, const CalibrationFile& c, std::string& error) {
  std::ofstream f(path);
  f << format_calibration(c);
  f.close();
  if (!f) {
    error = path + ": cannot write";
    return false;
  }
  return true;
}

CalibrationFile merge_calibration(const CalibrationFile& base, const CalibrationFile& update) {
  CalibrationFile c = base;
  c.sensor = update.sensor;
  c.date = update.date;
  c.source = update.source;
  if (update.has_mag) c.has_mag = true, c.mag = update.mag;
  if (update.has_gyro) c.has_gyro = true, c.gyro = update.gyro;
  if (update.has_acc) c.has_acc = true, c.acc = update.acc;
  return c;
}

drivers::mpu9250::Calibration to_driver(const CalibrationFile& c) {
  drivers::mpu9250::Calibration d;
  for (int i = 0; i < 3; ++i) {
    if (c.has_gyro) d.gyro_bias_rad_s[i] = static_cast<float>(c.gyro.bias_rad_s[i]);
    if (c.has_acc) {
      d.accel_offset_m_s2[i] = static_cast<float>(c.acc.offset_m_s2[i]);
      d.accel_scale[i] = static_cast<float>(c.acc.scale[i]);
    }
    if (c.has_mag) {
      d.mag_hard_iron_uT[i] = static_cast<float>(c.mag.hard_iron_uT[i]);
      for (int j = 0; j < 3; ++j) d.mag_soft_iron[i][j] = static_cast<float>(c.mag.soft_iron[i][j]);
    }
  }
  return d;
}

std::string sensor_id_from_chip(std::uint8_t who_am_i, const std::uint8_t asa[3]) {
  char b[40];
  const char* chip = who_am_i == 0x71 ? "mpu9250" : who_am_i == 0x73 ? "mpu9255" : nullptr;
  if (chip) {
    std::snprintf(b, sizeof b, "%s-asa-%02x%02x%02x", chip, asa[0], asa[1], asa[2]);
  } else {
    std::snprintf(b, sizeof b, "mpu%02x-asa-%02x%02x%02x", who_am_i, asa[0], asa[1], asa[2]);
  }
  return b;
}

std::string utc_now_iso8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::vector<std::pair<std::string, std::string>> calibration_trace_settings(
    const drivers::mpu9250::Calibration& c, const std::string& sensor) {
  std::vector<std::pair<std::string, std::string>> kv;
  if (!sensor.empty()) kv.emplace_back("sensor", sensor);
  kv.emplace_back("gyro_bias_rad_s", join3(c.gyro_bias_rad_s));
  kv.emplace_back("acc_offset_m_s2", join3(c.accel_offset_m_s2));
  kv.emplace_back("acc_scale", join3(c.accel_scale));
  kv.emplace_back("mag_hard_iron_uT", join3(c.mag_hard_iron_uT));
  kv.emplace_back("mag_soft_iron", join3(c.mag_soft_iron[0]) + "," + join3(c.mag_soft_iron[1]) +
                                       "," + join3(c.mag_soft_iron[2]));
  return kv;
}

std::string calibration_trace_text(const drivers::mpu9250::Calibration& c,
                                   const std::string& sensor) {
  std::string s;
  for (const auto& kv : calibration_trace_settings(c, sensor)) {
    s += (s.empty() ? "" : " ") + kv.first + "=" + kv.second;
  }
  return s;
}

bool parse_calibration_trace_settings(const std::vector<std::pair<std::string, std::string>>& kv,
                                      const std::string& where, drivers::mpu9250::Calibration& out,
                                      std::string& sensor, std::string& error) {
  drivers::mpu9250::Calibration c;
  struct Item {
    const char* key;
    float* dst;
    int n;
    bool seen;
  };
  Item items[] = {{"gyro_bias_rad_s", c.gyro_bias_rad_s, 3, false},
                  {"acc_offset_m_s2", c.accel_offset_m_s2, 3, false},
                  {"acc_scale", c.accel_scale, 3, false},
                  {"mag_hard_iron_uT", c.mag_hard_iron_uT, 3, false},
                  {"mag_soft_iron", &c.mag_soft_iron[0][0], 9, false}};
  sensor.clear();
  for (const auto& [k, v] : kv) {
    if (k == "sensor") {
      sensor = v;
      continue;
    }
    Item* it = nullptr;
    for (Item& i : items) {
      if (k == i.key) it = &i;
    }
    if (!it) {
      error = where + ": unknown calibration setting \"" + k + "\"";
      return false;
    }
    if (!parse_floats(v, it->dst, it->n)) {
      error = where + ": calibration setting " + k + "=\"" + v + "\" is not " +
              std::to_string(it->n) + " comma-separated numbers";
      return false;
    }
    it->seen = true;
  }
  for (const Item& i : items) {
    if (!i.seen) {
      error = where + ": calibration line without " + i.key;
      return false;
    }
  }
  out = c;
  return true;
}

}  // namespace bracelet::hosted
