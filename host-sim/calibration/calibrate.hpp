// Calibration on the PC: a recording through the node's calibration session (the same object as
// `bracelet --calibrate`, app/calibration_session.hpp), and a calibration file applied to a
// recording as the driver applies it (drivers/mpu9250/README.md).
#pragma once

#include <string>

#include "bracelet/app/calibration_session.hpp"
#include "bracelet/hosted/calibration_file.hpp"
#include "io/imu_recording.hpp"
#include "sim/recording.hpp"

namespace bracelet::hostsim {

/// Every sample of `rec` (non-finite magnetometer samples left out) through a calibration session
/// of `mode` with `params` (the magnetometer fit once, at the end, over every sample). True with
/// the section set in `out` when the session found a usable result; `line` says what it found
/// either way.
bool calibrate_recording(const ImuRecording& rec, app::CalibrationMode mode,
                         const app::CalibrationSessionParams<double>& params,
                         hosted::CalibrationFile& out, std::string& line);

/// gyr - bias, (acc - offset) .* scale, soft_iron (mag - hard_iron): the sections `cal` has.
void apply_calibration(Eigen::Vector3d& gyr_rad_s, Eigen::Vector3d& acc_m_s2,
                       Eigen::Vector3d& mag_uT, const hosted::CalibrationFile& cal);
/// The same on every sample of `rec`.
void apply_calibration(ImuRecording& rec, const hosted::CalibrationFile& cal);

/// Loads `path` and applies it to `rec` (false with `error` naming the file and field).
bool apply_calibration_file(ImuRecording& rec, const std::string& path, std::string& error);

/// run-recording --calibration: `spec` is CAL.json (both units) or UA.json,FA.json; each unit's IMU
/// rows are corrected with its file. `note` says what was applied (for the trace header).
bool apply_calibration_files(Recording& rec, const std::string& spec, std::string& note,
                             std::string& error);

}  // namespace bracelet::hostsim
