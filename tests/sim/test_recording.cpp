// Recording folder writer/reader: round trip, and errors that name file:line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/recording.hpp"
#include "sim/simulator.hpp"

namespace sim = bracelet::hostsim::sim;
namespace hs = bracelet::hostsim;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("bracelet_test_sim_" + name + "_" +
                      std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(d);
  return d.string();
}

hs::Recording small_recording() {
  sim::SimProfile p;
  EXPECT_TRUE(sim::profile_by_name("paper", p));
  p.motion.still_s = 0.5;
  p.motion.motion_s = 1.0;
  return sim::simulate(p, 2, 3);
}

void replace_line(const std::string& path, int line_1based, const std::string& text) {
  std::ifstream in(path);
  std::stringstream out;
  std::string l;
  for (int i = 1; std::getline(in, l); ++i) out << (i == line_1based ? text : l) << "\n";
  in.close();
  std::ofstream(path) << out.str();
}

std::string read_error(const std::string& dir) {
  hs::Recording r;
  std::string err;
  EXPECT_FALSE(hs::read_recording(dir, r, err));
  return err;
}

}  // namespace

TEST(Recording, RoundTrip) {
  const hs::Recording a = small_recording();
  const std::string dir = temp_dir("rt");
  std::string err;
  ASSERT_TRUE(hs::write_recording(dir, a, err)) << err;
  hs::Recording b;
  ASSERT_TRUE(hs::read_recording(dir, b, err)) << err;
  ASSERT_EQ(a.imu_ua.size(), b.imu_ua.size());
  ASSERT_EQ(a.uwb_fa.size(), b.uwb_fa.size());
  ASSERT_EQ(a.reference.size(), b.reference.size());
  EXPECT_EQ(b.anchors.size(), 4u);
  EXPECT_NEAR((a.arm.forearm.tag_offset_m - b.arm.forearm.tag_offset_m).norm(), 0.0, 1e-12);
  EXPECT_NEAR((a.arm.shoulder_nav_m - b.arm.shoulder_nav_m).norm(), 0.0, 1e-12);
  for (std::size_t i = 0; i < a.imu_ua.size(); ++i) {
    // The files hold 9 significant digits.
    EXPECT_NEAR((a.imu_ua[i].gyr_rad_s - b.imu_ua[i].gyr_rad_s).norm(), 0.0,
                1e-8 * (1 + a.imu_ua[i].gyr_rad_s.norm()));
    EXPECT_NEAR((a.imu_fa[i].acc_m_s2 - b.imu_fa[i].acc_m_s2).norm(), 0.0, 1e-7);
    EXPECT_NEAR((a.reference[i].q_nav_fa - b.reference[i].q_nav_fa).norm(), 0.0, 1e-8);
  }
  for (std::size_t i = 0; i < a.uwb_fa.size(); ++i) {
    EXPECT_EQ(a.uwb_fa[i].anchor, b.uwb_fa[i].anchor);
    EXPECT_NEAR(a.uwb_fa[i].range_m, b.uwb_fa[i].range_m, 1e-9);
  }
  const auto* prof = b.arm_extra.find("profile");
  ASSERT_NE(prof, nullptr);
  EXPECT_EQ(prof->as_string(), "paper");
  // reference.csv is optional.
  fs::remove(dir + "/reference.csv");
  hs::Recording c;
  ASSERT_TRUE(hs::read_recording(dir, c, err)) << err;
  EXPECT_TRUE(c.reference.empty());
  fs::remove_all(dir);
}

TEST(Recording, ErrorsNameFileAndLine) {
  const hs::Recording a = small_recording();
  const std::string dir = temp_dir("err");
  std::string err;
  ASSERT_TRUE(hs::write_recording(dir, a, err)) << err;
  const auto fresh = [&] {
    fs::remove_all(dir);
    ASSERT_TRUE(hs::write_recording(dir, a, err)) << err;
  };

  replace_line(dir + "/imu_upper_arm.csv", 5, "0.03,1,2,x,4,5,6,7,8,9");
  err = read_error(dir);
  EXPECT_NE(err.find("imu_upper_arm.csv:5"), std::string::npos) << err;
  EXPECT_NE(err.find("gz"), std::string::npos) << err;

  fresh();
  replace_line(dir + "/uwb_forearm.csv", 3, "0.2,7,2.0");
  err = read_error(dir);
  EXPECT_NE(err.find("uwb_forearm.csv:3"), std::string::npos) << err;
  EXPECT_NE(err.find("anchor"), std::string::npos) << err;

  fresh();
  replace_line(dir + "/imu_forearm.csv", 4, "0.0,1,2,3,4,5,6,7,8,9");  // time goes back
  err = read_error(dir);
  EXPECT_NE(err.find("imu_forearm.csv:4"), std::string::npos) << err;

  fresh();
  replace_line(dir + "/reference.csv", 1, "t_s,ua_x,ua_y");
  err = read_error(dir);
  EXPECT_NE(err.find("reference.csv:1"), std::string::npos) << err;
  EXPECT_NE(err.find("ua_z"), std::string::npos) << err;

  fresh();
  replace_line(dir + "/anchors.csv", 5, "");
  err = read_error(dir);
  EXPECT_NE(err.find("anchors.csv"), std::string::npos) << err;
  EXPECT_NE(err.find("at least 4"), std::string::npos) << err;

  fresh();
  std::ofstream(dir + "/arm.json")
      << "{\"shoulder_nominal_m\": [1, 2], \"upper_arm_length_m\": 0.3}";
  err = read_error(dir);
  EXPECT_NE(err.find("arm.json"), std::string::npos) << err;
  EXPECT_NE(err.find("shoulder_nominal_m"), std::string::npos) << err;

  fresh();
  std::ofstream(dir + "/arm.json") << "{\n  \"shoulder_nominal_m\": [1, 2, 3],\n  oops\n}";
  err = read_error(dir);
  EXPECT_NE(err.find("arm.json:3"), std::string::npos) << err;
  fs::remove_all(dir);
}
