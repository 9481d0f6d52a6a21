#include "sim/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace bracelet::hostsim::sim {

namespace k = kernels;

namespace {

// Samples of `rows` from the first one while the rest detector's window keeps growing from it.
std::size_t rest_from_start(const std::vector<RecImuRow>& rows) {
  k::RestDetector<double> det;
  const int block = k::RestParams<double>{}.block_samples;
  std::size_t len = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const RecImuRow& r = rows[i];
    const bool grew = det.add(r.gyr_rad_s, r.acc_m_s2, r.mag_uT, true);
    if ((i + 1) % static_cast<std::size_t>(block) != 0) continue;
    if (!grew || static_cast<std::size_t>(det.window_samples()) != i + 1) break;
    len = i + 1;
  }
  return len;
}

k::RestMeans<double> means(const std::vector<RecImuRow>& rows, std::size_t n) {
  k::RestMeans<double> m;
  n = std::min(n, rows.size());
  for (std::size_t i = 0; i < n; ++i) {
    m.gyr_rad_s += rows[i].gyr_rad_s;
    m.acc_m_s2 += rows[i].acc_m_s2;
    m.mag_uT += rows[i].mag_uT;
  }
  if (n > 0) {
    m.gyr_rad_s /= static_cast<double>(n);
    m.acc_m_s2 /= static_cast<double>(n);
    m.mag_uT /= static_cast<double>(n);
  }
  m.samples = m.mag_samples = static_cast<int>(n);
  return m;
}

std::size_t rows_within(const std::vector<RecImuRow>& rows, double window_s) {
  std::size_t n = 0;
  while (n < rows.size() && rows[n].t_s - rows.front().t_s <= window_s + 1e-9) ++n;
  return std::max<std::size_t>(n, 1);
}

bool truth_quat(const Json& extra, const char* key, k::Quat<double>& q, std::string& error) {
  const Json* t = extra.is_object() ? extra.find("truth") : nullptr;
  const Json* v = t != nullptr && t->is_object() ? t->find(key) : nullptr;
  if (v == nullptr || !v->is_array() || v->items().size() != 4) {
    error = std::string("arm.json: the known mounting needs truth.") + key +
            " (4 numbers; a simulated recording has it)";
    return false;
  }
  for (int i = 0; i < 4; ++i) {
    const Json& e = v->items()[static_cast<std::size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.as_number())) {
      error = std::string("arm.json: truth.") + key + " is not 4 finite numbers";
      return false;
    }
    q(i) = e.as_number();
  }
  q.normalize();
  return true;
}

}  // namespace

bool calibrate_start(const Recording& rec, const StartOptions& opt, StartCalibration& out,
                     std::string& error) {
  out = StartCalibration{};
  if (rec.imu_ua.empty() || rec.imu_fa.empty()) {
    error = "no IMU samples";
    return false;
  }
  const double dt = rec.imu_ua.size() > 1 ? rec.imu_ua[1].t_s - rec.imu_ua[0].t_s : 0.01;
  std::size_t n = 0;
  const Json* still = rec.arm_extra.is_object() ? rec.arm_extra.find("still_s") : nullptr;
  if (opt.still_s > 0) {
    n = rows_within(rec.imu_ua, opt.still_s);
    out.window_source = "--still";
  } else if (still != nullptr && still->is_number() && still->as_number() > 0) {
    n = rows_within(rec.imu_ua, still->as_number());
    out.window_source = "arm.json still_s";
  } else {
    const std::size_t n_ua = rest_from_start(rec.imu_ua), n_fa = rest_from_start(rec.imu_fa);
    n = std::min(n_ua, n_fa);
    out.window_source = "detected";
    const double got_s = static_cast<double>(n) * dt;
    if (got_s + 1e-9 < opt.min_rest_s) {
      if (opt.mount != MountSource::kCalibrate) {
        // The paper's assumption needs no calibration pose; the gyro bias then comes from the
        // first 2 s whatever they hold (as the paper's still seconds).
        n = rows_within(rec.imu_ua, 2.0);
        out.window_source = "first 2 s (no rest found)";
      } else {
        const bool ua_short = n_ua <= n_fa;
        char b[400];
        std::snprintf(b, sizeof b,
                      "%s: the recording does not begin with the arm still (%.2f s of rest from "
                      "the first sample, %.2f s needed): the mounting comes from the calibration "
                      "pose (arm hanging still, segment frames = navigation frame); give "
                      "arm.json's still_s, or --no-mount-calibration for the paper's sensor = "
                      "segment frame",
                      ua_short ? "imu_upper_arm.csv" : "imu_forearm.csv",
                      static_cast<double>(ua_short ? n_ua : n_fa) * dt, opt.min_rest_s);
        error = b;
        return false;
      }
    }
  }
  out.ua = means(rec.imu_ua, n);
  out.fa = means(rec.imu_fa, n);
  out.window_s = static_cast<double>(n) * dt;
  switch (opt.mount) {
    case MountSource::kNone:
      break;
    case MountSource::kTruth:
      if (!truth_quat(rec.arm_extra, "mount_ua_q_seg_unit", out.mount_ua, error) ||
          !truth_quat(rec.arm_extra, "mount_fa_q_seg_unit", out.mount_fa, error))
        return false;
      break;
    case MountSource::kCalibrate:
      if (opt.init_from_reference) {
        if (rec.reference.empty()) {
          error = "--init-from-reference: the recording has no reference.csv";
          return false;
        }
        out.mount_ua = rec.reference.front().q_nav_ua;
        out.mount_fa = rec.reference.front().q_nav_fa;
      } else {
        if (!k::mount_from_rest(out.ua, out.mount_ua) ||
            !k::mount_from_rest(out.fa, out.mount_fa)) {
          error =
              "the still start's accelerometer or magnetometer mean is unusable (zero, or "
              "the two parallel)";
          return false;
        }
        out.mount_from_accelerometer = true;
      }
      break;
  }
  return true;
}

bool given_axes(const Recording& rec, Eigen::Vector3d& j1_ua, Eigen::Vector3d& j2_fa) {
  if (!rec.has_axes) return false;
  j1_ua = rec.elbow_axis_ua;
  j2_fa = rec.pronation_axis_fa;
  return true;
}

kernels::ArmParams<double> arm_with_mounts(const Recording& rec, const StartCalibration& cal) {
  kernels::ArmParams<double> a = rec.arm;
  a.upper_arm.q_seg_unit = cal.mount_ua;
  a.forearm.q_seg_unit = cal.mount_fa;
  return a;
}

}  // namespace bracelet::hostsim::sim
