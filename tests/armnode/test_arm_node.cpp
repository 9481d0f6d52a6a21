// The node loop (firmware/app ArmNode) on the virtual devices (node/arm_bench.hpp) and on replayed
// traces: the schedule (a sample per tick, a DS-TWR round per unit every 10th tick), faults counted
// and survived, determinism, replay equal to the live run for every method, and no heap use after
// start.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>

#include "arm_node_fixture.hpp"
#include "armnode/node_runner.hpp"
#include "bracelet/app/arm_node.hpp"
#include "trace/replay.hpp"

namespace app = bracelet::app;
namespace hs = bracelet::hostsim;
using hs::armnode::NodeRunOptions;
using hs::armnode::NodeRunOutput;

// ---- Heap use counter: every operator new of this test binary, counted while enabled ----------
namespace {
std::atomic<bool> g_count{false};
std::atomic<long> g_allocs{0};
void* counted_alloc(std::size_t n) {
  if (g_count.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* counted_alloc_aligned(std::size_t n, std::size_t a) {
  if (g_count.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  void* p = std::aligned_alloc(a, (n + a - 1) / a * a);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t n) {
  return counted_alloc(n);
}
void* operator new[](std::size_t n) {
  return counted_alloc(n);
}
void* operator new(std::size_t n, std::align_val_t a) {
  return counted_alloc_aligned(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return counted_alloc_aligned(n, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace {

NodeRunOutput run_live(const hs::Recording& rec, app::ArmMethod m,
                       bracelet::hostsim::trace::Trace* tr,
                       const NodeRunOptions& base = NodeRunOptions{}) {
  NodeRunOptions opt = base;
  opt.method = m;
  NodeRunOutput out;
  std::string error;
  EXPECT_TRUE(hs::armnode::run_node_live(rec, opt, tr, out, error)) << error;
  return out;
}

bool same_records(const NodeRunOutput& a, const NodeRunOutput& b) {
  if (a.records.size() != b.records.size()) return false;
  for (std::size_t i = 0; i < a.records.size(); ++i)
    if (!hs::testing::same_record(a.records[i], b.records[i])) return false;
  return true;
}

}  // namespace

TEST(ArmNodeLive, OneRecordPerSampleAndOneRoundPerUnitEveryTenthTick) {
  const hs::Recording rec = hs::testing::cut_recording(1, 5.0);
  ASSERT_EQ(rec.imu_ua.size(), 500u);
  const NodeRunOutput out = run_live(rec, app::ArmMethod::kImuUwbCorrected, nullptr);
  ASSERT_EQ(out.records.size(), 500u);
  int aligning = 0;
  for (std::size_t i = 0; i < out.records.size(); ++i) {
    const app::NodeRecord& r = out.records[i];
    EXPECT_EQ(r.tick, i);
    EXPECT_EQ(r.units, 2);
    EXPECT_NEAR(out.t_s[i], rec.imu_ua[i].t_s, 1e-6) << i;
    EXPECT_TRUE(r.unit[0].flags & app::kUnitImuSample) << i;
    EXPECT_TRUE(r.unit[1].flags & app::kUnitImuSample) << i;
    EXPECT_EQ((r.unit[0].flags & app::kUnitUwbRound) != 0, i % 10 == 0) << i;
    EXPECT_EQ((r.unit[1].flags & app::kUnitUwbRound) != 0, i % 10 == 5) << i;
    if (r.unit[0].flags & app::kUnitAligning) ++aligning;
    for (int u = 0; u < 2; ++u)
      for (float v : r.unit[u].p_nav_m) EXPECT_TRUE(std::isfinite(v));
  }
  // Ticks 0..198 hold the running alignment; the filters start in tick 199 (200 samples).
  EXPECT_EQ(aligning, 199);
  const app::ArmNodeCounters& c = out.counters;
  EXPECT_EQ(c.ticks, 500u);
  EXPECT_EQ(c.ticks_without_sample, 0u);
  for (int u = 0; u < 2; ++u) {
    EXPECT_EQ(c.rounds_started[u], 50u);
    EXPECT_EQ(c.rounds_done[u], 50u);
    EXPECT_EQ(c.rounds_over_budget[u], 0u);
    EXPECT_EQ(c.rounds_skipped[u], 0u);
    EXPECT_EQ(c.ranges_ok[u] + c.range_gaps[u], 200u);
    EXPECT_EQ(c.imu[u].missed_data_ready, 0u);
    EXPECT_EQ(c.imu[u].bus_faults, 0u);
  }
  EXPECT_EQ(c.filter_faults, 0u);
  // The gaps are exactly the ranges the recording lacks (1 % dropped by the simulator).
  std::size_t missing[2] = {0, 0};
  for (int u = 0; u < 2; ++u) {
    const auto& rows = u == 0 ? rec.uwb_ua : rec.uwb_fa;
    missing[u] = 200 - rows.size();
    EXPECT_EQ(c.range_gaps[u], missing[u]) << u;
  }
}

TEST(ArmNodeLive, UwbFixFlagsSayWhatTheMethodFused) {
  const hs::Recording rec = hs::testing::cut_recording(1, 4.0);
  for (app::ArmMethod m :
       {app::ArmMethod::kImuRk4, app::ArmMethod::kBest, app::ArmMethod::kImuUwbCorrected}) {
    const NodeRunOutput out = run_live(rec, m, nullptr);
    ASSERT_EQ(out.records.size(), 400u);
    std::size_t fix_ticks[2] = {0, 0}, rejected[2] = {0, 0}, fix_off_round = 0;
    for (const app::NodeRecord& r : out.records) {
      for (int u = 0; u < 2; ++u) {
        const std::uint16_t f = r.unit[u].flags;
        if (f & app::kUnitUwbFix) ++fix_ticks[u];
        if (f & app::kUnitUwbRejected) ++rejected[u];
        if ((f & app::kUnitUwbFix) && !(f & app::kUnitUwbRound)) ++fix_off_round;
      }
    }
    EXPECT_EQ(fix_off_round, 0u) << app::to_string(m);
    for (int u = 0; u < 2; ++u) {
      EXPECT_EQ(fix_ticks[u], out.counters.uwb_fixes[u]) << app::to_string(m);
      if (m == app::ArmMethod::kImuRk4) {
        // IMU only: no EKF runs, nothing is fused or rejected.
        EXPECT_EQ(fix_ticks[u], 0u);
        EXPECT_EQ(rejected[u], 0u);
      } else if (m == app::ArmMethod::kBest) {
        // best fuses ranges from its start (tick 199) on: rounds 20..39 of each unit.
        EXPECT_GE(fix_ticks[u], 19u) << u;
        EXPECT_LE(fix_ticks[u], 20u) << u;
      } else {
        // The EKF gives a fix from the first round on.
        EXPECT_GE(fix_ticks[u] + rejected[u], 40u) << u;
        EXPECT_GT(fix_ticks[u], 35u) << u;
      }
    }
  }
}

TEST(ArmNodeLive, TwoRunsGiveTheSameTraceAndRecords) {
  const hs::Recording rec = hs::testing::cut_recording(2, 3.0);
  hs::trace::Trace t1, t2;
  const NodeRunOutput a = run_live(rec, app::ArmMethod::kBest, &t1);
  const NodeRunOutput b = run_live(rec, app::ArmMethod::kBest, &t2);
  EXPECT_TRUE(same_records(a, b));
  EXPECT_EQ(hs::trace::format_trace(t1), hs::trace::format_trace(t2));
}

TEST(ArmNodeReplay, EveryMethodReplaysTheSameTraceAsItsLiveRun) {
  const hs::Recording rec = hs::testing::cut_recording(3, 3.0);
  hs::trace::Trace tr;
  // The HAL traffic does not depend on the method: one trace recorded with imu_rk4 serves all.
  run_live(rec, app::ArmMethod::kImuRk4, &tr);
  ASSERT_GT(tr.records.size(), 1000u);
  for (int i = 0; i < app::kArmMethodCount; ++i) {
    const auto m = static_cast<app::ArmMethod>(i);
    const NodeRunOutput live = run_live(rec, m, nullptr);
    NodeRunOptions opt;
    opt.method = m;
    NodeRunOutput rep;
    std::string error;
    ASSERT_TRUE(hs::armnode::run_node_replay(tr, "t", rec, opt, rep, error))
        << app::to_string(m) << ": " << error;
    EXPECT_TRUE(same_records(live, rep)) << app::to_string(m);
    for (std::size_t k = 0; k < rep.t_s.size(); ++k) ASSERT_NEAR(rep.t_s[k], live.t_s[k], 1e-9);
  }
}

TEST(ArmNodeReplay, AChangedLoopDivergesWithTheTraceLine) {
  const hs::Recording rec = hs::testing::cut_recording(1, 2.0);
  hs::trace::Trace tr;
  run_live(rec, app::ArmMethod::kImuRk4, &tr);
  // Corrupt one written byte of a DW1000 transfer: the replay must stop there and say where.
  bool done = false;
  for (auto& r : tr.records) {
    if (!done && r.kind == hs::trace::Kind::kSpi && r.target == 2 && r.tx.size() > 3 &&
        r.t_us > 1500000) {
      r.tx[1] ^= 0x01;
      done = true;
    }
  }
  ASSERT_TRUE(done);
  NodeRunOptions opt;
  NodeRunOutput rep;
  std::string error;
  EXPECT_FALSE(hs::armnode::run_node_replay(tr, "corrupt.trace", rec, opt, rep, error));
  EXPECT_NE(error.find("corrupt.trace"), std::string::npos) << error;
}

TEST(ArmNodeFaults, AMissedDataReadyIsCountedAndTheLoopGoesOn) {
  const hs::Recording rec = hs::testing::cut_recording(1, 4.0);
  NodeRunOptions opt;
  opt.configure_bench = [](hs::node::ArmBench& b) { b.drop_edge[0] = {300, 301}; };
  const NodeRunOutput out = run_live(rec, app::ArmMethod::kImuUwbCorrected, nullptr, opt);
  // Tick 300: no edge within 15 ms, the poll reads row 300 (counted, its time the expected one).
  // Tick 301 waits from there: row 301's edge is dropped too and row 302's comes within the
  // timeout, so row 301 was overwritten unread: one sample lost, counted, its tick number skipped.
  EXPECT_EQ(out.counters.imu[0].missed_data_ready, 1u);
  EXPECT_EQ(out.counters.imu[1].missed_data_ready, 0u);
  EXPECT_EQ(out.counters.samples_lost, 1u);
  ASSERT_EQ(out.records.size(), 399u);
  EXPECT_EQ(out.records[299].tick, 299u);
  EXPECT_EQ(out.records[300].tick, 300u);
  EXPECT_NEAR(out.t_s[300], rec.imu_ua[300].t_s, 1e-6);
  EXPECT_EQ(out.records[301].tick, 302u);
  EXPECT_NEAR(out.t_s[301], rec.imu_ua[302].t_s, 1e-6);
  // The schedule stays on time: a round per unit every 10 ticks. Tick 300's upper-arm round starts
  // after the 15 ms wait, 3 ms before its slot ends: it runs over (counted), ends in later ticks,
  // and the next round is not skipped.
  EXPECT_EQ(out.counters.rounds_done[0], 40u);
  EXPECT_EQ(out.counters.rounds_done[1], 40u);
  EXPECT_EQ(out.counters.rounds_over_budget[0], 1u);
  EXPECT_EQ(out.counters.rounds_over_budget[1], 0u);
  EXPECT_EQ(out.counters.rounds_skipped[0] + out.counters.rounds_skipped[1], 0u);
}

TEST(ArmNodeFaults, AMissedForearmEdgeDoesNotShiftTheForearmByATick) {
  const hs::Recording rec = hs::testing::cut_recording(1, 4.0);
  const NodeRunOutput clean = run_live(rec, app::ArmMethod::kImuRk4, nullptr);
  NodeRunOptions opt;
  opt.configure_bench = [](hs::node::ArmBench& b) { b.drop_edge[1] = {250}; };
  const NodeRunOutput out = run_live(rec, app::ArmMethod::kImuRk4, nullptr, opt);
  // The forearm's wait ends after the sync window, the poll reads the sample of this tick: the
  // forearm keeps reading the sample of its own tick (with a 15 ms wait it would take the next
  // edge and stay a tick ahead for the rest of the run).
  EXPECT_EQ(out.counters.imu[1].missed_data_ready, 1u);
  EXPECT_EQ(out.counters.samples_lost, 0u);
  ASSERT_EQ(out.records.size(), clean.records.size());
  for (std::size_t k = 0; k < out.records.size(); ++k)
    for (int i = 0; i < 3; ++i)
      ASSERT_EQ(out.records[k].unit[1].p_nav_m[i], clean.records[k].unit[1].p_nav_m[i]) << k;
}

TEST(ArmNodeFaults, ALostRoundIsAGapNeverAStaleRange) {
  const hs::Recording rec = hs::testing::cut_recording(1, 4.0);
  const NodeRunOutput clean = run_live(rec, app::ArmMethod::kUwb, nullptr);
  NodeRunOptions opt;
  // The recording's upper-arm round at t = 3.0 s (the one tick 300 runs) is lost.
  opt.configure_bench = [](hs::node::ArmBench& b) {
    for (std::size_t i = 0; i < b.uwb_rounds(0).size(); ++i)
      if (std::abs(b.uwb_rounds(0)[i].t_s - 3.0) < 1e-6) b.dead_rounds.insert({0, i});
    EXPECT_EQ(b.dead_rounds.size(), 1u);
  };
  const NodeRunOutput out = run_live(rec, app::ArmMethod::kUwb, nullptr, opt);
  ASSERT_EQ(out.records.size(), 400u);
  const app::UnitRecord& r = out.records[300].unit[0];
  EXPECT_TRUE(r.flags & app::kUnitUwbRound);
  EXPECT_TRUE(r.flags & app::kUnitUwbGap);
  EXPECT_TRUE(r.flags & app::kUnitUwbRejected);
  EXPECT_FALSE(r.flags & app::kUnitUwbFix);
  EXPECT_EQ(out.counters.range_gaps[0], clean.counters.range_gaps[0] + 4);
  EXPECT_EQ(out.counters.uwb_fixes[0], clean.counters.uwb_fixes[0] - 1);
  // The position is held (no fix), not moved by an old range.
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(out.records[300].unit[0].p_nav_m[i], out.records[299].unit[0].p_nav_m[i]);
  // Before the lost round the two runs are identical; the loop runs on to the end.
  for (std::size_t k = 0; k < 300; ++k)
    ASSERT_TRUE(hs::testing::same_record(out.records[k], clean.records[k])) << k;
}

namespace {

/// Wraps a HAL so that its own work (the trace replay builds a record per call) is not counted:
/// only the loop, the drivers and the kernels are.
struct UncountedSpi : bracelet::hal::Spi {
  bracelet::hal::Spi& in;
  explicit UncountedSpi(bracelet::hal::Spi& i) : in(i) {}
  bracelet::hal::Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx,
                                 std::size_t len, std::uint32_t hz) override {
    const bool c = g_count.exchange(false);
    const auto s = in.transfer(cs, tx, rx, len, hz);
    g_count = c;
    return s;
  }
};
struct UncountedGpio : bracelet::hal::Gpio {
  bracelet::hal::Gpio& in;
  explicit UncountedGpio(bracelet::hal::Gpio& i) : in(i) {}
  bracelet::hal::Status set(std::uint32_t l, bool v) override {
    const bool c = g_count.exchange(false);
    const auto s = in.set(l, v);
    g_count = c;
    return s;
  }
  bracelet::hal::Status get(std::uint32_t l, bool& v) override {
    const bool c = g_count.exchange(false);
    const auto s = in.get(l, v);
    g_count = c;
    return s;
  }
  bracelet::hal::Status wait_edge(std::uint32_t l, bracelet::hal::Edge e, std::uint32_t t,
                                  std::uint64_t& te) override {
    const bool c = g_count.exchange(false);
    const auto s = in.wait_edge(l, e, t, te);
    g_count = c;
    return s;
  }
};
struct UncountedClock : bracelet::hal::Clock {
  bracelet::hal::Clock& in;
  explicit UncountedClock(bracelet::hal::Clock& i) : in(i) {}
  std::uint64_t now_us() override {
    const bool c = g_count.exchange(false);
    const auto v = in.now_us();
    g_count = c;
    return v;
  }
  void sleep_us(std::uint32_t us) override {
    const bool c = g_count.exchange(false);
    in.sleep_us(us);
    g_count = c;
  }
};
struct NullLink : bracelet::hal::Link {
  std::size_t records = 0;
  bracelet::hal::Status write(const std::uint8_t*, std::size_t len) override {
    if (len == app::kNodeRecordBytes) ++records;
    return bracelet::hal::Status::kOk;
  }
};

}  // namespace

TEST(ArmNodeHeap, TheCounterSeesAnAllocation) {
  g_allocs = 0;
  g_count = true;
  auto v = std::make_unique<std::vector<int>>(100);
  g_count = false;
  EXPECT_GE(g_allocs.load(), 2);  // the vector object and its buffer
}

TEST(ArmNodeHeap, TheLoopNeverAllocatesAfterStart) {
  const hs::Recording rec = hs::testing::cut_recording(1, 3.0);
  hs::trace::Trace tr;
  run_live(rec, app::ArmMethod::kImuRk4, &tr);
  for (int i = 0; i < app::kArmMethodCount; ++i) {
    const auto m = static_cast<app::ArmMethod>(i);
    hs::trace::Replay rp(tr, "t");
    UncountedSpi spi(rp.spi());
    UncountedGpio gpio(rp.gpio());
    UncountedClock clock(rp.clock());
    hs::armnode::NodeHardware hw(spi, gpio, clock, hs::node::ArmBenchParams{});
    app::ArmNodeParams<double> prm;
    std::string error;
    NodeRunOptions opt;
    opt.method = m;
    ASSERT_TRUE(hs::armnode::node_params(rec, opt, prm, error)) << error;
    NullLink link;
    auto node = std::make_unique<app::ArmNode<double>>(hw.units, 2, gpio, clock, &link, prm);
    int fu = -1;
    bool fr = false;
    ASSERT_TRUE(node->init(fu, fr));
    g_allocs = 0;
    g_count = true;
    while (node->tick() == app::ArmTick::kRecord) {
    }
    g_count = false;
    EXPECT_EQ(g_allocs.load(), 0) << app::to_string(m);
    EXPECT_EQ(link.records, 300u) << app::to_string(m);
    EXPECT_FALSE(rp.diverged()) << rp.error();
  }
}
