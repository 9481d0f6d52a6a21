// Golden trace: tests/dw1000/data/tag_3rounds.trace is the tag's SPI/GPIO/clock traffic of three
// DS-TWR rounds (written by `host-sim uwb-sim --rounds 3 --noise 0.02 --seed 5 --trace ...`, 10 m
// to four anchors). Replaying it through the driver and TwrTag must follow every record: a change
// in what the firmware writes shows up here as a divergence naming the trace line. Regenerate the
// file with that command when such a change is intended.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bracelet/dw1000/twr.hpp"
#include "trace/replay.hpp"
#include "trace/trace.hpp"

namespace bracelet::dw1000 {
namespace {

namespace trace = hostsim::trace;

TEST(TagReplay, GoldenTraceReplaysToThreeRoundsOfRanges) {
  const std::string path =
      std::string(BRACELET_SOURCE_DIR) + "/tests/dw1000/data/tag_3rounds.trace";
  trace::Trace t;
  std::string err;
  ASSERT_TRUE(trace::load_trace(path, t, err)) << err;
  trace::Replay rp(t, path);
  Config c;
  c.short_address = 0x0B01;
  Dw1000 drv(rp.spi(), rp.gpio(), rp.clock(), c);
  TwrTag tag(drv, rp.clock());
  ASSERT_EQ(drv.init(), Error::kOk) << rp.error();
  std::vector<RangingRound> rounds;
  while (rp.remaining() > 0 && !rp.diverged()) {
    const trace::Record& next = t.records[rp.consumed()];
    if (!tag.busy() && next.kind == trace::Kind::kClockNow) {
      tag.start_round();
    } else {
      tag.step();
    }
    RangingRound r;
    if (tag.take_round(r)) rounds.push_back(r);
  }
  EXPECT_EQ(rp.finish_report(), "");
  ASSERT_EQ(rounds.size(), 3u);
  for (const RangingRound& r : rounds) {
    for (std::size_t k = 0; k < 4; ++k) {
      ASSERT_TRUE(r.anchors[k].valid);
      EXPECT_NEAR(r.anchors[k].range_m, 10.0, 0.1);  // 2 cm timestamp noise
      // Anchors 1 and 3 run at -20 ppm against the tag's +20: single-sided is 3 m off.
      if (k % 2 == 0) {
        EXPECT_NEAR(r.anchors[k].ss_range_m - 10.0, 3.0, 0.1);
      }
    }
  }
  EXPECT_EQ(tag.counters().tx_stamp_mismatch, 0u);
}

}  // namespace
}  // namespace bracelet::dw1000
