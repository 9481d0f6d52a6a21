// A calibration session of one MPU-9250: the samples of one mode go to its kernel
// (kernels/mag_calibration.hpp, kernels/imu_calibration.hpp), and the session says how far it is
// and when it has enough. The same object serves the Linux program's `bracelet --calibrate`, host-
// sim's calibrate-* commands (fed from a recording) and a node that calibrates itself: no heap, no
// I/O, no exceptions (the magnetometer store is a member: kMagStore samples of three T).
//
// Modes:
//   kMag   turn the unit through all orientations: the ellipsoid fit with trimming; the fit is
//          repeated every `refit_every` samples on the samples so far (MagSampleStore), and the
//          session has enough when that fit is ok and its coverage reaches mag.coverage_enough;
//   kGyro  hold it still: the gyro bias of the still windows; enough after gyro.min_still_windows;
//   kAcc   hold it still in six poses or more, each axis once up and once down: enough when
//          AccPoseCalibrator::enough().
// The samples come uncalibrated: the driver must run without a calibration during a session.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/kernels/imu_calibration.hpp"
#include "bracelet/kernels/mag_calibration.hpp"

namespace bracelet::app {

enum class CalibrationMode : std::uint8_t { kMag, kGyro, kAcc };

constexpr const char* to_string(CalibrationMode m) {
  return m == CalibrationMode::kMag ? "mag" : m == CalibrationMode::kGyro ? "gyro" : "acc";
}

/// "mag", "gyro" or "acc"; false for anything else.
inline bool parse_calibration_mode(const char* s, CalibrationMode& out) {
  if (!std::strcmp(s, "mag")) {
    out = CalibrationMode::kMag;
  } else if (!std::strcmp(s, "gyro")) {
    out = CalibrationMode::kGyro;
  } else if (!std::strcmp(s, "acc")) {
    out = CalibrationMode::kAcc;
  } else {
    return false;
  }
  return true;
}

template <typename T>
struct CalibrationSessionParams {
  kernels::MagCalParams<T> mag{};
  kernels::GyroBiasParams<T> gyro{};
  kernels::AccCalParams<T> acc{};
  /// kMag: samples between two provisional fits (100: once a second at 100 Hz).
  std::uint32_t refit_every = 100;
};

template <typename T, std::size_t kMagStore = 4096>
class CalibrationSession {
 public:
  using V = kernels::Vec3<T>;

  CalibrationSession(CalibrationMode mode, const CalibrationSessionParams<T>& p = {})
      : mode_(mode), p_(p), gyro_(p.gyro), acc_(p.acc) {
    store_.reset();
  }

  CalibrationMode mode() const { return mode_; }

  /// One sample in SI units (accel/gyro frame); the magnetometer only when `mag_valid`.
  void add(const V& gyr_rad_s, const V& acc_m_s2, const V& mag_uT, bool mag_valid) {
    ++samples_;
    switch (mode_) {
      case CalibrationMode::kMag:
        if (!mag_valid) return;
        store_.add(mag_uT);
        if (++since_fit_ >= p_.refit_every) refit();
        return;
      case CalibrationMode::kGyro:
        gyro_.add(gyr_rad_s, acc_m_s2);
        return;
      case CalibrationMode::kAcc:
        acc_.add(gyr_rad_s, acc_m_s2);
        return;
    }
  }
  /// One driver sample.
  void add(const drivers::mpu9250::Sample& s) {
    add(V(T(s.gyr_rad_s[0]), T(s.gyr_rad_s[1]), T(s.gyr_rad_s[2])),
        V(T(s.acc_m_s2[0]), T(s.acc_m_s2[1]), T(s.acc_m_s2[2])),
        V(T(s.mag_uT[0]), T(s.mag_uT[1]), T(s.mag_uT[2])), s.mag_valid);
  }

  /// Fits the magnetometer samples so far (add() does it every refit_every samples).
  void refit() {
    since_fit_ = 0;
    mag_fit_ = kernels::fit_mag_calibration<T>([&](auto&& f) { store_.for_each(f); }, p_.mag);
  }

  bool enough() const {
    switch (mode_) {
      case CalibrationMode::kMag:
        return mag_fit_.ok() && mag_fit_.coverage >= p_.mag.coverage_enough;
      case CalibrationMode::kGyro:
        return gyro_.enough();
      case CalibrationMode::kAcc:
        return acc_.enough();
    }
    return false;
  }
  /// How far the session is, 0..1: coverage over what is enough (mag), still windows over those
  /// needed (gyro), poses and axes found (acc: six poses with every axis up and down).
  T progress() const {
    T f = T(0);
    switch (mode_) {
      case CalibrationMode::kMag:
        f = mag_fit_.ok() ? mag_fit_.coverage / p_.mag.coverage_enough : T(0);
        break;
      case CalibrationMode::kGyro:
        f = T(gyro_.still_windows()) / T(p_.gyro.min_still_windows);
        break;
      case CalibrationMode::kAcc: {
        int axes = 0;
        for (int b = 0; b < 6; ++b) axes += (acc_.missing_axes() >> b) & 1u ? 0 : 1;
        const int poses = acc_.poses() < 6 ? acc_.poses() : 6;
        f = T(axes + poses) / T(12);
        break;
      }
    }
    return f < T(1) ? f : T(1);
  }

  std::uint32_t samples() const { return samples_; }
  /// The latest magnetometer fit (refit() first for one over every sample).
  const kernels::MagCalibration<T>& mag() const { return mag_fit_; }
  kernels::GyroBiasResult<T> gyro() const { return gyro_.result(); }
  kernels::AccCalResult<T> acc() const { return acc_.result(); }
  const kernels::AccPoseCalibrator<T>& acc_poses() const { return acc_; }
  const kernels::MagSampleStore<T, kMagStore>& mag_store() const { return store_; }
  const CalibrationSessionParams<T>& params() const { return p_; }

 private:
  CalibrationMode mode_;
  CalibrationSessionParams<T> p_;
  kernels::MagSampleStore<T, kMagStore> store_;
  kernels::MagCalibration<T> mag_fit_{};
  kernels::GyroBiasCalibrator<T> gyro_;
  kernels::AccPoseCalibrator<T> acc_;
  std::uint32_t samples_ = 0;
  std::uint32_t since_fit_ = 0;
};

}  // namespace bracelet::app
