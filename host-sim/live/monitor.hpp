// The receiving end of the node's live output (`[output] udp`, run-recording --udp): datagrams of
// JSON lines (firmware/hosted record_json.hpp, "v" 1) or binary NodeRecords
// (app/node_record.hpp), told apart by their first bytes. Counts what arrived, what was lost (gaps
// in seq; in tick for binary records, one per tick), what was out of order or unreadable, the
// rate, and keeps the latest pose.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace bracelet::hostsim::live {

struct LatestUnit {
  double q[4] = {1, 0, 0, 0};
  double p_m[3] = {0, 0, 0};
};

struct MonitorStats {
  std::uint64_t received = 0;      ///< records read
  std::uint64_t lost = 0;          ///< records that never came (gaps in the sequence)
  std::uint64_t out_of_order = 0;  ///< records older than one already seen
  std::uint64_t bad = 0;           ///< datagrams that were neither (first_bad says why)
  std::string first_bad;
  std::string kind;  ///< "arm", "imu" or "binary" (the last record's)
  std::uint64_t last_seq = 0;
  std::uint64_t last_tick = 0;
  std::uint64_t last_t_us = 0;
  int units = 0;
  LatestUnit unit[2];
  bool any = false;
  std::uint16_t bound_port = 0;  ///< the port run_monitor() listens on (PORT 0: the kernel's pick)
};

/// Takes one datagram into `s` (a JSON line or a NodeRecord).
void take_datagram(const std::uint8_t* data, std::size_t len, MonitorStats& s);

/// One line: counts, the loss, and the latest pose (quaternion and, for the arm, positions).
std::string describe(const MonitorStats& s, double rate_hz);

struct MonitorOptions {
  std::string bind = "0.0.0.0";
  std::uint16_t port = 0;
  double seconds = 0.0;     ///< stop after this long (0: until a signal)
  std::uint64_t count = 0;  ///< stop after this many records (0: no limit)
  double report_every_s = 1.0;
  /// Called once the socket is bound, with the stats (bound_port set; tests start the sender).
  void (*on_ready)(void*, const MonitorStats&) = nullptr;
  void* on_ready_arg = nullptr;
  const volatile int* stop = nullptr;  ///< non-zero: stop
};

/// Binds a UDP socket on bind:port and takes datagrams until the options say stop, writing a
/// report line every report_every_s to `log` (nullptr: none). False with `error` when the socket
/// cannot be bound.
bool run_monitor(const MonitorOptions& opt, MonitorStats& s, std::FILE* log, std::string& error);

}  // namespace bracelet::hostsim::live
