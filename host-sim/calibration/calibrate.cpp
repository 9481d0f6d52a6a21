#include "calibration/calibrate.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "bracelet/hosted/calibration_results.hpp"

namespace bracelet::hostsim {

namespace {
// A BROAD trial has up to ~100 000 samples: the store keeps them all, or every second one.
constexpr std::size_t kRecordingStore = std::size_t{1} << 17;
}  // namespace

bool calibrate_recording(const ImuRecording& rec, app::CalibrationMode mode,
                         const app::CalibrationSessionParams<double>& params,
                         hosted::CalibrationFile& out, std::string& line) {
  app::CalibrationSessionParams<double> p = params;
  p.refit_every = std::numeric_limits<std::uint32_t>::max();  // one fit, at the end
  auto s = std::make_unique<app::CalibrationSession<double, kRecordingStore>>(mode, p);
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const Eigen::Vector3d& m = rec.mag_uT[i];
    s->add(rec.gyr_rad_s[i], rec.acc_m_s2[i], m, m.allFinite());
  }
  if (mode == app::CalibrationMode::kMag) s->refit();
  return hosted::session_result(*s, out, line);
}

void apply_calibration(Eigen::Vector3d& gyr_rad_s, Eigen::Vector3d& acc_m_s2,
                       Eigen::Vector3d& mag_uT, const hosted::CalibrationFile& cal) {
  for (int i = 0; i < 3; ++i) {
    if (cal.has_gyro) gyr_rad_s(i) -= cal.gyro.bias_rad_s[i];
    if (cal.has_acc) acc_m_s2(i) = (acc_m_s2(i) - cal.acc.offset_m_s2[i]) * cal.acc.scale[i];
  }
  if (cal.has_mag) {
    const Eigen::Vector3d d =
        mag_uT -
        Eigen::Vector3d(cal.mag.hard_iron_uT[0], cal.mag.hard_iron_uT[1], cal.mag.hard_iron_uT[2]);
    mag_uT =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&cal.mag.soft_iron[0][0]) *
        d;
  }
}

void apply_calibration(ImuRecording& rec, const hosted::CalibrationFile& cal) {
  for (std::size_t k = 0; k < rec.size(); ++k) {
    apply_calibration(rec.gyr_rad_s[k], rec.acc_m_s2[k], rec.mag_uT[k], cal);
  }
}

bool apply_calibration_file(ImuRecording& rec, const std::string& path, std::string& error) {
  hosted::CalibrationFile cal;
  if (!hosted::load_calibration(path, cal, error)) return false;
  apply_calibration(rec, cal);
  return true;
}

bool apply_calibration_files(Recording& rec, const std::string& spec, std::string& note,
                             std::string& error) {
  const auto comma = spec.find(',');
  const std::string path[2] = {spec.substr(0, comma),
                               comma == std::string::npos ? spec : spec.substr(comma + 1)};
  std::vector<RecImuRow>* rows[2] = {&rec.imu_ua, &rec.imu_fa};
  for (int u = 0; u < 2; ++u) {
    hosted::CalibrationFile cal;
    if (path[u].empty() || path[u].find(',') != std::string::npos) {
      error = "--calibration '" + spec + "' is not CAL.json or UA.json,FA.json";
      return false;
    }
    if (!hosted::load_calibration(path[u], cal, error)) return false;
    for (RecImuRow& r : *rows[u]) apply_calibration(r.gyr_rad_s, r.acc_m_s2, r.mag_uT, cal);
  }
  note = "the IMU samples were corrected with " + path[0] + " (upper arm) and " + path[1] +
         " (forearm) before the virtual MPU-9250s (run-recording --calibration)";
  return true;
}

}  // namespace bracelet::hostsim
