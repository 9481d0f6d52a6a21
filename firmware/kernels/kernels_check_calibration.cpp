// Instantiates the calibration kernels for double and float under the same constraints as
// kernels_check.cpp (EIGEN_NO_MALLOC, -fno-exceptions): the proof that they build for each target.
// Fixed point is not among them (mag_calibration.hpp says why).
#include "bracelet/kernels/imu_calibration.hpp"
#include "bracelet/kernels/mag_calibration.hpp"

namespace bracelet::kernels {
template class MagEllipsoidAccumulator<double>;
template class MagEllipsoidAccumulator<float>;
template class MagSampleStore<double, 64>;
template class MagSampleStore<float, 4096>;
template class GyroBiasCalibrator<double>;
template class GyroBiasCalibrator<float>;
template class AccPoseCalibrator<double>;
template class AccPoseCalibrator<float>;

template <typename T>
MagCalibration<T> mag_calibration_check(const MagSampleStore<T, 4096>& store) {
  return fit_mag_calibration<T>([&](auto&& f) { store.for_each(f); }, MagCalParams<T>{});
}
template MagCalibration<double> mag_calibration_check(const MagSampleStore<double, 4096>&);
template MagCalibration<float> mag_calibration_check(const MagSampleStore<float, 4096>&);
}  // namespace bracelet::kernels
