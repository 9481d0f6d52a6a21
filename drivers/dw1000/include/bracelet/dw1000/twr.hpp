// Double-sided two-way ranging (DS-TWR): the tag (initiator) and anchor (responder) roles.
//
//   tag                                   anchor
//   t1  Poll   ------------------------>  t2
//   t4  <------------------------ Answer  t3 = delayed TX at t2 + answer_reply_delay
//   t5  Final  ------------------------>  t6   (t5 = delayed TX at t4 + final_reply_delay)
//       <------------------------ Report       (t2, t3, t6)
//
// The tag computes the range itself with the asymmetric DS-TWR formula (Neirynck, Luk, McLaughlin,
// "An alternative double-sided two-way ranging method", WPNC 2016), which cancels clock offset to
// first order:
//   Tround1 = t4 - t1, Treply1 = t3 - t2, Tround2 = t6 - t3, Treply2 = t5 - t4,
//   tof = (Tround1 Tround2 - Treply1 Treply2) / (Tround1 + Tround2 + Treply1 + Treply2).
// The single-sided estimate (Tround1 - Treply1) / 2 is reported beside it as a diagnostic.
//
// One round = one exchange with each anchor in turn. An anchor that does not answer leaves a gap
// (valid = false with the reason), never the previous round's range; so does a range that comes
// out negative or beyond TagParams::max_range_m (kImplausible, counted). Both roles are
// non-blocking state machines: step() handles the pending radio events and returns; the 100 Hz loop
// (or the IRQ) calls it.
#pragma once

#include <cstddef>
#include <cstdint>

#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/frame.hpp"
#include "bracelet/hal/interfaces.hpp"

namespace bracelet::dw1000 {

constexpr std::size_t kMaxAnchors = 8;

/// The six timestamps of one exchange (40-bit ticks, each in its own device's clock).
struct TwrTimestamps {
  std::uint64_t t_poll_tx = 0;    ///< t1, tag
  std::uint64_t t_poll_rx = 0;    ///< t2, anchor
  std::uint64_t t_answer_tx = 0;  ///< t3, anchor
  std::uint64_t t_answer_rx = 0;  ///< t4, tag
  std::uint64_t t_final_tx = 0;   ///< t5, tag
  std::uint64_t t_final_rx = 0;   ///< t6, anchor
};

/// Longest interval the formula accepts [ticks]: 2^31 ticks = 33.6 ms, so the products fit in
/// int64.
constexpr std::uint64_t kMaxTwrIntervalTicks = 1ull << 31;

/// DS-TWR time of flight [ticks] (formula above, 40-bit wrap-around handled). false if an interval
/// exceeds kMaxTwrIntervalTicks or the denominator is zero.
bool ds_twr_tof_ticks(const TwrTimestamps& ts, double& tof_ticks);
/// Single-sided estimate (Tround1 - Treply1) / 2 [ticks]: biased by clock offset (diagnostic).
double ss_twr_tof_ticks(const TwrTimestamps& ts);

enum class RangeStatus : std::uint8_t {
  kOk = 0,
  kNotAttempted,   ///< round ended (or not yet reached this anchor)
  kNoAnswer,       ///< frame wait timeout or RX error waiting for the Answer
  kNoReport,       ///< frame wait timeout or RX error waiting for the Report
  kTxLate,         ///< the delayed Final could not be scheduled in time
  kBadTimestamps,  ///< intervals out of range: exchange discarded
  kWatchdog,       ///< the exchange outlived exchange_timeout_us
  kDriverError,    ///< SPI/GPIO failure
  kImplausible,    ///< the DS-TWR range is negative or beyond TagParams::max_range_m
};
const char* to_string(RangeStatus s);

struct AnchorRange {
  std::uint16_t anchor = 0;  ///< anchor short address
  RangeStatus status = RangeStatus::kNotAttempted;
  bool valid = false;              ///< range_m holds this round's DS-TWR range
  double range_m = 0.0;            ///< DS-TWR range [m] (valid only)
  double ss_range_m = 0.0;         ///< single-sided estimate [m] (valid only, diagnostic)
  std::uint64_t t_poll_tx_us = 0;  ///< host clock when this exchange started [us]
  TwrTimestamps ts;                ///< raw timestamps (valid only)
};

struct RangingRound {
  std::uint32_t index = 0;       ///< round counter
  std::uint64_t t_start_us = 0;  ///< host clock at start_round() [us]
  std::size_t n_anchors = 0;
  AnchorRange anchors[kMaxAnchors];
};

/// Counters of a role: exchanges, outcomes, and every rejected frame by reason.
struct TwrCounters {
  std::uint32_t rounds = 0;
  std::uint32_t exchanges = 0;
  std::uint32_t ranges_ok = 0;
  std::uint32_t gaps = 0;
  std::uint32_t tx_late = 0;
  std::uint32_t watchdog = 0;
  std::uint32_t rx_errors = 0;          ///< RX errors and timeouts seen by the role
  std::uint32_t tx_stamp_mismatch = 0;  ///< delayed TX stamp differed from the predicted one
  std::uint32_t driver_errors = 0;
  std::uint32_t implausible = 0;  ///< tag: ranges negative or beyond max_range_m (discarded)
  std::uint32_t rejected[kRejectCount] = {};
  std::uint32_t rejected_total() const {
    std::uint32_t n = 0;
    for (std::uint32_t r : rejected) n += r;
    return n;
  }
};

struct TagParams {
  std::size_t n_anchors = 4;  ///< anchors ranged per round (<= kMaxAnchors)
  /// Anchor short addresses, in ranging order.
  std::uint16_t anchors[kMaxAnchors] = {0x0A01, 0x0A02, 0x0A03, 0x0A04, 0, 0, 0, 0};
  /// Delay from the Answer's RX stamp to the Final's RMARKER [us]: must cover IRQ latency, the SPI
  /// work and the Final's preamble (~140 us at 128 symbols).
  double final_reply_delay_us = 500.0;
  /// Frame wait timeouts after the Poll and after the Final [us] (RX_FWTO).
  std::uint16_t answer_timeout_us = 1000;
  std::uint16_t report_timeout_us = 1000;
  /// Software watchdog per exchange [us] (a lost IRQ cannot stall the round).
  std::uint32_t exchange_timeout_us = 5000;
  /// Events handled per step() at most (keeps step() bounded).
  std::size_t max_events_per_step = 8;
  /// Longest range taken as one [m]; a longer one, like a negative one, is kImplausible. 1 km:
  /// far beyond a DW1000 link's reach (about 300 m line of sight at 6.8 Mbps), so no real range is
  /// lost, and a corrupted timestamp (up to 2^31 ticks, 10 000 km) is caught.
  double max_range_m = 1000.0;
};

class TwrTag {
 public:
  TwrTag(Dw1000& radio, hal::Clock& clock, const TagParams& params = {});

  /// Starts a round with every anchor; false if a round is running.
  bool start_round();
  /// Non-blocking: handles pending radio events and the watchdog.
  void step();
  bool busy() const { return state_ != State::kIdle; }
  /// A finished round is available (until take_round()).
  bool round_ready() const { return ready_; }
  /// Copies the finished round out and clears round_ready(); false if none.
  bool take_round(RangingRound& out);
  const RangingRound& current_round() const { return round_; }
  const TwrCounters& counters() const { return counters_; }
  const TagParams& params() const { return params_; }

  /// For tests: the frame handler the radio path uses (untrusted bytes in).
  void on_frame(const std::uint8_t* data, std::size_t len, std::uint64_t rx_stamp);

 private:
  enum class State : std::uint8_t { kIdle, kWaitAnswer, kWaitReport };
  void begin_exchange();
  void end_exchange(RangeStatus status);
  void reject(Reject r);
  void rearm_rx();

  Dw1000& radio_;
  hal::Clock& clock_;
  TagParams params_;
  State state_ = State::kIdle;
  std::size_t current_ = 0;
  std::uint8_t seq_ = 0;
  std::uint8_t xid_ = 0;
  bool have_poll_tx_ = false;
  bool final_pending_ = false;
  std::uint64_t deadline_us_ = 0;
  TwrTimestamps ts_;
  RangingRound round_;
  bool ready_ = false;
  std::uint32_t round_index_ = 0;
  SeqFilter seq_filter_;
  TwrCounters counters_;
};

struct AnchorParams {
  /// Delay from the Poll's RX stamp to the Answer's RMARKER [us].
  double answer_reply_delay_us = 500.0;
  /// How long the anchor waits for the Final after its Answer [us] before it drops the exchange.
  std::uint32_t final_timeout_us = 5000;
  std::size_t max_events_per_step = 8;
};

class TwrAnchor {
 public:
  TwrAnchor(Dw1000& radio, hal::Clock& clock, const AnchorParams& params = {});
  /// Turns the receiver on (after Dw1000::init()).
  Error start();
  /// Non-blocking: handles pending radio events.
  void step();
  const TwrCounters& counters() const { return counters_; }

  /// For tests: the frame handler the radio path uses (untrusted bytes in).
  void on_frame(const std::uint8_t* data, std::size_t len, std::uint64_t rx_stamp);

 private:
  enum class State : std::uint8_t { kListen, kWaitFinal, kSendReport };
  void listen();
  void reject(Reject r);

  Dw1000& radio_;
  hal::Clock& clock_;
  AnchorParams params_;
  State state_ = State::kListen;
  std::uint8_t seq_ = 0;
  std::uint16_t tag_ = 0;
  std::uint8_t xid_ = 0;
  std::uint64_t t_poll_rx_ = 0;
  std::uint64_t t_answer_tx_ = 0;
  bool answer_in_flight_ = false;
  std::uint64_t deadline_us_ = 0;
  SeqFilter seq_filter_;
  TwrCounters counters_;
};

}  // namespace bracelet::dw1000
