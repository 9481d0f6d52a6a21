#include "bracelet/linux/check.hpp"

#include <cmath>
#include <cstdio>

namespace bracelet::linux_node {

namespace mpu = drivers::mpu9250;

bool check_mpu9250(mpu::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock, std::uint32_t int_line,
                   const hosted::CalibrationFile* calibration, std::string& line) {
  char b[320];
  drv.set_calibration(mpu::Calibration{});
  const mpu::Status st = drv.init();
  if (st != mpu::Status::kOk) {
    std::snprintf(b, sizeof b, "MPU-9250: %s (WHO_AM_I read 0x%02x, AK8963 WIA 0x%02x, bus %s)",
                  mpu::to_string(st), drv.who_am_i(), drv.mag_wia(),
                  hal::to_string(drv.last_bus_status()));
    line = b;
    return false;
  }
  const std::uint8_t* asa = drv.mag_asa_raw();
  const std::string id = hosted::sensor_id_from_chip(drv.who_am_i(), asa);
  std::snprintf(b, sizeof b,
                "MPU-9250: WHO_AM_I 0x%02x, AK8963 WIA 0x%02x, ASA %u %u %u, sensor %s",
                drv.who_am_i(), drv.mag_wia(), asa[0], asa[1], asa[2], id.c_str());
  line = b;
  bool ok = true;
  const std::uint64_t t0 = clock.now_us();
  std::uint64_t t_edge = 0;
  const std::uint32_t timeout_us = 50000;  // five sample periods
  const hal::Status ws = gpio.wait_edge(int_line, hal::Edge::kRising, timeout_us, t_edge);
  mpu::Sample s;
  if (ws != hal::Status::kOk) {
    std::snprintf(b, sizeof b, "; no data-ready on line %u within %u ms (%s): check the INT wire",
                  static_cast<unsigned>(int_line), static_cast<unsigned>(timeout_us / 1000),
                  hal::to_string(ws));
    line += b;
    ok = false;
  } else {
    const mpu::Status rs = drv.read(s);
    if (rs != mpu::Status::kOk && rs != mpu::Status::kSaturated) {
      std::snprintf(b, sizeof b, "; data-ready after %.1f ms, but the read gave %s",
                    static_cast<double>(t_edge - t0) * 1e-3, mpu::to_string(rs));
      line += b;
      ok = false;
    } else {
      auto norm = [](const float* v) {
        return std::sqrt(static_cast<double>(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
      };
      std::snprintf(b, sizeof b,
                    "; data-ready after %.1f ms, |acc| %.2f m/s^2, |gyr| %.3f rad/s, |mag| %.1f uT "
                    "(uncalibrated), %.1f degC",
                    static_cast<double>(t_edge - t0) * 1e-3, norm(s.acc_m_s2), norm(s.gyr_rad_s),
                    s.mag_valid ? norm(s.mag_uT) : 0.0, static_cast<double>(s.temp_c));
      line += b;
    }
  }
  if (calibration) {
    if (calibration->sensor == id) {
      line += "; the calibration file is this sensor's";
    } else {
      line += "; warning: the calibration file is for sensor '" + calibration->sensor + "'";
    }
  }
  return ok;
}

bool check_dw1000(dw1000::Dw1000& radio, std::string& line) {
  char b[200];
  std::uint32_t id = 0;
  if (radio.read_u32(dw1000::reg::kDevId, 0, id) != dw1000::Error::kOk) {
    line = std::string("DW1000: reading DEV_ID failed (") + radio.error_detail() + ")";
    return false;
  }
  if (id != dw1000::reg::kDevIdExpected) {
    std::snprintf(b, sizeof b,
                  "DW1000: DEV_ID 0x%08x, not 0x%08x (another chip, SPI mode or wiring)", id,
                  dw1000::reg::kDevIdExpected);
    line = b;
    return false;
  }
  const dw1000::Error e = radio.init();
  std::snprintf(b, sizeof b, "DW1000: DEV_ID 0x%08x, init %s%s%s", id,
                e == dw1000::Error::kOk ? "ok" : "failed", e == dw1000::Error::kOk ? "" : ": ",
                e == dw1000::Error::kOk ? "" : radio.error_detail());
  line = b;
  return e == dw1000::Error::kOk;
}

}  // namespace bracelet::linux_node
