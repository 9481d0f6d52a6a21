// ArmBench: the simulated world behind the two-unit node loop: one hal::Spi, one
// hal::Gpio and one hal::Clock in front of two virtual MPU-9250s (devices/mpu9250_model.hpp) and
// two virtual radios (radio/radio_sim.hpp: a DW1000 tag chip and 4 simulated anchors each), fed
// from a sensor-level recording (sim/recording.hpp).
//
// Wiring (ArmBenchWiring):
//   SPI chip select  0 = MPU-9250 upper arm ("ua")    GPIO line 0 = MPU ua INT (data ready)
//                    1 = MPU-9250 forearm ("fa")                1 = MPU fa INT
//                    2 = DW1000 ua tag                          2 = DW1000 ua IRQ
//                    3 = DW1000 fa tag                          3 = DW1000 fa IRQ
// The node owns both tags' firmware: its dw1000::Dw1000 drivers (tag_radio_config(unit): cs 2/3,
// irq line 2/3, short address 0x0B01 / 0x0B02) and dw1000::TwrTag roles (tag_params(): anchors
// 0x0A01..0x0A04) run outside the radio simulators (MediumParams::tag_firmware_external); the
// anchors' roles run inside them. Anchor k (0-based) of a radio is rec.anchors[k] (anchors.csv
// order) at its anchors.csv position with short address 0x0A01 + k, so RangingRound::anchors[k]
// is that anchor. Clocks: the anchors +12, -17.5, +6, -19 ppm (those of radio/range_playback.cpp,
// both radios: the same physical anchors), the tags +8 (ua) and -11 ppm (fa); DS-TWR cancels them.
//
// World time: one clock for everything, in us (clock().now_us()). It starts when the simulated
// anchors have finished their own init (about 1 ms) and moves only in clock().sleep_us() and
// gpio().wait_edge(); both advance the whole world (both radio simulators, IMU sample latching and
// the range overrides) in time order. start(first_delay_us), called after the node's init, starts
// the feeds: with start_us = now + first_delay_us and t_0 = the earlier of the two IMU streams'
// first rows,
//   world_us(t_s) = start_us + round((t_s - t_0) * 1e6),   recording_time_s() is its inverse.
// IMU row i of a unit is latched into that unit's model at world_us(t_i), and its data-ready edge
// rises then (unless the model's interrupt is not enabled, or row i is in drop_edge[unit]).
//
// Ranges: each unit's range rows are grouped into rounds as host-sim/sim/eval_arm.cpp uwb_fixes()
// does: consecutive rows within round_window_s (0.05 s) of the round's first row, one per anchor
// (a second row of one anchor starts the next round). A round with first-row time t_r is current at
// world time t when world_us(t_r) - round_lead_s <= t < world_us(t_r) + round_hold_s (0.04 s and
// 0.06 s: a 100 ms window around the 10 Hz round); where two windows overlap the later round is
// current. The current round's ranges are the range overrides of that unit's four links
// (LinkParams::use_range_override): an anchor missing from the round, or every anchor when no round
// is current (before start(), between rounds, after the last) or the round is in dead_rounds, is
// NaN, a dead link: the tag reports a gap (valid = false), never a stale range. The overrides are
// updated at each window edge as world time advances, before the radio events at that time run.
// The DS-TWR range the tag computes equals the override up to timestamp quantisation and the
// second-order clock error (< 5 mm, tests/radio/test_range_playback.cpp); no noise is added.
//
// GPIO:
//   wait_edge(MPU INT line k, rising or both, timeout): the earliest data-ready edge of unit k not
//     yet returned. If it is at or before now it returns at once (kOk, t_us = its time); when more
//     than one is pending, the newest is returned and the skipped ones are counted as overruns.
//     Otherwise the world advances to the next edge if it comes within the timeout (kOk), else by
//     the timeout (kTimeout). Once every row of unit k is latched and its edges returned:
//     hal::Status::kEndOfTrace (the feed is over; time does not move). Before start(): kBusError.
//   wait_edge(DW IRQ line k, rising or both, timeout): the DW1000 IRQ is a level (SYS_STATUS &
//     SYS_MASK) that stays high until the driver clears the status bits, so this returns kOk at
//     once (t_us = now) when the line is already high; otherwise the world advances until it goes
//     high (t_us = the first whole us at or after the radio event that raised it) or the timeout
//     passes (kTimeout).
//   A falling edge is kInvalidArg on every line (the node only waits for rising edges).
//   get(): MPU INT lines read low (a 50 us pulse, low whenever the firmware looks); DW IRQ lines
//     read the tag chip's IRQ level.
//   set(): accepted and ignored on the DW lines (as VirtualDw1000::set, for RSTn / WAKEUP); the MPU
//     INT lines are inputs: kInvalidArg.
// SPI: cs 0/1 go to that unit's Mpu9250Model::spi_transfer, cs 2/3 to that unit's tag chip
//   (RadioSim::chip(0)) at the current world time.
// Errors: a model error (Mpu9250Model throws ModelError; a VirtualDw1000 records one; the radio
//   simulator throws) never reaches the firmware as an exception: the message is kept in errors()
//   and the call returns hal::Status::kBusError (sleep_us() only records it). A chip select or line
//   that is not wired is kInvalidArg, also recorded in errors(). Errors the anchors' chips record
//   are collected into errors() as world time advances.
// Faults for tests: drop_edge[unit] (IMU rows whose data-ready edge is not raised; the data is
//   latched all the same, like Mpu9250Bench::drop_edge) and dead_rounds ((unit, round index)
//   rounds whose four links are dead while the round is current).
// Reproducible: the same recording, params and faults give the same bytes on every HAL call (the
//   radio simulators are seeded and add no noise).
//
// Limits: SPI transfers and firmware work take no simulated time (the radio simulator's limit);
// the magnetometer's AK8963 takes every sample the IMU row has (no separate 100 Hz mag clock); the
// recording's rows are fed as they are (no resampling: IMU rows at other rates keep their times);
// a round runs only when the node starts one (ranges of a round the node does not run are unused);
// the tags do not hear each other (one simulator per tag, no collisions between units).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "bracelet/hal/interfaces.hpp"
#include "devices/mpu9250_model.hpp"
#include "radio/radio_sim.hpp"
#include "sim/recording.hpp"

namespace bracelet::hostsim::node {

/// Unit indices used by every per-unit argument.
inline constexpr std::size_t kUnitUa = 0;  ///< upper arm
inline constexpr std::size_t kUnitFa = 1;  ///< forearm
inline constexpr std::size_t kUnits = 2;

/// The bench's fixed wiring (see the table at the top of this file).
struct ArmBenchWiring {
  static constexpr std::uint8_t kMpuUaCs = 0;
  static constexpr std::uint8_t kMpuFaCs = 1;
  static constexpr std::uint8_t kDwUaCs = 2;
  static constexpr std::uint8_t kDwFaCs = 3;
  static constexpr std::uint32_t kMpuUaIntLine = 0;
  static constexpr std::uint32_t kMpuFaIntLine = 1;
  static constexpr std::uint32_t kDwUaIrqLine = 2;
  static constexpr std::uint32_t kDwFaIrqLine = 3;
  static constexpr std::uint8_t mpu_cs(std::size_t unit) {
    return unit == kUnitUa ? kMpuUaCs : kMpuFaCs;
  }
  static constexpr std::uint8_t dw_cs(std::size_t unit) {
    return unit == kUnitUa ? kDwUaCs : kDwFaCs;
  }
  static constexpr std::uint32_t mpu_int_line(std::size_t unit) {
    return unit == kUnitUa ? kMpuUaIntLine : kMpuFaIntLine;
  }
  static constexpr std::uint32_t dw_irq_line(std::size_t unit) {
    return unit == kUnitUa ? kDwUaIrqLine : kDwFaIrqLine;
  }
};

struct ArmBenchParams {
  /// Radio medium seeds: `seed` (ua) and `seed + 1` (fa). No noise is drawn with the defaults.
  std::uint64_t seed = 1;
  /// Virtual MPU-9250 of each unit (WHO_AM_I, ASA fuse values, temperature).
  std::array<devices::Mpu9250ModelParams, kUnits> mpu{};
  /// Anchor clock offsets [ppm] (both radios), tag clock offsets [ppm] (ua, fa).
  std::array<double, 4> anchor_clock_ppm = {+12.0, -17.5, +6.0, -19.0};
  std::array<double, kUnits> tag_clock_ppm = {+8.0, -11.0};
  /// Short addresses: anchors in anchors.csv order, tags (ua, fa).
  std::array<std::uint16_t, 4> anchor_addresses = {0x0A01, 0x0A02, 0x0A03, 0x0A04};
  std::array<std::uint16_t, kUnits> tag_addresses = {0x0B01, 0x0B02};
  /// Grouping of range rows into rounds [s] (EvalOptions::round_window_s of eval_arm).
  double round_window_s = 0.05;
  /// A round is current from its first row's time minus lead to plus hold [s].
  double round_lead_s = 0.04;
  double round_hold_s = 0.06;
};

/// One unit's round of recorded ranges (the grouping rule above).
struct BenchUwbRound {
  double t_s = 0.0;           ///< recording time of its first row [s]
  std::size_t first_row = 0;  ///< index of that row in uwb_ua / uwb_fa
  /// Recorded range per anchor slot (anchors.csv order) [m]; NaN: no row for that anchor.
  std::array<double, 4> range_m{};
};

/// Counters of one unit (everything the bench did that the firmware may want to know about).
struct ArmBenchUnitCounters {
  std::uint64_t rows_latched = 0;    ///< IMU rows latched into the model
  std::uint64_t edges_raised = 0;    ///< data-ready edges raised
  std::uint64_t edges_dropped = 0;   ///< rows whose edge drop_edge suppressed
  std::uint64_t edges_disabled = 0;  ///< rows latched while the model's interrupt was off
  std::uint64_t edges_returned = 0;  ///< MPU wait_edge calls that returned kOk
  std::uint64_t overruns = 0;        ///< pending edges skipped because a newer one was returned
  std::uint64_t mpu_timeouts = 0;    ///< MPU wait_edge calls that returned kTimeout
  std::uint64_t irq_waits = 0;       ///< DW wait_edge calls
  std::uint64_t irq_timeouts = 0;    ///< DW wait_edge calls that returned kTimeout
  std::uint64_t rounds_current = 0;  ///< override updates that made a recorded round current
};

struct ArmBenchCounters {
  std::array<ArmBenchUnitCounters, kUnits> unit{};
};

/// The driver configuration of a unit's tag on the bench wiring (cs 2/3, IRQ line 2/3, the short
/// address of `p`), and the tag role's parameters (4 anchors, `p`'s addresses in ranging order).
/// Free functions: a replay of a bench trace needs them without a bench.
dw1000::Config bench_tag_radio_config(const ArmBenchParams& p, std::size_t unit);
dw1000::TagParams bench_tag_params(const ArmBenchParams& p);

class ArmBench {
 public:
  /// Builds both radios (anchors initialised and listening) and the two IMU models from `rec`.
  /// Throws std::invalid_argument naming the stream and row if `rec` does not have exactly 4
  /// anchors, has a range row of an anchor id not in anchors.csv, or rows going back in time;
  /// std::runtime_error if a simulated anchor fails to initialise (a bug, not bad input).
  explicit ArmBench(const Recording& rec, const ArmBenchParams& params = ArmBenchParams{});
  ~ArmBench();
  ArmBench(const ArmBench&) = delete;
  ArmBench& operator=(const ArmBench&) = delete;

  // ---- The node's HAL -------------------------------------------------------------------------
  hal::Spi& spi() { return spi_; }
  hal::Gpio& gpio() { return gpio_; }
  hal::Clock& clock() { return clock_; }

  /// The driver configuration of a unit's tag on this bench (cs, IRQ line, short address; radio
  /// settings as the anchors').
  dw1000::Config tag_radio_config(std::size_t unit) const;
  /// The tag role's parameters (4 anchors, their addresses in ranging order).
  dw1000::TagParams tag_params() const;

  // ---- Feeds and time -------------------------------------------------------------------------
  /// Starts both IMU feeds and the round schedule at now + first_delay_us (call after the node's
  /// init, as Mpu9250Bench::start). Calling it again restarts the feeds.
  void start(std::uint64_t first_delay_us);
  bool started() const { return started_; }
  std::uint64_t now_us() const { return now_us_; }
  /// Recording time [s] of world time `world_us` (the inverse of the mapping; needs start()).
  double recording_time_s(std::uint64_t world_us) const;
  /// World time [us] of recording time `t_s` (rounded to the us; needs start()).
  std::uint64_t world_time_us(double t_s) const;
  /// World time of IMU row `row` of `unit` (its data-ready edge) [us].
  std::uint64_t imu_edge_time_us(std::size_t unit, std::size_t row) const;
  std::size_t imu_rows(std::size_t unit) const { return imu_[unit].size(); }
  std::size_t imu_rows_latched(std::size_t unit) const { return next_row_[unit]; }
  /// The rounds of recorded ranges of `unit` (the grouping rule above), in time order.
  const std::vector<BenchUwbRound>& uwb_rounds(std::size_t unit) const { return rounds_[unit]; }
  /// Index of the round current at `world_us` for `unit`, or kNoRound (ignores dead_rounds).
  std::size_t current_round(std::size_t unit, std::uint64_t world_us) const;
  static constexpr std::size_t kNoRound = std::numeric_limits<std::size_t>::max();

  // ---- Faults ---------------------------------------------------------------------------------
  /// IMU rows (per unit) whose data-ready edge is not raised.
  std::array<std::set<std::size_t>, kUnits> drop_edge;
  /// (unit, round index) rounds whose links are all dead while current.
  std::set<std::pair<std::size_t, std::size_t>> dead_rounds;

  // ---- Inspection -----------------------------------------------------------------------------
  const ArmBenchCounters& counters() const { return counters_; }
  /// Every model error and bad HAL use, in order ("fa mpu9250: ...", "ua radio: anchor2: ...").
  const std::vector<std::string>& errors() const { return errors_; }
  devices::Mpu9250Model& mpu(std::size_t unit) { return *mpu_.at(unit); }
  radio::RadioSim& radio(std::size_t unit) { return *radio_.at(unit); }
  /// The unit's tag chip (node 0 of its radio).
  radio::VirtualDw1000& tag_chip(std::size_t unit) { return radio_.at(unit)->chip(kTagNode); }

 private:
  static constexpr std::size_t kTagNode = 0;

  class BenchSpi : public hal::Spi {
   public:
    explicit BenchSpi(ArmBench& b) : b_(b) {}
    hal::Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                         std::uint32_t clock_hz) override;

   private:
    ArmBench& b_;
  };
  class BenchGpio : public hal::Gpio {
   public:
    explicit BenchGpio(ArmBench& b) : b_(b) {}
    hal::Status set(std::uint32_t line, bool level) override;
    hal::Status get(std::uint32_t line, bool& level) override;
    hal::Status wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                          std::uint64_t& t_us) override;

   private:
    ArmBench& b_;
  };
  class BenchClock : public hal::Clock {
   public:
    explicit BenchClock(ArmBench& b) : b_(b) {}
    std::uint64_t now_us() override { return b_.now_us_; }
    void sleep_us(std::uint32_t us) override;

   private:
    ArmBench& b_;
  };

  hal::Status wait_mpu(std::size_t unit, std::uint32_t timeout_us, std::uint64_t& t_us);
  hal::Status wait_irq(std::size_t unit, std::uint32_t timeout_us, std::uint64_t& t_us);
  hal::Status take_edge(std::size_t unit, std::uint64_t& t_us);
  /// Brings the whole world to t_us (never backwards). false if a model error was recorded.
  bool advance_to(std::uint64_t t_us);
  /// Runs unit's radio to t_us (events at t_us included), updating its overrides at window edges.
  /// stop_on_irq: stops when the tag's IRQ is high and returns true with t_irq_us.
  bool run_radio(std::size_t unit, std::uint64_t t_us, bool stop_on_irq, std::uint64_t& t_irq_us);
  void apply_overrides(std::size_t unit, std::uint64_t world_us);
  void latch_rows(std::size_t unit, std::uint64_t t_us);
  /// Appends radio errors not yet seen; true if there were any.
  bool collect_radio_errors(std::size_t unit);
  void record_error(std::string msg);

  ArmBenchParams params_;
  std::array<std::unique_ptr<devices::Mpu9250Model>, kUnits> mpu_;
  std::array<std::unique_ptr<radio::RadioSim>, kUnits> radio_;
  std::array<std::vector<devices::ImuSampleSi>, kUnits> imu_;
  std::array<std::vector<double>, kUnits> imu_t_s_;
  std::array<std::vector<BenchUwbRound>, kUnits> rounds_;
  /// World times of the window edges of each unit's rounds, sorted (after start()).
  std::array<std::vector<std::uint64_t>, kUnits> window_edges_us_;
  std::array<std::vector<std::uint64_t>, kUnits> round_start_us_;
  double t0_s_ = 0.0;
  std::uint64_t start_us_ = 0;
  bool started_ = false;
  std::uint64_t now_us_ = 0;
  std::array<std::size_t, kUnits> next_row_{};
  std::array<std::vector<std::uint64_t>, kUnits> pending_edges_us_;
  std::array<std::uint64_t, kUnits> radio_us_{};  ///< world time each radio's overrides are for
  std::array<std::vector<std::size_t>, kUnits> chip_errors_seen_;  ///< per chip of each radio
  std::array<std::size_t, kUnits> override_round_{};
  ArmBenchCounters counters_;
  std::vector<std::string> errors_;
  BenchSpi spi_{*this};
  BenchGpio gpio_{*this};
  BenchClock clock_{*this};
};

}  // namespace bracelet::hostsim::node
