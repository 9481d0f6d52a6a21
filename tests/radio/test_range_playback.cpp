// ranging_round_from_ranges: recorded ranges come back out of the tag's DS-TWR computation.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "radio/range_playback.hpp"

namespace bracelet::hostsim::radio {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(RangePlayback, GivenRangesComeBackWithinQuantisation) {
  RangePlayback pb;
  const std::array<std::array<double, 4>, 5> cases = {{{1.45, 2.10, 3.33, 0.80},
                                                       {0.0, 10.0, 25.0, 4.04},
                                                       {-12.6, 271.79, -143.07, 0.22},
                                                       {3.89, 3.57, 3.77, 4.04},
                                                       {300.0, 0.01, 5.5, 2.0}}};
  double worst = 0.0;
  double t = 1717961953.4387;  // UNIX seconds, as in rcv_uwb
  int implausible = 0;
  for (const auto& c : cases) {
    const PlayedRound r = pb.ranging_round_from_ranges(t, c);
    for (std::size_t k = 0; k < 4; ++k) {
      if (c[k] < 0) {  // the tag's firmware takes no negative time of flight for a range
        EXPECT_FALSE(r.ranges[k].valid) << c[k];
        EXPECT_EQ(r.ranges[k].status, dw1000::RangeStatus::kImplausible) << c[k];
        ++implausible;
        continue;
      }
      ASSERT_TRUE(r.ranges[k].valid) << c[k];
      worst = std::max(worst, std::abs(r.ranges[k].range_m - c[k]));
      EXPECT_NEAR(r.ranges[k].range_m, c[k], 0.005) << c[k];
    }
    t += 0.1;
  }
  EXPECT_EQ(implausible, 2);
  EXPECT_EQ(pb.tag_counters().implausible, 2u);
  std::printf("[ playback ] worst |computed - given| %.4f m\n", worst);
  EXPECT_EQ(pb.tag_counters().tx_stamp_mismatch, 0u);
  EXPECT_TRUE(pb.sim().model_errors().empty());
}

TEST(RangePlayback, MissingRangeIsAGap) {
  RangePlayback pb;
  PlayedRound r = pb.ranging_round_from_ranges(0.0, {2.0, 3.0, 4.0, 5.0});
  for (const auto& x : r.ranges) ASSERT_TRUE(x.valid);
  r = pb.ranging_round_from_ranges(0.1, {2.0, kNaN, 4.0, kNaN});
  EXPECT_TRUE(r.ranges[0].valid);
  EXPECT_FALSE(r.ranges[1].valid);
  EXPECT_EQ(r.ranges[1].status, dw1000::RangeStatus::kNoAnswer);
  EXPECT_EQ(r.ranges[1].range_m, 0.0);
  EXPECT_TRUE(r.ranges[2].valid);
  EXPECT_FALSE(r.ranges[3].valid);
  r = pb.ranging_round_from_ranges(0.2, {2.0, 3.5, 4.0, 5.5});
  EXPECT_NEAR(r.ranges[1].range_m, 3.5, 0.005);
  EXPECT_NEAR(r.ranges[3].range_m, 5.5, 0.005);
}

TEST(RangePlayback, CallsCloserThanARoundStillWork) {
  RangePlayback pb;
  for (int i = 0; i < 5; ++i) {
    const PlayedRound r = pb.ranging_round_from_ranges(100.0 + 1e-4 * i, {1.0, 2.0, 3.0, 4.0});
    for (std::size_t k = 0; k < 4; ++k)
      EXPECT_NEAR(r.ranges[k].range_m, 1.0 + static_cast<double>(k), 0.005);
  }
}

// The first 100 rows of rcv_uwb sequence 1, anchor 1 (real ranges), through the DS-TWR path.
TEST(RangePlayback, RealRcvUwbRangesPlayThrough) {
  const std::string path = std::string(BRACELET_SHARED_DATA) + "/rcv_uwb/sequence1/anchor_1.csv";
  std::ifstream f(path);
  if (!f) GTEST_SKIP() << "no data at " << path;
  std::string line;
  std::getline(f, line);  // header
  RangePlayback pb;
  int n = 0;
  double worst = 0.0;
  double t = 0.0;
  while (n < 100 && std::getline(f, line)) {
    std::stringstream ss(line);
    std::string time, addr, range;
    std::getline(ss, time, ',');
    std::getline(ss, addr, ',');
    std::getline(ss, range, ',');
    const double r = std::stod(range);
    const PlayedRound out = pb.ranging_round_from_ranges(t, {r, kNaN, kNaN, kNaN});
    // The recording's few negative ranges (its outliers) come back as implausible gaps.
    ASSERT_EQ(out.ranges[0].valid, r >= 0) << path << " row " << n + 2 << ": " << r;
    if (r >= 0) worst = std::max(worst, std::abs(out.ranges[0].range_m - r));
    t += 0.1;
    ++n;
  }
  EXPECT_EQ(n, 100);
  EXPECT_LT(worst, 0.005);
}

}  // namespace
}  // namespace bracelet::hostsim::radio
