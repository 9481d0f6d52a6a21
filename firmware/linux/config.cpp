#include "bracelet/linux/config.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <set>
#include <sstream>

#include "bracelet/app/arm_node.hpp"
#include "bracelet/app/best_settings.hpp"
#include "bracelet/hal/text/number.hpp"
#include "bracelet/hal/text/text_file.hpp"
#include "bracelet/hosted/record_json.hpp"
#include "bracelet/kernels/uwb_geometry.hpp"

namespace bracelet::linux_node {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// Decimal without a leading zero, or hex with 0x (hal/text): strtoul's base 0 read "017" as 15.
bool to_ulong(const std::string& v, unsigned long max, unsigned long& out) {
  std::uint64_t x = 0;
  if (!hal::text::parse_uint_dec_or_hex(v.c_str(), max, x)) return false;
  out = static_cast<unsigned long>(x);
  return true;
}

bool leading_zero(const std::string& v) {
  return v.size() > 1 && v[0] == '0' && v[1] >= '0' && v[1] <= '9';
}

// Strict decimal, finite (hal/text): no hex, no inf or nan.
bool to_double(const std::string& v, double& out) {
  return hal::text::parse_number(v.c_str(), out);
}

// The [anchors] geometry (kernels/uwb_geometry.hpp): coincident or collinear is an error, coplanar
// a warning in c.warnings.
bool check_anchors(NodeConfig& c, const std::string& source, std::string& error) {
  if (c.anchors.empty()) return true;
  kernels::Vec3<double> p[NodeConfig::kMaxAnchors];
  for (std::size_t i = 0; i < c.anchors.size(); ++i) {
    const double* a = c.anchors[i].p_nav_m;
    p[i] = kernels::Vec3<double>(a[0], a[1], a[2]);
  }
  const kernels::UwbGeometryResult<double> g =
      kernels::uwb_anchor_geometry<double>(p, static_cast<int>(c.anchors.size()));
  if (g.status == kernels::UwbGeometry::kOk) return true;
  char b[200];
  std::snprintf(b, sizeof b,
                " (RMS spread %.3g m along their main axis, %.3g m off their best line, %.3g m off "
                "their best plane): ",
                g.spread_m[0], g.spread_m[1], g.spread_m[2]);
  const std::string what = source + ": [anchors]: anchors " + kernels::to_string(g.status) + b +
                           kernels::uwb_geometry_meaning(g.status);
  if (g.status == kernels::UwbGeometry::kCoplanar) {
    c.warnings.push_back(what);
    return true;
  }
  error = what;
  return false;
}

// [bus], [calibration], output.udp and output.udp_format (the keys at the top of config.hpp).
// False with `error` set (after `at`) for a bad value or an unknown key.
bool parse_bus_calibration_udp(const std::string& section, const std::string& k,
                               const std::string& v, const std::string& at, NodeConfig& c,
                               std::string& error) {
  const std::string key = section + "." + k;
  unsigned long u = 0;
  auto fail = [&](const std::string& what) {
    error = at + "'" + v + "' " + what;
    return false;
  };
  if (key == "bus.backend") {
    if (v == "spidev") {
      c.bus.backend = BusBackend::kSpidev;
    } else if (v == "cp2130") {
      c.bus.backend = BusBackend::kCp2130;
    } else if (v == "mcp2221a") {
      c.bus.backend = BusBackend::kMcp2221a;
    } else {
      return fail("is not spidev, cp2130 or mcp2221a");
    }
  } else if (key == "bus.usb_vid" || key == "bus.usb_pid") {
    if (!to_ulong(v, 0xFFFF, u) || u == 0) return fail("is not a 16-bit USB id 0x0001-0xffff");
    (key == "bus.usb_vid" ? c.bus.usb_vid : c.bus.usb_pid) = static_cast<std::uint16_t>(u);
  } else if (key == "bus.usb_serial") {
    c.bus.usb_serial = v;
  } else if (key == "bus.data_ready") {
    if (v == "gpio") {
      c.bus.data_ready = DataReadyMode::kGpio;
    } else if (v == "poll") {
      c.bus.data_ready = DataReadyMode::kPoll;
    } else {
      return fail("is not gpio or poll");
    }
  } else if (key == "bus.poll_interval_us") {
    if (!to_ulong(v, 10000, u) || u < 100) return fail("is not an interval 100..10000 us");
    c.bus.poll_interval_us = static_cast<std::uint32_t>(u);
  } else if (key == "bus.i2c_clock_hz") {
    if (!to_ulong(v, 400000, u) || u < 50000) return fail("is not a clock 50000..400000 Hz");
    c.bus.i2c_clock_hz = static_cast<std::uint32_t>(u);
  } else if (key == "calibration.file") {
    c.calibration.file = v;
  } else if (key == "calibration.upper_arm" || key == "calibration.forearm") {
    c.calibration.unit_file[key == "calibration.forearm" ? 1 : 0] = v;
  } else if (key == "output.udp") {
    if (!hosted::parse_host_port(v, c.udp.host, c.udp.port)) {
      return fail("is not HOST:PORT (a host name or address and a port 1..65535)");
    }
  } else if (key == "output.udp_format") {
    if (v == "json") {
      c.udp.format = UdpFormat::kJson;
    } else if (v == "binary") {
      c.udp.format = UdpFormat::kBinary;
    } else {
      return fail("is not json or binary");
    }
  } else {
    error = at + "unknown key";
    return false;
  }
  return true;
}

// The checks of [bus], [calibration] and output.udp against the rest (after the loop's own).
bool check_bus_calibration_udp(const NodeConfig& c, const std::set<std::string>& seen,
                               const std::string& source, std::string& error) {
  auto fail = [&](const std::string& what) {
    error = source + ": " + what;
    return false;
  };
  const bool usb = c.bus.backend != BusBackend::kSpidev;
  const bool arm = c.loop == NodeLoop::kArm;
  for (const char* k : {"bus.usb_vid", "bus.usb_pid", "bus.usb_serial"}) {
    if (!usb && seen.count(k))
      return fail(std::string(k) + ": needs bus.backend cp2130 or mcp2221a");
  }
  if (seen.count("bus.i2c_clock_hz") && c.bus.backend != BusBackend::kMcp2221a) {
    return fail("bus.i2c_clock_hz: needs bus.backend = mcp2221a");
  }
  if (seen.count("bus.poll_interval_us") && c.bus.data_ready != DataReadyMode::kPoll) {
    return fail("bus.poll_interval_us: needs bus.data_ready = poll");
  }
  if (c.bus.backend == BusBackend::kMcp2221a && (arm || c.imu_bus != ImuBus::kI2c)) {
    return fail("bus.backend = mcp2221a: an I2C bridge carries the IMU loop with imu.bus = i2c");
  }
  if (c.bus.backend == BusBackend::kCp2130 && !arm && c.imu_bus != ImuBus::kSpi) {
    return fail("bus.backend = cp2130: an SPI bridge needs imu.bus = spi");
  }
  // Keys of the devices a bridge replaces.
  std::vector<std::string> unused;
  if (c.bus.backend == BusBackend::kCp2130) {
    unused = {"imu.spi_device", "upper_arm.mpu_spi_device", "upper_arm.dw_spi_device",
              "forearm.mpu_spi_device", "forearm.dw_spi_device"};
  } else if (c.bus.backend == BusBackend::kMcp2221a) {
    unused = {"imu.i2c_device"};
  }
  if (c.bus.data_ready == DataReadyMode::kPoll) {
    for (const char* k : {"gpio.imu_int", "upper_arm.mpu_int", "upper_arm.dw_irq",
                          "forearm.mpu_int", "forearm.dw_irq"}) {
      unused.emplace_back(k);
    }
  }
  for (const std::string& k : unused) {
    if (seen.count(k)) {
      return fail(k + ": not used with bus.backend = " + to_string(c.bus.backend) +
                  ", bus.data_ready = " + to_string(c.bus.data_ready));
    }
  }
  if (arm && seen.count("calibration.file")) {
    return fail("calibration.file: node.loop = arm takes calibration.upper_arm and .forearm");
  }
  if (!arm && (seen.count("calibration.upper_arm") || seen.count("calibration.forearm"))) {
    return fail("calibration.upper_arm/forearm: node.loop = imu takes calibration.file");
  }
  if (arm && c.units == 1 && seen.count("calibration.forearm")) {
    return fail("calibration.forearm: given with node.units = 1");
  }
  if (seen.count("output.udp_format") && !c.udp.enabled()) {
    return fail("output.udp_format: needs output.udp");
  }
  if (!arm && c.udp.format == UdpFormat::kBinary) {
    return fail("output.udp_format: binary is the arm loop's NodeRecord; the IMU loop sends json");
  }
  return true;
}

}  // namespace

const char* to_string(BusBackend b) {
  return b == BusBackend::kSpidev ? "spidev" : b == BusBackend::kCp2130 ? "cp2130" : "mcp2221a";
}
const char* to_string(DataReadyMode d) {
  return d == DataReadyMode::kGpio ? "gpio" : "poll";
}

bool parse_config(const std::string& text, const std::string& source, NodeConfig& out,
                  std::string& error) {
  NodeConfig c;
  std::set<std::string> seen;
  std::set<unsigned> anchor_ids;
  std::string section;
  std::istringstream in(text);
  std::string raw;
  std::size_t line_no = 0;
  auto at = [&](const std::string& key) {
    return source + ":" + std::to_string(line_no) + ": " + (key.empty() ? "" : key + ": ");
  };
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string ln = trim(raw);
    if (ln.empty() || ln[0] == '#' || ln[0] == ';') continue;
    if (ln[0] == '[') {
      if (ln.back() != ']') {
        error = at("") + "section header '" + ln + "' has no closing ']'";
        return false;
      }
      section = trim(ln.substr(1, ln.size() - 2));
      static const std::set<std::string> kSections = {"imu",     "gpio",   "uwb",  "anchors",
                                                      "arm",     "output", "node", "upper_arm",
                                                      "forearm", "best",   "bus",  "calibration"};
      if (!kSections.count(section)) {
        error = at("") + "unknown section [" + section +
                "] (imu, gpio, uwb, anchors, arm, output, node, upper_arm, forearm, best, bus, "
                "calibration)";
        return false;
      }
      continue;
    }
    const auto eq = ln.find('=');
    if (eq == std::string::npos) {
      error = at("") + "'" + ln + "' is not 'key = value'";
      return false;
    }
    const std::string k = trim(ln.substr(0, eq));
    const std::string v = trim(ln.substr(eq + 1));
    if (section.empty()) {
      error = at(k) + "key before any [section]";
      return false;
    }
    const std::string key = section + "." + k;
    if (!seen.insert(key).second) {
      error = at(key) + "given twice";
      return false;
    }
    if (v.empty()) {
      error = at(key) + "no value";
      return false;
    }
    unsigned long u = 0;
    double d = 0.0;
    auto need_uint = [&](unsigned long max, const char* what) {
      if (to_ulong(v, max, u)) return true;
      error = at(key) + "'" + v + "' " +
              (leading_zero(v) ? std::string("has a leading zero (octal to C, decimal to people): "
                                             "write it in decimal without it, or in hex with 0x")
                               : "is not " + std::string(what));
      return false;
    };
    auto need_length = [&](double& dst) {
      if (!to_double(v, d) || !(d > 0.0 && d <= 1.0)) {
        error = at(key) + "'" + v + "' is not a length in (0, 1] m";
        return false;
      }
      dst = d;
      return true;
    };
    auto need_vec3 = [&](double(&dst)[3], double lo, double hi, const char* what) {
      std::istringstream xyz(v);
      std::string p[4];
      xyz >> p[0] >> p[1] >> p[2] >> p[3];
      double t[3];
      for (int i = 0; i < 3; ++i) {
        if (!to_double(p[i], t[i]) || t[i] < lo || t[i] > hi || !p[3].empty()) {
          error = at(key) + "'" + v + "' is not three coordinates x y z " + what;
          return false;
        }
      }
      for (int i = 0; i < 3; ++i) dst[i] = t[i];
      return true;
    };
    const int unit_ix = section == "upper_arm" ? 0 : section == "forearm" ? 1 : -1;
    if (section == "bus" || section == "calibration" || key == "output.udp" ||
        key == "output.udp_format") {
      if (!parse_bus_calibration_udp(section, k, v, at(key), c, error)) return false;
    } else if (section == "best") {
      if (!to_double(v, d)) {
        error = at(key) + "'" + v + "' is not a number";
        return false;
      }
      switch (app::set_best_param(c.best, k.c_str(), d)) {
        case app::BestSetStatus::kOk:
          c.best_set.emplace_back(k, d);
          break;
        case app::BestSetStatus::kUnknownName:
          error = at(key) + "unknown parameter (known: " + app::kBestSettingNames + ")";
          return false;
        case app::BestSetStatus::kBadValue: {
          char why[80];
          app::best_param_limits_text(k.c_str(), why, sizeof why);
          error = at(key) + "'" + v + "': " + why;
          return false;
        }
      }
    } else if (key == "node.loop") {
      if (v == "imu")
        c.loop = NodeLoop::kImu;
      else if (v == "arm")
        c.loop = NodeLoop::kArm;
      else {
        error = at(key) + "'" + v + "' is not imu or arm";
        return false;
      }
    } else if (key == "node.units") {
      if (v != "1" && v != "2") {
        error = at(key) + "'" + v + "' is not 1 or 2";
        return false;
      }
      c.units = v == "1" ? 1 : 2;
    } else if (key == "node.method") {
      app::ArmMethod m{};
      if (!app::parse_arm_method(v.c_str(), m)) {
        error = at(key) + "'" + v +
                "' is not imu_euler, imu_rk4, uwb, imu_uwb, imu_uwb_literal, imu_uwb_corrected "
                "or best";
        return false;
      }
      c.method = v;
    } else if (key == "node.mount_calibration") {
      if (v != "true" && v != "false") {
        error = at(key) + "'" + v + "' is not true or false";
        return false;
      }
      c.mount_calibration = v == "true";
    } else if (key == "node.orient_filter") {
      if (!kernels::parse_orient_filter(v.c_str(), c.orient_filter)) {
        error = at(key) + "'" + v + "' is not madgwick or best";
        return false;
      }
    } else if (unit_ix >= 0) {
      UnitConfig& uc = c.unit[unit_ix];
      if (k == "mpu_spi_device") {
        uc.mpu_spi_device = v;
      } else if (k == "dw_spi_device") {
        uc.dw_spi_device = v;
      } else if (k == "mpu_spi_mode") {
        if (!need_uint(3, "an SPI mode 0..3")) return false;
        uc.mpu_spi_mode = static_cast<std::uint8_t>(u);
      } else if (k == "mpu_int" || k == "dw_irq" || k == "dw_reset") {
        if (!need_uint(1023, "a GPIO line offset 0..1023")) return false;
        const unsigned off = static_cast<unsigned>(u);
        if (k == "mpu_int") uc.mpu_int_offset = off;
        if (k == "dw_irq") uc.dw_irq_offset = off;
        if (k == "dw_reset") uc.has_dw_reset = true, uc.dw_reset_offset = off;
      } else if (k == "tag_address") {
        if (!need_uint(0xFFFE, "a 16-bit short address 0x0000-0xfffe")) return false;
        uc.tag_address = static_cast<std::uint16_t>(u);
      } else {
        error = at(key) + "unknown key";
        return false;
      }
    } else if (key == "arm.shoulder_nominal_m") {
      if (!need_vec3(c.shoulder_nominal_m, -1e3, 1e3, "[m]")) return false;
    } else if (key == "arm.upper_arm.offset_m") {
      if (!need_vec3(c.ua_offset_m, -1.0, 1.0, "[m], each within +-1 m")) return false;
    } else if (key == "arm.upper_arm.tag_offset_m") {
      if (!need_vec3(c.ua_tag_offset_m, -1.0, 1.0, "[m], each within +-1 m")) return false;
    } else if (key == "arm.forearm.offset_m") {
      if (!need_vec3(c.fa_offset_m, -1.0, 1.0, "[m], each within +-1 m")) return false;
    } else if (key == "arm.forearm.tag_offset_m") {
      if (!need_vec3(c.fa_tag_offset_m, -1.0, 1.0, "[m], each within +-1 m")) return false;
    } else if (key == "arm.elbow_axis_ua" || key == "arm.pronation_axis_fa") {
      const bool j1 = key == "arm.elbow_axis_ua";
      double(&a)[3] = j1 ? c.elbow_axis_ua : c.pronation_axis_fa;
      if (!need_vec3(a, -1.0, 1.0, "a unit vector")) return false;
      const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      if (!(n > 0.5)) {
        error = at(key) + "not a unit vector (norm " + std::to_string(n) + ")";
        return false;
      }
      for (int i = 0; i < 3; ++i) a[i] /= n;
      c.has_elbow_axes[j1 ? 0 : 1] = true;
    } else if (key == "output.format") {
      if (v == "csv")
        c.output_format = OutputFormat::kCsv;
      else if (v == "binary")
        c.output_format = OutputFormat::kBinary;
      else {
        error = at(key) + "'" + v + "' is not csv or binary";
        return false;
      }
    } else if (key == "imu.bus") {
      if (v == "spi")
        c.imu_bus = ImuBus::kSpi;
      else if (v == "i2c")
        c.imu_bus = ImuBus::kI2c;
      else {
        error = at(key) + "'" + v + "' is not spi or i2c";
        return false;
      }
    } else if (key == "imu.spi_device") {
      c.imu_spi_device = v;
    } else if (key == "imu.spi_mode") {
      if (!need_uint(3, "an SPI mode 0..3")) return false;
      c.imu_spi_mode = static_cast<std::uint8_t>(u);
    } else if (key == "imu.i2c_device") {
      c.imu_i2c_device = v;
    } else if (key == "imu.i2c_address") {
      if (!need_uint(0x7F, "a 7-bit I2C address (0x00-0x7f)")) return false;
      if (u != 0x68 && u != 0x69) {
        error = at(key) + "'" + v + "': the MPU-9250 answers at 0x68 or 0x69 only";
        return false;
      }
      c.imu_i2c_address = static_cast<std::uint8_t>(u);
    } else if (key == "gpio.chip") {
      c.gpio_chip = v;
    } else if (key == "gpio.imu_int" || key == "gpio.uwb_irq" || key == "gpio.uwb_reset") {
      if (!need_uint(1023, "a GPIO line offset 0..1023")) return false;
      if (key == "gpio.imu_int") c.imu_int_offset = static_cast<unsigned>(u);
      if (key == "gpio.uwb_irq") c.has_uwb_irq = true, c.uwb_irq_offset = static_cast<unsigned>(u);
      if (key == "gpio.uwb_reset") {
        c.has_uwb_reset = true;
        c.uwb_reset_offset = static_cast<unsigned>(u);
      }
    } else if (key == "uwb.spi_device") {
      c.uwb_spi_device = v;
    } else if (section == "anchors") {
      if (!to_ulong(k, 65535, u) || u == 0) {
        error = at(key) +
                "an anchor ID is a number 1..65535 (decimal without a leading zero, or "
                "hex with 0x)";
        return false;
      }
      if (!anchor_ids.insert(static_cast<unsigned>(u)).second) {
        error = at(key) + "anchor " + std::to_string(u) + " given twice";
        return false;
      }
      if (c.anchors.size() >= NodeConfig::kMaxAnchors) {
        error = at(key) + "more than " + std::to_string(NodeConfig::kMaxAnchors) + " anchors";
        return false;
      }
      Anchor a;
      a.id = static_cast<std::uint16_t>(u);
      std::istringstream xyz(v);
      std::string p[4];
      xyz >> p[0] >> p[1] >> p[2] >> p[3];
      for (int i = 0; i < 3; ++i) {
        if (!to_double(p[i], a.p_nav_m[i])) {
          error = at(key) + "'" + v + "' is not three coordinates x y z [m]";
          return false;
        }
      }
      if (!p[3].empty()) {
        error = at(key) + "'" + v + "' has more than three coordinates";
        return false;
      }
      c.anchors.push_back(a);
    } else if (key == "arm.segment") {
      if (v == "upper_arm")
        c.arm_segment = ArmSegment::kUpperArm;
      else if (v == "forearm")
        c.arm_segment = ArmSegment::kForearm;
      else {
        error = at(key) + "'" + v + "' is not upper_arm or forearm";
        return false;
      }
    } else if (key == "arm.upper_arm_length_m") {
      if (!need_length(c.upper_arm_length_m)) return false;
    } else if (key == "arm.forearm_length_m") {
      if (!need_length(c.forearm_length_m)) return false;
    } else if (key == "output.path") {
      c.output_path = v;
    } else {
      error = at(key) + "unknown key";
      return false;
    }
  }
  auto missing = [&](const std::string& key, const char* why) {
    error = source + ": missing key " + key + " (" + why + ")";
    return false;
  };
  if (!seen.count("bus.data_ready") && c.bus.backend != BusBackend::kSpidev) {
    c.bus.data_ready = DataReadyMode::kPoll;  // a bridge has no interrupt wire
  }
  const bool spi_nodes = c.bus.backend == BusBackend::kSpidev;
  const bool int_lines = c.bus.data_ready == DataReadyMode::kGpio;
  if (!check_bus_calibration_udp(c, seen, source, error)) return false;
  if (c.loop == NodeLoop::kArm) {
    for (int i = 0; i < 2; ++i) {
      const char* sec = i == 0 ? "upper_arm" : "forearm";
      UnitConfig& uc = c.unit[i];
      if (i >= c.units) {
        for (const auto& key : seen) {
          if (key.rfind(std::string(sec) + ".", 0) == 0) {
            error = source + ": [" + sec + "] " + key + " given with node.units = 1";
            return false;
          }
        }
        continue;
      }
      for (const char* k : {"mpu_spi_device", "mpu_int", "dw_spi_device", "dw_irq"}) {
        const bool node_key = k[3] == 's';  // *_spi_device
        if ((node_key && !spi_nodes) || (!node_key && !int_lines)) continue;
        if (!seen.count(std::string(sec) + "." + k)) {
          return missing(std::string(sec) + "." + k, "needed by unit of node.loop = arm");
        }
      }
      if (!seen.count(std::string(sec) + ".tag_address")) {
        uc.tag_address = i == 0 ? 0x0B01 : 0x0B02;
      }
    }
    if (c.gpio_chip.empty() &&
        (int_lines || seen.count("upper_arm.dw_reset") || seen.count("forearm.dw_reset"))) {
      return missing("gpio.chip", "the gpiochip of the units' lines");
    }
    if (c.anchors.size() != 4) {
      error = source + ": anchors: " + std::to_string(c.anchors.size()) +
              " given, node.loop = arm ranges to exactly 4";
      return false;
    }
    if (!check_anchors(c, source, error)) return false;
    if (c.units == 1 && c.method == "best") {
      error = source + ": node.method: best needs node.units = 2";
      return false;
    }
    if (c.method != "best") {
      for (const auto& key : seen) {
        if (key.rfind("best.", 0) == 0) {
          error = source + ": " + key + ": [best] is used with node.method = best only";
          return false;
        }
      }
    }
    out = c;
    return true;
  }
  for (const auto& key : seen) {
    if (key.rfind("upper_arm.", 0) == 0 || key.rfind("forearm.", 0) == 0 ||
        key.rfind("best.", 0) == 0) {
      error = source + ": " + key + ": this section needs node.loop = arm";
      return false;
    }
  }
  if (!seen.count("imu.bus")) return missing("imu.bus", "spi or i2c");
  if (c.imu_bus == ImuBus::kSpi && c.imu_spi_device.empty() && spi_nodes) {
    return missing("imu.spi_device", "needed with imu.bus = spi");
  }
  if (c.imu_bus == ImuBus::kI2c && c.imu_i2c_device.empty() &&
      c.bus.backend != BusBackend::kMcp2221a) {
    return missing("imu.i2c_device", "needed with imu.bus = i2c");
  }
  if (c.gpio_chip.empty() && (int_lines || c.has_uwb_reset)) {
    return missing("gpio.chip", "the gpiochip of the INT line");
  }
  if (int_lines && !seen.count("gpio.imu_int")) {
    return missing("gpio.imu_int", "the MPU-9250 INT line offset");
  }
  if (!c.anchors.empty() && c.anchors.size() < 4) {
    error = source + ": anchors: " + std::to_string(c.anchors.size()) +
            " given, ranging needs 4 or more (or none for an IMU-only node)";
    return false;
  }
  if (!check_anchors(c, source, error)) return false;
  out = c;
  return true;
}

bool load_config(const std::string& path, NodeConfig& out, std::string& error) {
  std::string text;
  if (!hal::text::read_text_file(path, text, error, kMaxConfigBytes)) return false;
  return parse_config(text, path, out, error);
}

}  // namespace bracelet::linux_node
