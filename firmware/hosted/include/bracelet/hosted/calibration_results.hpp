// A calibration session's results (app/calibration_session.hpp) as calibration-file sections, and
// the one-line summaries the Linux program and host-sim print for them.
#pragma once

#include <cstdio>
#include <string>

#include "bracelet/app/calibration_session.hpp"
#include "bracelet/hosted/calibration_file.hpp"

namespace bracelet::hosted {

template <typename T>
MagCalibrationEntry mag_entry(const kernels::MagCalibration<T>& f) {
  MagCalibrationEntry e;
  for (int i = 0; i < 3; ++i) {
    e.hard_iron_uT[i] = static_cast<double>(f.hard_iron_uT(i));
    for (int j = 0; j < 3; ++j) e.soft_iron[i][j] = static_cast<double>(f.soft_iron(i, j));
  }
  e.field_uT = static_cast<double>(f.field_uT);
  e.residual_uT = static_cast<double>(f.residual_uT);
  e.coverage = static_cast<double>(f.coverage);
  e.samples = f.samples;
  e.used = f.used;
  return e;
}

template <typename T>
GyroCalibrationEntry gyro_entry(const kernels::GyroBiasResult<T>& r) {
  GyroCalibrationEntry e;
  for (int i = 0; i < 3; ++i) {
    e.bias_rad_s[i] = static_cast<double>(r.bias_rad_s(i));
    e.std_rad_s[i] = static_cast<double>(r.std_rad_s(i));
  }
  e.samples = r.still_samples;
  return e;
}

template <typename T>
AccCalibrationEntry acc_entry(const kernels::AccCalResult<T>& r) {
  AccCalibrationEntry e;
  for (int i = 0; i < 3; ++i) {
    e.offset_m_s2[i] = static_cast<double>(r.offset_m_s2(i));
    e.scale[i] = static_cast<double>(r.scale(i));
  }
  e.residual_m_s2 = static_cast<double>(r.residual_m_s2);
  e.poses = r.poses;
  return e;
}

/// "+x +y -z" style list of the axes bits set in AccCalResult::missing_axes.
inline std::string missing_axes_text(std::uint8_t bits) {
  std::string s;
  for (int k = 0; k < 3; ++k) {
    for (int d = 0; d < 2; ++d) {
      if (bits & (1u << (2 * k + d))) {
        s += std::string(s.empty() ? "" : " ") + (d == 0 ? "+" : "-") + static_cast<char>('x' + k);
      }
    }
  }
  return s;
}

/// What the session found, one line ("mag: ok, field 48.02 uT, residual 0.31 uT, ..."), and
/// whether it is a usable result. `out` receives the section when usable.
template <typename T, std::size_t N>
bool session_result(const app::CalibrationSession<T, N>& s, CalibrationFile& out,
                    std::string& line) {
  char b[320];
  switch (s.mode()) {
    case app::CalibrationMode::kMag: {
      const auto& f = s.mag();
      if (!f.ok()) {
        std::snprintf(b, sizeof b, "mag: no calibration (%s) after %u samples",
                      kernels::to_string(f.status), static_cast<unsigned>(f.samples));
        line = b;
        return false;
      }
      std::snprintf(b, sizeof b,
                    "mag: field %.2f uT, residual %.3f uT, coverage %.0f %% (%.0f %% enough), "
                    "hard iron %.2f %.2f %.2f uT, axis ratio %.4f, %u samples, %u trimmed",
                    static_cast<double>(f.field_uT), static_cast<double>(f.residual_uT),
                    100.0 * static_cast<double>(f.coverage),
                    100.0 * static_cast<double>(s.params().mag.coverage_enough),
                    static_cast<double>(f.hard_iron_uT(0)), static_cast<double>(f.hard_iron_uT(1)),
                    static_cast<double>(f.hard_iron_uT(2)), static_cast<double>(f.axis_ratio),
                    static_cast<unsigned>(f.samples), static_cast<unsigned>(f.trimmed()));
      line = b;
      out.has_mag = true;
      out.mag = mag_entry(f);
      return true;
    }
    case app::CalibrationMode::kGyro: {
      const auto r = s.gyro();
      std::snprintf(b, sizeof b,
                    "gyro: %s, bias %.5f %.5f %.5f rad/s, std %.5f %.5f %.5f rad/s, %u still "
                    "samples, %u moving windows",
                    r.ok() ? "ok" : kernels::to_string(r.status),
                    static_cast<double>(r.bias_rad_s(0)), static_cast<double>(r.bias_rad_s(1)),
                    static_cast<double>(r.bias_rad_s(2)), static_cast<double>(r.std_rad_s(0)),
                    static_cast<double>(r.std_rad_s(1)), static_cast<double>(r.std_rad_s(2)),
                    static_cast<unsigned>(r.still_samples),
                    static_cast<unsigned>(r.moving_windows));
      line = b;
      if (!r.ok()) return false;
      out.has_gyro = true;
      out.gyro = gyro_entry(r);
      return true;
    }
    case app::CalibrationMode::kAcc: {
      const auto r = s.acc();
      std::snprintf(
          b, sizeof b,
          "acc: %s, %d poses%s%s, offset %.4f %.4f %.4f m/s^2, scale %.5f %.5f %.5f, "
          "residual %.4f m/s^2 (%.4f before)",
          r.ok() ? "ok" : kernels::to_string(r.status), r.poses,
          r.missing_axes ? ", never held: " : "", missing_axes_text(r.missing_axes).c_str(),
          static_cast<double>(r.offset_m_s2(0)), static_cast<double>(r.offset_m_s2(1)),
          static_cast<double>(r.offset_m_s2(2)), static_cast<double>(r.scale(0)),
          static_cast<double>(r.scale(1)), static_cast<double>(r.scale(2)),
          static_cast<double>(r.residual_m_s2), static_cast<double>(r.residual_before_m_s2));
      line = b;
      if (!r.ok()) return false;
      out.has_acc = true;
      out.acc = acc_entry(r);
      return true;
    }
  }
  return false;
}

}  // namespace bracelet::hosted
