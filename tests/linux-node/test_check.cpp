// `bracelet --check` (firmware/linux check.hpp) on host-sim's device benches: what it says when
// everything answers, and when the chip, the INT wire or the DW1000 does not.
#include <gtest/gtest.h>

#include <string>

#include "bracelet/app/polled_data_ready.hpp"
#include "bracelet/linux/check.hpp"
#include "devices/mpu9250_bench.hpp"
#include "node/arm_bench.hpp"
#include "sim/simulator.hpp"

namespace {

using namespace bracelet;
using namespace bracelet::hostsim;
namespace mpu = drivers::mpu9250;

std::vector<devices::ImuSampleSi> still(int n) {
  devices::ImuSampleSi s;
  s.acc_m_s2 = Eigen::Vector3d(0, 0, 9.81);
  s.mag_uT = Eigen::Vector3d(0, 20, -45);
  return std::vector<devices::ImuSampleSi>(static_cast<std::size_t>(n), s);
}

TEST(Check, Mpu9250AnswersWithItsIdAndASample) {
  devices::Mpu9250Bench bench;
  bench.set_samples(still(20), 100.0);
  bench.start(0);
  mpu::Mpu9250 drv(bench.spi(), 0, bench.clock());
  hosted::CalibrationFile cal;
  cal.sensor = "mpu9250-asa-b0b1a5";
  std::string line;
  EXPECT_TRUE(linux_node::check_mpu9250(drv, bench.gpio(), bench.clock(), 0, &cal, line)) << line;
  EXPECT_NE(line.find("WHO_AM_I 0x71, AK8963 WIA 0x48, ASA 176 177 165, sensor "
                      "mpu9250-asa-b0b1a5"),
            std::string::npos)
      << line;
  EXPECT_NE(line.find("|acc| 9.81 m/s^2"), std::string::npos) << line;
  EXPECT_NE(line.find("|mag| 49.2 uT"), std::string::npos) << line;
  EXPECT_NE(line.find("the calibration file is this sensor's"), std::string::npos) << line;
  cal.sensor = "mpu9250-asa-000000";
  EXPECT_TRUE(linux_node::check_mpu9250(drv, bench.gpio(), bench.clock(), 0, &cal, line));
  EXPECT_NE(line.find("warning: the calibration file is for sensor 'mpu9250-asa-000000'"),
            std::string::npos)
      << line;
}

TEST(Check, Mpu9250FaultsAreNamed) {
  {
    devices::Mpu9250Bench bench;
    bench.model().faults().wrong_who_am_i = true;
    mpu::Mpu9250 drv(bench.spi(), 0, bench.clock());
    std::string line;
    EXPECT_FALSE(linux_node::check_mpu9250(drv, bench.gpio(), bench.clock(), 0, nullptr, line));
    EXPECT_NE(line.find("MPU-9250: wrong-chip (WHO_AM_I read 0x70"), std::string::npos) << line;
  }
  {
    // The INT wire not connected: every edge dropped (a feed longer than the check's wait).
    devices::Mpu9250Bench bench;
    bench.set_samples(still(200), 100.0);
    for (std::size_t k = 0; k < 200; ++k) bench.drop_edge.insert(k);
    bench.start(0);
    mpu::Mpu9250 drv(bench.spi(), 0, bench.clock());
    std::string line;
    EXPECT_FALSE(linux_node::check_mpu9250(drv, bench.gpio(), bench.clock(), 0, nullptr, line));
    EXPECT_NE(line.find("no data-ready on line 0 within 50 ms (timeout): check the INT wire"),
              std::string::npos)
        << line;
  }
  {
    // Polled data-ready needs no wire.
    devices::Mpu9250Bench bench;
    bench.set_samples(still(20), 100.0);
    bench.start(0);
    mpu::Config mc;
    mc.latch_int = true;
    mpu::Mpu9250 drv(bench.spi(), 0, bench.latching_clock(), mc);
    app::PolledDataReady poll(bench.latching_clock(), 1000);
    poll.add_mpu9250(0, drv);
    std::string line;
    EXPECT_TRUE(linux_node::check_mpu9250(drv, poll, bench.latching_clock(), 0, nullptr, line))
        << line;
    EXPECT_NE(line.find("; data-ready after"), std::string::npos) << line;
  }
}

TEST(Check, Dw1000AnswersWithItsDevId) {
  const Recording rec = sim::simulate(sim::paper_profile(), 1, 1);
  node::ArmBench bench(rec);
  dw1000::Dw1000 dw(bench.spi(), bench.gpio(), bench.clock(), bench.tag_radio_config(0));
  std::string line;
  EXPECT_TRUE(linux_node::check_dw1000(dw, line)) << line;
  EXPECT_EQ(line, "DW1000: DEV_ID 0xdeca0130, init ok");
  // Nothing on chip select 5: the read fails and says so.
  dw1000::Config c = bench.tag_radio_config(0);
  c.spi_cs = 5;
  dw1000::Dw1000 none(bench.spi(), bench.gpio(), bench.clock(), c);
  EXPECT_FALSE(linux_node::check_dw1000(none, line));
  EXPECT_NE(line.find("DW1000: reading DEV_ID failed"), std::string::npos) << line;
}

}  // namespace
