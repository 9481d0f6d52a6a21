// DS-TWR through the firmware's driver and roles, on the virtual DW1000s and radio medium.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "radio_fixture.hpp"

namespace bracelet::hostsim::radio {
namespace {

using testing::make_world;
using testing::true_range;
using testing::WorldSpec;

TEST(TwrSim, CleanRoundGivesTrueRangesToAllFourAnchors) {
  std::string err;
  auto sim = make_world(WorldSpec{}, err);
  ASSERT_TRUE(sim) << err;
  dw1000::RangingRound r;
  ASSERT_TRUE(sim->run_round(r));
  ASSERT_EQ(r.n_anchors, 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    ASSERT_TRUE(r.anchors[k].valid) << k << " " << dw1000::to_string(r.anchors[k].status);
    // Timestamps are whole 15.65 ps ticks: a few mm of quantisation.
    EXPECT_NEAR(r.anchors[k].range_m, true_range(*sim, k), 0.005) << k;
  }
  EXPECT_TRUE(sim->model_errors().empty()) << sim->model_errors().front();
  EXPECT_EQ(sim->tag().counters().tx_stamp_mismatch, 0u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(sim->anchor(k).counters().tx_stamp_mismatch, 0u);
}

// The claim: +-20 ppm clocks leave DS-TWR below 1 cm, while the single-sided formula errs
// by tens of centimetres (here: metres, with a 500 us reply time) at 10 m.
TEST(TwrSim, DsTwrCancelsClockOffsetWhereSsTwrFails) {
  WorldSpec w;
  w.tag_ppm = +20.0;
  w.anchor_ppm = {-20.0, +20.0, -20.0, -10.0};
  w.tag_position_m = Eigen::Vector3d(0, 0, 0);
  w.anchor_position_m = {Eigen::Vector3d(10, 0, 0), Eigen::Vector3d(0, 10, 0),
                         Eigen::Vector3d(-6, 0, 8), Eigen::Vector3d(0, -8, 6)};
  std::string err;
  auto sim = make_world(w, err);
  ASSERT_TRUE(sim) << err;
  double worst_ds = 0.0;
  double ss_at_10m_minus20 = 0.0;
  for (int round = 0; round < 20; ++round) {
    dw1000::RangingRound r;
    ASSERT_TRUE(sim->run_round(r));
    for (std::size_t k = 0; k < 4; ++k) {
      ASSERT_TRUE(r.anchors[k].valid);
      const double truth = true_range(*sim, k);
      ASSERT_NEAR(truth, 10.0, 1e-9);
      worst_ds = std::max(worst_ds, std::abs(r.anchors[k].range_m - truth));
      if (k == 0) ss_at_10m_minus20 = r.anchors[k].ss_range_m - truth;
    }
    const double err_ss_same_ppm = r.anchors[1].ss_range_m - true_range(*sim, 1);
    EXPECT_LT(std::abs(err_ss_same_ppm), 0.01);  // both +20 ppm: SS-TWR is fine too
    sim->run_until(sim->now() + 0.1);
  }
  std::printf(
      "[ DS vs SS ] 10 m, tag +20 ppm, anchor -20 ppm: DS-TWR worst |error| %.4f m over 20 "
      "rounds x 4 anchors, SS-TWR error %.3f m\n",
      worst_ds, ss_at_10m_minus20);
  EXPECT_LT(worst_ds, 0.01);
  EXPECT_GT(std::abs(ss_at_10m_minus20), 0.3);
}

TEST(TwrSim, DriftingClocksStillBelowOneCentimetre) {
  WorldSpec w;
  w.tag_ppm = 15.0;
  w.anchor_ppm = {-18.0, 5.0, 19.0, -2.0};
  w.drift_ppm_per_s = 0.05;
  std::string err;
  auto sim = make_world(w, err);
  ASSERT_TRUE(sim) << err;
  for (int round = 0; round < 50; ++round) {
    dw1000::RangingRound r;
    ASSERT_TRUE(sim->run_round(r));
    for (std::size_t k = 0; k < 4; ++k) {
      ASSERT_TRUE(r.anchors[k].valid);
      EXPECT_NEAR(r.anchors[k].range_m, true_range(*sim, k), 0.01);
    }
    sim->run_until(sim->now() + 0.5);  // 25 s in all: the 40-bit counters wrap (17.2 s)
  }
}

TEST(TwrSim, DeadAnchorLeavesAGapNeverAStaleRange) {
  std::string err;
  auto sim = make_world(WorldSpec{}, err);
  ASSERT_TRUE(sim) << err;
  dw1000::RangingRound r;
  ASSERT_TRUE(sim->run_round(r));
  ASSERT_TRUE(r.anchors[2].valid);
  sim->link(2).frame_loss_probability = 1.0;
  sim->run_until(sim->now() + 0.1);
  ASSERT_TRUE(sim->run_round(r));
  EXPECT_TRUE(r.anchors[0].valid);
  EXPECT_TRUE(r.anchors[1].valid);
  EXPECT_FALSE(r.anchors[2].valid);
  EXPECT_EQ(r.anchors[2].status, dw1000::RangeStatus::kNoAnswer);
  EXPECT_EQ(r.anchors[2].range_m, 0.0);
  EXPECT_TRUE(r.anchors[3].valid);
  EXPECT_GE(sim->driver(0).counters().rx_frame_wait_timeout, 1u);
  EXPECT_GE(sim->tag().counters().gaps, 1u);
}

// A time of flight that comes out negative (here a link whose timing says -1.5 m, as a Report with
// a wrong t3 does) or beyond 1 km is no range: marked invalid, counted, never handed on as valid.
TEST(TwrSim, NegativeOrFarRangesAreImplausibleNotValid) {
  std::string err;
  auto sim = make_world(WorldSpec{}, err);
  ASSERT_TRUE(sim) << err;
  sim->link(1).use_range_override = true;
  sim->link(1).range_override_m = -1.5;
  sim->link(3).use_range_override = true;
  sim->link(3).range_override_m = 1500.0;
  dw1000::RangingRound r;
  ASSERT_TRUE(sim->run_round(r));
  EXPECT_TRUE(r.anchors[0].valid);
  EXPECT_TRUE(r.anchors[2].valid);
  for (int k : {1, 3}) {
    EXPECT_FALSE(r.anchors[k].valid) << k;
    EXPECT_EQ(r.anchors[k].status, dw1000::RangeStatus::kImplausible) << k;
    EXPECT_EQ(r.anchors[k].range_m, 0.0) << k;
  }
  EXPECT_EQ(sim->tag().counters().implausible, 2u);
  EXPECT_EQ(sim->tag().counters().ranges_ok, 2u);
  // Just inside the bound, and close to zero, are ranges.
  sim->link(1).range_override_m = 0.05;
  sim->link(3).range_override_m = 999.0;
  sim->run_until(sim->now() + 0.1);
  ASSERT_TRUE(sim->run_round(r));
  EXPECT_TRUE(r.anchors[3].valid);
  EXPECT_NEAR(r.anchors[3].range_m, 999.0, 0.01);
  EXPECT_EQ(sim->tag().counters().implausible, 2u);
  EXPECT_STREQ(dw1000::to_string(dw1000::RangeStatus::kImplausible), "implausible");
}

TEST(TwrSim, ReceiveErrorsAreCountedAndRecovered) {
  WorldSpec w;
  for (auto& l : w.links) {
    l.crc_error_probability = 0.05;
    l.phy_header_error_probability = 0.05;
    l.frame_loss_probability = 0.05;
  }
  w.seed = 7;
  std::string err;
  auto sim = make_world(w, err);
  ASSERT_TRUE(sim) << err;
  int valid = 0, gaps = 0;
  for (int round = 0; round < 100; ++round) {
    dw1000::RangingRound r;
    ASSERT_TRUE(sim->run_round(r));
    for (std::size_t k = 0; k < 4; ++k) {
      if (r.anchors[k].valid) {
        ++valid;
        EXPECT_NEAR(r.anchors[k].range_m, true_range(*sim, k), 0.005);
      } else {
        ++gaps;
      }
    }
    sim->run_until(sim->now() + 0.1);
  }
  std::uint32_t crc = sim->driver(0).counters().rx_crc_error;
  std::uint32_t phy = sim->driver(0).counters().rx_phy_header_error;
  std::uint32_t resets = sim->driver(0).counters().rx_resets;
  for (std::size_t k = 0; k < 4; ++k) {
    crc += sim->driver(sim->anchor_node(k)).counters().rx_crc_error;
    phy += sim->driver(sim->anchor_node(k)).counters().rx_phy_header_error;
    resets += sim->driver(sim->anchor_node(k)).counters().rx_resets;
  }
  std::printf(
      "[ errors ] 400 exchanges at 15%% frame trouble: %d ranges, %d gaps, %u CRC, %u PHR, "
      "%u RX resets\n",
      valid, gaps, crc, phy, resets);
  EXPECT_GT(crc, 0u);
  EXPECT_GT(phy, 0u);
  EXPECT_GE(resets, crc + phy);
  EXPECT_GT(gaps, 0);
  EXPECT_GT(valid, 150);  // 4 frames per exchange at 85 %: 0.85^4 = 52 % (~209) expected
  EXPECT_TRUE(sim->model_errors().empty()) << sim->model_errors().front();
}

TEST(TwrSim, BiasNlosAndNoiseShowInTheRanges) {
  WorldSpec w;
  w.links[0].range_bias_m = 0.25;
  w.links[1].nlos_probability = 1.0;
  w.links[1].nlos_excess_mean_m = 0.5;
  w.links[2].range_noise_m = 0.05;
  std::string err;
  auto sim = make_world(w, err);
  ASSERT_TRUE(sim) << err;
  double sum0 = 0, sum1 = 0, sum2 = 0, sq2 = 0;
  const int n = 200;
  for (int round = 0; round < n; ++round) {
    dw1000::RangingRound r;
    ASSERT_TRUE(sim->run_round(r));
    for (std::size_t k = 0; k < 4; ++k) ASSERT_TRUE(r.anchors[k].valid);
    sum0 += r.anchors[0].range_m - true_range(*sim, 0);
    const double e1 = r.anchors[1].range_m - true_range(*sim, 1);
    EXPECT_GT(e1, -0.01);  // NLOS only lengthens
    sum1 += e1;
    const double e2 = r.anchors[2].range_m - true_range(*sim, 2);
    sum2 += e2;
    sq2 += e2 * e2;
    EXPECT_NEAR(r.anchors[3].range_m, true_range(*sim, 3), 0.005);
    sim->run_until(sim->now() + 0.1);
  }
  EXPECT_NEAR(sum0 / n, 0.25, 0.005);
  EXPECT_NEAR(sum1 / n, 0.5, 0.15);
  const double sd2 = std::sqrt(sq2 / n - (sum2 / n) * (sum2 / n));
  EXPECT_GT(sd2, 0.02);
  EXPECT_LT(sd2, 0.1);
}

// Antenna delays are calibration data: a unit whose physical delays differ from the configured ones
// ranges long by the mismatch; configuring its measured delays removes the bias.
TEST(TwrSim, AntennaDelayCalibrationRemovesTheBias) {
  std::string err;
  auto sim = make_world(testing::WorldSpec{}, err);
  ASSERT_TRUE(sim) << err;
  dw1000::RangingRound r;
  ASSERT_TRUE(sim->run_round(r));
  const double before = r.anchors[0].range_m - true_range(*sim, 0);
  EXPECT_NEAR(before, 0.0, 0.003);
  // Miscalibrate anchor 1 by 100 ticks on TX and RX: 100 ticks of flight = 0.469 m.
  dw1000::Config c = sim->driver(sim->anchor_node(0)).config();
  c.tx_antenna_delay_ticks = static_cast<std::uint16_t>(c.tx_antenna_delay_ticks - 100);
  c.rx_antenna_delay_ticks = static_cast<std::uint16_t>(c.rx_antenna_delay_ticks - 100);
  ASSERT_EQ(sim->driver(sim->anchor_node(0)).configure(c), dw1000::Error::kOk);
  ASSERT_TRUE(sim->run_round(r));
  const double miscal = r.anchors[0].range_m - true_range(*sim, 0);
  EXPECT_NEAR(miscal, dw1000::ticks_to_m(100.0), 0.003);
  EXPECT_NEAR(r.anchors[1].range_m, true_range(*sim, 1), 0.003);  // other anchors unaffected
  c.tx_antenna_delay_ticks = static_cast<std::uint16_t>(c.tx_antenna_delay_ticks + 100);
  c.rx_antenna_delay_ticks = static_cast<std::uint16_t>(c.rx_antenna_delay_ticks + 100);
  ASSERT_EQ(sim->driver(sim->anchor_node(0)).configure(c), dw1000::Error::kOk);
  ASSERT_TRUE(sim->run_round(r));
  EXPECT_NEAR(r.anchors[0].range_m, true_range(*sim, 0), 0.003);
}

TEST(TwrSim, ReplayedAndForeignFramesAreRejectedAndCounted) {
  std::string err;
  auto sim = make_world(testing::WorldSpec{}, err);
  ASSERT_TRUE(sim) << err;
  dw1000::RangingRound r;
  ASSERT_TRUE(sim->run_round(r));
  // While the tag waits for anchor 1's Answer (its receiver is on from ~190 us after the start, the
  // Answer's RMARKER comes at ~650 us), a rogue sends an old Answer (exchange id 0, from round 1)
  // and a Report out of turn.
  auto frame = [](dw1000::MsgType t, std::uint8_t xid, std::uint8_t seq) {
    dw1000::Message m;
    m.mac = {seq, 0xDECA, 0x0B01, 0x0A01};
    m.type = t;
    m.xid = xid;
    std::vector<std::uint8_t> b(dw1000::kMaxMacFrameLength);
    b.resize(dw1000::encode_message(m, b.data(), b.size()));
    return b;
  };
  const double t0 = sim->now();
  sim->inject_frame(0, frame(dw1000::MsgType::kAnswer, 0, 99), t0 + 250e-6);
  sim->inject_frame(0, frame(dw1000::MsgType::kReport, 8, 98), t0 + 400e-6);
  ASSERT_TRUE(sim->run_round(r));
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_TRUE(r.anchors[k].valid) << k;
    EXPECT_NEAR(r.anchors[k].range_m, true_range(*sim, k), 0.003);
  }
  const dw1000::TwrCounters& c = sim->tag().counters();
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(dw1000::Reject::kReplayed)], 1u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(dw1000::Reject::kUnexpected)], 1u);
  EXPECT_EQ(c.rejected_total(), 2u);
}

TEST(TwrSim, SameSeedSameRanges) {
  WorldSpec w;
  for (auto& l : w.links) {
    l.range_noise_m = 0.05;
    l.outlier_probability = 0.05;
    l.frame_loss_probability = 0.02;
  }
  std::string err;
  auto a = make_world(w, err);
  auto b = make_world(w, err);
  w.seed = 2;
  auto c = make_world(w, err);
  ASSERT_TRUE(a && b && c) << err;
  bool differs = false;
  for (int round = 0; round < 20; ++round) {
    dw1000::RangingRound ra, rb, rc;
    ASSERT_TRUE(a->run_round(ra));
    ASSERT_TRUE(b->run_round(rb));
    ASSERT_TRUE(c->run_round(rc));
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(ra.anchors[k].valid, rb.anchors[k].valid);
      EXPECT_EQ(ra.anchors[k].range_m, rb.anchors[k].range_m);
      if (ra.anchors[k].range_m != rc.anchors[k].range_m) differs = true;
    }
  }
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace bracelet::hostsim::radio
