// `bracelet --calibrate mag|gyro|acc`: one MPU-9250's calibration session
// (app/calibration_session.hpp) on the live sensor. The driver is initialised without a
// calibration, then every data-ready sample (the same wait and read as the loops, app/imu_unit.hpp)
// goes to the session; a progress line a second says how far it is and what to do; the session
// ends when it has enough, at max_seconds of HAL time or max_ticks, on a stop request, or when the
// HAL has nothing more (a replayed trace). Independent of the backends: tests run it on a replay.
#pragma once

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <string>

#include "bracelet/app/calibration_session.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/hal/interfaces.hpp"
#include "bracelet/hosted/calibration_file.hpp"

namespace bracelet::linux_node {

struct CalibrateOptions {
  app::CalibrationMode mode = app::CalibrationMode::kMag;
  std::uint32_t int_line = 0;                        ///< the MPU-9250's data-ready line
  std::FILE* progress = nullptr;                     ///< a line a second (nullptr: none)
  const volatile std::sig_atomic_t* stop = nullptr;  ///< non-zero: end the session now
  std::uint64_t max_ticks = 0;                       ///< 0: no limit
  double max_seconds = 0.0;                          ///< of HAL time; 0: no limit
  app::CalibrationSessionParams<double> params{};
};

struct CalibrateResult {
  bool enough = false;              ///< the session reached what it needs
  bool usable = false;              ///< `section` holds a result (mag: also enough coverage)
  std::string line;                 ///< what it found (hosted::session_result)
  hosted::CalibrationFile section;  ///< the mode's section, sensor id set
  std::uint64_t ticks = 0;
  std::uint32_t samples = 0;
  bool stopped_by_request = false;
};

/// False with `error` set when the driver could not init (the session never ran).
bool run_calibration(drivers::mpu9250::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock,
                     const CalibrateOptions& opt, CalibrateResult& result, std::string& error);

}  // namespace bracelet::linux_node
