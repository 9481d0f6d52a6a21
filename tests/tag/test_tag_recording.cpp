// The strict tag-recording reader (host-sim/tag/tag_recording.hpp): a good folder read back, and
// every refusal naming file:line and the column.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tag/tag_recording.hpp"

namespace hs = bracelet::hostsim;
namespace fs = std::filesystem;

namespace {

const char* kAnchors =
    "id,x_m,y_m,z_m\n7475,0,0,0\n9524,2.61,2.67,0\n10548,5.52,0.05,1.86\n15155,3.12,-2.59,1.85\n";
const char* kImu =
    "t_s,gx,gy,gz,ax,ay,az\n100.000,0,0,0,0,0,9.81\n100.012,0,0,0,0,0,9.81\n"
    "100.025,0,0,0,0,0,9.81\n";
const char* kUwb =
    "t_s,anchor,range_m\n100.010,7475,3.2\n100.010,9524,4.1\n100.010,10548,3.0\n"
    "100.020,15155,2.5\n";
const char* kRef = "t_s,x_m,y_m,z_m\n100.0,1,2,1.5\n100.02,,,\n100.04,1.1,2,1.5\n";

void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

// A fresh folder per test with the good files; `name` keeps parallel tests apart.
fs::path folder() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path d = fs::temp_directory_path() /
                     (std::string("bracelet_test_tag_") + info->name() + "_" +
                      std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(d);
  fs::create_directories(d);
  write(d / "anchors.csv", kAnchors);
  write(d / "imu_tag.csv", kImu);
  write(d / "uwb_tag.csv", kUwb);
  return d;
}

std::string read_error(const fs::path& d) {
  hs::TagRecording r;
  std::string err;
  EXPECT_FALSE(hs::read_tag_recording(d.string(), r, err));
  return err;
}

}  // namespace

TEST(TagRecording, ReadsAGoodFolder) {
  const fs::path d = folder();
  write(d / "reference.csv", kRef);
  write(d / "tag.json",
        R"({"registration": {"range_bias_m": {"7475": -0.01, "15155": 0.2}}, "x": 1})");
  hs::TagRecording r;
  std::string err;
  ASSERT_TRUE(hs::read_tag_recording(d.string(), r, err)) << err;
  ASSERT_EQ(r.anchors.size(), 4u);
  EXPECT_EQ(r.anchors[2].id, 10548);
  EXPECT_EQ(r.imu.size(), 3u);
  EXPECT_FALSE(r.has_mag);
  ASSERT_EQ(r.uwb.size(), 4u);  // the burst's three ranges are kept, each on its own
  EXPECT_EQ(r.uwb[1].anchor, 1);
  EXPECT_DOUBLE_EQ(r.uwb[1].t_s, r.uwb[0].t_s);
  EXPECT_EQ(r.uwb[3].anchor, 3);
  EXPECT_TRUE(r.has_reference);
  EXPECT_EQ(r.reference.size(), 2u);  // the empty row is a gap
  ASSERT_TRUE(r.has_range_bias);
  EXPECT_DOUBLE_EQ(r.range_bias_m[0], -0.01);
  EXPECT_DOUBLE_EQ(r.range_bias_m[3], 0.2);
  EXPECT_DOUBLE_EQ(r.range_bias_m[1], 0.0);
}

TEST(TagRecording, OptionalFilesAndMagnetometer) {
  const fs::path d = folder();
  write(d / "imu_tag.csv",
        "mx,t_s,gx,gy,gz,ax,ay,az,my,mz\n20,1,0,0,0,0,0,9.8,0,-40\n"
        "21,1.01,0,0,0,0,0,9.8,0,-40\n");
  hs::TagRecording r;
  std::string err;
  ASSERT_TRUE(hs::read_tag_recording(d.string(), r, err)) << err;
  EXPECT_TRUE(r.has_mag);
  EXPECT_DOUBLE_EQ(r.imu[1].mag_uT(0), 21.0);
  EXPECT_DOUBLE_EQ(r.imu[1].acc_m_s2(2), 9.8);
  EXPECT_FALSE(r.has_reference);
  EXPECT_FALSE(r.has_tag_json);
  EXPECT_FALSE(r.has_range_bias);
}

TEST(TagRecording, AnchorErrors) {
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"id,x_m,y_m,z_m\n1,0,0,0\n2,1,0,0\n1,0,1,0\n3,0,0,1\n", "anchors.csv:4: column 'id'"},
      {"id,x_m,y_m,z_m\n1,0,0,0\n2,1,0,0\n3,0,1,0\n4,0,0,inf\n", "anchors.csv:5:"},
      {"id,x_m,y_m,z_m\n1,0,0,0\n2,1,0,0\n3,0,1,0\n4,0,0,nan\n", "anchors.csv:5: column 'z_m'"},
      {"id,x_m,y_m,z_m\n1,0,0,0\n65536,1,0,0\n3,0,1,0\n", "anchors.csv:3: column 'id'"},
      {"id,x_m,y_m,z_m\n1,0,0,0\n2.5,1,0,0\n3,0,1,0\n", "anchors.csv:3: column 'id'"},
      {"id,x_m,y_m,z_m\n1,0,0,0\n2,1,0,0\n", "2 anchors, at least 3"},
      {"id,x_m,y_m,z_m\n1,0,0,0\n2,1,0,0\n3,2,0,0\n", "collinear"},
      {"id,x_m,y_m\n1,0,0\n2,1,0\n3,0,1\n", "anchors.csv:1: header has no column 'z_m'"},
      {"id,x_m,y_m,z_m,w\n1,0,0,0,1\n2,1,0,0,1\n3,0,1,0,1\n", "anchors.csv:1: column 'w'"},
      {"id,x_m,x_m,y_m,z_m\n1,0,0,0,0\n", "anchors.csv:1: column 'x_m' appears twice"},
  };
  for (const Case& c : cases) {
    const fs::path d = folder();
    write(d / "anchors.csv", c.text);
    write(d / "uwb_tag.csv", "t_s,anchor,range_m\n1,1,2\n");
    const std::string err = read_error(d);
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.text << " -> " << err;
  }
  // Nine anchors: too many (the filters hold at most 8).
  std::string nine = "id,x_m,y_m,z_m\n";
  for (int i = 0; i < 9; ++i)
    nine += std::to_string(100 + i) + "," + std::to_string(i % 3) + "," + std::to_string(i / 3) +
            "," + std::to_string(i % 2) + "\n";
  const fs::path d = folder();
  write(d / "anchors.csv", nine);
  const std::string err = read_error(d);
  EXPECT_NE(err.find("anchors.csv:10: more than 8 anchors"), std::string::npos) << err;
}

TEST(TagRecording, ImuErrors) {
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"t_s,gx,gy,gz,ax,ay,az\n1,0,0,0,0,0,9\n0.5,0,0,0,0,0,9\n", "imu_tag.csv:3: column 't_s'"},
      {"t_s,gx,gy,gz,ax,ay,az\n1,0,0,0,0,0,9\n1,0,0,0,0,0,9\n", "imu_tag.csv:3: column 't_s'"},
      {"t_s,gx,gy,gz,ax,ay,az\n1,0,0,0,0,0,9\n2,0,0x10,0,0,0,9\n", "imu_tag.csv:3: column 'gy'"},
      {"t_s,gx,gy,gz,ax,ay,az\n1,0,0,0,0,0,9\n2,0,0,0,,0,9\n", "imu_tag.csv:3: column 'ax'"},
      {"t_s,gx,gy,gz,ax,ay,az,mx,my\n1,0,0,0,0,0,9,1,1\n",
       "imu_tag.csv:1: header has no column 'mz'"},
      {"t_s,gx,gy,gz,ax,ay\n1,0,0,0,0,0\n", "imu_tag.csv:1: header has no column 'az'"},
      {"t_s,gx,gy,gz,ax,ay,az,temp\n1,0,0,0,0,0,9,20\n", "imu_tag.csv:1: column 'temp'"},
  };
  for (const Case& c : cases) {
    const fs::path d = folder();
    write(d / "imu_tag.csv", c.text);
    const std::string err = read_error(d);
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.text << " -> " << err;
  }
}

TEST(TagRecording, UwbErrors) {
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"t_s,anchor,range_m\n1,7475,2\n1,1234,2\n", "uwb_tag.csv:3: column 'anchor': '1234'"},
      {"t_s,anchor,range_m\n1,7475,2\n0.9,9524,2\n", "uwb_tag.csv:3: column 't_s'"},
      {"t_s,anchor,range_m\n1,7475,-0.1\n", "uwb_tag.csv:2: column 'range_m': -0.1 is negative"},
      {"t_s,anchor,range_m\n1,7475,2000\n", "uwb_tag.csv:2: column 'range_m'"},
      {"t_s,anchor,range_m\n1,7475.5,2\n", "uwb_tag.csv:2: column 'anchor'"},
      {"t_s,anchor,range_m\n1,7475,5abc\n", "uwb_tag.csv:2: column 'range_m'"},
      {"t_s,anchor,range\n1,7475,2\n", "uwb_tag.csv:1: column 'range'"},
      {"t_s,anchor,range_m\n", "uwb_tag.csv: no data rows"},
  };
  for (const Case& c : cases) {
    const fs::path d = folder();
    write(d / "uwb_tag.csv", c.text);
    const std::string err = read_error(d);
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.text << " -> " << err;
  }
}

TEST(TagRecording, ReferenceAndJsonErrors) {
  struct Case {
    std::string file, text, expect;
  };
  const Case cases[] = {
      {"reference.csv", "t_s,x_m,y_m,z_m\n1,0,0,0\n1,0,0,0\n", "reference.csv:3: column 't_s'"},
      {"reference.csv", "t_s,x_m,y_m,z_m\n1,0,,0\n", "reference.csv:2: column 'y_m'"},
      {"reference.csv", "t_s,x,y,z\n1,0,0,0\n", "reference.csv:1: column 'x'"},
      {"tag.json", "{\"registration\": {\"range_bias_m\": {\"1\": 0.1}}}", "'1' is not an id"},
      {"tag.json", "{\"registration\": {\"range_bias_m\": {\"7475\": \"a\"}}}", "7475' must be"},
      {"tag.json", "{\"registration\": {\"range_bias_m\": [1]}}", "must be an object"},
      {"tag.json", "{\"a\": 0x10}", "tag.json:1:"},
      {"tag.json", "[1]", "not a JSON object"},
  };
  for (const Case& c : cases) {
    const fs::path d = folder();
    write(d / c.file, c.text);
    const std::string err = read_error(d);
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.text << " -> " << err;
  }
}
