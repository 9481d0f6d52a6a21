// The rcv_uwb reader: times as UTC, file:line errors on bad rows, the real files when present.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "uwb/rcv_data.hpp"

namespace hs = bracelet::hostsim;
namespace fs = std::filesystem;

namespace {

const char kYaml[] =
    "anchor1:\n  - position:\n      data: [0.7, 0.8, 0.5]\n  - orientation:\n      data: [0, 0, 0, "
    "1]\n\nanchor2:\n  - position:\n      data: [-0.7, 0.7, 0.5]\n  - orientation:\n      data: "
    "[0, 0, 0, 1]\nanchor3:\n  - position:\n      data: [-0.7, -0.7, 0.6]\nanchor4:\n  - "
    "position:\n      data: [0.8, -0.6, 0.6]\n";
const char kHeader[] =
    "Time,Address,Range,Rxpower,Position X,Position Y,Position Z,Orientation X,Orientation "
    "Y,Orientation Z,Orientation W\n";
const char kGtHeader[] =
    "Time,Position X,Position Y,Position Z,Orientation X,Orientation Y,Orientation Z,Orientation "
    "W\n";

class RcvFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("uwbekf_rcv_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    write("anchor.yaml", kYaml);
    for (int k = 1; k <= 4; ++k) {
      write("anchor_" + std::to_string(k) + ".csv",
            std::string(kHeader) + "2024-06-09 19:39:13.438740,8" + std::to_string(k) +
                ",1.45,-62.67,0.05,-0.004,0.076,0,0,0,1\n" + "2024-06-09 19:39:13.600000,8" +
                std::to_string(k) + ",1.46,-62.00,0.05,-0.004,0.076,0,0,0,1\n");
    }
    write("gt.csv", std::string(kGtHeader) +
                        "2024-06-09 19:39:13.400000,0.05,-0.004,0.076,0,0,0,1\n"
                        "2024-06-09 19:39:13.410000,0.06,-0.004,0.076,0,0,0,1\n");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
  }
  std::string load_error() {
    hs::RcvSequence s;
    std::string err;
    EXPECT_FALSE(hs::load_rcv_sequence(dir_.string(), s, err));
    return err;
  }
  fs::path dir_;
};

}  // namespace

TEST(RcvTime, IsoDateTimeReadAsUtc) {
  double t = 0;
  ASSERT_TRUE(hs::parse_iso_utc("1970-01-01 00:00:00", t));
  EXPECT_EQ(t, 0.0);
  ASSERT_TRUE(hs::parse_iso_utc("2024-06-09 19:39:13.438740", t));
  EXPECT_NEAR(t, 1717961953.438740, 1e-6);  // date -u -d '2024-06-09 19:39:13' +%s = 1717961953
  ASSERT_TRUE(hs::parse_iso_utc("2024-02-29T23:59:59.5", t));
  EXPECT_NEAR(t, 1709251199.5, 1e-6);
  EXPECT_FALSE(hs::parse_iso_utc("2024-06-09", t));
  EXPECT_FALSE(hs::parse_iso_utc("2024-13-09 19:39:13", t));
  EXPECT_FALSE(hs::parse_iso_utc("2024-06-09 19:39:13.", t));
  EXPECT_FALSE(hs::parse_iso_utc("2024-06-09 19:39:13.4x", t));
  EXPECT_FALSE(hs::parse_iso_utc("2024/06/09 19:39:13", t));
  // A day the month does not have was once read as the next month's (2024-02-31 = March 2).
  for (const char* bad :
       {"2024-02-31 10:00:00", "2023-02-29 10:00:00", "2100-02-29 10:00:00", "2024-04-31 10:00:00",
        "2024-06-00 10:00:00", "2024-06-09 24:00:00", "2024-06-09 23:59:60", "+024-06-09 10:00:00",
        "2024-+6-09 10:00:00", "2024-06- 9 10:00:00", "1969-12-31 23:59:59"})
    EXPECT_FALSE(hs::parse_iso_utc(bad, t)) << bad;
  EXPECT_TRUE(hs::parse_iso_utc("2000-02-29 10:00:00", t));  // 2000 is a leap year
  EXPECT_TRUE(hs::parse_iso_utc("2024-12-31 23:59:59", t));
}

TEST_F(RcvFiles, LoadsAGoodSequence) {
  hs::RcvSequence s;
  std::string err;
  ASSERT_TRUE(hs::load_rcv_sequence(dir_.string(), s, err)) << err;
  ASSERT_EQ(s.anchors_m.size(), 4u);
  EXPECT_DOUBLE_EQ(s.anchors_m[2].z(), 0.6);
  ASSERT_EQ(s.ranges.size(), 8u);
  EXPECT_EQ(s.ranges[0].address, 81);
  EXPECT_NEAR(s.ranges[0].t_s, 1717961953.43874, 1e-6);
  EXPECT_EQ(s.gt.size(), 2u);
  Eigen::Vector3d p;
  ASSERT_TRUE(hs::reference_at(s.gt, 1717961953.405, 0.05, p));
  EXPECT_NEAR(p.x(), 0.055, 1e-6);  // a double at 1.7e9 s resolves 2.4e-7 s of the 10 ms step
  EXPECT_FALSE(hs::reference_at(s.gt, 1717961953.5, 0.05, p));  // after the stream
}

TEST_F(RcvFiles, BadRangeRowNamesFileAndLine) {
  write("anchor_3.csv", std::string(kHeader) +
                            "2024-06-09 19:39:13.438740,83,1.45,-62.67,0.05,-0.004,0.076,0,0,0,1\n"
                            "2024-06-09 19:39:13.538740,83,abc,-62.67,0.05,-0.004,0.076,0,0,0,1\n");
  const std::string err = load_error();
  EXPECT_NE(err.find("anchor_3.csv:3"), std::string::npos) << err;
  EXPECT_NE(err.find("Range"), std::string::npos) << err;
}

TEST_F(RcvFiles, BadTimeShortRowAndBackwardsTime) {
  write("anchor_1.csv",
        std::string(kHeader) +
            "2024-06-09 25:39:13.438740,81,1.45,-62.67,0.05,-0.004,0.076,0,0,0,1\n");
  EXPECT_NE(load_error().find("anchor_1.csv:2: column 'Time'"), std::string::npos);
  write("anchor_1.csv", std::string(kHeader) + "2024-06-09 19:39:13.4,81,1.45\n");
  EXPECT_NE(load_error().find("anchor_1.csv:2: 3 fields"), std::string::npos);
  write("anchor_1.csv", std::string(kHeader) +
                            "2024-06-09 19:39:14.4,81,1.45,-62.67,0.05,-0.004,0.076,0,0,0,1\n"
                            "2024-06-09 19:39:13.4,81,1.45,-62.67,0.05,-0.004,0.076,0,0,0,1\n");
  EXPECT_NE(load_error().find("anchor_1.csv:3: time goes backwards"), std::string::npos);
  write("anchor_1.csv", std::string(kHeader) +
                            "2024-06-09 19:39:13.4,81,1.45,-62.67,0.05,-0.004,0.076,0,0,0,1\n"
                            "2024-06-09 19:39:14.4,99,1.45,-62.67,0.05,-0.004,0.076,0,0,0,1\n");
  EXPECT_NE(load_error().find("anchor_1.csv:3: address 99"), std::string::npos);
}

TEST_F(RcvFiles, BadYamlAndGtAndMissingFiles) {
  write("gt.csv", std::string(kGtHeader) + "2024-06-09 19:39:13.4,0.05,nan,0.076,0,0,0,1\n");
  EXPECT_NE(load_error().find("gt.csv:2: column 'Position Y'"), std::string::npos);
  write("anchor.yaml", "anchor1:\n  - position:\n      data: [0.7, 0.8]\n");
  EXPECT_NE(load_error().find("anchor.yaml:3"), std::string::npos);
  write("anchor.yaml",
        "anchor1:\n  - position:\n      data: [0.7, 0.8, 1]\nanchor3:\n  - "
        "position:\n      data: [0.7, 0.8, 1]\n");
  EXPECT_NE(load_error().find("anchor2 is missing"), std::string::npos);
  write("anchor.yaml", kYaml);
  fs::remove(dir_ / "anchor_4.csv");
  EXPECT_NE(load_error().find("anchor_4.csv: cannot open"), std::string::npos);
  write("anchor_4.csv", "Time,Address\n");
  EXPECT_NE(load_error().find("anchor_4.csv:1: header lacks column 'Range'"), std::string::npos);
}

TEST_F(RcvFiles, NumbersAreStrictDecimal) {
  write("anchor_2.csv",
        std::string(kHeader) +
            "2024-06-09 19:39:13.438740,82,0x1.8p0,-62.67,0.05,-0.004,0.076,0,0,0,1\n");
  EXPECT_NE(load_error().find("anchor_2.csv:2: column 'Range': '0x1.8p0' is not a finite number"),
            std::string::npos);
  write("anchor_2.csv", std::string(kHeader) +
                            "2024-06-09 19:39:13.438740,82,inf,-62.67,0.05,-0.004,0.076,0,0,0,1\n");
  EXPECT_NE(load_error().find("anchor_2.csv:2: column 'Range'"), std::string::npos);
  write("anchor_2.csv", kHeader);
  write("anchor.yaml",
        std::string(kYaml).replace(std::string(kYaml).find("0.7, 0.8"), 3, "0x0.b3p0"));
  EXPECT_NE(load_error().find("anchor.yaml:3: position needs three finite numbers"),
            std::string::npos);
}

// An anchor file with a header and no rows once gave "RMSE over 0 rows: 0.000" and exit 0.
TEST_F(RcvFiles, AnAnchorFileWithoutRowsIsAnError) {
  write("anchor_2.csv", kHeader);
  EXPECT_EQ(load_error(), (dir_ / "anchor_2.csv").string() + ": no ranges (a header and no rows)");
}

// No time of flight is negative: such a recorded range is kept, marked invalid, counted.
TEST_F(RcvFiles, ANegativeRangeIsInvalidAndCounted) {
  write("anchor_3.csv",
        std::string(kHeader) +
            "2024-06-09 19:39:13.438740,83,-1.5,-62.67,0.05,-0.004,0.076,0,0,0,1\n"
            "2024-06-09 19:39:13.538740,83,1.47,-62.67,0.05,-0.004,0.076,0,0,0,1\n");
  hs::RcvSequence s;
  std::string err;
  ASSERT_TRUE(hs::load_rcv_sequence(dir_.string(), s, err)) << err;
  EXPECT_EQ(s.negative_ranges, 1u);
  EXPECT_EQ(s.first_negative, (dir_ / "anchor_3.csv").string() + ":2");
  int invalid = 0;
  for (const hs::RcvRange& r : s.ranges) invalid += !r.valid && r.range_m == -1.5 ? 1 : 0;
  EXPECT_EQ(invalid, 1);
}

TEST_F(RcvFiles, CollinearOrCoincidentAnchorsAreAnErrorNamingTheFile) {
  const std::string yaml = (dir_ / "anchor.yaml").string();
  write("anchor.yaml",
        "anchor1:\n  - position:\n      data: [0, 0, 1]\nanchor2:\n  - position:\n      data: [1, "
        "0, 1]\nanchor3:\n  - position:\n      data: [2, 0, 1]\nanchor4:\n  - position:\n      "
        "data: [3, 0, 1]\n");
  EXPECT_EQ(load_error().rfind(yaml + ": anchors collinear (RMS spread 1.12 m", 0), 0u);
  write("anchor.yaml",
        "anchor1:\n  - position:\n      data: [1, 1, 1]\nanchor2:\n  - position:\n      data: [1, "
        "1, 1]\nanchor3:\n  - position:\n      data: [1, 1, 1]\nanchor4:\n  - position:\n      "
        "data: [1, 1, 1]\n");
  EXPECT_EQ(load_error().rfind(yaml + ": anchors coincident", 0), 0u);
}

TEST(RcvReal, Sequence1LoadsWithTheExpectedRows) {
  const std::string dir = std::string(BRACELET_SHARED_DATA) + "/rcv_uwb/sequence1";
  hs::RcvSequence s;
  std::string err;
  if (!hs::load_rcv_sequence(dir, s, err)) GTEST_SKIP() << err;
  EXPECT_EQ(s.anchors_m.size(), 4u);
  EXPECT_EQ(s.ranges.size(), 843u + 842u + 837u + 844u);  // wc -l minus the headers
  EXPECT_EQ(s.gt.size(), 14758u);
  for (size_t i = 1; i < s.ranges.size(); ++i) ASSERT_LE(s.ranges[i - 1].t_s, s.ranges[i].t_s);
}
