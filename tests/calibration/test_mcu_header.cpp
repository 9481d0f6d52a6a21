// toolchain/calibration_header.py's compiled-in calibration (the MCU image's) equals the C++
// reader's driver calibration of the same file, float for float; the forearm, given no file, is
// the identity.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "bracelet/hosted/calibration_file.hpp"
#include "mcu_calibration.hpp"

namespace {

using namespace bracelet;

TEST(McuCalibrationHeader, HoldsWhatTheReaderReads) {
  hosted::CalibrationFile f;
  std::string err;
  ASSERT_TRUE(hosted::load_calibration(
      std::string(BRACELET_SOURCE_DIR) + "/tests/data/calibration_example.json", f, err))
      << err;
  ASSERT_TRUE(f.has_mag && f.has_gyro && f.has_acc);
  const drivers::mpu9250::Calibration d = hosted::to_driver(f);
  const auto& c = bracelet_mcu_calibration::kUnit[0];
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(c.gyro_bias_rad_s[i], d.gyro_bias_rad_s[i]) << i;
    EXPECT_EQ(c.accel_offset_m_s2[i], d.accel_offset_m_s2[i]) << i;
    EXPECT_EQ(c.accel_scale[i], d.accel_scale[i]) << i;
    EXPECT_EQ(c.mag_hard_iron_uT[i], d.mag_hard_iron_uT[i]) << i;
    for (int j = 0; j < 3; ++j) EXPECT_EQ(c.mag_soft_iron[i][j], d.mag_soft_iron[i][j]);
  }
  EXPECT_STREQ(bracelet_mcu_calibration::kSensor[0], f.sensor.c_str());
  const drivers::mpu9250::Calibration identity;
  EXPECT_EQ(std::memcmp(&bracelet_mcu_calibration::kUnit[1], &identity, sizeof identity), 0);
  EXPECT_STREQ(bracelet_mcu_calibration::kSensor[1], "");
}

}  // namespace
