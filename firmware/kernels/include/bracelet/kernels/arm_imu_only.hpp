// The paper's IMU-only comparison methods (Table 1 and the IMU column of Table 3): one Madgwick
// filter per segment (eq. 7/20 `imu_euler`, eq. 8/21 `imu_rk4`), and the unit positions from the
// two orientations through the arm model (arm_model.hpp, the segments' orientations from the units'
// through the mountings), the shoulder held at its nominal position. The orientation filter is a
// setting (orient_filter.hpp): Madgwick (the paper's) or the project's OrientEskf in its place.
// Pure: no heap, no I/O, no exceptions.
#pragma once

#include <cstdint>

#include "bracelet/kernels/arm_model.hpp"
#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/orient_filter.hpp"

namespace bracelet::kernels {

template <typename T>
struct ArmImuOnlyParams {
  /// Orientation filter settings of both segments (integration kEuler = `imu_euler`, kRk4 =
  /// `imu_rk4`).
  MadgwickParams<T> madgwick{};
  /// The segments' orientation filter: kMadgwick (the paper's methods) or kBest (OrientEskf with
  /// `eskf`, its sample period and use_magnetometer taken from `madgwick`; integration is then the
  /// ESKF's).
  OrientFilterKind filter = OrientFilterKind::kMadgwick;
  OrientEskfParams<T> eskf{};
  /// Gyro bias subtracted before the orientation step (eq. 28's b) [rad/s], per segment. Default 0;
  /// host-sim eval-arm sets it from the still period at the start of a trial.
  Vec3<T> gyr_bias_ua_rad_s = Vec3<T>::Zero();
  Vec3<T> gyr_bias_fa_rad_s = Vec3<T>::Zero();
};

/// One segment's IMU sample: gyro [rad/s], specific force [m/s^2], magnetic field [uT], sensor
/// frame.
template <typename T>
struct ImuSample {
  Vec3<T> gyr_rad_s = Vec3<T>::Zero();
  Vec3<T> acc_m_s2 = Vec3<T>::Zero();
  Vec3<T> mag_uT = Vec3<T>::Zero();
};

template <typename T>
class ArmImuOnly {
 public:
  using Params = ArmImuOnlyParams<T>;

  ArmImuOnly(const ArmParams<T>& arm, const Params& params)
      : arm_(arm), params_(params), ua_(filter_params(params)), fa_(filter_params(params)) {}

  void reset(const Quat<T>& q_nav_ua, const Quat<T>& q_nav_fa) {
    ua_.reset(q_nav_ua);
    fa_.reset(q_nav_fa);
  }

  /// One 100 Hz tick. Returns the two filters' flags, bits 0-7 (upper arm low byte, forearm high
  /// byte).
  std::uint16_t step(const ImuSample<T>& ua, const ImuSample<T>& fa) {
    const std::uint16_t f_ua =
        ua_.update(Vec3<T>(ua.gyr_rad_s - params_.gyr_bias_ua_rad_s), ua.acc_m_s2, ua.mag_uT);
    const std::uint16_t f_fa =
        fa_.update(Vec3<T>(fa.gyr_rad_s - params_.gyr_bias_fa_rad_s), fa.acc_m_s2, fa.mag_uT);
    return static_cast<std::uint16_t>((f_ua & 0xffu) | ((f_fa & 0xffu) << 8));
  }

  const Quat<T>& q_nav_ua() const { return ua_.q_nav_body(); }
  const Quat<T>& q_nav_fa() const { return fa_.q_nav_body(); }
  const OrientFilter<T>& filter_ua() const { return ua_; }
  const OrientFilter<T>& filter_fa() const { return fa_; }
  /// Joints, units and tags of the current estimate (the units' orientations through the
  /// mountings of ArmParams).
  ArmPose<T> pose() const { return arm_forward_units(arm_, q_nav_ua(), q_nav_fa()); }

 private:
  static OrientFilterParams<T> filter_params(const Params& p) {
    OrientFilterParams<T> f;
    f.kind = p.filter;
    f.madgwick = p.madgwick;
    f.best = p.eskf;
    f.best.sample_period_s = p.madgwick.sample_period_s;
    f.best.use_magnetometer = p.madgwick.use_magnetometer;
    return f;
  }

  ArmParams<T> arm_;
  Params params_;
  OrientFilter<T> ua_, fa_;
};

}  // namespace bracelet::kernels
