// host-sim monitor PORT: prints the rate, the losses and the latest pose of the node's live
// output (host-sim/live/README.md).
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>

#include "commands.hpp"
#include "io/cli.hpp"
#include "live/monitor.hpp"

namespace bracelet::hostsim {

namespace {

volatile int g_monitor_stop = 0;
extern "C" void monitor_on_signal(int) {
  g_monitor_stop = 1;
}

const char kHelp[] =
    "usage: host-sim monitor PORT [--bind ADDR] [--seconds S] [--count N]\n"
    "\n"
    "Listens for the node's live output (the Linux program's [output] udp = HOST:PORT, or\n"
    "host-sim run-recording --udp HOST:PORT) on UDP port PORT and prints once a second the rate\n"
    "[records/s], what arrived, what was lost (gaps in the records' sequence), what came out of\n"
    "order or could not be read, and the latest pose (quaternion, yaw/pitch/roll and, for the arm\n"
    "loop, the unit positions). JSON lines (\"v\": 1) and binary NodeRecords are told apart by\n"
    "their first bytes. Ends on SIGINT/SIGTERM, after --seconds, or after --count records.\n"
    "  --bind     the local address to listen on, default 0.0.0.0\n";

}  // namespace

int cmd_monitor(int argc, char** argv) {
  live::MonitorOptions opt;
  bool have_port = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--help" || a == "-h") {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (a == "--bind" && has) {
      opt.bind = argv[++i];
    } else if (a == "--seconds" && has) {
      if (!parse_number(argv[++i], opt.seconds) || !(opt.seconds > 0)) {
        std::fprintf(stderr, "monitor: --seconds '%s' is not a positive number\n", argv[i]);
        return 2;
      }
    } else if (a == "--count" && has) {
      if (!parse_u64(argv[++i], opt.count) || opt.count == 0) {
        std::fprintf(stderr, "monitor: --count '%s' is not a count 1..2^64-1\n", argv[i]);
        return 2;
      }
    } else if (!a.empty() && a[0] != '-' && !have_port) {
      std::uint64_t p = 0;
      if (!parse_u64(a.c_str(), p) || p == 0 || p > 65535) {
        std::fprintf(stderr, "monitor: PORT '%s' is not a port 1..65535\n", a.c_str());
        return 2;
      }
      opt.port = static_cast<std::uint16_t>(p);
      have_port = true;
    } else {
      std::fprintf(stderr, "monitor: unknown or incomplete argument '%s'\n%s", a.c_str(), kHelp);
      return 2;
    }
  }
  if (!have_port) {
    std::fputs(kHelp, stderr);
    return 2;
  }
  std::signal(SIGINT, monitor_on_signal);
  std::signal(SIGTERM, monitor_on_signal);
  opt.stop = &g_monitor_stop;
  live::MonitorStats s;
  std::string err;
  std::fprintf(stdout, "monitor: listening on %s:%u\n", opt.bind.c_str(),
               static_cast<unsigned>(opt.port));
  std::fflush(stdout);
  if (!live::run_monitor(opt, s, stdout, err)) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  std::printf("monitor: end: %s\n", live::describe(s, 0.0).c_str());
  if (!s.first_bad.empty()) std::printf("monitor: first bad datagram: %s\n", s.first_bad.c_str());
  return 0;
}

}  // namespace bracelet::hostsim
