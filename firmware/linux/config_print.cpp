// format_config(): the effective configuration written out (`bracelet --print-config`).
#include <cstdio>
#include <string>

#include "bracelet/linux/config.hpp"

namespace bracelet::linux_node {

namespace {

class Writer {
 public:
  void section(const char* name) { s_ += std::string(s_.empty() ? "" : "\n") + "[" + name + "]\n"; }
  void kv(const std::string& k, const std::string& v) { s_ += k + " = " + v + "\n"; }
  void num(const std::string& k, double v) { kv(k, fmt("%.10g", v)); }
  void uint(const std::string& k, unsigned long v) { kv(k, std::to_string(v)); }
  void hex(const std::string& k, unsigned v, int digits) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%0*x", digits, v);
    kv(k, b);
  }
  void vec3(const std::string& k, const double (&v)[3]) {
    kv(k, fmt("%.10g", v[0]) + " " + fmt("%.10g", v[1]) + " " + fmt("%.10g", v[2]));
  }
  void comment(const std::string& c) { s_ += "# " + c + "\n"; }
  const std::string& text() const { return s_; }

 private:
  static std::string fmt(const char* f, double v) {
    char b[40];
    std::snprintf(b, sizeof b, f, v);
    return b;
  }
  std::string s_;
};

void write_bus(Writer& w, const NodeConfig& c) {
  w.section("bus");
  w.kv("backend", to_string(c.bus.backend));
  if (c.bus.backend != BusBackend::kSpidev) {
    const bool cp = c.bus.backend == BusBackend::kCp2130;
    w.hex("usb_vid", c.bus.usb_vid ? c.bus.usb_vid : (cp ? 0x10C4u : 0x04D8u), 4);
    w.hex("usb_pid", c.bus.usb_pid ? c.bus.usb_pid : (cp ? 0x87A0u : 0x00DDu), 4);
    if (c.bus.usb_serial.empty()) {
      w.comment("usb_serial: not given (the only bridge plugged in)");
    } else {
      w.kv("usb_serial", c.bus.usb_serial);
    }
  }
  if (c.bus.backend == BusBackend::kMcp2221a) w.uint("i2c_clock_hz", c.bus.i2c_clock_hz);
  w.kv("data_ready", to_string(c.bus.data_ready));
  if (c.bus.data_ready == DataReadyMode::kPoll) w.uint("poll_interval_us", c.bus.poll_interval_us);
}

void write_output(Writer& w, const NodeConfig& c, bool arm) {
  w.section("output");
  w.kv("path", c.output_path);
  if (arm) w.kv("format", c.output_format == OutputFormat::kCsv ? "csv" : "binary");
  if (c.udp.enabled()) {
    w.kv("udp", c.udp.host + ":" + std::to_string(c.udp.port));
    w.kv("udp_format", c.udp.format == UdpFormat::kJson ? "json" : "binary");
  } else {
    w.comment("udp: not given (no live output)");
  }
}

}  // namespace

std::string format_config(const NodeConfig& c) {
  Writer w;
  const bool arm = c.loop == NodeLoop::kArm;
  const bool spi_nodes = c.bus.backend == BusBackend::kSpidev;
  const bool lines = c.bus.data_ready == DataReadyMode::kGpio;
  w.section("node");
  w.kv("loop", arm ? "arm" : "imu");
  if (arm) {
    w.uint("units", static_cast<unsigned long>(c.units));
    w.kv("method", c.method);
  }
  w.kv("orient_filter", kernels::to_string(c.orient_filter));
  write_bus(w, c);
  if (arm) {
    if (!c.gpio_chip.empty()) {
      w.section("gpio");
      w.kv("chip", c.gpio_chip);
    }
    for (int u = 0; u < c.units; ++u) {
      const UnitConfig& uc = c.unit[u];
      w.section(u == 0 ? "upper_arm" : "forearm");
      if (spi_nodes) w.kv("mpu_spi_device", uc.mpu_spi_device);
      w.uint("mpu_spi_mode", uc.mpu_spi_mode);
      if (lines) w.uint("mpu_int", uc.mpu_int_offset);
      if (spi_nodes) w.kv("dw_spi_device", uc.dw_spi_device);
      if (lines) w.uint("dw_irq", uc.dw_irq_offset);
      if (uc.has_dw_reset) w.uint("dw_reset", uc.dw_reset_offset);
      w.hex("tag_address", uc.tag_address, 4);
    }
    w.section("anchors");
    for (const Anchor& a : c.anchors) {
      char id[16];
      std::snprintf(id, sizeof id, "0x%04x", static_cast<unsigned>(a.id));
      w.vec3(id, a.p_nav_m);
    }
    w.section("arm");
    w.vec3("shoulder_nominal_m", c.shoulder_nominal_m);
    w.num("upper_arm_length_m", c.upper_arm_length_m);
    w.num("forearm_length_m", c.forearm_length_m);
    w.vec3("upper_arm.offset_m", c.ua_offset_m);
    w.vec3("upper_arm.tag_offset_m", c.ua_tag_offset_m);
    w.vec3("forearm.offset_m", c.fa_offset_m);
    w.vec3("forearm.tag_offset_m", c.fa_tag_offset_m);
    if (c.method == "best") {
      w.section("best");
      w.comment(
          "the settings given; every other is ArmFusionParams' default "
          "(host-sim/fusion/README.md)");
      for (const auto& [name, value] : c.best_set) w.num(name, value);
    }
    w.section("calibration");
    for (int u = 0; u < c.units; ++u) {
      const char* k = u == 0 ? "upper_arm" : "forearm";
      if (c.calibration.unit_file[u].empty()) {
        w.comment(std::string(k) + ": not given (uncalibrated)");
      } else {
        w.kv(k, c.calibration.unit_file[u]);
      }
    }
  } else {
    w.section("imu");
    const bool spi = c.imu_bus == ImuBus::kSpi;
    w.kv("bus", spi ? "spi" : "i2c");
    if (spi && spi_nodes) w.kv("spi_device", c.imu_spi_device);
    if (spi) w.uint("spi_mode", c.imu_spi_mode);
    if (!spi && c.bus.backend != BusBackend::kMcp2221a) w.kv("i2c_device", c.imu_i2c_device);
    if (!spi) w.hex("i2c_address", c.imu_i2c_address, 2);
    if (!c.gpio_chip.empty() || lines) {
      w.section("gpio");
      w.kv("chip", c.gpio_chip);
      if (lines) w.uint("imu_int", c.imu_int_offset);
      if (c.has_uwb_irq) w.uint("uwb_irq", c.uwb_irq_offset);
      if (c.has_uwb_reset) w.uint("uwb_reset", c.uwb_reset_offset);
    }
    if (!c.uwb_spi_device.empty()) {
      w.section("uwb");
      w.kv("spi_device", c.uwb_spi_device);
    }
    if (!c.anchors.empty()) {
      w.section("anchors");
      for (const Anchor& a : c.anchors) w.vec3(std::to_string(a.id), a.p_nav_m);
    }
    w.section("arm");
    w.kv("segment", c.arm_segment == ArmSegment::kUpperArm ? "upper_arm" : "forearm");
    w.num("upper_arm_length_m", c.upper_arm_length_m);
    w.num("forearm_length_m", c.forearm_length_m);
    w.section("calibration");
    if (c.calibration.file.empty()) {
      w.comment("file: not given (uncalibrated)");
    } else {
      w.kv("file", c.calibration.file);
    }
  }
  write_output(w, c, arm);
  return w.text();
}

}  // namespace bracelet::linux_node
