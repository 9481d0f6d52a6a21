// Trace format, recording wrappers and replay HAL.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "trace/recording.hpp"
#include "trace/replay.hpp"
#include "trace/trace.hpp"

namespace {

using namespace bracelet;
using namespace bracelet::hostsim::trace;

// A fake backend: SPI answers each byte with its complement, I2C read returns 0x10, 0x11, ...,
// GPIO edges every 1000 us, the clock advances on sleep.
struct FakeClock : hal::Clock {
  std::uint64_t t = 5000;
  std::uint64_t now_us() override { return t; }
  void sleep_us(std::uint32_t us) override { t += us; }
};
struct FakeSpi : hal::Spi {
  hal::Status transfer(std::uint8_t, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                       std::uint32_t) override {
    for (std::size_t i = 0; i < len; ++i) {
      if (rx) rx[i] = static_cast<std::uint8_t>(~(tx ? tx[i] : 0));
    }
    return hal::Status::kOk;
  }
};
struct FakeI2c : hal::I2c {
  hal::Status write(std::uint8_t addr, const std::uint8_t*, std::size_t) override {
    return addr == 0x68 ? hal::Status::kOk : hal::Status::kNack;
  }
  hal::Status read(std::uint8_t, std::uint8_t* d, std::size_t n) override {
    for (std::size_t i = 0; i < n; ++i) d[i] = static_cast<std::uint8_t>(0x10 + i);
    return hal::Status::kOk;
  }
  hal::Status write_read(std::uint8_t addr, const std::uint8_t* w, std::size_t wn, std::uint8_t* d,
                         std::size_t n) override {
    if (write(addr, w, wn) != hal::Status::kOk) return hal::Status::kNack;
    return read(addr, d, n);
  }
};
struct FakeGpio : hal::Gpio {
  FakeClock& clk;
  explicit FakeGpio(FakeClock& c) : clk(c) {}
  hal::Status set(std::uint32_t, bool) override { return hal::Status::kOk; }
  hal::Status get(std::uint32_t, bool& l) override {
    l = true;
    return hal::Status::kOk;
  }
  hal::Status wait_edge(std::uint32_t, hal::Edge, std::uint32_t, std::uint64_t& t) override {
    clk.t += 1000;
    t = clk.t;
    return hal::Status::kOk;
  }
};

// The firmware under test: a fixed sequence of calls; `variant` changes one of them.
hal::Status firmware(hal::Spi& spi, hal::I2c& i2c, hal::Gpio& gpio, hal::Clock& clock,
                     int variant = 0) {
  clock.sleep_us(100000);
  std::uint8_t tx[3] = {0xF5, 0x00, 0x00}, rx[3] = {};
  if (variant == 1) tx[0] = 0xBB;
  if (spi.transfer(0, tx, rx, 3, 1000000) != hal::Status::kOk) return hal::Status::kBusError;
  const std::uint8_t reg = 0x3A;
  std::uint8_t buf[4] = {};
  hal::Status st = i2c.write_read(0x68, &reg, 1, buf, 4);
  if (st != hal::Status::kOk) return st;
  if (i2c.write(0x0C, &reg, 1) != hal::Status::kNack) return hal::Status::kBusError;
  std::uint64_t t = 0;
  for (int i = 0; i < 3; ++i) {
    st = gpio.wait_edge(2, hal::Edge::kRising, 20000, t);
    if (st != hal::Status::kOk) return st;
  }
  bool level = false;
  gpio.get(1, level);
  gpio.set(3, level);
  (void)clock.now_us();
  return hal::Status::kOk;
}

Trace record_firmware() {
  FakeClock clk;
  FakeSpi spi;
  FakeI2c i2c;
  FakeGpio gpio(clk);
  Recorder rec(clk);
  RecordingSpi rspi(spi, rec);
  RecordingI2c ri2c(i2c, rec);
  RecordingGpio rgpio(gpio, rec);
  RecordingClock rclk(clk, rec);
  EXPECT_EQ(firmware(rspi, ri2c, rgpio, rclk), hal::Status::kOk);
  rec.trace().header.producer = "test_trace";
  rec.trace().header.devices.push_back({"fake", {{"bus", "spi"}, {"cs", "0"}}});
  return rec.trace();
}

TEST(Trace, RecordsEveryCallInOrder) {
  const Trace t = record_firmware();
  ASSERT_EQ(t.records.size(), 10u);
  EXPECT_EQ(t.records[0].kind, Kind::kClockSleep);
  EXPECT_EQ(t.records[0].value_us, 100000u);
  EXPECT_EQ(t.records[1].kind, Kind::kSpi);
  EXPECT_EQ(t.records[1].rx, (std::vector<std::uint8_t>{0x0A, 0xFF, 0xFF}));
  EXPECT_EQ(t.records[1].t_us, 105000u);
  EXPECT_EQ(t.records[3].status, hal::Status::kNack);
  EXPECT_EQ(t.records[6].value_us, 108000u);
  EXPECT_EQ(t.records[9].kind, Kind::kClockNow);
}

TEST(Trace, TextRoundTrip) {
  const Trace t = record_firmware();
  const std::string text = format_trace(t);
  EXPECT_EQ(text.rfind("bracelet-trace 1\n", 0), 0u);
  Trace back;
  std::string err;
  ASSERT_TRUE(parse_trace(text, "mem", back, err)) << err;
  EXPECT_EQ(back.header.producer, "test_trace");
  ASSERT_EQ(back.header.devices.size(), 1u);
  EXPECT_EQ(back.header.devices[0].get("cs"), "0");
  ASSERT_EQ(back.records.size(), t.records.size());
  for (std::size_t i = 0; i < t.records.size(); ++i) {
    EXPECT_EQ(format_record(back.records[i]), format_record(t.records[i]));
    EXPECT_EQ(back.records[i].line, i + 5);  // version, producer, device, ---, then records
  }
  EXPECT_EQ(format_trace(back), text);
}

TEST(Trace, ReplayReproducesTheRun) {
  const Trace t = record_firmware();
  Replay rp(t, "mem");
  EXPECT_EQ(firmware(rp.spi(), rp.i2c(), rp.gpio(), rp.clock()), hal::Status::kOk);
  EXPECT_FALSE(rp.diverged());
  EXPECT_EQ(rp.finish_report(), "");
}

TEST(Trace, ReplayStopsAtFirstDivergenceNamingIt) {
  Trace t;
  std::string err;
  ASSERT_TRUE(parse_trace(format_trace(record_firmware()), "fw.trace", t, err)) << err;
  Replay rp(t, "fw.trace");
  EXPECT_EQ(firmware(rp.spi(), rp.i2c(), rp.gpio(), rp.clock(), 1), hal::Status::kBusError);
  ASSERT_TRUE(rp.diverged());
  const std::string& m = rp.error();
  EXPECT_NE(m.find("fw.trace:6"), std::string::npos) << m;
  EXPECT_NE(m.find("transaction #1"), std::string::npos) << m;
  EXPECT_NE(m.find("written byte 0 is 0xbb, the trace has 0xf5"), std::string::npos) << m;
  EXPECT_NE(m.find("expected spi"), std::string::npos) << m;
  // Every later call fails too.
  std::uint64_t tt = 0;
  EXPECT_EQ(rp.gpio().wait_edge(2, hal::Edge::kRising, 20000, tt), hal::Status::kDiverged);
  EXPECT_EQ(rp.finish_report(), m);
}

TEST(Trace, ReplayReportsLeftOversAndRunningPastTheEnd) {
  const Trace t = record_firmware();
  {
    Replay rp(t, "mem");
    rp.clock().sleep_us(100000);
    const std::string rep = rp.finish_report();
    EXPECT_NE(rep.find("9 transactions left over"), std::string::npos) << rep;
    EXPECT_NE(rep.find("spi cs=0"), std::string::npos) << rep;
  }
  {
    Replay rp(t, "mem");
    ASSERT_EQ(firmware(rp.spi(), rp.i2c(), rp.gpio(), rp.clock()), hal::Status::kOk);
    std::uint64_t tt = 0;
    EXPECT_EQ(rp.gpio().wait_edge(2, hal::Edge::kRising, 20000, tt), hal::Status::kEndOfTrace);
    EXPECT_TRUE(rp.exhausted());
    EXPECT_FALSE(rp.diverged());
    EXPECT_NE(rp.error().find("trace ended after 10"), std::string::npos) << rp.error();
  }
}

TEST(Trace, WrongKindAndWrongTimeoutDiverge) {
  const Trace t = record_firmware();
  Replay rp(t, "mem");
  std::uint8_t b[3] = {};
  EXPECT_EQ(rp.spi().transfer(0, b, b, 3, 1000000), hal::Status::kDiverged);
  EXPECT_NE(rp.error().find("a different kind of call"), std::string::npos) << rp.error();
  EXPECT_NE(rp.error().find("expected clock-sleep us=100000, got spi"), std::string::npos)
      << rp.error();
}

TEST(Trace, TruncatedTraceGivesLineNumberedErrorAtEveryCut) {
  const std::string text = format_trace(record_firmware());
  for (std::size_t cut = 0; cut < text.size(); ++cut) {
    Trace t;
    std::string err;
    EXPECT_FALSE(parse_trace(text.substr(0, cut), "cut.trace", t, err)) << "cut at " << cut;
    EXPECT_EQ(err.rfind("cut.trace:", 0), 0u) << err;
  }
}

TEST(Trace, SpecificErrorsNameLineAndProblem) {
  const std::string head = "bracelet-trace 1\nproducer x\n---\n";
  struct Case {
    std::string body;
    std::string want;
  } cases[] = {
      {"10 spi 0 1000000 zz 00 ok\nend 1\n", "cut.trace:4: bad hex in tx"},
      {"10 spi 0 1000000 aa00 00 ok\nend 1\n", "cut.trace:4: spi rx has 1 bytes, tx 2"},
      {"10 spi 0 1000000 aa 00 okay\nend 1\n", "cut.trace:4: unknown status \"okay\""},
      {"10 spx 0\nend 1\n", "cut.trace:4: unknown record kind \"spx\""},
      {"10 i2c-wr 0x68 3a 2 0011 ok\n5 clock-now 5\nend 2\n", "cut.trace:5: time goes backwards"},
      {"10 i2c-wr 0x98 3a 2 0011 ok\nend 1\n", "cut.trace:4: bad I2C address"},
      {"10 i2c-wr 0x68 3a 3 0011 ok\nend 1\n", "cut.trace:4: i2c read of 3 bytes holds 2"},
      {"10 gpio-wait 1 up 100 0 ok\nend 1\n", "cut.trace:4: bad edge \"up\""},
      {"10 clock-now\nend 1\n", "cut.trace:4: clock-now record needs 1 fields"},
      {"10 clock-now 5\nend 2\n", "cut.trace:5: end line says 2 records"},
      {"10 clock-now 5\nend 1\nmore\n", "cut.trace:6: text after the end line"},
      // A read that succeeded must hold its data (replay once left the buffer unwritten).
      {"10 i2c-wr 0x68 3a 2 - ok\nend 1\n",
       "cut.trace:4: i2c-wr with status ok holds no data (\"-\"): the 2 bytes read are missing"},
      {"10 i2c-r 0x68 6 - ok\nend 1\n", "cut.trace:4: i2c-r with status ok holds no data"},
      {"10 spi 0 1000000 aa00 - ok\nend 1\n", "cut.trace:4: spi with status ok holds no data"},
      {"10 spi 0 1000000 aa00 0011 timeout\nend 1\n",
       "cut.trace:4: spi with status timeout holds read data"},
      // The monotonic clock: clock-now values and a line's edge times never decrease.
      {"10 clock-now 500\n20 clock-now 499\nend 2\n",
       "cut.trace:5: clock-now value 499 is before the one at line 4 (500): the clock goes "
       "backwards"},
      {"10 gpio-wait 0 rising 100 700 ok\n20 gpio-wait 1 rising 100 650 ok\n"
       "30 gpio-wait 0 rising 100 1 ok\nend 3\n",
       "cut.trace:6: gpio-wait edge time 1 on line 0 is before that line's edge at line 4 (700)"},
      {"10 spi 0 1000000 " + std::string(70000, 'a') + " - timeout\nend 1\n",
       "cut.trace:4: line longer than 65536 bytes"},
  };
  for (const Case& c : cases) {
    Trace t;
    std::string err;
    EXPECT_FALSE(parse_trace(head + c.body, "cut.trace", t, err)) << c.body;
    EXPECT_EQ(err.rfind(c.want, 0), 0u) << "got: " << err << "\nwant: " << c.want;
  }
  Trace t;
  std::string err;
  EXPECT_FALSE(parse_trace("bracelet-trace 2\n", "v.trace", t, err));
  EXPECT_EQ(err, "v.trace:1: trace format version 2 not supported (this build reads 1)");
  EXPECT_FALSE(load_trace("/nonexistent/x.trace", t, err));
  EXPECT_NE(err.find("/nonexistent/x.trace: cannot open"), std::string::npos);
}

// An edge queued before the wait began is earlier than the last clock-now read: allowed (a live
// node sees that); only a line's own edges, and clock-now values among themselves, must not go
// back.
TEST(Trace, AnEdgeBeforeTheLastClockReadIsAccepted) {
  Trace t;
  std::string err;
  EXPECT_TRUE(
      parse_trace("bracelet-trace 1\n---\n10 clock-now 900\n20 gpio-wait 0 rising 100 850 ok\n"
                  "30 gpio-wait 0 rising 100 0 timeout\n40 clock-now 950\nend 4\n",
                  "ok.trace", t, err))
      << err;
}

// A trace built in memory (not through the reader) with a successful read that holds no data:
// the replay diverges instead of serving an unwritten buffer.
TEST(Trace, ReplayDivergesOnAnOkReadWithoutData) {
  Trace t;
  Record r;
  r.kind = Kind::kI2cWriteRead;
  r.target = 0x68;
  r.tx = {0x3a};
  r.rx_len = 2;
  r.line = 7;
  t.records.push_back(r);
  Replay rp(t, "mem.trace");
  const std::uint8_t reg = 0x3a;
  std::uint8_t buf[2] = {0xee, 0xee};
  EXPECT_EQ(rp.i2c().write_read(0x68, &reg, 1, buf, 2), hal::Status::kDiverged);
  EXPECT_TRUE(rp.diverged());
  EXPECT_EQ(rp.error().rfind("mem.trace:7: replay diverged at transaction #0 (the trace's read "
                             "with status ok holds 0 bytes, the firmware read 2)",
                             0),
            0u)
      << rp.error();
  Record s;
  s.kind = Kind::kSpi;
  s.clock_hz = 1000000;
  s.tx = {0x80, 0x00};
  Trace ts;
  ts.records.push_back(s);
  Replay rs(ts, "mem.trace");
  std::uint8_t rx[2] = {0xee, 0xee};
  EXPECT_EQ(rs.spi().transfer(0, s.tx.data(), rx, 2, 1000000), hal::Status::kDiverged);
}

TEST(Trace, GarbledBytesNeverCrash) {
  const std::string text = format_trace(record_firmware());
  std::mt19937 rng(7);
  int rejected = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string g = text;
    const int n = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < n; ++k) {
      g[rng() % g.size()] = static_cast<char>(rng() % 256);
    }
    Trace t;
    std::string err;
    if (!parse_trace(g, "g.trace", t, err)) {
      ++rejected;
      EXPECT_EQ(err.rfind("g.trace:", 0), 0u) << err;
    } else {
      // Whatever parsed must serve a replay without crashing.
      Replay rp(t, "g.trace");
      firmware(rp.spi(), rp.i2c(), rp.gpio(), rp.clock());
      (void)rp.finish_report();
    }
  }
  EXPECT_GT(rejected, 1000);
}

}  // namespace
