// The MCU replay backend (hal/mcu PackedReplay) against host-sim's text replay: the bundled traces,
// packed by toolchain/trace_pack.py at build time, drive the node loop to the same orientations and
// counters, bit for bit; a changed byte, a cut blob and a bad header are reported.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "bracelet/app/imu_node.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/hal/mcu/packed_replay.hpp"
#include "bracelet/hal/mcu/text.hpp"
#include "imu_node/node_run.hpp"
#include "trace/trace.hpp"

namespace {

using namespace bracelet;
namespace mpu = drivers::mpu9250;
using hal::mcu::PackedReplay;

std::vector<std::uint8_t> read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(f), {});
}

struct McuRun {
  std::vector<Eigen::Vector4d> q;
  app::ImuNodeCounters counters;
  bool finished = false;
  std::string error;
  mpu::Status init = mpu::Status::kNotInitialised;
};

template <typename T>
McuRun run_packed(const std::vector<std::uint8_t>& blob) {
  McuRun out;
  PackedReplay r(blob.data(), blob.size());
  if (!r.valid()) {
    out.error = r.error();
    return out;
  }
  const auto& info = r.info();
  mpu::Mpu9250 drv = info.bus == hal::mcu::PackedBus::kSpi
                         ? mpu::Mpu9250(r.spi(), info.target, r.clock())
                         : mpu::Mpu9250(r.i2c(), info.target, r.clock());
  app::ImuNodeParams p;
  p.int_line = info.int_line;
  app::ImuNode<T> node(drv, r.gpio(), r.clock(), p);
  out.init = node.init();
  if (out.init == mpu::Status::kOk) {
    for (;;) {
      const app::TickResult t = node.tick();
      if (t == app::TickResult::kStopped) break;
      if (t != app::TickResult::kSample) continue;
      const auto& q = node.q_nav_body();
      out.q.emplace_back(static_cast<double>(q(0)), static_cast<double>(q(1)),
                         static_cast<double>(q(2)), static_cast<double>(q(3)));
    }
  }
  out.counters = node.counters();
  out.finished = r.finished_cleanly();
  out.error = r.error();
  return out;
}

class PackedVsHost : public ::testing::TestWithParam<const char*> {};

TEST_P(PackedVsHost, SameOrientationsAndCountersAsTheTextReplay) {
  const std::string name = GetParam();
  const std::string text = std::string(BRACELET_SOURCE_DIR) + "/tests/data/" + name + ".trace";
  const auto blob = read_file(std::string(BRACELET_PACKED_DIR) + "/" + name + ".btp");
  ASSERT_GT(blob.size(), 16u) << "packed trace missing";
  hostsim::trace::Trace t;
  std::string err;
  ASSERT_TRUE(hostsim::trace::load_trace(text, t, err)) << err;
  // Packed much smaller than the text form.
  EXPECT_LT(blob.size() * 3, static_cast<std::size_t>(std::ifstream(text, std::ios::ate).tellg()));

  for (const hostsim::ScalarKind kind :
       {hostsim::ScalarKind::kFloat, hostsim::ScalarKind::kFixed}) {
    hostsim::NodeRunResult host;
    ASSERT_TRUE(hostsim::replay_node(t, text, kind, host, err)) << err;
    const McuRun mcu = kind == hostsim::ScalarKind::kFloat ? run_packed<float>(blob)
                                                           : run_packed<fx::fixed_t>(blob);
    ASSERT_EQ(mcu.init, mpu::Status::kOk) << mcu.error;
    EXPECT_TRUE(mcu.finished) << mcu.error;
    EXPECT_STREQ(mcu.error.c_str(), "");
    ASSERT_EQ(mcu.q.size(), host.q_nav_body.size());
    ASSERT_FALSE(mcu.q.empty());
    for (std::size_t i = 0; i < mcu.q.size(); ++i) {
      ASSERT_EQ(mcu.q[i], host.q_nav_body[i]) << "sample " << i;
    }
    EXPECT_EQ(mcu.counters.ticks, host.counters.ticks);
    EXPECT_EQ(mcu.counters.samples, host.counters.samples);
    EXPECT_EQ(mcu.counters.bus_faults, host.counters.bus_faults);
    EXPECT_EQ(mcu.counters.missed_data_ready, host.counters.missed_data_ready);
  }
}

INSTANTIATE_TEST_SUITE_P(BundledTraces, PackedVsHost,
                         ::testing::Values("imu_node_synthetic_4s_spi",
                                           "imu_node_synthetic_4s_i2c"));

std::vector<std::uint8_t> spi_blob() {
  return read_file(std::string(BRACELET_PACKED_DIR) + "/imu_node_synthetic_4s_spi.btp");
}

TEST(PackedReplay, ChangedWrittenByteIsADivergenceNamingRecordLineAndByte) {
  auto blob = spi_blob();
  ASSERT_GT(blob.size(), 32u);
  // Record 0: byte0, cs, clock varint 1000000 (3 bytes), len 2, TX "6b 80" (H_RESET).
  ASSERT_EQ(blob[16] & 0x0F, 1);
  ASSERT_EQ(blob[21], 2);
  ASSERT_EQ(blob[22], 0x6b);
  ASSERT_EQ(blob[23], 0x80);
  blob[23] = 0x81;
  const McuRun r = run_packed<float>(blob);
  EXPECT_NE(r.init, mpu::Status::kOk);
  EXPECT_FALSE(r.finished);
  EXPECT_NE(r.error.find("trace record #0 (line 7)"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("written byte 1 is 0x80, the trace has 0x81"), std::string::npos)
      << r.error;
}

TEST(PackedReplay, CutBlobStopsWithAMessage) {
  auto blob = spi_blob();
  blob.resize(blob.size() / 2);
  const McuRun r = run_packed<float>(blob);
  EXPECT_FALSE(r.finished);
  EXPECT_NE(r.error.find("cut short"), std::string::npos) << r.error;
  EXPECT_FALSE(r.q.empty());  // the first half still ran
}

TEST(PackedReplay, BadHeaderIsRejected) {
  std::vector<std::uint8_t> blob(32, 0);
  PackedReplay r(blob.data(), blob.size());
  EXPECT_FALSE(r.valid());
  EXPECT_NE(std::string(r.error()).find("BTP1"), std::string::npos);
  std::uint8_t buf[4];
  EXPECT_EQ(r.spi().transfer(0, nullptr, buf, 4, 1000000), hal::Status::kEndOfTrace);
}

TEST(PackedReplay, CallsAfterTheLastRecordAreEndOfTrace) {
  // Two records: clock-now 5 us, clock-sleep 7 us.
  std::vector<std::uint8_t> blob = {'B', 'T', 'P', '1', 0, 0, 0, 0,  2, 0,
                                    0,   0,   9,   0,   0, 0, 8, 10, 9, 7};
  PackedReplay r(blob.data(), blob.size());
  ASSERT_TRUE(r.valid());
  EXPECT_EQ(r.clock().now_us(), 5u);
  r.clock().sleep_us(7);
  EXPECT_TRUE(r.finished_cleanly());
  std::uint64_t t = 0;
  EXPECT_EQ(r.gpio().wait_edge(0, hal::Edge::kRising, 100, t), hal::Status::kEndOfTrace);
  EXPECT_TRUE(r.exhausted());
  EXPECT_NE(std::string(r.error()).find("trace ended after 2 records"), std::string::npos);
}

// The text reader's rule on the MCU too: a clock-now value or a line's edge time that goes back
// stops the replay (before, the value was served and the loop's time stepped back).
TEST(PackedReplay, TimeGoingBackwardsIsADivergence) {
  // clock-now 10, clock-now 5 (zigzag differences 20 and 9).
  std::vector<std::uint8_t> now = {'B', 'T', 'P', '1', 0, 0, 0, 0,  2, 0,
                                   0,   0,   0,   0,   0, 0, 8, 20, 8, 9};
  PackedReplay r(now.data(), now.size());
  ASSERT_TRUE(r.valid());
  EXPECT_EQ(r.clock().now_us(), 10u);
  EXPECT_EQ(r.clock().now_us(), 10u);  // the last good time, not 5
  EXPECT_TRUE(r.diverged());
  EXPECT_NE(std::string(r.error()).find("trace record #1: replay diverged: clock-now value before "
                                        "the previous one"),
            std::string::npos)
      << r.error();
  // gpio-wait line 0 rising timeout 100 at 700, line 1 at 650 (earlier, another line: fine),
  // line 0 at 1 (back).
  std::vector<std::uint8_t> edges = {'B', 'T', 'P', '1', 0,    0,   0, 0, 3,   0,    0,
                                     0,   0,   0,   0,   0,    7,   0, 0, 100, 0xf8, 0x0a,  // +700
                                     7,   1,   0,   100, 0x63,                              // -50
                                     7,   0,   0,   100, 0x91, 0x0a};                       // -649
  PackedReplay e(edges.data(), edges.size());
  ASSERT_TRUE(e.valid());
  std::uint64_t t = 0;
  EXPECT_EQ(e.gpio().wait_edge(0, hal::Edge::kRising, 100, t), hal::Status::kOk);
  EXPECT_EQ(t, 700u);
  EXPECT_EQ(e.gpio().wait_edge(1, hal::Edge::kRising, 100, t), hal::Status::kOk);
  EXPECT_EQ(t, 650u);
  EXPECT_EQ(e.gpio().wait_edge(0, hal::Edge::kRising, 100, t), hal::Status::kDiverged);
  EXPECT_NE(std::string(e.error()).find("edge time before the line's previous edge"),
            std::string::npos)
      << e.error();
}

TEST(PackedReplay, WrongSleepIsADivergence) {
  std::vector<std::uint8_t> blob = {'B', 'T', 'P', '1', 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 9, 7};
  PackedReplay r(blob.data(), blob.size());
  r.clock().sleep_us(8);
  EXPECT_TRUE(r.diverged());
  EXPECT_NE(std::string(r.error()).find("another sleep duration"), std::string::npos) << r.error();
}

TEST(TextBuf, FixedMatchesPrintfOnTheGoldenQuaternions) {
  std::ifstream f(std::string(BRACELET_SOURCE_DIR) +
                  "/tests/data/imu_node_synthetic_4s.golden.csv");
  std::string line;
  std::getline(f, line);
  int n = 0;
  while (std::getline(f, line)) {
    double v[5];
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4]),
              5);
    for (int i = 1; i < 5; ++i) {
      // Values near the golden ones but with all binary digits (as a float quaternion has them).
      const double x = static_cast<double>(static_cast<float>(v[i] * (1.0 + 1e-7 * i)));
      char ref[32];
      std::snprintf(ref, sizeof ref, "%.9f", x);
      hal::mcu::Text<32> t;
      t.fixed(x, 9);
      ASSERT_STREQ(t.c_str(), ref) << x;
      ++n;
    }
  }
  EXPECT_EQ(n, 1600);
}

TEST(TextBuf, IntegersHexAndTruncation) {
  hal::mcu::Text<64> t;
  t.dec(0).put(' ').sdec(-42).put(' ').hex(0x1a2b).put(' ').hex8(0x0f).put(' ').scaled(-1234, 2);
  EXPECT_STREQ(t.c_str(), "0 -42 0x1a2b 0f -12.34");
  EXPECT_FALSE(t.truncated());
  hal::mcu::Text<64> f;
  f.fixed(-0.0000000001, 9).put(' ').fixed(1e300, 9).put(' ').fixed(2.5, 0);
  EXPECT_STREQ(f.c_str(), "-0.000000000 nan 3");
  hal::mcu::Text<4> s;
  s.put("abcdef");
  EXPECT_STREQ(s.c_str(), "abc");
  EXPECT_TRUE(s.truncated());
}

}  // namespace
