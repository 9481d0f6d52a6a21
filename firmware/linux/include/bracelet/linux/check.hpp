// `bracelet --check`: what is on the bus, without starting the loop. Each check says what it found
// (or what did not answer) in one line; independent of the backends, so tests run them on
// host-sim's device benches.
#pragma once

#include <cstdint>
#include <string>

#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/hal/interfaces.hpp"
#include "bracelet/hosted/calibration_file.hpp"

namespace bracelet::linux_node {

/// The MPU-9250: init (WHO_AM_I, the AK8963's WIA and fuse-ROM ASA, hence the sensor id), then one
/// data-ready wait on `int_line` (the INT wire, or the polled status) and one sample read.
/// `calibration`, when given, is compared by its sensor id. True when all of it answered;
/// `line` says what was found either way.
bool check_mpu9250(drivers::mpu9250::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock,
                   std::uint32_t int_line, const hosted::CalibrationFile* calibration,
                   std::string& line);

/// The DW1000: DEV_ID (0xDECA0130), then init (soft reset, LDE load, configuration).
bool check_dw1000(dw1000::Dw1000& radio, std::string& line);

}  // namespace bracelet::linux_node
