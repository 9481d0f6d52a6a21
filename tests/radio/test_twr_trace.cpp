// The tag's HAL traffic recorded into a host-sim trace, then replayed through a fresh driver and
// tag: the replay must follow the trace to the last record and compute the same ranges.
#include <vector>

#include <gtest/gtest.h>

#include "radio_fixture.hpp"
#include "trace/replay.hpp"
#include "trace/trace.hpp"

namespace bracelet::hostsim::radio {
namespace {

TEST(TwrTrace, RecordedRoundsReplayToTheSameRanges) {
  std::unique_ptr<trace::Recorder> rec;
  testing::WorldSpec w;
  w.tag_ppm = 11.0;
  w.anchor_ppm = {-20.0, 3.0, 17.0, -8.0};
  w.links[1].range_noise_m = 0.03;
  w.links[3].frame_loss_probability = 0.3;
  w.before_init = [&](RadioSim& sim) {
    rec = std::make_unique<trace::Recorder>(sim.host_clock(0));
    sim.record(0, *rec);
  };
  std::string err;
  auto sim = testing::make_world(w, err);
  ASSERT_TRUE(sim) << err;
  std::vector<dw1000::RangingRound> live;
  for (int i = 0; i < 6; ++i) {
    dw1000::RangingRound r;
    ASSERT_TRUE(sim->run_round(r));
    live.push_back(r);
    sim->run_until(sim->now() + 0.1);
  }
  trace::Trace& t = rec->trace();
  t.header.producer = "tests/radio/test_twr_trace";
  ASSERT_GT(t.records.size(), 100u);

  // Through the text form, as a file would be.
  trace::Trace parsed;
  ASSERT_TRUE(trace::parse_trace(trace::format_trace(t), "memory", parsed, err)) << err;
  trace::Replay rp(parsed, "memory");
  dw1000::Dw1000 drv(rp.spi(), rp.gpio(), rp.clock(), sim->driver(0).config());
  dw1000::TwrTag tag(drv, rp.clock(), sim->tag().params());
  ASSERT_EQ(drv.init(), dw1000::Error::kOk) << rp.error();
  std::vector<dw1000::RangingRound> replayed;
  while (rp.remaining() > 0 && !rp.diverged()) {
    // The firmware's entry points: a round starts with a clock read, a step with the IRQ line.
    const trace::Record& next = parsed.records[rp.consumed()];
    if (!tag.busy() && next.kind == trace::Kind::kClockNow) {
      tag.start_round();
    } else {
      tag.step();
    }
    dw1000::RangingRound r;
    if (tag.take_round(r)) replayed.push_back(r);
  }
  EXPECT_EQ(rp.finish_report(), "");
  ASSERT_EQ(replayed.size(), live.size());
  int gaps = 0;
  for (std::size_t i = 0; i < live.size(); ++i) {
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(replayed[i].anchors[k].valid, live[i].anchors[k].valid);
      EXPECT_EQ(replayed[i].anchors[k].range_m, live[i].anchors[k].range_m);
      gaps += !live[i].anchors[k].valid;
    }
  }
  EXPECT_GT(gaps, 0);  // the lossy link made some, and they replay as gaps too
}

}  // namespace
}  // namespace bracelet::hostsim::radio
