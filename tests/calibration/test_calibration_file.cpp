// The calibration file (firmware/hosted calibration_file.hpp): round trip, merge, the driver's
// calibration from it, the errors that name the field, and the trace header line.
#include <gtest/gtest.h>

#include <string>

#include "bracelet/hosted/calibration_file.hpp"
#include "trace/trace.hpp"

namespace {

using namespace bracelet;
using hosted::CalibrationFile;

CalibrationFile example() {
  CalibrationFile c;
  c.sensor = "mpu9250-asa-b0b1a5";
  c.date = "2026-12-14T10:21:07Z";
  c.source = "test";
  c.has_mag = true;
  c.mag.hard_iron_uT[0] = 12.5;
  c.mag.soft_iron[1][0] = c.mag.soft_iron[0][1] = -0.03;
  c.mag.field_uT = 48.25;
  c.mag.residual_uT = 0.31;
  c.mag.coverage = 0.9;
  c.has_acc = true;
  c.acc.offset_m_s2[2] = 0.3;
  c.acc.scale[1] = 0.985;
  c.acc.poses = 6;
  return c;
}

TEST(CalibrationFile, RoundTripAndDriverCalibration) {
  const CalibrationFile c = example();
  CalibrationFile back;
  std::string err;
  ASSERT_TRUE(hosted::parse_calibration(hosted::format_calibration(c), "c.json", back, err)) << err;
  EXPECT_EQ(back.sensor, c.sensor);
  EXPECT_EQ(back.date, c.date);
  EXPECT_TRUE(back.has_mag && back.has_acc && !back.has_gyro);
  EXPECT_DOUBLE_EQ(back.mag.hard_iron_uT[0], 12.5);
  EXPECT_DOUBLE_EQ(back.mag.soft_iron[0][1], -0.03);
  EXPECT_DOUBLE_EQ(back.mag.field_uT, 48.25);
  EXPECT_EQ(back.acc.poses, 6);
  const drivers::mpu9250::Calibration d = hosted::to_driver(back);
  EXPECT_FLOAT_EQ(d.mag_hard_iron_uT[0], 12.5f);
  EXPECT_FLOAT_EQ(d.mag_soft_iron[1][0], -0.03f);
  EXPECT_FLOAT_EQ(d.accel_offset_m_s2[2], 0.3f);
  EXPECT_FLOAT_EQ(d.accel_scale[1], 0.985f);
  EXPECT_FLOAT_EQ(d.gyro_bias_rad_s[0], 0.0f);  // no gyro section: the identity
}

TEST(CalibrationFile, MergeKeepsTheOtherSections) {
  CalibrationFile g;
  g.sensor = "other";
  g.has_gyro = true;
  g.gyro.bias_rad_s[1] = 0.004;
  const CalibrationFile m = hosted::merge_calibration(example(), g);
  EXPECT_TRUE(m.has_mag && m.has_acc && m.has_gyro);
  EXPECT_DOUBLE_EQ(m.gyro.bias_rad_s[1], 0.004);
  EXPECT_DOUBLE_EQ(m.mag.hard_iron_uT[0], 12.5);
  EXPECT_EQ(m.sensor, "other");
}

TEST(CalibrationFile, ErrorsNameTheField) {
  struct Case {
    const char* text;
    const char* says;
  };
  const Case cases[] = {
      {R"({"version": 2})", "version: version 2 not supported"},
      {R"({"mag": {}})", "version: missing"},
      {R"({"version": 1, "colour": 1})", "colour: unknown key"},
      {R"({"version": 1, "mag": {"hard_iron_uT": [1, 2, 3], "soft_iron": [[1, 0, 0], [0, 1], [0, 0, 1]], "field_uT": 48, "residual_uT": 0.3}})",
       "mag.soft_iron row 2: has 2 numbers, 3 needed"},
      {R"({"version": 1, "mag": {"hard_iron_uT": [1, 2, 3], "soft_iron": [[1, 0, 0], [0, 1, 0], [0, 0, -1]], "field_uT": 48, "residual_uT": 0.3}})",
       "mag.soft_iron: determinant"},
      {R"({"version": 1, "mag": {"hard_iron_uT": [1, 2, 3], "soft_iron": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "residual_uT": 0.3}})",
       "mag.field_uT: missing"},
      {R"({"version": 1, "gyro": {"bias_rad_s": [0, "x", 0]}})",
       "gyro.bias_rad_s: item 2 is not a number"},
      {R"({"version": 1, "acc": {"offset_m_s2": [0, 0, 0], "scale": [1, 0, 1]}})",
       "acc.scale: a scale is not positive"},
      {R"({"version": 1, "mag": )", "bad.json:1:"},
  };
  for (const Case& c : cases) {
    CalibrationFile out;
    std::string err;
    EXPECT_FALSE(hosted::parse_calibration(c.text, "bad.json", out, err)) << c.text;
    EXPECT_NE(err.find(c.says), std::string::npos) << err;
    EXPECT_EQ(err.rfind("bad.json", 0), 0u) << err;
  }
  CalibrationFile out;
  std::string err;
  EXPECT_FALSE(hosted::load_calibration("/nonexistent/cal.json", out, err));
  EXPECT_NE(err.find("/nonexistent/cal.json: cannot open"), std::string::npos);
}

TEST(CalibrationFile, SensorIdFromTheChip) {
  const std::uint8_t asa[3] = {176, 177, 165};
  EXPECT_EQ(hosted::sensor_id_from_chip(0x71, asa), "mpu9250-asa-b0b1a5");
  EXPECT_EQ(hosted::sensor_id_from_chip(0x73, asa), "mpu9255-asa-b0b1a5");
}

TEST(CalibrationTraceLine, RoundTripsThroughTheTraceHeader) {
  drivers::mpu9250::Calibration d = hosted::to_driver(example());
  d.gyro_bias_rad_s[2] = 0.0034567891f;
  hostsim::trace::Trace t;
  t.header.producer = "test";
  hostsim::trace::DeviceInfo line;
  line.name = "mpu9250";
  line.settings = hosted::calibration_trace_settings(d, "mpu9250-asa-b0b1a5");
  t.header.calibrations.push_back(line);
  const std::string text = hostsim::trace::format_trace(t);
  EXPECT_NE(text.find("\ncalibration mpu9250 sensor=mpu9250-asa-b0b1a5 gyro_bias_rad_s=0,0,"),
            std::string::npos)
      << text;
  hostsim::trace::Trace back;
  std::string err;
  ASSERT_TRUE(hostsim::trace::parse_trace(text, "t.trace", back, err)) << err;
  ASSERT_EQ(back.header.calibrations.size(), 1u);
  drivers::mpu9250::Calibration r;
  std::string sensor;
  ASSERT_TRUE(hosted::parse_calibration_trace_settings(back.header.calibrations[0].settings,
                                                       "t.trace", r, sensor, err))
      << err;
  EXPECT_EQ(sensor, "mpu9250-asa-b0b1a5");
  EXPECT_EQ(r.gyro_bias_rad_s[2], d.gyro_bias_rad_s[2]);  // float round trip, exactly
  EXPECT_EQ(r.mag_soft_iron[1][0], d.mag_soft_iron[1][0]);
  EXPECT_EQ(r.accel_scale[1], d.accel_scale[1]);
  // A missing key and a bad value are named.
  auto kv = back.header.calibrations[0].settings;
  kv.pop_back();
  EXPECT_FALSE(hosted::parse_calibration_trace_settings(kv, "t.trace:3", r, sensor, err));
  EXPECT_NE(err.find("t.trace:3: calibration line without mag_soft_iron"), std::string::npos);
  kv = back.header.calibrations[0].settings;
  kv[1].second = "1,2";
  EXPECT_FALSE(hosted::parse_calibration_trace_settings(kv, "t.trace:3", r, sensor, err));
  EXPECT_NE(err.find("gyro_bias_rad_s=\"1,2\" is not 3 comma-separated numbers"), std::string::npos)
      << err;
}

}  // namespace
