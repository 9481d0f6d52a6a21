#include "live/monitor.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include "bracelet/app/node_record.hpp"
#include "bracelet/hosted/json.hpp"
#include "bracelet/hosted/record_json.hpp"

namespace bracelet::hostsim::live {

namespace {

using hosted::Json;

void bad(MonitorStats& s, const std::string& why) {
  ++s.bad;
  if (s.first_bad.empty()) s.first_bad = why;
}

// Counts seq against the last one: a gap is lost records, an older one out of order.
void sequence(MonitorStats& s, std::uint64_t seq) {
  if (s.any) {
    if (seq <= s.last_seq) {
      ++s.out_of_order;
      return;
    }
    s.lost += seq - s.last_seq - 1;
  }
  s.last_seq = seq;
  s.any = true;
  ++s.received;
}

// A whole number 0..2^53 (what a double holds exactly), else false.
bool whole(const Json* v, std::uint64_t& out) {
  if (!v || !v->is_number()) return false;
  const double d = v->as_number();
  if (!(d >= 0 && d <= 9007199254740992.0) || d != std::floor(d)) return false;
  out = static_cast<std::uint64_t>(d);
  return true;
}

bool numbers(const Json* a, double* out, std::size_t n) {
  if (!a || !a->is_array() || a->items().size() != n) return false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!a->items()[i].is_number()) return false;
    out[i] = a->items()[i].as_number();
  }
  return true;
}

}  // namespace

void take_datagram(const std::uint8_t* data, std::size_t len, MonitorStats& s) {
  if (len >= 2 && data[0] == 0x42 && data[1] == 0x4E) {  // "BN": a NodeRecord
    app::NodeRecord r;
    const app::RecordError e = app::decode_node_record(data, len, r);
    if (e != app::RecordError::kOk)
      return bad(s, std::string("binary record: ") + app::to_string(e));
    const std::uint64_t before = s.received;
    sequence(s, r.tick);
    if (s.received == before) return;
    s.kind = "binary";
    s.last_tick = r.tick;
    s.last_t_us = r.t_us;
    s.units = r.units;
    for (int u = 0; u < 2; ++u) {
      for (int i = 0; i < 4; ++i) s.unit[u].q[i] = r.unit[u].q_nav_body[i];
      for (int i = 0; i < 3; ++i) s.unit[u].p_m[i] = r.unit[u].p_nav_m[i];
    }
    return;
  }
  Json j;
  std::string err;
  if (!Json::parse(std::string(reinterpret_cast<const char*>(data), len), "datagram", j, err)) {
    return bad(s, err);
  }
  const Json* v = j.find("v");
  const Json* kind = j.find("kind");
  const Json* seq = j.find("seq");
  if (!v || !v->is_number() || v->as_number() != hosted::kRecordJsonVersion) {
    return bad(s, "a JSON record without \"v\": " + std::to_string(hosted::kRecordJsonVersion));
  }
  std::uint64_t seq_n = 0;
  if (!kind || !kind->is_string() || !whole(seq, seq_n)) {
    return bad(s, "a JSON record without kind or a whole seq");
  }
  LatestUnit u[2];
  int units = 0;
  if (kind->as_string() == "imu") {
    if (!numbers(j.find("q"), u[0].q, 4)) return bad(s, "an imu record without q");
    units = 1;
  } else if (kind->as_string() == "arm") {
    const char* keys[2] = {"ua", "fa"};
    for (int k = 0; k < 2; ++k) {
      const Json* x = j.find(keys[k]);
      if (!x) continue;
      if (!numbers(x->find("q"), u[k].q, 4) || !numbers(x->find("p_m"), u[k].p_m, 3)) {
        return bad(s, std::string("an arm record with a bad \"") + keys[k] + "\"");
      }
      units = k + 1;
    }
  } else {
    return bad(s, "a JSON record of kind \"" + kind->as_string() + "\"");
  }
  const std::uint64_t before = s.received;
  sequence(s, seq_n);
  if (s.received == before) return;
  s.kind = kind->as_string();
  whole(j.find("tick"), s.last_tick);
  whole(j.find("t_us"), s.last_t_us);
  s.units = units;
  for (int k = 0; k < 2; ++k) s.unit[k] = u[k];
}

std::string describe(const MonitorStats& s, double rate_hz) {
  char b[400];
  const double total = static_cast<double>(s.received + s.lost);
  std::snprintf(
      b, sizeof b, "%.1f rec/s, %llu received, %llu lost (%.2f %%), %llu out of order, %llu bad",
      rate_hz, static_cast<unsigned long long>(s.received), static_cast<unsigned long long>(s.lost),
      total > 0 ? 100.0 * static_cast<double>(s.lost) / total : 0.0,
      static_cast<unsigned long long>(s.out_of_order), static_cast<unsigned long long>(s.bad));
  std::string line = b;
  if (!s.any) return line + "; nothing yet";
  std::snprintf(b, sizeof b, "; latest %s tick %llu t %.2f s", s.kind.c_str(),
                static_cast<unsigned long long>(s.last_tick),
                static_cast<double>(s.last_t_us) * 1e-6);
  line += b;
  for (int u = 0; u < s.units && u < 2; ++u) {
    const double* q = s.unit[u].q;
    // Heading, pitch, roll of the ZYX (yaw-pitch-roll) reading of q_nav_body [deg].
    const double yaw =
        std::atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
    const double pitch = std::asin(std::max(-1.0, std::min(1.0, 2 * (q[0] * q[2] - q[3] * q[1]))));
    const double roll =
        std::atan2(2 * (q[0] * q[1] + q[2] * q[3]), 1 - 2 * (q[1] * q[1] + q[2] * q[2]));
    const double deg = 180.0 / M_PI;
    std::snprintf(b, sizeof b, "; %s q %.3f %.3f %.3f %.3f (yaw %.1f pitch %.1f roll %.1f deg)",
                  s.units == 1 && s.kind == "imu" ? "imu" : (u == 0 ? "ua" : "fa"), q[0], q[1],
                  q[2], q[3], yaw * deg, pitch * deg, roll * deg);
    line += b;
    if (s.kind != "imu") {
      std::snprintf(b, sizeof b, " p %.3f %.3f %.3f m", s.unit[u].p_m[0], s.unit[u].p_m[1],
                    s.unit[u].p_m[2]);
      line += b;
    }
  }
  return line;
}

bool run_monitor(const MonitorOptions& opt, MonitorStats& s, std::FILE* log, std::string& error) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* res = nullptr;
  const std::string where = opt.bind + ":" + std::to_string(opt.port);
  const int rc = getaddrinfo(opt.bind.c_str(), std::to_string(opt.port).c_str(), &hints, &res);
  if (rc != 0) {
    error = "monitor " + where + ": " + gai_strerror(rc);
    return false;
  }
  int fd = ::socket(res->ai_family, res->ai_socktype | SOCK_CLOEXEC, res->ai_protocol);
  if (fd < 0 || ::bind(fd, res->ai_addr, res->ai_addrlen) != 0) {
    error = "monitor " + where + ": cannot bind (" + std::strerror(errno) + ")";
    if (fd >= 0) ::close(fd);
    freeaddrinfo(res);
    return false;
  }
  freeaddrinfo(res);
  sockaddr_storage local{};
  socklen_t local_len = sizeof local;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &local_len) == 0) {
    s.bound_port =
        ntohs(local.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&local)->sin6_port
                                          : reinterpret_cast<sockaddr_in*>(&local)->sin_port);
  }
  if (opt.on_ready) opt.on_ready(opt.on_ready_arg, s);
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto last_report = t0;
  std::uint64_t received_at_report = 0;
  std::uint8_t buf[65536];
  for (;;) {
    if (opt.stop && *opt.stop) break;
    if (opt.count && s.received >= opt.count) break;
    const double elapsed = std::chrono::duration<double>(clock::now() - t0).count();
    if (opt.seconds > 0 && elapsed >= opt.seconds) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) > 0) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n > 0) take_datagram(buf, static_cast<std::size_t>(n), s);
    }
    const double since = std::chrono::duration<double>(clock::now() - last_report).count();
    if (log && since >= opt.report_every_s) {
      const double rate = static_cast<double>(s.received - received_at_report) / since;
      std::fprintf(log, "monitor: %s\n", describe(s, rate).c_str());
      std::fflush(log);
      last_report = clock::now();
      received_at_report = s.received;
    }
  }
  ::close(fd);
  return true;
}

}  // namespace bracelet::hostsim::live
