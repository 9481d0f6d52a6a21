// Recorded (or true) ranges played through the virtual anchors and the tag's DS-TWR path.
//
//   RangePlayback pb;                               // a tag and 4 anchors in the virtual radio
//   PlayedRound r = pb.ranging_round_from_ranges(t_s, {r1, r2, r3, r4});   // NaN = no range
//   if (r.ranges[k].valid) use(r.ranges[k].range_m);
//
// Each call runs one full DS-TWR round (Poll, Answer, Final, Report to each anchor in turn) through
// the firmware's own Dw1000 driver and TwrTag / TwrAnchor roles on register-level DW1000 models
// whose clocks have different ppm offsets. The medium sets each tag-anchor time of flight to
// ranges_m[k] / c (a negative or huge recorded range included: the timestamps are built so that the
// driver computes it), so the tag computes the recorded range from real 40-bit timestamps, up to
// their quantisation (15.65 ps ticks) and the second-order clock error of DS-TWR (about 10 ppm of
// the range with the default offsets): |computed - given| < 5 mm up to 300 m
// (tests/radio/test_range_playback.cpp). A NaN range makes that anchor's frames vanish: the tag
// reports a gap (valid = false, status kNoAnswer), never a stale value. No noise, bias or loss is
// added (the recorded ranges have their own).
//
// Time: t_s may be on any axis (UNIX seconds, say); the first call defines the origin. Calls must
// not go backwards. A round takes about 6 ms of simulated time; a call whose t_s falls inside the
// previous round starts right after it. Between calls the device clocks keep running (the 40-bit
// counters wrap every 17.2 s).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "bracelet/dw1000/twr.hpp"
#include "radio/radio_sim.hpp"

namespace bracelet::hostsim::radio {

struct RangePlaybackParams {
  /// Clock offsets of the four anchors and the tag [ppm]; DS-TWR cancels them.
  std::array<double, 4> anchor_clock_ppm = {+12.0, -17.5, +6.0, -19.0};
  double tag_clock_ppm = +8.0;
  /// Anchor short addresses (the tag's ranging order).
  std::array<std::uint16_t, 4> anchor_addresses = {0x0A01, 0x0A02, 0x0A03, 0x0A04};
  std::uint16_t tag_address = 0x0B01;
  std::uint64_t seed = 1;
};

struct PlayedRange {
  bool valid = false;  ///< range_m is this round's DS-TWR range
  double range_m = 0.0;
  dw1000::RangeStatus status = dw1000::RangeStatus::kNotAttempted;
};

struct PlayedRound {
  double t_s = 0.0;  ///< the t_s the round was asked for
  std::array<PlayedRange, 4> ranges{};
};

class RangePlayback {
 public:
  /// Throws std::runtime_error if the virtual devices fail to initialise (a bug, not bad input).
  explicit RangePlayback(const RangePlaybackParams& params = {});

  /// One DS-TWR round to the four anchors at time t_s with the given ranges [m] (NaN: no range).
  PlayedRound ranging_round_from_ranges(double t_s, const std::array<double, 4>& ranges_m);

  /// The tag's protocol counters (rounds, gaps, rejected frames) and driver counters.
  const dw1000::TwrCounters& tag_counters() { return sim_->tag().counters(); }
  const dw1000::Counters& tag_driver_counters() { return sim_->driver(0).counters(); }
  RadioSim& sim() { return *sim_; }

 private:
  std::unique_ptr<RadioSim> sim_;
  bool have_origin_ = false;
  double origin_s_ = 0.0;
};

}  // namespace bracelet::hostsim::radio
