// The DW1000 driver against hal fakes and against host-sim's register-level chip model.
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "radio/radio_sim.hpp"

namespace bracelet::dw1000 {
namespace {

namespace radio = hostsim::radio;

// ---- SPI header
// ---------------------------------------------------------------------------------------

std::vector<std::uint8_t> header(bool write, std::uint8_t file, std::uint16_t sub) {
  std::uint8_t h[3] = {};
  const std::size_t n = Dw1000::encode_header(write, file, sub, h);
  return {h, h + n};
}

TEST(Dw1000Header, OneTwoAndThreeOctets) {
  EXPECT_EQ(header(false, reg::kDevId, 0), (std::vector<std::uint8_t>{0x00}));
  EXPECT_EQ(header(true, reg::kTxBuffer, 0), (std::vector<std::uint8_t>{0x89}));
  EXPECT_EQ(header(false, reg::kSysStatus, 0x03), (std::vector<std::uint8_t>{0x4F, 0x03}));
  EXPECT_EQ(header(true, reg::kPmsc, 0x7F), (std::vector<std::uint8_t>{0xF6, 0x7F}));
  EXPECT_EQ(header(true, reg::kPmsc, 0x80), (std::vector<std::uint8_t>{0xF6, 0x80, 0x01}));
  // LDE_RXANTD 0x2E:1804: sub-address 0x1804 = low 7 bits 0x04, high bits 0x30.
  EXPECT_EQ(header(false, reg::kLdeIf, reg::kLdeRxAntd),
            (std::vector<std::uint8_t>{0x6E, 0x84, 0x30}));
  EXPECT_EQ(header(true, reg::kLdeIf, 0x7FFF), (std::vector<std::uint8_t>{0xEE, 0xFF, 0xFF}));
}

/// Captures transfers; answers reads with `reply` after the header.
struct CaptureSpi : hal::Spi {
  std::vector<std::vector<std::uint8_t>> tx;
  std::vector<std::uint32_t> hz;
  std::vector<std::uint8_t> reply;
  hal::Status status = hal::Status::kOk;
  hal::Status transfer(std::uint8_t, const std::uint8_t* t, std::uint8_t* r, std::size_t len,
                       std::uint32_t clock_hz) override {
    tx.emplace_back(t, t + len);
    hz.push_back(clock_hz);
    if (r) {
      std::memset(r, 0, len);
      const std::size_t h = (t[0] & 0x40) ? ((t[1] & 0x80) ? 3 : 2) : 1;
      for (std::size_t i = 0; i + h < len && i < reply.size(); ++i) r[h + i] = reply[i];
    }
    return status;
  }
};
struct NullGpio : hal::Gpio {
  hal::Status set(std::uint32_t, bool) override { return hal::Status::kOk; }
  hal::Status get(std::uint32_t, bool& l) override {
    l = false;
    return hal::Status::kOk;
  }
  hal::Status wait_edge(std::uint32_t, hal::Edge, std::uint32_t, std::uint64_t&) override {
    return hal::Status::kTimeout;
  }
};
struct NullClock : hal::Clock {
  std::uint64_t t = 0;
  std::uint64_t now_us() override { return t; }
  void sleep_us(std::uint32_t us) override { t += us; }
};

TEST(Dw1000Driver, ReadsDevIdWithAOneOctetHeaderAtTheSlowClock) {
  CaptureSpi spi;
  NullGpio gpio;
  NullClock clock;
  spi.reply = {0x30, 0x01, 0xCA, 0xDE};
  Config c;
  c.spi_cs = 3;
  Dw1000 d(spi, gpio, clock, c);
  ASSERT_EQ(d.init(), Error::kOk) << d.error_detail();
  ASSERT_FALSE(spi.tx.empty());
  EXPECT_EQ(spi.tx[0], (std::vector<std::uint8_t>{0x00, 0, 0, 0, 0}));
  EXPECT_EQ(spi.hz[0], c.spi_init_hz);
  EXPECT_EQ(spi.hz.back(), c.spi_hz);
}

TEST(Dw1000Driver, WrongDevIdIsAClearError) {
  CaptureSpi spi;
  NullGpio gpio;
  NullClock clock;
  spi.reply = {0x78, 0x56, 0x34, 0x12};
  Dw1000 d(spi, gpio, clock);
  EXPECT_EQ(d.init(), Error::kBadDevId);
  const std::string detail = d.error_detail();
  EXPECT_NE(detail.find("0x12345678"), std::string::npos) << detail;
  EXPECT_NE(detail.find("0xDECA0130"), std::string::npos) << detail;
  EXPECT_EQ(spi.tx.size(), 1u);  // nothing written to an unknown chip
  std::uint8_t f[4] = {};
  EXPECT_EQ(d.load_tx_frame(f, 4), Error::kNotInitialised);
}

TEST(Dw1000Driver, SpiFailureIsReportedWithTheRegister) {
  CaptureSpi spi;
  NullGpio gpio;
  NullClock clock;
  spi.status = hal::Status::kBusError;
  Dw1000 d(spi, gpio, clock);
  EXPECT_EQ(d.init(), Error::kSpi);
  EXPECT_NE(std::string(d.error_detail()).find("0x00"), std::string::npos);
  EXPECT_EQ(d.counters().spi_errors, 1u);
}

TEST(Dw1000Driver, RejectsUnsupportedConfigurations) {
  CaptureSpi spi;
  NullGpio gpio;
  NullClock clock;
  spi.reply = {0x30, 0x01, 0xCA, 0xDE};
  Dw1000 d(spi, gpio, clock);
  ASSERT_EQ(d.init(), Error::kOk);
  Config c;
  c.channel = 6;
  EXPECT_EQ(d.configure(c), Error::kBadConfig);
  EXPECT_NE(std::string(d.error_detail()).find("channel 6"), std::string::npos);
  c = Config{};
  c.preamble_code = 3;  // a 16 MHz code at 64 MHz PRF
  EXPECT_EQ(d.configure(c), Error::kBadConfig);
  c = Config{};
  c.preamble_symbols = 100;
  EXPECT_EQ(d.configure(c), Error::kBadConfig);
  c = Config{};
  std::uint8_t big[kMaxFrameLength] = {};
  EXPECT_EQ(d.load_tx_frame(big, kMaxFrameLength - 1), Error::kFrameTooLong);
  EXPECT_EQ(d.load_tx_frame(big, kMaxFrameLength - 2), Error::kOk);
}

// ---- Against the chip model
// ---------------------------------------------------------------------------

struct Pair {
  std::unique_ptr<radio::RadioSim> sim;
  Dw1000* a = nullptr;
  Dw1000* b = nullptr;
};

Pair make_pair(double distance_m, radio::LinkParams link = {}, std::uint32_t dev_id = 0xDECA0130) {
  radio::MediumParams mp;
  mp.run_firmware = false;
  Pair p;
  p.sim = std::make_unique<radio::RadioSim>(mp);
  radio::NodeSpec t;
  t.chip.name = "tag";
  t.chip.dev_id = dev_id;
  t.chip.clock.start_ticks = 1099511627776.0 - 2e7;  // wraps 0.3 ms into the run
  t.radio.short_address = 0x0B01;
  p.sim->add_tag(t, TagParams{});
  radio::NodeSpec an;
  an.chip.name = "anchor1";
  an.chip.clock.offset_ppm = 12.0;
  an.position_m = Eigen::Vector3d(distance_m, 0, 0);
  an.radio.short_address = 0x0A01;
  p.sim->add_anchor(an, AnchorParams{}, link);
  p.a = &p.sim->driver(0);
  p.b = &p.sim->driver(1);
  return p;
}

Event next_event(radio::RadioSim& sim, Dw1000& d, double within_s) {
  const double end = sim.now() + within_s;
  while (sim.now() < end) {
    const Event ev = d.poll();
    if (ev.kind != EventKind::kNone) return ev;
    sim.run_until(sim.now() + 2e-6);
  }
  return Event{};
}

TEST(Dw1000Chip, InitConfiguresTheRegisters) {
  Pair p = make_pair(3.0);
  std::string err;
  ASSERT_TRUE(p.sim->init(err)) << err;
  std::uint32_t chan = 0;
  ASSERT_EQ(p.a->read_u32(reg::kChanCtrl, 0, chan), Error::kOk);
  EXPECT_EQ(chan, 5u | 5u << 4 | 2u << 18 | 9u << 22 | 9u << 27);
  std::uint8_t antd[2] = {};
  ASSERT_EQ(p.a->read(reg::kLdeIf, reg::kLdeRxAntd, antd, 2), Error::kOk);
  EXPECT_EQ(antd[0] | antd[1] << 8, 16436);
  std::uint32_t panadr = 0;
  ASSERT_EQ(p.a->read_u32(reg::kPanAdr, 0, panadr), Error::kOk);
  EXPECT_EQ(panadr, 0xDECA0B01u);
  EXPECT_TRUE(p.sim->model_errors().empty()) << p.sim->model_errors().front();
}

TEST(Dw1000Chip, ModelRejectsFastSpiBeforeInitAndOutOfRangeAccess) {
  Pair p = make_pair(3.0);
  std::uint8_t tx[5] = {0x00}, rx[5] = {};
  EXPECT_EQ(p.sim->chip(0).transfer(0, tx, rx, 5, 2'000'000), hal::Status::kOk);
  EXPECT_EQ(rx[4], 0xDE);
  EXPECT_EQ(p.sim->chip(0).transfer(0, tx, rx, 5, 20'000'000), hal::Status::kBusError);
  ASSERT_FALSE(p.sim->model_errors().empty());
  EXPECT_NE(p.sim->model_errors()[0].find("3 MHz"), std::string::npos);
  std::string err;
  ASSERT_TRUE(p.sim->init(err)) << err;
  std::uint8_t b[8] = {};
  EXPECT_EQ(p.a->read(reg::kSysStatus, 2, b, 4), Error::kSpi);  // 2 + 4 > 5 octets
  EXPECT_NE(p.sim->model_errors().back().find("0x0F:0x0002"), std::string::npos)
      << p.sim->model_errors().back();
  EXPECT_EQ(p.a->read(0x07, 0, b, 1), Error::kSpi);  // reserved file
  EXPECT_NE(p.sim->model_errors().back().find("reserved"), std::string::npos);
}

TEST(Dw1000Chip, WrongChipFailsInit) {
  Pair p = make_pair(3.0, {}, 0xDECA0120);
  std::string err;
  EXPECT_FALSE(p.sim->init(err));
  EXPECT_NE(err.find("bad-dev-id"), std::string::npos) << err;
  EXPECT_NE(err.find("0xDECA0120"), std::string::npos) << err;
}

TEST(Dw1000Chip, FrameGoesAcrossWithTimestampsAndDelayedTxGranularity) {
  Pair p = make_pair(7.5);
  std::string err;
  ASSERT_TRUE(p.sim->init(err)) << err;
  ASSERT_EQ(p.b->start_rx(), Error::kOk);
  const std::uint8_t frame[] = {0x41, 0x88, 7, 0xCA, 0xDE, 0x01, 0x0A, 0x01, 0x0B, 0x61, 7};
  ASSERT_EQ(p.a->load_tx_frame(frame, sizeof frame), Error::kOk);
  std::uint64_t now = 0;
  ASSERT_EQ(p.a->read_sys_time(now), Error::kOk);
  // Idle until 100 us before the tag's counter wraps, so the frame's stamp is past the wrap.
  p.sim->run_until(p.sim->now() + static_cast<double>(kTsMask + 1 - now) * kTickS - 100e-6);
  ASSERT_EQ(p.a->read_sys_time(now), Error::kOk);
  EXPECT_EQ(now & 0x1FF, 0u);  // SYS_TIME counts in 512-tick steps
  // Low 9 bits set: the chip ignores them, the predicted stamp accounts for it.
  const std::uint64_t dx = ts_add(now, us_to_ticks(300.0)) | 0x1FF;
  std::uint64_t predicted = 0;
  ASSERT_EQ(p.a->start_tx_delayed(dx, false, predicted), Error::kOk);
  EXPECT_EQ(predicted, ts_add(dx & ~0x1FFull, 16436));
  const Event tx = next_event(*p.sim, *p.a, 1e-3);
  ASSERT_EQ(tx.kind, EventKind::kTxDone);
  EXPECT_EQ(tx.timestamp, predicted);
  const Event rx = next_event(*p.sim, *p.b, 1e-3);
  ASSERT_EQ(rx.kind, EventKind::kRxGood) << to_string(rx.kind);
  ASSERT_EQ(rx.length, sizeof frame);
  EXPECT_EQ(std::memcmp(p.b->rx_frame(), frame, sizeof frame), 0);
  EXPECT_EQ(p.a->counters().tx_frames, 1u);
  EXPECT_EQ(p.b->counters().rx_good, 1u);
  // The tag's counter wrapped during this test: the stamp is below the value read before.
  EXPECT_LT(tx.timestamp, now);
}

TEST(Dw1000Chip, LateDelayedTxIsCancelledAndCounted) {
  Pair p = make_pair(3.0);
  std::string err;
  ASSERT_TRUE(p.sim->init(err)) << err;
  std::uint8_t f[11] = {0x41, 0x88};
  ASSERT_EQ(p.a->load_tx_frame(f, sizeof f), Error::kOk);
  std::uint64_t now = 0, stamp = 0;
  ASSERT_EQ(p.a->read_sys_time(now), Error::kOk);
  EXPECT_EQ(p.a->start_tx_delayed(ts_add(now, us_to_ticks(20.0)), false, stamp), Error::kTxLate);
  EXPECT_EQ(p.a->counters().tx_late, 1u);
  EXPECT_NE(std::string(p.a->error_detail()).find("HPDWARN"), std::string::npos);
  EXPECT_EQ(next_event(*p.sim, *p.a, 1e-3).kind, EventKind::kNone);
  EXPECT_EQ(p.sim->frames_on_air(), 0u);
}

TEST(Dw1000Chip, FrameWaitTimeoutResetsTheReceiver) {
  Pair p = make_pair(3.0);
  std::string err;
  ASSERT_TRUE(p.sim->init(err)) << err;
  ASSERT_EQ(p.b->set_rx_timeout_us(200), Error::kOk);
  ASSERT_EQ(p.b->start_rx(), Error::kOk);
  const Event ev = next_event(*p.sim, *p.b, 1e-3);
  EXPECT_EQ(ev.kind, EventKind::kRxFrameWaitTimeout);
  EXPECT_EQ(p.b->counters().rx_frame_wait_timeout, 1u);
  EXPECT_EQ(p.b->counters().rx_resets, 1u);
  EXPECT_EQ(next_event(*p.sim, *p.b, 1e-3).kind, EventKind::kNone);  // IRQ released
}

TEST(Dw1000Chip, PreambleTimeoutResetsTheReceiver) {
  Pair p = make_pair(3.0);
  std::string err;
  ASSERT_TRUE(p.sim->init(err)) << err;
  ASSERT_EQ(p.b->set_preamble_timeout_pacs(20), Error::kOk);
  ASSERT_EQ(p.b->start_rx(), Error::kOk);
  const Event ev = next_event(*p.sim, *p.b, 1e-3);
  EXPECT_EQ(ev.kind, EventKind::kRxPreambleTimeout);
  EXPECT_EQ(p.b->counters().rx_preamble_timeout, 1u);
  EXPECT_EQ(p.b->counters().rx_resets, 1u);
}

Event send_one(Pair& p) {
  const std::uint8_t frame[] = {0x41, 0x88, 1, 0xCA, 0xDE, 0x01, 0x0A, 0x01, 0x0B, 0x61, 1};
  EXPECT_EQ(p.b->start_rx(), Error::kOk);
  EXPECT_EQ(p.a->load_tx_frame(frame, sizeof frame), Error::kOk);
  EXPECT_EQ(p.a->start_tx(false), Error::kOk);
  return next_event(*p.sim, *p.b, 1e-3);
}

TEST(Dw1000Chip, CrcAndPhyHeaderErrorsResetTheReceiverAndAreCounted) {
  radio::LinkParams crc;
  crc.crc_error_probability = 1.0;
  Pair p = make_pair(3.0, crc);
  std::string err;
  ASSERT_TRUE(p.sim->init(err)) << err;
  EXPECT_EQ(send_one(p).kind, EventKind::kRxCrcError);
  EXPECT_EQ(p.b->counters().rx_crc_error, 1u);
  EXPECT_EQ(p.b->counters().rx_resets, 1u);
  p.sim->link(0).crc_error_probability = 0.0;
  p.sim->link(0).phy_header_error_probability = 1.0;
  EXPECT_EQ(send_one(p).kind, EventKind::kRxPhyHeaderError);
  EXPECT_EQ(p.b->counters().rx_phy_header_error, 1u);
  EXPECT_EQ(p.b->counters().rx_resets, 2u);
  p.sim->link(0).phy_header_error_probability = 0.0;
  EXPECT_EQ(send_one(p).kind, EventKind::kRxGood);  // the receiver works again
  EXPECT_EQ(p.b->counters().rx_good, 1u);
}

TEST(Dw1000Chip, MismatchedChannelHearsNothing) {
  Pair p = make_pair(3.0);
  std::string err;
  ASSERT_TRUE(p.sim->init(err)) << err;
  Config c = p.b->config();
  c.preamble_code = 10;
  ASSERT_EQ(p.b->configure(c), Error::kOk);
  EXPECT_EQ(send_one(p).kind, EventKind::kNone);
}

// ---- Timestamps and the DS-TWR formula
// ---------------------------------------------------------------

TEST(Dw1000Time, FortyBitWrapAround) {
  EXPECT_EQ(ts_diff(5, kTsMask - 4), 10u);
  EXPECT_EQ(ts_add(kTsMask, 1), 0u);
  EXPECT_EQ(delayed_tx_stamp(kTsMask, 0x300), 0x100u);  // 0xFFFFFFFE00 + 0x300 wraps
  EXPECT_EQ(delayed_tx_stamp(0x12345, 0), 0x12200u);
}

TwrTimestamps exact(double tof_s, double reply1_s, double reply2_s, double ppm_tag, double ppm_anc,
                    std::uint64_t tag0, std::uint64_t anc0) {
  // Tag clock ticks = tag0 + f (1 + ppm_tag) t; anchor likewise. Poll at t = 0.
  const double ft = kTickHz * (1 + 1e-6 * ppm_tag), fa = kTickHz * (1 + 1e-6 * ppm_anc);
  const double t2 = tof_s, t3 = t2 + reply1_s, t4 = t3 + tof_s, t5 = t4 + reply2_s, t6 = t5 + tof_s;
  auto tag = [&](double t) {
    return ts_add(tag0, static_cast<std::uint64_t>(std::llround(ft * t)));
  };
  auto anc = [&](double t) {
    return ts_add(anc0, static_cast<std::uint64_t>(std::llround(fa * t)));
  };
  return {tag(0), anc(t2), anc(t3), tag(t4), tag(t5), anc(t6)};
}

TEST(Dw1000Time, DsTwrFormulaCancelsOffsetsAcrossTheWrap) {
  const double tof = 10.0 / kSpeedOfLightMps;
  for (double ppm : {-20.0, 0.0, 20.0}) {
    const TwrTimestamps ts =
        exact(tof, 300e-6, 700e-6, ppm, -ppm, kTsMask - 1000, kTsMask - 50000000);
    double est = 0;
    ASSERT_TRUE(ds_twr_tof_ticks(ts, est));
    EXPECT_NEAR(ticks_to_m(est), 10.0, 0.002) << ppm;
    if (ppm != 0.0) {
      EXPECT_GT(std::abs(ticks_to_m(ss_twr_tof_ticks(ts)) - 10.0), 1.0);
    }
  }
}

TEST(Dw1000Time, DsTwrRejectsIntervalsTooLong) {
  const TwrTimestamps ts = exact(1e-8, 40e-3, 300e-6, 0, 0, 0, 0);
  double est = 0;
  EXPECT_FALSE(ds_twr_tof_ticks(ts, est));
  TwrTimestamps zero;
  EXPECT_FALSE(ds_twr_tof_ticks(zero, est));
}

}  // namespace
}  // namespace bracelet::dw1000
