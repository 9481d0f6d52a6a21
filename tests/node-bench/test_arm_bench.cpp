// ArmBench (host-sim/node/arm_bench.hpp) driven by the real drivers: two Mpu9250 and two Dw1000 +
// TwrTag, through a small hand-written loop shaped like the node loop (firmware/app ArmNode: a 100
// Hz tick on the ua data-ready edge, then fa; a synchronous DS-TWR round for ua at tick % 10 == 0
// and for fa at tick % 10 == 5). Given a recording, the loop must read the recording's samples and
// ranges.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "node/arm_bench.hpp"
#include "sim/simulator.hpp"
#include "trace/recording.hpp"
#include "trace/replay.hpp"
#include "trace/trace.hpp"

namespace bracelet::hostsim::node {
namespace {

namespace mpu = drivers::mpu9250;

constexpr std::uint32_t kMpuTimeoutUs = 15000;
// The fa edge comes with the ua edge; a longer wait would return fa's NEXT edge (10 ms later) when
// fa's edge of this tick was lost, and shift fa by a tick for the rest of the run.
constexpr std::uint32_t kSecondMpuTimeoutUs = 5000;
constexpr std::uint64_t kRoundBudgetUs = 8000;  // a round must end ~8 ms after its tick
constexpr std::uint32_t kIrqWaitUs = 1000;

struct TickOut {
  std::size_t tick = 0;
  hal::Status wait[kUnits] = {hal::Status::kOk, hal::Status::kOk};
  std::uint64_t t_us[kUnits] = {0, 0};
  mpu::Status read[kUnits] = {mpu::Status::kOk, mpu::Status::kOk};
  mpu::Sample s[kUnits];
};

struct RoundOut {
  std::size_t tick = 0;
  std::size_t unit = 0;
  std::uint64_t t_tick_us = 0;
  std::uint64_t t_end_us = 0;
  bool taken = false;
  dw1000::RangingRound r;
};

struct LoopOut {
  std::vector<TickOut> ticks;
  std::vector<RoundOut> rounds;
  hal::Status end = hal::Status::kOk;  ///< the ua wait status that ended the loop
  std::string init_error;
};

struct LoopSetup {
  dw1000::Config radio[kUnits];
  dw1000::TagParams tag;
};

LoopSetup setup_of(const ArmBench& b) {
  LoopSetup s;
  for (std::size_t u = 0; u < kUnits; ++u) s.radio[u] = b.tag_radio_config(u);
  s.tag = b.tag_params();
  return s;
}

/// The node loop, by hand. `after_init` starts the bench's feeds (nothing on replay).
LoopOut run_loop(hal::Spi& spi, hal::Gpio& gpio, hal::Clock& clock, const LoopSetup& setup,
                 const std::function<void()>& after_init, std::size_t max_ticks = 100000) {
  LoopOut out;
  mpu::Mpu9250 imu[kUnits] = {mpu::Mpu9250(spi, ArmBenchWiring::mpu_cs(kUnitUa), clock),
                              mpu::Mpu9250(spi, ArmBenchWiring::mpu_cs(kUnitFa), clock)};
  dw1000::Dw1000 dw[kUnits] = {dw1000::Dw1000(spi, gpio, clock, setup.radio[kUnitUa]),
                               dw1000::Dw1000(spi, gpio, clock, setup.radio[kUnitFa])};
  dw1000::TwrTag tag[kUnits] = {dw1000::TwrTag(dw[kUnitUa], clock, setup.tag),
                                dw1000::TwrTag(dw[kUnitFa], clock, setup.tag)};
  for (std::size_t u = 0; u < kUnits; ++u) {
    if (imu[u].init() != mpu::Status::kOk) {
      out.init_error = "mpu " + std::to_string(u);
      return out;
    }
    if (dw[u].init() != dw1000::Error::kOk) {
      out.init_error = "dw1000 " + std::to_string(u) + ": " + dw[u].error_detail();
      return out;
    }
  }
  after_init();
  for (std::size_t tick = 0; tick < max_ticks; ++tick) {
    TickOut t;
    t.tick = tick;
    bool end = false;
    for (std::size_t u = 0; u < kUnits && !end; ++u) {
      const std::uint32_t timeout = u == kUnitUa ? kMpuTimeoutUs : kSecondMpuTimeoutUs;
      t.wait[u] =
          gpio.wait_edge(ArmBenchWiring::mpu_int_line(u), hal::Edge::kRising, timeout, t.t_us[u]);
      if (t.wait[u] == hal::Status::kOk) {
        t.read[u] = imu[u].read(t.s[u]);
      } else if (t.wait[u] != hal::Status::kTimeout) {
        end = true;
        out.end = t.wait[u];
      }
    }
    if (end) break;
    out.ticks.push_back(t);
    for (std::size_t u = 0; u < kUnits; ++u) {
      if (tick % 10 != (u == kUnitUa ? 0u : 5u)) continue;
      RoundOut r;
      r.tick = tick;
      r.unit = u;
      r.t_tick_us = t.wait[kUnitUa] == hal::Status::kOk ? t.t_us[kUnitUa] : clock.now_us();
      const std::uint64_t deadline = r.t_tick_us + kRoundBudgetUs;
      tag[u].start_round();
      while (tag[u].busy()) {
        const std::uint64_t now = clock.now_us();
        if (now >= deadline) break;
        std::uint64_t t_edge = 0;
        const auto timeout =
            static_cast<std::uint32_t>(std::min<std::uint64_t>(kIrqWaitUs, deadline - now));
        (void)gpio.wait_edge(ArmBenchWiring::dw_irq_line(u), hal::Edge::kRising, timeout, t_edge);
        tag[u].step();
      }
      r.taken = tag[u].take_round(r.r);
      r.t_end_us = clock.now_us();
      out.rounds.push_back(r);
    }
  }
  return out;
}

/// The first `seconds` of a recording (rows with t_s < seconds).
Recording cut(const Recording& rec, double seconds) {
  Recording out = rec;
  auto keep = [&](auto& rows) {
    rows.erase(
        std::remove_if(rows.begin(), rows.end(), [&](const auto& r) { return r.t_s >= seconds; }),
        rows.end());
  };
  keep(out.imu_ua);
  keep(out.imu_fa);
  keep(out.uwb_ua);
  keep(out.uwb_fa);
  keep(out.reference);
  return out;
}

const Recording& paper_3s() {
  static const Recording rec = cut(sim::simulate(sim::paper_profile(), 1, 7), 3.0);
  return rec;
}

/// A hand-made recording: 4 anchors, `n` IMU rows at 100 Hz with values that change every row, and
/// a round every 100 ms per unit (ua at 0.1 k, fa at 0.1 k + 0.05, anchors 7 ms apart) whose ranges
/// encode unit, round and anchor: 2 + unit + 0.01 round + 0.1 anchor [m]. Round 3 of fa has no
/// anchor 2 row.
Recording tiny(std::size_t n) {
  Recording rec;
  const Eigen::Vector3d corners[4] = {{0, 0, 0}, {4, 0, 2.5}, {4, 4, 0}, {0, 4, 2.5}};
  for (int i = 0; i < 4; ++i) rec.anchors.push_back(RecAnchor{i + 1, corners[i]});
  for (std::size_t i = 0; i < n; ++i) {
    const double x = static_cast<double>(i);
    RecImuRow r;
    r.t_s = 0.01 * x;
    r.gyr_rad_s = Eigen::Vector3d(0.1 * std::sin(0.3 * x), -0.05 + 0.001 * x, 0.2 * std::cos(x));
    r.acc_m_s2 = Eigen::Vector3d(0.3 * std::sin(x), 0.2, 9.81 - 0.01 * x);
    r.mag_uT = Eigen::Vector3d(20.0 + 0.1 * x, -5.0, -40.0 + 3.0 * std::sin(x));
    rec.imu_ua.push_back(r);
    r.acc_m_s2.x() += 1.0;
    r.gyr_rad_s.z() -= 0.5;
    rec.imu_fa.push_back(r);
  }
  const double t_end = 0.01 * static_cast<double>(n);
  for (int u = 0; u < 2; ++u) {
    auto& out = u == 0 ? rec.uwb_ua : rec.uwb_fa;
    for (int k = 1; 0.1 * k + 0.05 * u + 0.021 < t_end; ++k) {
      for (int a = 0; a < 4; ++a) {
        if (u == 1 && k == 3 && a == 1) continue;
        out.push_back(
            RecRangeRow{0.1 * k + 0.05 * u + 0.007 * a, a + 1, 2.0 + u + 0.01 * k + 0.1 * a});
      }
    }
  }
  return rec;
}

/// Half an LSB of each quantity plus float rounding.
void expect_sample_near(const mpu::Sample& s, const RecImuRow& r, const std::string& where) {
  const double acc_lsb = 9.80665 / 4096.0;                         // +-8 g
  const double gyr_lsb = (1.0 / 16.4) * 3.14159265358979 / 180.0;  // +-2000 deg/s
  const double mag_lsb = 0.15 * 1.2;                               // 16 bit, ASA factor <= 1.2
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.acc_m_s2[i], r.acc_m_s2(i), 0.5 * acc_lsb + 1e-5) << where << " acc " << i;
    EXPECT_NEAR(s.gyr_rad_s[i], r.gyr_rad_s(i), 0.5 * gyr_lsb + 1e-6) << where << " gyr " << i;
    EXPECT_NEAR(s.mag_uT[i], r.mag_uT(i), 0.5 * mag_lsb + 1e-4) << where << " mag " << i;
  }
  EXPECT_TRUE(s.mag_valid) << where;
}

std::function<void()> starter(ArmBench& b) {
  return [&b] { b.start(10000); };
}

TEST(ArmBench, PaperRecordingReadsItsSamplesAndRanges) {
  const Recording& rec = paper_3s();
  ASSERT_EQ(rec.imu_ua.size(), 300u);
  ArmBench bench(rec);
  const LoopOut out =
      run_loop(bench.spi(), bench.gpio(), bench.clock(), setup_of(bench), starter(bench));
  ASSERT_EQ(out.init_error, "");
  EXPECT_EQ(out.end, hal::Status::kEndOfTrace);
  ASSERT_EQ(out.ticks.size(), rec.imu_ua.size());
  for (std::size_t k = 0; k < out.ticks.size(); ++k) {
    const TickOut& t = out.ticks[k];
    for (std::size_t u = 0; u < kUnits; ++u) {
      ASSERT_EQ(t.wait[u], hal::Status::kOk) << "tick " << k << " unit " << u;
      EXPECT_EQ(t.read[u], mpu::Status::kOk) << "tick " << k << " unit " << u;
      EXPECT_EQ(t.t_us[u], bench.imu_edge_time_us(u, k));
      expect_sample_near(t.s[u], (u == kUnitUa ? rec.imu_ua : rec.imu_fa)[k],
                         "tick " + std::to_string(k) + " unit " + std::to_string(u));
    }
    EXPECT_EQ(t.t_us[kUnitFa], t.t_us[kUnitUa]);  // both IMUs sample at the same instants
    if (k > 0) {
      EXPECT_EQ(t.t_us[kUnitUa] - out.ticks[k - 1].t_us[kUnitUa], 10000u);
    }
  }
  EXPECT_NEAR(bench.recording_time_s(out.ticks[42].t_us[kUnitUa]), rec.imu_ua[42].t_s, 1e-9);

  // A round per unit per 100 ms; its ranges are the recording's (rows of that unit within 40 ms
  // after the tick: the simulator's round starts at the tick), a gap where the recording has none.
  ASSERT_EQ(out.rounds.size(), 2 * out.ticks.size() / 10);
  std::size_t compared = 0, gaps = 0;
  for (const RoundOut& r : out.rounds) {
    ASSERT_TRUE(r.taken) << "tick " << r.tick << " unit " << r.unit;
    EXPECT_LE(r.t_end_us - r.t_tick_us, kRoundBudgetUs);
    const double t_tick = bench.recording_time_s(r.t_tick_us);
    const auto& rows = r.unit == kUnitUa ? rec.uwb_ua : rec.uwb_fa;
    for (std::size_t a = 0; a < 4; ++a) {
      double expected = std::numeric_limits<double>::quiet_NaN();
      for (const RecRangeRow& row : rows)
        if (row.anchor == static_cast<int>(a + 1) && row.t_s > t_tick - 1e-3 &&
            row.t_s < t_tick + 0.04)
          expected = row.range_m;
      const dw1000::AnchorRange& got = r.r.anchors[a];
      if (std::isnan(expected)) {
        EXPECT_FALSE(got.valid) << "tick " << r.tick << " unit " << r.unit << " anchor " << a;
        ++gaps;
      } else {
        ASSERT_TRUE(got.valid) << "tick " << r.tick << " unit " << r.unit << " anchor " << a;
        EXPECT_NEAR(got.range_m, expected, 0.005) << "tick " << r.tick << " anchor " << a;
        ++compared;
      }
    }
  }
  // 58 recorded rounds in 3 s (ua from 0.1 s, fa from 0.15 s), 1 % of the ranges dropped.
  EXPECT_GE(compared, 200u);
  EXPECT_GE(gaps, 8u);  // at least the two unit's first rounds (before any recorded round)
  EXPECT_TRUE(bench.errors().empty()) << bench.errors().front();
  EXPECT_EQ(bench.counters().unit[kUnitUa].overruns, 0u);
  EXPECT_EQ(bench.counters().unit[kUnitFa].mpu_timeouts, 0u);
}

TEST(ArmBench, RoundRuleGapsDroppedEdgesAndEnd) {
  const Recording rec = tiny(120);
  ArmBench bench(rec);
  ASSERT_EQ(bench.uwb_rounds(kUnitFa).size(), 11u);
  EXPECT_TRUE(std::isnan(bench.uwb_rounds(kUnitFa)[2].range_m[1]));  // round k = 3: no anchor 2
  bench.dead_rounds.insert({kUnitUa, 4});                            // ua round k = 5 (t = 0.5 s)
  bench.drop_edge[kUnitUa].insert(37);
  bench.drop_edge[kUnitFa].insert(62);  // not next to a round tick (60, 65)
  const LoopOut out =
      run_loop(bench.spi(), bench.gpio(), bench.clock(), setup_of(bench), starter(bench));
  ASSERT_EQ(out.init_error, "");
  EXPECT_EQ(out.end, hal::Status::kEndOfTrace);

  // The dropped edges: that wait times out; the next tick is on time again.
  std::size_t timeouts = 0;
  for (const TickOut& t : out.ticks) {
    for (std::size_t u = 0; u < kUnits; ++u) {
      if (t.wait[u] != hal::Status::kTimeout) continue;
      ++timeouts;
      EXPECT_EQ(u == kUnitUa ? 37u : 62u, t.tick) << "unit " << u;
    }
  }
  EXPECT_EQ(timeouts, 2u);
  ASSERT_EQ(out.ticks.size(), 120u);  // the timed-out tick is still a tick: tick k = row k
  EXPECT_EQ(out.ticks[37].wait[kUnitFa], hal::Status::kOk);  // fa's edge 37 was pending
  EXPECT_EQ(out.ticks[38].t_us[kUnitUa], bench.imu_edge_time_us(kUnitUa, 38));
  EXPECT_EQ(bench.counters().unit[kUnitUa].edges_dropped, 1u);
  EXPECT_EQ(bench.counters().unit[kUnitUa].mpu_timeouts, 1u);

  // Ranges: tick 10 k (ua) ranges recorded round k; 10 k + 5 (fa) round k; 2 + u + 0.01 k + 0.1 a.
  std::size_t checked = 0;
  for (const RoundOut& r : out.rounds) {
    ASSERT_TRUE(r.taken) << "tick " << r.tick;
    const double t_tick = bench.recording_time_s(r.t_tick_us);
    const int k =
        static_cast<int>(std::lround((t_tick - 0.05 * static_cast<double>(r.unit)) / 0.1));
    for (std::size_t a = 0; a < 4; ++a) {
      const dw1000::AnchorRange& g = r.r.anchors[a];
      const bool none = k == 0;                                    // no round recorded before 0.1 s
      const bool dead = r.unit == kUnitUa && k == 5;               // dead_rounds
      const bool missing = r.unit == kUnitFa && k == 3 && a == 1;  // no row in the recording
      const std::string where = "tick " + std::to_string(r.tick) + " unit " +
                                std::to_string(r.unit) + " anchor " + std::to_string(a);
      if (none || dead || missing) {
        EXPECT_FALSE(g.valid) << where;
        EXPECT_EQ(g.status, dw1000::RangeStatus::kNoAnswer) << where;
      } else {
        ASSERT_TRUE(g.valid) << where;
        EXPECT_NEAR(g.range_m,
                    2.0 + static_cast<double>(r.unit) + 0.01 * k + 0.1 * static_cast<double>(a),
                    0.005)
            << where;
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 60u);
  // After the end: end of trace again, time does not move.
  const std::uint64_t t_end = bench.clock().now_us();
  std::uint64_t t = 0;
  EXPECT_EQ(bench.gpio().wait_edge(0, hal::Edge::kRising, 15000, t), hal::Status::kEndOfTrace);
  EXPECT_EQ(bench.gpio().wait_edge(1, hal::Edge::kRising, 15000, t), hal::Status::kEndOfTrace);
  EXPECT_EQ(bench.clock().now_us(), t_end);
  EXPECT_TRUE(bench.errors().empty()) << bench.errors().front();
}

TEST(ArmBench, PendingEdgesOverrunAndLevelIrq) {
  const Recording rec = tiny(50);
  ArmBench bench(rec);
  const LoopSetup setup = setup_of(bench);
  mpu::Mpu9250 imu(bench.spi(), 0, bench.clock());
  ASSERT_EQ(imu.init(), mpu::Status::kOk);
  dw1000::Dw1000 dw(bench.spi(), bench.gpio(), bench.clock(), setup.radio[kUnitUa]);
  ASSERT_EQ(dw.init(), dw1000::Error::kOk) << dw.error_detail();
  bench.start(0);
  // 35 ms without waiting: rows 0..3 pending; the newest is returned, three overruns counted.
  bench.clock().sleep_us(35000);
  std::uint64_t t = 0;
  ASSERT_EQ(bench.gpio().wait_edge(0, hal::Edge::kRising, 15000, t), hal::Status::kOk);
  EXPECT_EQ(t, bench.imu_edge_time_us(kUnitUa, 3));
  EXPECT_EQ(bench.counters().unit[kUnitUa].overruns, 3u);
  ASSERT_EQ(bench.gpio().wait_edge(0, hal::Edge::kRising, 15000, t), hal::Status::kOk);
  EXPECT_EQ(t, bench.imu_edge_time_us(kUnitUa, 4));
  EXPECT_EQ(bench.clock().now_us(), t);
  // The DW1000 IRQ is a level: once the Poll is sent it stays high until the driver clears it, and
  // a wait returns at once, at the current time.
  dw1000::TwrTag tag(dw, bench.clock(), setup.tag);
  ASSERT_TRUE(tag.start_round());
  std::uint64_t t_irq = 0;
  ASSERT_EQ(bench.gpio().wait_edge(2, hal::Edge::kRising, 1000, t_irq), hal::Status::kOk);
  EXPECT_GT(t_irq, t);
  EXPECT_EQ(bench.clock().now_us(), t_irq);
  bool level = false;
  ASSERT_EQ(bench.gpio().get(2, level), hal::Status::kOk);
  EXPECT_TRUE(level);
  std::uint64_t t_again = 0;
  ASSERT_EQ(bench.gpio().wait_edge(2, hal::Edge::kBoth, 1000, t_again), hal::Status::kOk);
  EXPECT_EQ(t_again, t_irq);
  // The other tag is idle: its line stays low and the wait times out after exactly the timeout.
  ASSERT_EQ(bench.gpio().wait_edge(3, hal::Edge::kRising, 700, t_again), hal::Status::kTimeout);
  EXPECT_EQ(bench.clock().now_us(), t_irq + 700);
  EXPECT_EQ(bench.counters().unit[kUnitFa].irq_timeouts, 1u);
  EXPECT_TRUE(bench.errors().empty()) << bench.errors().front();
}

TEST(ArmBench, ModelErrorsBecomeBusErrorsAndAreListed) {
  const Recording rec = tiny(20);
  ArmBench bench(rec);
  // The MPU-9250 allows only 1 MHz on its configuration registers: the model throws, the bench
  // returns kBusError and keeps the message.
  const std::uint8_t tx[2] = {0x6B, 0x80};  // PWR_MGMT_1 write
  std::uint8_t rx[2] = {};
  EXPECT_EQ(bench.spi().transfer(1, tx, rx, 2, 20000000), hal::Status::kBusError);
  ASSERT_EQ(bench.errors().size(), 1u);
  EXPECT_NE(bench.errors()[0].find("fa mpu9250"), std::string::npos) << bench.errors()[0];
  EXPECT_NE(bench.errors()[0].find("PWR_MGMT_1"), std::string::npos) << bench.errors()[0];
  // A DW1000 access beyond a register: the chip records it, the bench returns kBusError.
  std::uint8_t big[8] = {0x00};  // DEV_ID (4 octets) read of 7
  std::uint8_t big_rx[8] = {};
  EXPECT_EQ(bench.spi().transfer(2, big, big_rx, 8, 2000000), hal::Status::kBusError);
  ASSERT_EQ(bench.errors().size(), 2u);
  EXPECT_NE(bench.errors()[1].find("ua radio: ua tag"), std::string::npos) << bench.errors()[1];
  // Nothing on chip select 4 or GPIO line 9; the MPU INT is an input; data-ready before start().
  EXPECT_EQ(bench.spi().transfer(4, tx, rx, 2, 1000000), hal::Status::kInvalidArg);
  bool level = false;
  EXPECT_EQ(bench.gpio().get(9, level), hal::Status::kInvalidArg);
  EXPECT_EQ(bench.gpio().set(0, true), hal::Status::kInvalidArg);
  EXPECT_EQ(bench.gpio().set(2, true), hal::Status::kOk);  // DW RSTn / WAKEUP: accepted
  std::uint64_t t = 0;
  EXPECT_EQ(bench.gpio().wait_edge(0, hal::Edge::kRising, 100, t), hal::Status::kBusError);
  EXPECT_EQ(bench.gpio().wait_edge(2, hal::Edge::kFalling, 100, t), hal::Status::kInvalidArg);
  EXPECT_EQ(bench.errors().size(), 7u);
}

TEST(ArmBench, RadioWithAnExternalTagDoesNotRunTheTag) {
  const Recording rec = tiny(20);
  ArmBench bench(rec);
  radio::RadioSim& sim = bench.radio(kUnitUa);
  dw1000::RangingRound r;
  EXPECT_THROW(sim.run_round(r), std::logic_error);
  // The tag chip was never initialised by the simulator (the node's driver does it) and its line
  // stays low: run_until_irq runs to the end and says so.
  const double t_end = sim.now() + 0.01;
  EXPECT_FALSE(sim.run_until_irq(0, t_end));
  EXPECT_EQ(sim.now(), t_end);
  EXPECT_EQ(bench.tag_chip(kUnitUa).frames_sent(), 0u);
  EXPECT_EQ(sim.tag().counters().rounds, 0u);
}

TEST(ArmBench, BadRecordingsAreRejectedWithTheRow) {
  Recording rec = tiny(60);
  ASSERT_GT(rec.uwb_fa.size(), 5u);
  rec.uwb_fa[5].anchor = 9;
  try {
    ArmBench b(rec);
    FAIL() << "accepted anchor 9";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("uwb_forearm row 5: anchor id 9"), std::string::npos)
        << e.what();
  }
  rec = tiny(20);
  rec.imu_ua[7].t_s = 0.0;
  EXPECT_THROW(ArmBench b(rec), std::invalid_argument);
  rec = tiny(20);
  rec.anchors.pop_back();
  EXPECT_THROW(ArmBench b(rec), std::invalid_argument);
}

/// The loop's HAL traffic through trace::Recording* wrappers around the bench.
struct RecordedRun {
  LoopOut out;
  trace::Trace trace;
  double simulated_s = 0.0;
  std::uint64_t t_begin_us = 0;     ///< world time before the drivers' init
  std::uint64_t loop_begin_us = 0;  ///< world time at start() (after the drivers' init)
};

RecordedRun record_run(const Recording& rec) {
  RecordedRun run;
  ArmBench bench(rec);
  trace::Recorder recorder(bench.clock());
  trace::RecordingSpi spi(bench.spi(), recorder);
  trace::RecordingGpio gpio(bench.gpio(), recorder);
  trace::RecordingClock clock(bench.clock(), recorder);
  const std::uint64_t t_begin = bench.clock().now_us();
  run.t_begin_us = t_begin;
  run.out = run_loop(spi, gpio, clock, setup_of(bench), [&] {
    run.loop_begin_us = bench.clock().now_us();
    bench.start(10000);
  });
  run.simulated_s = static_cast<double>(bench.clock().now_us() - t_begin) * 1e-6;
  run.trace = recorder.trace();
  run.trace.header.producer = "tests/node-bench/test_arm_bench";
  return run;
}

void expect_same(const LoopOut& a, const LoopOut& b) {
  ASSERT_EQ(a.ticks.size(), b.ticks.size());
  ASSERT_EQ(a.rounds.size(), b.rounds.size());
  EXPECT_EQ(a.end, b.end);
  for (std::size_t k = 0; k < a.ticks.size(); ++k) {
    for (std::size_t u = 0; u < kUnits; ++u) {
      EXPECT_EQ(a.ticks[k].wait[u], b.ticks[k].wait[u]) << k;
      EXPECT_EQ(a.ticks[k].t_us[u], b.ticks[k].t_us[u]) << k;
      for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(a.ticks[k].s[u].raw_acc[i], b.ticks[k].s[u].raw_acc[i]) << k;
        EXPECT_EQ(a.ticks[k].s[u].raw_gyr[i], b.ticks[k].s[u].raw_gyr[i]) << k;
        EXPECT_EQ(a.ticks[k].s[u].raw_mag[i], b.ticks[k].s[u].raw_mag[i]) << k;
      }
    }
  }
  for (std::size_t i = 0; i < a.rounds.size(); ++i) {
    EXPECT_EQ(a.rounds[i].taken, b.rounds[i].taken) << i;
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(a.rounds[i].r.anchors[k].valid, b.rounds[i].r.anchors[k].valid) << i;
      EXPECT_EQ(a.rounds[i].r.anchors[k].range_m, b.rounds[i].r.anchors[k].range_m) << i;
    }
  }
}

TEST(ArmBench, TwoRunsGiveTheSameBytesAndTheTraceReplays) {
  const Recording& rec = paper_3s();
  const RecordedRun a = record_run(rec);
  const RecordedRun b = record_run(rec);
  ASSERT_EQ(a.out.init_error, "");
  const std::string text = trace::format_trace(a.trace);
  EXPECT_EQ(text, trace::format_trace(b.trace));  // every HAL call, byte for byte
  expect_same(a.out, b.out);

  // Replay through the same hand loop (no bench behind it): same readings, no divergence.
  trace::Trace parsed;
  std::string err;
  ASSERT_TRUE(trace::parse_trace(text, "memory", parsed, err)) << err;
  trace::Replay rp(parsed, "memory");
  ArmBench for_setup(rec);  // only for the wiring constants of the loop
  const LoopOut replayed = run_loop(rp.spi(), rp.gpio(), rp.clock(), setup_of(for_setup), [] {});
  EXPECT_FALSE(rp.diverged()) << rp.error();
  EXPECT_EQ(rp.finish_report(), "");
  expect_same(a.out, replayed);

  // Trace size: everything, and the loop alone (after init) split by device.
  std::size_t loop_bytes = 0, imu_bytes = 0, radio_bytes = 0;
  for (const trace::Record& r : a.trace.records) {
    if (r.t_us < a.loop_begin_us) continue;
    const std::size_t n = trace::format_record(r).size() + 1;
    loop_bytes += n;
    const bool spi = r.kind == trace::Kind::kSpi;
    const bool gpio = r.kind == trace::Kind::kGpioWait || r.kind == trace::Kind::kGpioGet;
    if ((spi || gpio) && r.target <= 1) imu_bytes += n;
    if ((spi || gpio) && r.target >= 2) radio_bytes += n;
  }
  const double loop_s = a.simulated_s - static_cast<double>(a.loop_begin_us - a.t_begin_us) * 1e-6;
  std::printf(
      "[ arm-bench ] trace of the two-unit loop: %zu records, %zu bytes in %.3f s simulated "
      "(%.0f bytes/s with the drivers' init)\n",
      a.trace.records.size(), text.size(), a.simulated_s,
      static_cast<double>(text.size()) / a.simulated_s);
  std::printf(
      "[ arm-bench ] the loop alone: %.0f bytes per simulated second (MPU-9250s %.0f, "
      "DW1000 tags %.0f, clock reads %.0f)\n",
      static_cast<double>(loop_bytes) / loop_s, static_cast<double>(imu_bytes) / loop_s,
      static_cast<double>(radio_bytes) / loop_s,
      static_cast<double>(loop_bytes - imu_bytes - radio_bytes) / loop_s);
  EXPECT_GT(a.trace.records.size(), 1000u);
}

}  // namespace
}  // namespace bracelet::hostsim::node
