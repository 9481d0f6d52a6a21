// MPU-9250 driver against the virtual MPU-9250 + AK8963, over SPI and over I2C, with every fault.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "bracelet/app/imu_node.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "devices/mpu9250_bench.hpp"
#include "trace/recording.hpp"

namespace {

using namespace bracelet;
namespace mpu = bracelet::drivers::mpu9250;
using hostsim::devices::ImuSampleSi;
using hostsim::devices::ModelError;
using hostsim::devices::Mpu9250Bench;

constexpr double kPi = 3.14159265358979323846;

// A slowly varying sample k (varies so that the stuck-data check does not fire on live data).
ImuSampleSi sample(std::size_t k) {
  const double t = static_cast<double>(k) * 0.01;
  ImuSampleSi s;
  s.gyr_rad_s = {0.3 * std::sin(t), -0.2 + 0.1 * t, 1.5 * std::cos(2 * t)};
  s.acc_m_s2 = {0.5 + 0.01 * std::sin(3 * t), -1.2, 9.6 + 0.02 * std::cos(t)};
  s.mag_uT = {12.0 + std::sin(t), -25.0, 38.0 - 0.5 * std::cos(t)};
  return s;
}

std::vector<ImuSampleSi> samples(std::size_t n) {
  std::vector<ImuSampleSi> v;
  for (std::size_t k = 0; k < n; ++k) v.push_back(sample(k));
  return v;
}

class DriverTest : public ::testing::TestWithParam<mpu::Bus> {
 protected:
  void make(const mpu::Config& cfg = mpu::Config{},
            const hostsim::devices::Mpu9250ModelParams& mp = {}) {
    bench = std::make_unique<Mpu9250Bench>(mp);
    bench->set_samples(samples(200), 100.0);
    if (GetParam() == mpu::Bus::kSpi) {
      drv = std::make_unique<mpu::Mpu9250>(bench->spi(), Mpu9250Bench::kSpiCs, bench->clock(), cfg);
    } else {
      drv = std::make_unique<mpu::Mpu9250>(bench->i2c(), mpu::kMpuI2cAddr, bench->clock(), cfg);
    }
  }
  void start() {
    ASSERT_EQ(drv->init(), mpu::Status::kOk);
    bench->start(10000);
  }
  hal::Status wait() {
    std::uint64_t t = 0;
    return bench->gpio().wait_edge(Mpu9250Bench::kIntLine, hal::Edge::kRising, 15000, t);
  }
  std::unique_ptr<Mpu9250Bench> bench;
  std::unique_ptr<mpu::Mpu9250> drv;
};

TEST_P(DriverTest, InitConfiguresTheChip) {
  make();
  ASSERT_EQ(drv->init(), mpu::Status::kOk);
  auto& m = bench->model();
  EXPECT_EQ(drv->who_am_i(), 0x71);
  EXPECT_EQ(drv->mag_wia(), 0x48);
  EXPECT_EQ(drv->mag_asa_raw()[0], 176);
  EXPECT_FLOAT_EQ(drv->mag_asa()[0], (176.0f - 128.0f) / 256.0f + 1.0f);
  EXPECT_DOUBLE_EQ(m.output_rate_hz(), 100.0);
  EXPECT_EQ(m.reg(mpu::reg::kGyroConfig), 0x18);   // +-2000 deg/s
  EXPECT_EQ(m.reg(mpu::reg::kAccelConfig), 0x10);  // +-8 g
  EXPECT_EQ(m.reg(mpu::reg::kPwrMgmt1), 0x01);
  EXPECT_TRUE(m.data_ready_interrupt_enabled());
  EXPECT_EQ(m.ak_reg(mpu::ak::kCntl1), 0x16);  // 16-bit, continuous mode 2
  if (GetParam() == mpu::Bus::kSpi) {
    EXPECT_EQ(m.reg(mpu::reg::kUserCtrl), 0x30);  // I2C master on, I2C interface off
    EXPECT_EQ(m.reg(mpu::reg::kI2cSlv0Ctrl), 0x88);
  } else {
    EXPECT_EQ(m.reg(mpu::reg::kIntPinCfg) & 0x02, 0x02);  // bypass
  }
  EXPECT_GE(bench->clock().now_us(), 100000u);  // waited out the reset
}

TEST_P(DriverTest, AcceptsMpu9255) {
  hostsim::devices::Mpu9250ModelParams mp;
  mp.who_am_i = 0x73;
  make(mpu::Config{}, mp);
  EXPECT_EQ(drv->init(), mpu::Status::kOk);
}

TEST_P(DriverTest, ScalesToSiAndRemapsTheMagnetometer) {
  make();
  start();
  mpu::Sample s;
  for (std::size_t k = 0; k < 50; ++k) {
    ASSERT_EQ(wait(), hal::Status::kOk);
    ASSERT_EQ(drv->read(s), mpu::Status::kOk) << k;
    const ImuSampleSi want = sample(k);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(s.acc_m_s2[i], want.acc_m_s2(i), 9.80665 / 4096 * 0.51 + 1e-5);
      EXPECT_NEAR(s.gyr_rad_s[i], want.gyr_rad_s(i), kPi / 180 / 16.4 * 0.51 + 1e-6);
      EXPECT_NEAR(s.mag_uT[i], want.mag_uT(i), 0.15 * 1.2 * 0.51 + 1e-4);
    }
    EXPECT_TRUE(s.mag_valid);
    EXPECT_NEAR(s.temp_c, 25.0, 0.01);
  }
  // The AK8963 frame: x_ak = y_mpu, so the raw x count follows the mpu y field (-25 uT).
  EXPECT_NEAR(s.raw_mag[0] * 0.15 * drv->mag_asa()[0], -25.0, 0.2);
  EXPECT_LT(s.raw_mag[2], 0);  // z_ak = -z_mpu, mpu z is +38 uT
}

TEST_P(DriverTest, OneBurstPerTickOnSpiTwoOnI2c) {
  make();
  start();
  hostsim::trace::Recorder rec(bench->clock());
  hostsim::trace::RecordingSpi rspi(bench->spi(), rec);
  hostsim::trace::RecordingI2c ri2c(bench->i2c(), rec);
  std::unique_ptr<mpu::Mpu9250> d2;
  // A second driver object on the same (already initialised) chip, through the recorders.
  mpu::Sample s;
  ASSERT_EQ(wait(), hal::Status::kOk);
  if (GetParam() == mpu::Bus::kSpi) {
    d2 = std::make_unique<mpu::Mpu9250>(rspi, Mpu9250Bench::kSpiCs, bench->clock());
  } else {
    d2 = std::make_unique<mpu::Mpu9250>(ri2c, mpu::kMpuI2cAddr, bench->clock());
  }
  ASSERT_EQ(d2->init(), mpu::Status::kOk);
  rec.trace().records.clear();
  bench->start(10000);
  ASSERT_EQ(wait(), hal::Status::kOk);
  ASSERT_EQ(d2->read(s), mpu::Status::kOk);
  if (GetParam() == mpu::Bus::kSpi) {
    ASSERT_EQ(rec.trace().records.size(), 1u);
    EXPECT_EQ(rec.trace().records[0].tx.size(), 24u);
    EXPECT_EQ(rec.trace().records[0].tx[0], 0xBA);  // INT_STATUS | read
    EXPECT_EQ(rec.trace().records[0].clock_hz, 20000000u);
  } else {
    ASSERT_EQ(rec.trace().records.size(), 2u);
    EXPECT_EQ(rec.trace().records[0].target, 0x68u);
    EXPECT_EQ(rec.trace().records[0].rx_len, 15u);
    EXPECT_EQ(rec.trace().records[1].target, 0x0Cu);
    EXPECT_EQ(rec.trace().records[1].rx_len, 8u);
  }
}

TEST_P(DriverTest, CalibrationIsApplied) {
  make();
  mpu::Calibration cal;
  cal.gyro_bias_rad_s[2] = 0.5f;
  cal.accel_offset_m_s2[0] = 0.5f;
  cal.accel_scale[1] = 2.0f;
  cal.mag_hard_iron_uT[0] = 12.0f;
  cal.mag_soft_iron[2][2] = 0.5f;
  cal.mag_soft_iron[1][0] = 0.25f;  // soft iron couples the axes: y += 0.25 (x - 12)
  drv->set_calibration(cal);
  start();
  mpu::Sample s;
  ASSERT_EQ(wait(), hal::Status::kOk);
  ASSERT_EQ(drv->read(s), mpu::Status::kOk);
  const ImuSampleSi w = sample(0);
  EXPECT_NEAR(s.gyr_rad_s[2], w.gyr_rad_s(2) - 0.5, 2e-3);
  EXPECT_NEAR(s.acc_m_s2[0], w.acc_m_s2(0) - 0.5, 2e-3);
  EXPECT_NEAR(s.acc_m_s2[1], 2.0 * w.acc_m_s2(1), 5e-3);
  EXPECT_NEAR(s.mag_uT[0], w.mag_uT(0) - 12.0, 0.1);
  EXPECT_NEAR(s.mag_uT[1], w.mag_uT(1) + 0.25 * (w.mag_uT(0) - 12.0), 0.1);
  EXPECT_NEAR(s.mag_uT[2], 0.5 * w.mag_uT(2), 0.1);
}

TEST_P(DriverTest, WrongChip) {
  make();
  bench->model().faults().wrong_who_am_i = true;
  EXPECT_EQ(drv->init(), mpu::Status::kWrongChip);
  EXPECT_EQ(drv->who_am_i(), 0x70);
  EXPECT_FALSE(drv->initialised());
  mpu::Sample s;
  EXPECT_EQ(drv->read(s), mpu::Status::kNotInitialised);
  bench->model().faults().wrong_who_am_i = false;
  EXPECT_EQ(drv->recover(), mpu::Status::kOk);
}

TEST_P(DriverTest, NackOnI2cAndTimeoutOnBoth) {
  make();
  start();
  mpu::Sample s;
  ASSERT_EQ(wait(), hal::Status::kOk);
  if (GetParam() == mpu::Bus::kI2c) {
    bench->model().faults().nack = true;
    EXPECT_EQ(drv->read(s), mpu::Status::kNack);
    EXPECT_EQ(drv->last_bus_status(), hal::Status::kNack);
    bench->model().faults().nack = false;
  }
  bench->model().faults().timeout = true;
  EXPECT_EQ(drv->read(s), mpu::Status::kBusTimeout);
  EXPECT_EQ(drv->last_bus_status(), hal::Status::kTimeout);
  EXPECT_EQ(drv->init(), mpu::Status::kBusTimeout);
  EXPECT_FALSE(drv->initialised());
  if (GetParam() == mpu::Bus::kI2c) {
    bench->model().faults().timeout = false;
    bench->model().faults().nack = true;
    EXPECT_EQ(drv->init(), mpu::Status::kNack);
    bench->model().faults().nack = false;
  }
  bench->model().faults().timeout = false;
  EXPECT_EQ(drv->recover(), mpu::Status::kOk);
  ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kOk);
}

TEST_P(DriverTest, StuckData) {
  mpu::Config cfg;
  cfg.stuck_after_reads = 5;
  make(cfg);
  start();
  mpu::Sample s;
  ASSERT_EQ(wait(), hal::Status::kOk);
  ASSERT_EQ(drv->read(s), mpu::Status::kOk);
  bench->model().faults().stuck = true;
  std::vector<mpu::Status> got;
  for (int k = 0; k < 6; ++k) {
    ASSERT_EQ(wait(), hal::Status::kOk);
    got.push_back(drv->read(s));
  }
  // The first frozen read repeats the previous bytes: 5 identical reads after 4 more.
  EXPECT_EQ(got[0], mpu::Status::kOk);
  EXPECT_EQ(got[2], mpu::Status::kOk);
  EXPECT_EQ(got[3], mpu::Status::kStuckData);
  EXPECT_EQ(got[5], mpu::Status::kStuckData);
  // Flagged until two reads in a row change (one change may be a reset's zeros).
  bench->model().faults().stuck = false;
  ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kStuckData);
  ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kOk);
  // Re-initialising does not clear it.
  bench->model().faults().stuck = true;
  mpu::Status last = mpu::Status::kOk;
  for (int k = 0; k < 5; ++k) {
    ASSERT_EQ(wait(), hal::Status::kOk);
    last = drv->read(s);
  }
  ASSERT_EQ(last, mpu::Status::kStuckData);
  ASSERT_EQ(drv->recover(), mpu::Status::kOk);
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(wait(), hal::Status::kOk);
    EXPECT_EQ(drv->read(s), mpu::Status::kStuckData) << k;
  }
}

TEST_P(DriverTest, SaturationInjectedAndNatural) {
  make();
  start();
  mpu::Sample s;
  bench->model().faults().saturate = true;
  ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kSaturated);
  EXPECT_TRUE(s.flags & mpu::kSampleAccSaturated);
  EXPECT_TRUE(s.flags & mpu::kSampleGyrSaturated);
  bench->model().faults().saturate = false;
  // 12 g on z saturates +-8 g at +32767 counts = 8 g.
  auto v = samples(5);
  v[2].acc_m_s2.z() = 12 * 9.80665;
  bench->set_samples(v, 100.0);
  bench->start(10000);
  for (int k = 0; k < 3; ++k) ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kSaturated);
  EXPECT_EQ(s.raw_acc[2], 32767);
  EXPECT_NEAR(s.acc_m_s2[2], 8 * 9.80665, 0.01);
}

TEST_P(DriverTest, MagnetometerOverflowInjectedAndNatural) {
  make();
  start();
  mpu::Sample s;
  bench->model().faults().mag_overflow = true;
  ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kMagOverflow);
  EXPECT_FALSE(s.mag_valid);
  bench->model().faults().mag_overflow = false;
  ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kOk);
  EXPECT_TRUE(s.mag_valid);
  auto v = samples(3);
  v[1].mag_uT = {3000.0, -2000.0, 100.0};  // |x|+|y|+|z| > 4912 uT
  bench->set_samples(v, 100.0);
  bench->start(10000);
  ASSERT_EQ(wait(), hal::Status::kOk);
  ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kMagOverflow);
}

TEST_P(DriverTest, MissedDataReadyAndNoNewData) {
  make();
  start();
  mpu::Sample s;
  bench->drop_edge = {3};
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(wait(), hal::Status::kOk);
    ASSERT_EQ(drv->read(s), mpu::Status::kOk);
  }
  // Sample 3 comes without its edge: the wait times out, the data is there all the same.
  EXPECT_EQ(wait(), hal::Status::kTimeout);
  EXPECT_EQ(bench->clock().now_us(), bench->sample_time_us(2) + 15000);
  EXPECT_EQ(drv->read(s), mpu::Status::kOk);
  EXPECT_NEAR(s.gyr_rad_s[2], sample(3).gyr_rad_s(2), 2e-3);
  // Reading again before the next sample: INT_STATUS says nothing new.
  EXPECT_EQ(drv->read(s), mpu::Status::kNoNewData);
  EXPECT_TRUE(s.flags & mpu::kSampleNotNew);
}

TEST_P(DriverTest, ChipResetIsRecoveredByReinit) {
  make();
  start();
  mpu::Sample s;
  ASSERT_EQ(wait(), hal::Status::kOk);
  bench->model().power_on_reset();  // brown-out: interrupt disabled, ranges back to +-2 g
  EXPECT_EQ(wait(), hal::Status::kTimeout);
  EXPECT_EQ(wait(), hal::Status::kTimeout);
  ASSERT_EQ(drv->recover(), mpu::Status::kOk);
  bench->start(10000);
  ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kOk);
  EXPECT_NEAR(s.acc_m_s2[2], sample(0).acc_m_s2(2), 0.01);
}

TEST_P(DriverTest, WithoutMagnetometer) {
  mpu::Config cfg;
  cfg.use_magnetometer = false;
  make(cfg);
  start();
  mpu::Sample s;
  ASSERT_EQ(wait(), hal::Status::kOk);
  EXPECT_EQ(drv->read(s), mpu::Status::kOk);
  EXPECT_FALSE(s.mag_valid);
  EXPECT_EQ(bench->model().ak_reg(mpu::ak::kCntl1), 0x00);
}

INSTANTIATE_TEST_SUITE_P(Buses, DriverTest, ::testing::Values(mpu::Bus::kSpi, mpu::Bus::kI2c),
                         [](const ::testing::TestParamInfo<mpu::Bus>& i) {
                           return std::string(i.param == mpu::Bus::kSpi ? "Spi" : "I2c");
                         });

// ---- The model is loud about what it does not model --------------------------------------------

TEST(Mpu9250Model, UnmodelledRegisterThrowsNamingIt) {
  hostsim::devices::Mpu9250Model m;
  std::uint8_t tx[2] = {0x80 | 0x12, 0}, rx[2];
  try {
    m.spi_transfer(tx, rx, 2, 1000000);
    FAIL() << "no throw";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("unmodelled register (0x12)"), std::string::npos)
        << e.what();
  }
  std::uint8_t w[2] = {0x3B, 0x01};
  EXPECT_THROW(m.spi_transfer(w, rx, 2, 1000000), ModelError);  // ACCEL_OUT is read-only
}

TEST(Mpu9250Model, FastClockOnConfigurationRegisterThrows) {
  Mpu9250Bench b;
  mpu::Config cfg;
  cfg.spi_config_clock_hz = 20000000;
  mpu::Mpu9250 d(b.spi(), Mpu9250Bench::kSpiCs, b.clock(), cfg);
  try {
    d.init();
    FAIL() << "no throw";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("PWR_MGMT_1 (0x6b) at 20000000 Hz"), std::string::npos)
        << e.what();
  }
}

TEST(Mpu9250Model, AkModeChangeNeedsPowerDownAndFuseRomNeedsItsMode) {
  hostsim::devices::Mpu9250Model m;
  const std::uint8_t bypass[2] = {mpu::reg::kIntPinCfg, 0x02};
  ASSERT_EQ(m.i2c_write(0x68, bypass, 2), hal::Status::kOk);
  const std::uint8_t cont2[2] = {mpu::ak::kCntl1, 0x16};
  ASSERT_EQ(m.i2c_write(0x0C, cont2, 2), hal::Status::kOk);
  const std::uint8_t fuse[2] = {mpu::ak::kCntl1, 0x0F};
  EXPECT_THROW(m.i2c_write(0x0C, fuse, 2), ModelError);
  const std::uint8_t asa = mpu::ak::kAsax;
  std::uint8_t out[3];
  EXPECT_THROW(m.i2c_write_read(0x0C, &asa, 1, out, 3), ModelError);
  // The AK8963 is not on the bus without bypass.
  const std::uint8_t nobypass[2] = {mpu::reg::kIntPinCfg, 0x00};
  ASSERT_EQ(m.i2c_write(0x68, nobypass, 2), hal::Status::kOk);
  EXPECT_EQ(m.i2c_write_read(0x0C, &asa, 1, out, 1), hal::Status::kNack);
}

// ---- The node loop counts faults and recovers ---------------------------------------------------

TEST(ImuNode, CountsMissedDataReadyAndStillUsesTheSample) {
  Mpu9250Bench b;
  b.set_samples(samples(20), 100.0);
  b.drop_edge = {5, 9, 14, 15};
  mpu::Mpu9250 d(b.spi(), Mpu9250Bench::kSpiCs, b.clock());
  app::ImuNode<float> node(d, b.gpio(), b.clock());
  ASSERT_EQ(node.init(), mpu::Status::kOk);
  b.start(10000);
  int samples_seen = 0;
  while (node.tick() != app::TickResult::kStopped) {
    if (node.counters().samples > static_cast<unsigned>(samples_seen)) ++samples_seen;
  }
  // 5 and 9: the poll after the timeout finds the sample. 14 and 15 in a row: the poll finds 14,
  // the next wait sees the edge of 16, so 15 is lost (overwritten, as on the chip).
  EXPECT_EQ(node.counters().missed_data_ready, 3u);
  EXPECT_EQ(node.counters().samples, 19u);
  EXPECT_EQ(samples_seen, 19);
  EXPECT_TRUE(node.orientation_initialised());
  EXPECT_NEAR(node.q_nav_body().norm(), 1.0f, 1e-5f);
}

TEST(ImuNode, ReinitialisesAfterAChipResetOrStuckData) {
  Mpu9250Bench b;
  b.set_samples(samples(200), 100.0);
  mpu::Config cfg;
  cfg.stuck_after_reads = 3;
  mpu::Mpu9250 d(b.spi(), Mpu9250Bench::kSpiCs, b.clock(), cfg);
  app::ImuNodeParams np;
  np.recover_after_failed_ticks = 4;
  app::ImuNode<double> node(d, b.gpio(), b.clock(), np);
  ASSERT_EQ(node.init(), mpu::Status::kOk);
  b.start(10000);
  for (int k = 0; k < 10; ++k) ASSERT_EQ(node.tick(), app::TickResult::kSample);
  b.model().power_on_reset();  // no more data-ready edges; reads say no new data
  int k = 0;
  while (node.counters().recoveries == 0 && k++ < 20) node.tick();
  EXPECT_EQ(node.counters().recoveries, 1u);
  EXPECT_GE(node.counters().missed_data_ready, 4u);
  EXPECT_EQ(node.tick(), app::TickResult::kSample);  // edges are back after the re-init
  b.model().faults().stuck = true;
  k = 0;
  while (node.counters().recoveries == 1 && k++ < 20) node.tick();
  EXPECT_EQ(node.counters().recoveries, 2u);
  EXPECT_GE(node.counters().stuck, 4u);
  b.model().faults().stuck = false;
  node.tick();
  EXPECT_EQ(node.tick(), app::TickResult::kSample);
}

TEST(ImuNode, FaultStatusesAreCountedApart) {
  Mpu9250Bench b;
  b.set_samples(samples(50), 100.0);
  mpu::Mpu9250 d(b.i2c(), mpu::kMpuI2cAddr, b.clock());
  app::ImuNode<float> node(d, b.gpio(), b.clock());
  ASSERT_EQ(node.init(), mpu::Status::kOk);
  b.start(10000);
  ASSERT_EQ(node.tick(), app::TickResult::kSample);
  b.model().faults().saturate = true;
  EXPECT_EQ(node.tick(), app::TickResult::kNoSample);  // full scale: not used
  b.model().faults().saturate = false;
  b.model().faults().mag_overflow = true;
  EXPECT_EQ(node.tick(), app::TickResult::kSample);
  b.model().faults().mag_overflow = false;
  b.model().faults().nack = true;
  EXPECT_EQ(node.tick(), app::TickResult::kNoSample);
  b.model().faults().nack = false;
  EXPECT_EQ(node.tick(), app::TickResult::kSample);
  const auto& c = node.counters();
  EXPECT_EQ(c.saturated, 1u);
  EXPECT_EQ(c.mag_overflow, 1u);
  EXPECT_EQ(c.bus_faults, 1u);
  EXPECT_EQ(c.samples, 3u);
}

}  // namespace

namespace {

// A chip whose output registers freeze for good. Re-initialising it (every 10 failed ticks) once
// reset the stuck detector, so 710 of 1000 ticks passed the frozen sample on as good data.
TEST(ImuNode, AStuckChipStaysFlaggedAcrossReinitialisations) {
  Mpu9250Bench b;
  b.set_samples(samples(1200), 100.0);
  mpu::Mpu9250 d(b.spi(), Mpu9250Bench::kSpiCs, b.clock());
  app::ImuNode<float> node(d, b.gpio(), b.clock());
  ASSERT_EQ(node.init(), mpu::Status::kOk);
  b.start(10000);
  for (int k = 0; k < 50; ++k) ASSERT_EQ(node.tick(), app::TickResult::kSample);
  b.model().faults().stuck = true;
  int good = 0, ticks = 0;
  while (ticks < 1000 && node.counters().ticks < 1150) {
    const app::TickResult r = node.tick();
    ASSERT_NE(r, app::TickResult::kStopped);
    good += r == app::TickResult::kSample;
    ++ticks;
  }
  // The first stuck_after_reads - 1 identical reads cannot be told from a chip at rest.
  std::printf("[ stuck ] %d of %d frozen ticks gave a sample, %u recoveries\n", good, ticks,
              node.counters().recoveries);
  EXPECT_LE(good, mpu::Config{}.stuck_after_reads - 1) << "of " << ticks << " stuck ticks";
  EXPECT_GE(node.counters().recoveries, 90u);
  EXPECT_GE(node.counters().stuck, 900u);
  b.model().faults().stuck = false;  // changing data again: good at once
  node.tick();
  EXPECT_EQ(node.tick(), app::TickResult::kSample);
}

// A gyro at full scale is no measurement of the motion (the axis clipped): the sample is not used,
// counted (the model's saturate fault clips ACCEL_X and GYRO_Z).
TEST(ImuNode, ASaturatedGyroSampleIsCountedAndNotUsed) {
  Mpu9250Bench b;
  b.set_samples(samples(50), 100.0);
  mpu::Mpu9250 d(b.spi(), Mpu9250Bench::kSpiCs, b.clock());
  app::ImuNode<double> node(d, b.gpio(), b.clock());
  ASSERT_EQ(node.init(), mpu::Status::kOk);
  b.start(10000);
  ASSERT_EQ(node.tick(), app::TickResult::kSample);
  ASSERT_EQ(node.tick(), app::TickResult::kSample);
  const app::ImuNodeCounters before = node.counters();
  const auto q = node.q_nav_body();
  b.model().faults().saturate = true;
  EXPECT_EQ(node.tick(), app::TickResult::kNoSample);
  EXPECT_EQ(node.last_read_status(), mpu::Status::kSaturated);
  EXPECT_EQ(node.q_nav_body(), q);  // the filter did not see it
  b.model().faults().saturate = false;
  EXPECT_EQ(node.tick(), app::TickResult::kSample);
  EXPECT_EQ(node.counters().saturated, before.saturated + 1);
  EXPECT_EQ(node.counters().samples, before.samples + 1);
  EXPECT_EQ(node.counters().recoveries, 0u);  // a range overrun is not a chip fault
}

// An accelerometer past full scale (12 g against +-8 g) while the gyro is in range: the sample is
// kept for its rate, its clipped accelerometer replaced by the last one within range.
TEST(ImuUnit, AClippedAccelerometerIsReplacedByTheLastOneInRange) {
  Mpu9250Bench b;
  auto v = samples(5);
  v[2].acc_m_s2.z() = 12 * 9.80665;
  b.set_samples(v, 100.0);
  mpu::Mpu9250 d(b.spi(), Mpu9250Bench::kSpiCs, b.clock());
  app::ImuUnit unit(d, b.gpio(), b.clock());
  ASSERT_EQ(unit.init(), mpu::Status::kOk);
  b.start(10000);
  app::ImuNodeCounters c;
  for (int k = 0; k < 2; ++k) ASSERT_EQ(unit.wait_and_read(c), app::ImuRead::kSample);
  const mpu::Sample in_range = unit.sample();
  ASSERT_EQ(unit.wait_and_read(c), app::ImuRead::kSample);
  EXPECT_EQ(unit.last_read_status(), mpu::Status::kSaturated);
  EXPECT_TRUE(unit.sample().flags & mpu::kSampleAccSaturated);
  EXPECT_FALSE(unit.sample().flags & mpu::kSampleGyrSaturated);
  EXPECT_EQ(unit.sample().raw_acc[2], 32767);  // what the chip said, kept for logs
  for (int i = 0; i < 3; ++i) EXPECT_EQ(unit.sample().acc_m_s2[i], in_range.acc_m_s2[i]) << i;
  EXPECT_NEAR(unit.sample().gyr_rad_s[2], static_cast<float>(v[2].gyr_rad_s.z()), 2e-3f);
  EXPECT_EQ(c.saturated, 1u);
  ASSERT_EQ(unit.wait_and_read(c), app::ImuRead::kSample);
  EXPECT_NEAR(unit.sample().acc_m_s2[2], static_cast<float>(v[3].acc_m_s2.z()), 0.01f);
}

/// Passes the bench's GPIO through, but answers edge number `at` with time `t_edge_us`.
struct EdgeTimeAt : hal::Gpio {
  hal::Gpio& in;
  int at;
  std::uint64_t t_edge_us;
  int n = 0;
  EdgeTimeAt(hal::Gpio& g, int a, std::uint64_t t) : in(g), at(a), t_edge_us(t) {}
  hal::Status set(std::uint32_t l, bool v) override { return in.set(l, v); }
  hal::Status get(std::uint32_t l, bool& v) override { return in.get(l, v); }
  hal::Status wait_edge(std::uint32_t l, hal::Edge e, std::uint32_t to, std::uint64_t& t) override {
    const hal::Status s = in.wait_edge(l, e, to, t);
    if (++n == at && s == hal::Status::kOk) t = t_edge_us;
    return s;
  }
};

// A live clock that steps back (a driver bug, a misconfigured clock) never makes the loop's time
// go back or wrap: the time is held, the step counted and flagged for that tick.
TEST(ImuUnit, AnEdgeTimeGoingBackwardsIsHeldCountedAndFlagged) {
  Mpu9250Bench b;
  b.set_samples(samples(40), 100.0);
  EdgeTimeAt gpio(b.gpio(), 20, 1);
  mpu::Mpu9250 d(b.spi(), Mpu9250Bench::kSpiCs, b.clock());
  app::ImuUnit unit(d, gpio, b.clock());
  ASSERT_EQ(unit.init(), mpu::Status::kOk);
  b.start(10000);
  app::ImuNodeCounters c;
  std::uint64_t last = 0;
  int held_at = -1, reads = 0, samples_read = 0;
  for (app::ImuRead r; (r = unit.wait_and_read(c)) != app::ImuRead::kStopped; ++reads) {
    EXPECT_GE(unit.t_us(), last) << "read " << reads;
    if (unit.time_held()) {
      EXPECT_EQ(held_at, -1) << "held twice";
      held_at = reads;
      EXPECT_EQ(unit.t_us(), last);  // the previous tick's time, not 1
    }
    last = unit.t_us();
    samples_read += r == app::ImuRead::kSample;
  }
  EXPECT_EQ(held_at, 19);
  EXPECT_EQ(c.clock_backwards, 1u);
  EXPECT_EQ(samples_read, 40);
}

}  // namespace
