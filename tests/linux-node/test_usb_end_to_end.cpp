// The USB bridges end to end: hal/usb's Cp2130Spi and Mcp2221I2c on the virtual bridges
// (devices/usb_bridge_models.hpp) in front of the virtual MPU-9250 and the arm bench, with no
// interrupt wire (app::PolledDataReady), under the node loops. The loops give what they give on
// the direct bus with the INT line; the rate over the fake transport is printed.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "armnode/node_runner.hpp"
#include "bracelet/app/polled_data_ready.hpp"
#include "bracelet/hal/usb/usb_bridges.hpp"
#include "bracelet/linux/node_runner.hpp"
#include "devices/mpu9250_bench.hpp"
#include "devices/usb_bridge_models.hpp"
#include "node/arm_bench.hpp"
#include "sim/simulator.hpp"

namespace {

using namespace bracelet;
using namespace bracelet::hostsim;
namespace mpu = drivers::mpu9250;

std::vector<devices::ImuSampleSi> turning(int n) {
  std::vector<devices::ImuSampleSi> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double a = 0.01 * i;  // 1 rad/s about z
    auto& s = v[static_cast<std::size_t>(i)];
    s.gyr_rad_s = Eigen::Vector3d(0.01, -0.02, 1.0);
    s.acc_m_s2 = Eigen::Vector3d(0.1 * std::sin(a), 0.1 * std::cos(a), 9.8);
    s.mag_uT = Eigen::Vector3d(20 * std::sin(a), 20 * std::cos(a), -45);
  }
  return v;
}

// The IMU loop's output rows (t_s,qw,qx,qy,qz) from run_imu_node into a string.
struct Rows {
  std::string text;
  linux_node::RunSummary sum;
};

Rows run_imu(mpu::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock, devices::Mpu9250Bench& bench,
             std::uint64_t max_ticks) {
  Rows r;
  std::FILE* f = std::tmpfile();
  linux_node::RunOptions opt;
  opt.out = f;
  opt.max_ticks = max_ticks;
  opt.after_init = [&] { bench.start(10000); };
  std::string err;
  EXPECT_TRUE(linux_node::run_imu_node(drv, gpio, clock, 0, opt, r.sum, err)) << err;
  std::rewind(f);
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) r.text.append(buf, n);
  std::fclose(f);
  return r;
}

// Orientation columns only (the times of a polled loop are the polls').
std::string quaternions(const std::string& rows) {
  std::string out;
  std::size_t pos = 0;
  while (pos < rows.size()) {
    const std::size_t nl = rows.find('\n', pos);
    const std::string line = rows.substr(pos, nl - pos);
    out += line.substr(line.find(',') + 1) + "\n";
    pos = nl + 1;
  }
  return out;
}

constexpr int kSamples = 1000;  // 10 s at 100 Hz

TEST(UsbEndToEnd, ImuLoopOverTheCp2130WithPolledDataReady) {
  devices::Mpu9250Bench direct;
  direct.set_samples(turning(kSamples), 100.0);
  mpu::Mpu9250 d(direct.spi(), 0, direct.clock());
  const Rows ref = run_imu(d, direct.gpio(), direct.clock(), direct, 0);
  ASSERT_EQ(ref.sum.rows, static_cast<std::uint64_t>(kSamples));

  devices::Mpu9250Bench bench;
  bench.set_samples(turning(kSamples), 100.0);
  devices::Cp2130Model bridge(bench.spi());
  hal::usb::Cp2130Spi spi(bridge, 0);
  mpu::Config mc;
  mc.latch_int = true;
  mpu::Mpu9250 drv(spi, 0, bench.latching_clock(), mc);
  app::PolledDataReady poll(bench.latching_clock(), 1000);
  poll.add_mpu9250(0, drv);
  const auto t0 = std::chrono::steady_clock::now();
  const Rows got = run_imu(drv, poll, bench.latching_clock(), bench, kSamples);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(got.sum.rows, static_cast<std::uint64_t>(kSamples));
  EXPECT_EQ(got.sum.counters.missed_data_ready, 0u);
  EXPECT_EQ(got.sum.counters.no_new_data, 0u);
  EXPECT_EQ(got.sum.counters.bus_faults, 0u);
  EXPECT_EQ(quaternions(got.text), quaternions(ref.text));
  EXPECT_EQ(bridge.mode(0), 0);
  const double per_tick = static_cast<double>(bridge.counters().total()) / kSamples;
  std::printf(
      "IMU loop over the CP2130 model, polled every 1 ms: %d ticks in %.3f s of CPU time "
      "(%.0f ticks/s, %.1f x the 100 Hz loop), %.1f USB transfers and %.1f polls per "
      "tick\n",
      kSamples, wall_s, kSamples / wall_s, kSamples / wall_s / 100.0, per_tick,
      static_cast<double>(poll.polls()) / kSamples);
}

TEST(UsbEndToEnd, ImuLoopOverTheMcp2221aOnI2c) {
  devices::Mpu9250Bench direct;
  direct.set_samples(turning(kSamples), 100.0);
  mpu::Mpu9250 d(direct.i2c(), 0x68, direct.clock());
  const Rows ref = run_imu(d, direct.gpio(), direct.clock(), direct, 0);

  devices::Mpu9250Bench bench;
  bench.set_samples(turning(kSamples), 100.0);
  devices::Mcp2221Model bridge(bench.i2c());
  hal::usb::Mcp2221I2c i2c(bridge);
  ASSERT_EQ(i2c.set_speed(400000), hal::Status::kOk);
  EXPECT_EQ(bridge.speed_hz(), 400000u);
  mpu::Config mc;
  mc.latch_int = true;
  mpu::Mpu9250 drv(i2c, 0x68, bench.latching_clock(), mc);
  app::PolledDataReady poll(bench.latching_clock(), 2000);
  poll.add_mpu9250(0, drv);
  const auto t0 = std::chrono::steady_clock::now();
  const Rows got = run_imu(drv, poll, bench.latching_clock(), bench, kSamples);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(got.sum.rows, static_cast<std::uint64_t>(kSamples));
  EXPECT_EQ(got.sum.counters.bus_faults, 0u);
  EXPECT_EQ(quaternions(got.text), quaternions(ref.text));
  std::printf(
      "IMU loop over the MCP2221A model (I2C), polled every 2 ms: %.0f ticks/s, %.1f USB "
      "transfers per tick\n",
      kSamples / wall_s, static_cast<double>(bridge.counters().total()) / kSamples);
  // An address nobody answers: NACK through the bridge.
  std::uint8_t r = 0;
  const std::uint8_t reg = 0x75;
  EXPECT_EQ(i2c.write_read(0x50, &reg, 1, &r, 1), hal::Status::kNack);
}

TEST(UsbEndToEnd, ArmLoopOverTheCp2130WithPolledDataReady) {
  Recording rec = sim::simulate(sim::paper_profile(), 1, 1);
  auto cut = [](auto& rows, double t_end) {
    while (!rows.empty() && rows.back().t_s >= t_end) rows.pop_back();
  };
  const double t_end = rec.imu_ua.front().t_s + 5.0;
  cut(rec.imu_ua, t_end);
  cut(rec.imu_fa, t_end);
  cut(rec.uwb_ua, t_end);
  cut(rec.uwb_fa, t_end);
  cut(rec.reference, t_end);
  armnode::NodeRunOptions ho;
  ho.method = app::ArmMethod::kImuUwbCorrected;
  armnode::NodeRunOutput live;
  std::string err;
  ASSERT_TRUE(armnode::run_node_live(rec, ho, nullptr, live, err)) << err;

  node::ArmBench bench(rec, ho.bench);
  devices::Cp2130Model bridge(bench.spi());
  hal::usb::Cp2130Spi spi(bridge, 0);
  app::PolledDataReady poll(bench.clock(), 1000);
  armnode::NodeHardware hw(spi, poll, bench.clock(), ho.bench);
  for (int u = 0; u < 2; ++u) {
    poll.add_mpu9250(hw.units[u].imu_int_line, *hw.units[u].imu);
    poll.add_dw1000(hw.units[u].radio_irq_line, *hw.units[u].radio);
  }
  app::ArmNodeParams<double> prm;
  ASSERT_TRUE(armnode::node_params(rec, ho, prm, err)) << err;
  linux_node::RunOptions opt;
  opt.max_ticks = live.records.size();
  opt.after_init = [&] { bench.start(ho.first_sample_delay_us); };
  linux_node::ArmRunSummary sum;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(linux_node::run_arm_node(hw.units, 2, poll, bench.clock(), prm,
                                       linux_node::OutputFormat::kBinary, opt, sum, err))
      << err;
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(bench.errors().empty()) << bench.errors().front();
  EXPECT_EQ(sum.records, live.records.size());
  EXPECT_EQ(sum.counters.ticks_without_sample, live.counters.ticks_without_sample);
  EXPECT_EQ(sum.counters.rounds_done[0], live.counters.rounds_done[0]);
  EXPECT_EQ(sum.counters.rounds_done[1], live.counters.rounds_done[1]);
  EXPECT_EQ(sum.counters.uwb_fixes[0], live.counters.uwb_fixes[0]);
  EXPECT_EQ(bridge.mode(2), 0);
  const double ticks = static_cast<double>(sum.records);
  std::printf(
      "arm loop (2 units, imu_uwb_corrected) over the CP2130 model, polled every 1 ms: "
      "%.0f ticks in %.3f s of CPU time (%.0f ticks/s, %.1f x the 100 Hz loop), %.1f USB "
      "transfers and %.1f polls per tick; UWB rounds %u/%u, fixes %u/%u\n",
      ticks, wall_s, ticks / wall_s, ticks / wall_s / 100.0,
      static_cast<double>(bridge.counters().total()) / ticks,
      static_cast<double>(poll.polls()) / ticks, sum.counters.rounds_done[0],
      sum.counters.rounds_done[1], sum.counters.uwb_fixes[0], sum.counters.uwb_fixes[1]);
}

}  // namespace

namespace {

using namespace bracelet;
using namespace bracelet::hostsim;

TEST(UsbBridgeModels, WhatTheChipWouldRefuseThrows) {
  devices::Mpu9250Bench bench;
  devices::Cp2130Model cp(bench.spi());
  std::uint8_t hdr[10] = {0, 0, 0x02, 0, 2, 0, 0, 0, 0xF5, 0};
  int done = 0;
  // A WriteRead before a chip select was chosen.
  EXPECT_THROW(cp.bulk(0x01, hdr, 10, done, 100), devices::ModelError);
  std::uint8_t word[2] = {0, 0x08};
  EXPECT_EQ(cp.control(0x40, 0x31, 0, 0, word, 2, 100), 2);
  std::uint8_t cs[2] = {0, 0x02};
  EXPECT_EQ(cp.control(0x40, 0x25, 0, 0, cs, 2, 100), 2);
  hdr[4] = 3;  // the header says 3 bytes, 2 follow
  EXPECT_THROW(cp.bulk(0x01, hdr, 10, done, 100), devices::ModelError);
  std::uint8_t in[2];
  EXPECT_THROW(cp.bulk(0x82, in, 2, done, 100), devices::ModelError);  // nothing asked for
  EXPECT_THROW(cp.interrupt(0x83, in, 2, done, 100), devices::ModelError);
  // Through the driver's encoding: WHO_AM_I at 750 kHz, the word and the mode as sent.
  hal::usb::Cp2130Spi spi(cp, 3);
  spi.set_mode(1, 0);
  std::uint8_t tx[2] = {0xF5, 0}, rx[2] = {};
  ASSERT_EQ(spi.transfer(0, tx, rx, 2, 1000000), hal::Status::kOk);
  EXPECT_EQ(rx[1], 0x71);
  EXPECT_EQ(cp.mode(0), 3);
  EXPECT_EQ(spi.spi_word(1000000, 1) & 0x30, 0);     // channel 1: mode 0
  EXPECT_EQ(spi.spi_word(1000000, 0) & 0x30, 0x30);  // channel 0: mode 3

  devices::Mcp2221Model mcp(bench.i2c());
  std::uint8_t report[64] = {0x93, 1, 0, 0x68 << 1 | 1};
  EXPECT_THROW(mcp.interrupt(0x03, report, 64, done, 100), devices::ModelError);  // no write first
  EXPECT_THROW(mcp.interrupt(0x83, report, 64, done, 100), devices::ModelError);  // no command
  EXPECT_THROW(mcp.interrupt(0x03, report, 10, done, 100), devices::ModelError);  // not 64 bytes
  std::uint8_t big[64] = {0x90, 61, 0, 0x68 << 1};  // more than one report holds
  EXPECT_THROW(mcp.interrupt(0x03, big, 64, done, 100), devices::ModelError);
}

}  // namespace
