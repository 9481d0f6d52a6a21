// The recording folder reader's value checks: arm.json's numbers within the body they describe
// (file and key named), anchors.csv's geometry (coincident or collinear refused, coplanar warned).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "sim/recording.hpp"
#include "sim/simulator.hpp"

namespace sim = bracelet::hostsim::sim;
namespace hs = bracelet::hostsim;
namespace fs = std::filesystem;

namespace {

// A short simulated folder, written once per test.
std::string folder(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("bracelet_test_checks_" + name + "_" +
                      std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(d);
  sim::SimProfile p;
  EXPECT_TRUE(sim::profile_by_name("paper", p));
  p.motion.still_s = 0.5;
  p.motion.motion_s = 0.5;
  std::string err;
  EXPECT_TRUE(hs::write_recording(d.string(), sim::simulate(p, 1, 1), err)) << err;
  return d.string();
}

std::string read_error(const std::string& dir) {
  hs::Recording r;
  std::string err;
  EXPECT_FALSE(hs::read_recording(dir, r, err));
  return err;
}

// Sets arm.json's `key` (a top-level number or a units.NAME.KEY vector) to `json`.
void set_arm(const std::string& dir, const std::string& key, const std::string& json) {
  hs::Json j;
  std::string err;
  ASSERT_TRUE(hs::Json::parse_file(dir + "/arm.json", j, err)) << err;
  hs::Json v;
  ASSERT_TRUE(hs::Json::parse(json, "value", v, err)) << err;
  const auto dot = key.find('.');
  if (dot == std::string::npos) {
    j.set(key, v);
  } else {  // units.upper_arm.offset_m
    const std::string unit = key.substr(dot + 1, key.rfind('.') - dot - 1);
    hs::Json units = *j.find("units");
    hs::Json u = *units.find(unit);
    u.set(key.substr(key.rfind('.') + 1), v);
    units.set(unit, u);
    j.set("units", units);
  }
  std::ofstream(dir + "/arm.json") << j.dump(2) << "\n";
}

TEST(RecordingChecks, ArmNumbersOutsideTheBodyAreNamed) {
  const std::string dir = folder("arm");
  const std::string arm = dir + "/arm.json";
  struct Case {
    const char* key;
    const char* value;
    std::string want;
  } cases[] = {
      {"upper_arm_length_m", "1e300", "'upper_arm_length_m' = 1e+300 is outside 0.05..1 m"},
      {"forearm_length_m", "0.01", "'forearm_length_m' = 0.01 is outside 0.05..1 m"},
      {"upper_arm_length_m", "1.5", "'upper_arm_length_m' = 1.5 is outside 0.05..1 m"},
      {"units.forearm.offset_m", "[3, 0, -0.2]",
       "'units.forearm.offset_m' = [3, 0, -0.2] is outside a length of 0.5 m"},
      {"units.upper_arm.tag_offset_m", "[0, -100000, 0]",
       "'units.upper_arm.tag_offset_m' = [0, -100000, 0] is outside a length of 0.5 m"},
      {"shoulder_nominal_m", "[1e9, 1.5, 1.4]",
       "'shoulder_nominal_m' = [1e+09, 1.5, 1.4] is outside 1 km of the origin"},
  };
  hs::Json good;
  std::string err;
  ASSERT_TRUE(hs::Json::parse_file(arm, good, err)) << err;
  for (const Case& c : cases) {
    std::ofstream(arm) << good.dump(2) << "\n";
    set_arm(dir, c.key, c.value);
    EXPECT_EQ(read_error(dir), arm + ": " + c.want);
  }
  // The limits themselves are in range.
  std::ofstream(arm) << good.dump(2) << "\n";
  set_arm(dir, "upper_arm_length_m", "1");
  set_arm(dir, "forearm_length_m", "0.05");
  set_arm(dir, "units.forearm.offset_m", "[0.3, 0, -0.4]");
  hs::Recording r;
  EXPECT_TRUE(hs::read_recording(dir, r, err)) << err;
}

TEST(RecordingChecks, AnchorsOnALineOrAtAPointAreRefusedCoplanarOnesWarned) {
  const std::string dir = folder("anchors");
  const std::string path = dir + "/anchors.csv";
  std::ofstream(path) << "id,x_m,y_m,z_m\n1,1,1,1\n2,1,1,1\n3,1,1,1\n4,1,1,1\n";
  EXPECT_EQ(read_error(dir).rfind(path + ": anchors coincident", 0), 0u);
  std::ofstream(path) << "id,x_m,y_m,z_m\n1,0,0,1\n2,1,0,1\n3,2,0,1\n4,3,0,1\n";
  EXPECT_EQ(read_error(dir).rfind(path + ": anchors collinear", 0), 0u);
  std::ofstream(path) << "id,x_m,y_m,z_m\n1,0,0,1\n2,3,0,1\n3,3,3,1\n4,0,3,1\n";
  hs::Recording r;
  std::string err;
  ::testing::internal::CaptureStderr();
  EXPECT_TRUE(hs::read_recording(dir, r, err)) << err;
  const std::string warned = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(warned.rfind("warning: " + path + ": anchors coplanar", 0), 0u) << warned;
  EXPECT_NE(warned.find("height above their plane is unobservable"), std::string::npos);
}

// A range beyond what the DS-TWR tag takes (1 km) is no range (1e300 was accepted).
TEST(RecordingChecks, ARangeBeyondOneKilometreIsRefused) {
  const std::string dir = folder("range");
  const std::string path = dir + "/uwb_upper_arm.csv";
  std::ofstream(path) << "t_s,anchor,range_m\n0,1,1.5\n0.1,2,1e300\n";
  EXPECT_EQ(read_error(dir), path + ":3: range_m 1e+300 is beyond 1000 m");
  std::ofstream(path) << "t_s,anchor,range_m\n0,1,1.5\n0.1,2,1000\n";
  hs::Recording r;
  std::string err;
  EXPECT_TRUE(hs::read_recording(dir, r, err)) << err;
}

}  // namespace
