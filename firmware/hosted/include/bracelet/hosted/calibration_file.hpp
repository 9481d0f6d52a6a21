// The calibration file of one MPU-9250 (README.md beside this folder's sources): JSON, SI units,
// one section per sensor, written by `bracelet --calibrate` and host-sim calibrate-mag|gyro|acc,
// read by the Linux program (`[calibration] file = ...`), host-sim (`--calibration CAL.json`) and
// toolchain/calibration_header.py (the MCU image's compiled-in calibration).
//
//   {
//     "format": "bracelet-calibration", "version": 1,
//     "sensor": "mpu9250-asa-b0b1a5",         who it belongs to (sensor_id_from_chip())
//     "date": "2026-12-14T10:21:07Z",          when it was made (UTC)
//     "source": "bracelet --calibrate mag",    what made it
//     "mag":  {"hard_iron_uT": [bx, by, bz], "soft_iron": [[..], [..], [..]], "field_uT": F,
//              "residual_uT": r, "coverage": c, "samples": n, "used": k},
//     "gyro": {"bias_rad_s": [..], "std_rad_s": [..], "samples": n},
//     "acc":  {"offset_m_s2": [..], "scale": [..], "residual_m_s2": r, "poses": n}
//   }
// m_calibrated = soft_iron (m_raw - hard_iron_uT); gyr = gyr_raw - bias_rad_s; acc = (acc_raw -
// offset_m_s2) .* scale; all in the MPU-9250's accel/gyro frame (the magnetometer remapped into
// it), after the driver's scaling to SI. Every section is optional; a section given has its
// required keys (the first two of mag's four figures, field_uT and residual_uT; bias_rad_s;
// offset_m_s2 and scale), the others are quality figures.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bracelet/drivers/mpu9250/mpu9250.hpp"

namespace bracelet::hosted {

inline constexpr int kCalibrationVersion = 1;

struct MagCalibrationEntry {
  double hard_iron_uT[3] = {0.0, 0.0, 0.0};
  double soft_iron[3][3] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};
  double field_uT = 0.0;     ///< the field norm the fit found
  double residual_uT = 0.0;  ///< RMS radial residual after calibration
  double coverage = -1.0;    ///< fraction of the sphere covered (< 0: not given)
  std::uint64_t samples = 0, used = 0;
};

struct GyroCalibrationEntry {
  double bias_rad_s[3] = {0.0, 0.0, 0.0};
  double std_rad_s[3] = {0.0, 0.0, 0.0};
  std::uint64_t samples = 0;
};

struct AccCalibrationEntry {
  double offset_m_s2[3] = {0.0, 0.0, 0.0};
  double scale[3] = {1.0, 1.0, 1.0};
  double residual_m_s2 = 0.0;
  int poses = 0;
};

struct CalibrationFile {
  std::string sensor;  ///< the sensor's id ("" when not known)
  std::string date;    ///< ISO 8601 UTC
  std::string source;  ///< what made it
  bool has_mag = false, has_gyro = false, has_acc = false;
  MagCalibrationEntry mag;
  GyroCalibrationEntry gyro;
  AccCalibrationEntry acc;
};

/// Parses a calibration file; `name` names it in messages ("CAL.json:3:7: ..." for JSON syntax,
/// "CAL.json: mag.soft_iron: row 2 has 2 numbers, 3 needed" for content). Unknown keys, wrong
/// types, non-finite numbers, a soft iron that is not invertible with a positive determinant, a
/// scale that is not positive and a version other than kCalibrationVersion are errors.
bool parse_calibration(const std::string& text, const std::string& name, CalibrationFile& out,
                       std::string& error);
bool load_calibration(const std::string& path, CalibrationFile& out, std::string& error);
/// The file's text (pretty-printed JSON, numbers to 9 significant digits, a trailing newline).
std::string format_calibration(const CalibrationFile& c);
bool save_calibration(const std::string& path, const CalibrationFile& c, std::string& error);

/// `update`'s sections replace those of `base` (sensor, date and source too); the others are kept.
CalibrationFile merge_calibration(const CalibrationFile& base, const CalibrationFile& update);

/// The driver's calibration: the sections given, the identity for the others.
drivers::mpu9250::Calibration to_driver(const CalibrationFile& c);

/// An id of the chip for the "sensor" field: "mpu9250-asa-b0b1a5" (WHO_AM_I 0x71; "mpu9255" for
/// 0x73, else "mpuXX") with the AK8963's three fuse-ROM sensitivity bytes, which differ from part
/// to part.
std::string sensor_id_from_chip(std::uint8_t who_am_i, const std::uint8_t asa[3]);

/// The current UTC time as ISO 8601 ("2026-12-14T10:21:07Z").
std::string utc_now_iso8601();

/// The settings of a trace's `calibration NAME KEY=VALUE...` header line
/// (hal/replay/TRACE_FORMAT.md): sensor, gyro_bias_rad_s, acc_offset_m_s2, acc_scale,
/// mag_hard_iron_uT, mag_soft_iron (row-major), comma-separated, 9 significant digits (a float
/// round-trips). `sensor` is left out when empty.
std::vector<std::pair<std::string, std::string>> calibration_trace_settings(
    const drivers::mpu9250::Calibration& c, const std::string& sensor);
/// The same as one text: "KEY=VALUE KEY=VALUE ...".
std::string calibration_trace_text(const drivers::mpu9250::Calibration& c,
                                   const std::string& sensor);
/// Reads those settings back (every key required but sensor; unknown keys are errors). `where`
/// names the line in messages.
bool parse_calibration_trace_settings(const std::vector<std::pair<std::string, std::string>>& kv,
                                      const std::string& where, drivers::mpu9250::Calibration& out,
                                      std::string& sensor, std::string& error);

}  // namespace bracelet::hosted
