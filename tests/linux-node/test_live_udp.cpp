// The live output on loopback: hal/linux's UDP link (non-blocking, losses counted, never a fault
// of the loop), the JSON lines, host-sim monitor's counting, and the IMU loop of the Linux
// program sending to a monitor end to end.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "bracelet/hal/linux/udp_link.hpp"
#include "bracelet/hosted/record_json.hpp"
#include "bracelet/linux/node_runner.hpp"
#include "devices/mpu9250_bench.hpp"
#include "live/monitor.hpp"

namespace {

using namespace bracelet;
using namespace bracelet::hostsim;
using hal::linux_backend::UdpLink;

// A loopback UDP socket bound to a port of the kernel's choosing, `rcvbuf` bytes of receive
// buffer (0: the default).
struct Receiver {
  explicit Receiver(int rcvbuf = 0) {
    fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    if (rcvbuf > 0) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
  }
  ~Receiver() { ::close(fd); }
  // What is waiting, without blocking.
  void drain(live::MonitorStats& s) {
    std::uint8_t buf[2048];
    for (;;) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
      if (n <= 0) break;
      live::take_datagram(buf, static_cast<std::size_t>(n), s);
    }
  }
  int fd = -1;
  std::uint16_t port = 0;
};

TEST(LiveUdp, JsonLinesArriveAndAreRead) {
  Receiver rx;
  UdpLink link;
  std::string err;
  ASSERT_TRUE(link.open("127.0.0.1", rx.port, err)) << err;
  app::NodeRecord r;
  r.units = 2;
  r.method = 5;
  r.unit[0].p_nav_m[0] = 1.25f;
  r.unit[1].q_nav_body[0] = 0.5f;
  for (std::uint32_t k = 0; k < 10; ++k) {
    r.tick = k;
    const std::string j = hosted::node_record_json(r, k);
    ASSERT_EQ(link.write(reinterpret_cast<const std::uint8_t*>(j.data()), j.size()),
              hal::Status::kOk);
  }
  EXPECT_EQ(
      hosted::node_record_json(r, 9).rfind("{\"v\":1,\"kind\":\"arm\",\"seq\":9,\"tick\":9,", 0),
      0u);
  live::MonitorStats s;
  for (int i = 0; i < 50 && s.received < 10; ++i) {
    rx.drain(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_EQ(s.received, 10u);
  EXPECT_EQ(s.lost, 0u);
  EXPECT_EQ(s.bad, 0u) << s.first_bad;
  EXPECT_EQ(s.kind, "arm");
  EXPECT_EQ(s.units, 2);
  EXPECT_DOUBLE_EQ(s.unit[0].p_m[0], 1.25);
  EXPECT_DOUBLE_EQ(s.unit[1].q[0], 0.5);
  EXPECT_EQ(link.counters().sent, 10u);
  // A binary record and a bad datagram.
  std::uint8_t b[app::kNodeRecordBytes];
  r.tick = 12;  // 10 and 11 lost
  app::encode_node_record(r, b);
  live::take_datagram(b, sizeof b, s);
  EXPECT_EQ(s.lost, 2u);
  EXPECT_EQ(s.kind, "binary");
  const std::string junk = "{\"kind\":\"arm\"}";
  live::take_datagram(reinterpret_cast<const std::uint8_t*>(junk.data()), junk.size(), s);
  EXPECT_EQ(s.bad, 1u);
  EXPECT_NE(s.first_bad.find("without \"v\": 1"), std::string::npos) << s.first_bad;
  const std::string huge = "{\"v\":1,\"kind\":\"imu\",\"seq\":1e30,\"q\":[1,0,0,0]}";
  live::take_datagram(reinterpret_cast<const std::uint8_t*>(huge.data()), huge.size(), s);
  EXPECT_EQ(s.bad, 2u);  // a seq no double holds exactly is refused, not cast
}

TEST(LiveUdp, AFullReceiverOrNoneNeverBlocksAndLossesAreCounted) {
  // A receiver that does not read, with a small buffer: the link never blocks, every write is
  // kOk, and what the receiver could not keep shows as lost in its sequence.
  Receiver rx(4096);
  UdpLink link;
  std::string err;
  ASSERT_TRUE(link.open("127.0.0.1", rx.port, err, 4096)) << err;
  app::NodeRecord r;
  r.units = 1;
  const int n = 5000;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < n; ++k) {
    const std::string j = hosted::node_record_json(r, static_cast<std::uint64_t>(k));
    ASSERT_EQ(link.write(reinterpret_cast<const std::uint8_t*>(j.data()), j.size()),
              hal::Status::kOk);
  }
  const double s_elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s_elapsed, 2.0);  // 5000 sends; a blocking send would wait for the reader forever
  const auto& c = link.counters();
  EXPECT_EQ(c.sent + c.dropped + c.refused + c.failed, static_cast<std::uint64_t>(n));
  EXPECT_EQ(c.failed, 0u);
  live::MonitorStats s;
  rx.drain(s);
  EXPECT_GT(s.received, 0u);
  EXPECT_LT(s.received, static_cast<std::uint64_t>(n));  // 4 kB hold a few dozen
  EXPECT_EQ(s.received + s.lost, s.last_seq + 1);
  // Nobody listening: ECONNREFUSED from the ICMP reply, counted, still kOk.
  std::uint16_t closed_port = 0;
  {
    Receiver gone;
    closed_port = gone.port;
  }
  UdpLink to_nobody;
  ASSERT_TRUE(to_nobody.open("127.0.0.1", closed_port, err)) << err;
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(to_nobody.write(reinterpret_cast<const std::uint8_t*>("x"), 1), hal::Status::kOk);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_GT(to_nobody.counters().refused, 0u);
  // A destination that cannot be resolved is an error at open, naming it.
  UdpLink bad;
  EXPECT_FALSE(bad.open("no-such-host.invalid", 9750, err));
  EXPECT_NE(err.find("UDP no-such-host.invalid:9750: cannot resolve the host"), std::string::npos)
      << err;
  std::string h;
  std::uint16_t p = 0;
  EXPECT_TRUE(hosted::parse_host_port("[::1]:9750", h, p));
  EXPECT_EQ(h, "::1");
  EXPECT_EQ(p, 9750);
  for (const char* bad_hp : {"host", ":9750", "host:", "host:0", "host:65536", "host:97x0"}) {
    EXPECT_FALSE(hosted::parse_host_port(bad_hp, h, p)) << bad_hp;
  }
}

struct MonitorThread {
  live::MonitorOptions opt;
  live::MonitorStats stats;
  std::thread t;
  std::atomic<std::uint16_t> port{0};
  std::string err;
  bool ok = false;
  void start() {
    opt.bind = "127.0.0.1";
    opt.port = 0;
    opt.on_ready = [](void* self, const live::MonitorStats& s) {
      static_cast<MonitorThread*>(self)->port = s.bound_port;
    };
    opt.on_ready_arg = this;
    t = std::thread([this] { ok = live::run_monitor(opt, stats, nullptr, err); });
    for (int i = 0; i < 1000 && port == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
};

TEST(LiveUdp, TheImuLoopSendsToAMonitor) {
  // 200 records in one burst (the bench runs the loop as fast as it can): what a default socket
  // buffer holds, so none is lost here; at the node's 100 Hz the receiver keeps up anyway.
  MonitorThread m;
  m.opt.count = 200;
  m.opt.seconds = 10;
  m.start();
  ASSERT_NE(m.port.load(), 0);
  devices::Mpu9250Bench bench;
  devices::ImuSampleSi s;
  s.acc_m_s2 = Eigen::Vector3d(0, 0, 9.81);
  s.mag_uT = Eigen::Vector3d(0, 20, -45);
  s.gyr_rad_s = Eigen::Vector3d(0, 0, 0.3);
  std::vector<devices::ImuSampleSi> feed(200, s);
  for (std::size_t k = 0; k < feed.size(); ++k) {
    feed[k].acc_m_s2.x() = 0.05 * std::sin(0.3 * static_cast<double>(k));  // not stuck data
  }
  bench.set_samples(feed, 100.0);
  drivers::mpu9250::Mpu9250 drv(bench.spi(), 0, bench.clock());
  UdpLink link;
  std::string err;
  ASSERT_TRUE(link.open("127.0.0.1", m.port, err)) << err;
  linux_node::RunOptions opt;
  opt.udp = &link;
  opt.after_init = [&] { bench.start(10000); };
  linux_node::RunSummary sum;
  ASSERT_TRUE(linux_node::run_imu_node(drv, bench.gpio(), bench.clock(), 0, opt, sum, err)) << err;
  m.t.join();
  ASSERT_TRUE(m.ok) << m.err;
  EXPECT_EQ(sum.rows, 200u);
  EXPECT_EQ(link.counters().sent, 200u);
  EXPECT_EQ(m.stats.received, 200u);
  EXPECT_EQ(m.stats.lost, 0u);
  EXPECT_EQ(m.stats.kind, "imu");
  EXPECT_EQ(m.stats.last_seq, 199u);
  const double* q = m.stats.unit[0].q;
  EXPECT_NEAR(std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), 1.0, 1e-6);
  EXPECT_NE(live::describe(m.stats, 100.0).find("200 received, 0 lost (0.00 %)"), std::string::npos)
      << live::describe(m.stats, 100.0);
}

}  // namespace
