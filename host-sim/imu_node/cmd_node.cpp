// host-sim record-broad, replay and eval-replay: the node's IMU loop against the virtual MPU-9250
// and from recorded traces.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bracelet/hosted/calibration_file.hpp"
#include "commands.hpp"
#include "imu_node/node_run.hpp"
#include "io/cli.hpp"
#include "io/dir_list.hpp"
#include "io/imu_recording.hpp"
#include "orient/broad_error.hpp"
#include "orient/run_orientation.hpp"
#include "trace/trace.hpp"

namespace bracelet::hostsim {
namespace {

const char kRecordHelp[] =
    "usage: host-sim record-broad TRIAL --out TRACE [--bus spi|i2c] [--start S] [--seconds S]\n"
    "                             [--calibration CAL.json] [--poll-us N]\n"
    "\n"
    "Brings TRIAL (a BROAD .mat or an IMU CSV) to 100 Hz (host-sim resample: linear "
    "interpolation),\n"
    "feeds it through the virtual MPU-9250 + AK8963 with the node's driver and IMU loop running,\n"
    "and writes every HAL call as a trace (hal/replay/TRACE_FORMAT.md). TRIAL is read as by\n"
    "orient; at 100 Hz it may hold at most 10^7 samples (a gap of 10^9 s is an error, exit 1).\n"
    "  --bus      how the MPU-9250 is wired, default spi\n"
    "  --start    first second of the trial to use, default 0\n"
    "  --seconds  length of the piece to use, default: all\n"
    "  --scalar, --filter  the IMU loop's arithmetic and orientation filter while recording (as\n"
    "             replay's; the trace does not depend on them)\n"
    "  --calibration CAL.json  the driver applies it (firmware/hosted/README.md); the trace\n"
    "             records it in a `calibration mpu9250` header line\n"
    "  --poll-us N  no INT line: data-ready polled from INT_STATUS every N us (as the Linux\n"
    "             program's bus.data_ready = poll); replay polls the same way\n";

const char kReplayHelp[] =
    "usage: host-sim replay TRACE --out OUT.csv [--scalar float|double|fixed] [--filter "
    "madgwick|best]\n"
    "                       [--calibration CAL.json]\n"
    "\n"
    "Replays TRACE through the node's driver and IMU loop and writes t_s,qw,qx,qy,qz per 100 Hz\n"
    "tick (t_s from the first sample). Stops with the trace line and what differed when the\n"
    "firmware does something the trace does not hold; records left over are an error too. A\n"
    "trace whose clock or edge times go back, or whose successful read holds no data, is refused\n"
    "with its line (hal/replay/TRACE_FORMAT.md).\n"
    "  --scalar   arithmetic of the orientation loop, default float (the node's)\n"
    "  --filter   the loop's orientation filter (ImuNode's setting): madgwick (default, RK4) or\n"
    "             best (the project's OrientEskf, as host-sim orient --filter best)\n"
    "  --calibration CAL.json  the driver applies this instead of the trace's `calibration\n"
    "             mpu9250` line (by default the trace's, none: no calibration)\n";

const char kEvalHelp[] =
    "usage: host-sim eval-replay [DIR] [--bus spi|i2c] [--scalar float|double|fixed] [--tol DEG]\n"
    "                            [--filter madgwick|best]\n"
    "\n"
    "For each BROAD trial in DIR (default ../shared/data/broad): resample to 100 Hz, "
    "record-broad,\n"
    "replay (through the trace text), and compare the total RMSE (BROAD measure) with the\n"
    "kernel-level orient (madgwick-rk4, double; with --filter best: best, double) on the same\n"
    "100 Hz data. --filter: the node loop's orientation filter, default madgwick. Fails when a\n"
    "difference\n"
    "exceeds --tol (default 0.5 deg). sat / movf: samples the driver flagged saturated / with a\n"
    "magnetometer overflow.\n";

struct Args {
  std::vector<std::string> pos;
  std::string out, calibration;
  NodeBus bus = NodeBus::kSpi;
  ScalarKind scalar = ScalarKind::kFloat;
  kernels::OrientFilterKind filter = kernels::OrientFilterKind::kMadgwick;
  double start_s = 0.0, seconds = -1.0, tol_deg = 0.5, poll_us = 0.0;
};

// Returns -1 to go on, else the exit code.
int parse_args(const char* cmd, const char* help, int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s: %s needs a value\n", cmd, s.c_str());
        return nullptr;
      }
      return argv[++i];
    };
    auto number = [&](double& dst) {
      const char* v = value();
      if (!v) return false;
      if (!parse_number(v, dst) || !(dst >= 0.0)) {
        std::fprintf(stderr, "%s: %s '%s' is not a non-negative number\n", cmd, s.c_str(), v);
        return false;
      }
      return true;
    };
    if (s == "--help" || s == "-h") {
      std::fputs(help, stdout);
      return 0;
    } else if (s == "--out" || s == "--calibration") {
      const char* v = value();
      if (!v) return 2;
      (s == "--out" ? a.out : a.calibration) = v;
    } else if (s == "--bus") {
      const char* v = value();
      if (!v) return 2;
      if (!std::strcmp(v, "spi"))
        a.bus = NodeBus::kSpi;
      else if (!std::strcmp(v, "i2c"))
        a.bus = NodeBus::kI2c;
      else {
        std::fprintf(stderr, "%s: --bus '%s' (spi or i2c)\n", cmd, v);
        return 2;
      }
    } else if (s == "--scalar") {
      const char* v = value();
      if (!v) return 2;
      if (!parse_scalar(v, a.scalar)) {
        std::fprintf(stderr, "%s: unknown scalar '%s' (double, float, fixed)\n", cmd, v);
        return 2;
      }
    } else if (s == "--filter") {
      const char* v = value();
      if (!v) return 2;
      if (!kernels::parse_orient_filter(v, a.filter)) {
        std::fprintf(stderr, "%s: unknown filter '%s' (madgwick, best)\n", cmd, v);
        return 2;
      }
    } else if (s == "--start") {
      if (!number(a.start_s)) return 2;
    } else if (s == "--seconds") {
      if (!number(a.seconds)) return 2;
    } else if (s == "--tol") {
      if (!number(a.tol_deg)) return 2;
    } else if (s == "--poll-us") {
      if (!number(a.poll_us)) return 2;
      if (a.poll_us < 1 || a.poll_us > 10000 || a.poll_us != std::floor(a.poll_us)) {
        std::fprintf(stderr, "%s: --poll-us takes a whole number of us 1..10000\n", cmd);
        return 2;
      }
    } else if (!s.empty() && s[0] == '-') {
      std::fprintf(stderr, "%s: unknown option '%s'\n%s", cmd, s.c_str(), help);
      return 2;
    } else {
      a.pos.push_back(s);
    }
  }
  return -1;
}

// A piece [start, start + seconds) of a recording (seconds < 0: to the end).
ImuRecording cut(const ImuRecording& in, double start_s, double seconds) {
  ImuRecording out = in;
  const std::size_t n = in.size();
  const std::size_t i0 = std::min(n, static_cast<std::size_t>(std::llround(start_s * in.rate_hz)));
  const std::size_t i1 =
      seconds < 0 ? n
                  : std::min(n, i0 + static_cast<std::size_t>(std::llround(seconds * in.rate_hz)));
  auto sub = [&](auto& v) {
    if (v.size() == n)
      v = std::decay_t<decltype(v)>(v.begin() + static_cast<long>(i0),
                                    v.begin() + static_cast<long>(i1));
  };
  sub(out.t_s);
  sub(out.gyr_rad_s);
  sub(out.acc_m_s2);
  sub(out.mag_uT);
  sub(out.ref_q_nav_body);
  sub(out.movement);
  for (double& t : out.t_s) t -= static_cast<double>(i0) / in.rate_hz;
  return out;
}

bool load_100hz(const std::string& path, ImuRecording& rec, std::string& err) {
  ImuRecording raw;
  if (!load_imu_recording(path, raw, err)) return false;
  if (std::fabs(raw.rate_hz - 100.0) <= 1e-9) {
    rec = std::move(raw);
    return true;
  }
  return resample(raw, 100.0, rec, err);
}

void print_counters(const NodeRunResult& r) {
  const auto& c = r.counters;
  std::printf(
      "ticks %u, samples %u, missed data-ready %u, no new data %u, bus faults %u, stuck %u, "
      "saturated %u, mag overflow %u, clock steps back %u, recoveries %u\n",
      c.ticks, c.samples, c.missed_data_ready, c.no_new_data, c.bus_faults, c.stuck, c.saturated,
      c.mag_overflow, c.clock_backwards, c.recoveries);
}

}  // namespace

int cmd_record_broad(int argc, char** argv) {
  Args a;
  if (const int rc = parse_args("record-broad", kRecordHelp, argc, argv, a); rc >= 0) return rc;
  if (a.pos.size() != 1 || a.out.empty()) {
    std::fputs(kRecordHelp, stderr);
    return 2;
  }
  ImuRecording rec;
  std::string err;
  if (!load_100hz(a.pos[0], rec, err)) {
    std::fprintf(stderr, "record-broad: %s\n", err.c_str());
    return 1;
  }
  rec = cut(rec, a.start_s, a.seconds);
  NodeRecordOptions opt;
  opt.bus = a.bus;
  opt.scalar = a.scalar;
  opt.filter = a.filter;
  opt.producer = "host-sim record-broad " + rec.name + " (100 Hz";
  if (a.start_s > 0 || a.seconds >= 0) {
    char buf[96];
    std::snprintf(buf, sizeof buf, ", from %.2f s, %zu samples", a.start_s, rec.size());
    opt.producer += buf;
  }
  opt.producer += ")";
  if (!a.calibration.empty()) {
    hosted::CalibrationFile cal;
    if (!hosted::load_calibration(a.calibration, cal, err)) {
      std::fprintf(stderr, "record-broad: %s\n", err.c_str());
      return 1;
    }
    opt.calibrated = true;
    opt.calibration = hosted::to_driver(cal);
    opt.calibration_sensor = cal.sensor;
  }
  opt.poll_interval_us = static_cast<std::uint32_t>(a.poll_us);
  trace::Trace t;
  NodeRunResult res;
  if (!record_node(rec, opt, t, res, err) || !trace::save_trace(a.out, t, err)) {
    std::fprintf(stderr, "record-broad: %s\n", err.c_str());
    return 1;
  }
  std::printf("record-broad: %s -> %s: %zu samples at 100 Hz, %zu trace records\n",
              a.pos[0].c_str(), a.out.c_str(), rec.size(), t.records.size());
  print_counters(res);
  return 0;
}

int cmd_replay(int argc, char** argv) {
  Args a;
  if (const int rc = parse_args("replay", kReplayHelp, argc, argv, a); rc >= 0) return rc;
  if (a.pos.size() != 1 || a.out.empty()) {
    std::fputs(kReplayHelp, stderr);
    return 2;
  }
  trace::Trace t;
  std::string err;
  if (!trace::load_trace(a.pos[0], t, err)) {
    std::fprintf(stderr, "replay: %s\n", err.c_str());
    return 1;
  }
  NodeRunResult res;
  drivers::mpu9250::Calibration cal;
  if (!a.calibration.empty()) {
    hosted::CalibrationFile file;
    if (!hosted::load_calibration(a.calibration, file, err)) {
      std::fprintf(stderr, "replay: %s\n", err.c_str());
      return 1;
    }
    cal = hosted::to_driver(file);
  }
  if (!replay_node(t, a.pos[0], a.scalar, res, err, a.filter,
                   a.calibration.empty() ? nullptr : &cal)) {
    std::fprintf(stderr, "replay: %s\n", err.c_str());
    return 1;
  }
  if (!write_quaternion_csv(a.out, res, err)) {
    std::fprintf(stderr, "replay: %s\n", err.c_str());
    return 1;
  }
  std::printf("replay: %s -> %s: %zu records, %zu orientation rows (filter %s)\n", a.pos[0].c_str(),
              a.out.c_str(), t.records.size(), res.t_s.size(), kernels::to_string(a.filter));
  print_counters(res);
  return 0;
}

int cmd_eval_replay(int argc, char** argv) {
  Args a;
  if (const int rc = parse_args("eval-replay", kEvalHelp, argc, argv, a); rc >= 0) return rc;
  if (a.pos.size() > 1 || !a.calibration.empty() || a.poll_us > 0) {
    std::fputs(kEvalHelp, stderr);
    return 2;
  }
  const std::string dir = a.pos.empty() ? "../shared/data/broad" : a.pos[0];
  std::vector<std::string> files;
  std::string list_err;
  if (!list_files(dir, ".mat", files, list_err)) {
    std::fprintf(stderr, "eval-replay: %s\n", list_err.c_str());
    return 1;
  }
  for (std::string& f : files) f = dir + "/" + f;
  if (files.empty()) {
    std::fprintf(stderr, "eval-replay: no .mat files in %s\n", dir.c_str());
    return 1;
  }
  std::printf("eval-replay: %zu trials, bus %s, node scalar %s, filter %s, tolerance %.2f deg\n",
              files.size(), a.bus == NodeBus::kSpi ? "spi" : "i2c", to_string(a.scalar),
              kernels::to_string(a.filter), a.tol_deg);
  std::printf("%-45s %10s %10s %8s %5s %5s  %s\n", "trial", "orient", "replay", "diff", "sat",
              "movf", "");
  int failures = 0;
  double sum_o = 0, sum_r = 0, max_diff = 0;
  for (const std::string& f : files) {
    ImuRecording rec;
    std::string err;
    if (!load_100hz(f, rec, err)) {
      std::printf("%-45s error: %s\n", f.c_str(), err.c_str());
      ++failures;
      continue;
    }
    OrientOptions kopt;
    if (a.filter == kernels::OrientFilterKind::kBest) kopt.filter = FilterKind::kBest;
    const OrientResult ko = run_orientation(rec, kopt);
    const OrientationError eo = broad_rmse(ko.q_nav_body, rec);
    NodeRecordOptions opt;
    opt.bus = a.bus;
    opt.scalar = a.scalar;
    opt.filter = a.filter;
    trace::Trace t, back;
    NodeRunResult recorded, replayed;
    const std::string text_src = rec.name + ".trace";
    if (!record_node(rec, opt, t, recorded, err) ||
        !trace::parse_trace(trace::format_trace(t), text_src, back, err) ||
        !replay_node(back, text_src, a.scalar, replayed, err, a.filter)) {
      std::printf("%-45s error: %s\n", rec.name.c_str(), err.c_str());
      ++failures;
      continue;
    }
    const OrientationError er = broad_rmse(per_sample(replayed, rec.size(), 100.0), rec);
    const double diff = er.total_deg - eo.total_deg;
    const bool ok = std::fabs(diff) <= a.tol_deg && replayed.q_nav_body == recorded.q_nav_body;
    if (!ok) ++failures;
    sum_o += eo.total_deg;
    sum_r += er.total_deg;
    max_diff = std::max(max_diff, std::fabs(diff));
    std::printf("%-45s %10.3f %10.3f %+8.3f %5u %5u  %s%s\n", rec.name.c_str(), eo.total_deg,
                er.total_deg, diff, replayed.counters.saturated, replayed.counters.mag_overflow,
                ok ? "ok" : "FAIL",
                replayed.q_nav_body == recorded.q_nav_body ? "" : " (replay != recording run)");
  }
  const double n = static_cast<double>(files.size());
  std::printf("%-45s %10.3f %10.3f   max |diff| %.3f deg\n", "mean total RMSE [deg]", sum_o / n,
              sum_r / n, max_diff);
  std::printf("eval-replay: %d of %zu trials outside %.2f deg or failed\n", failures, files.size(),
              a.tol_deg);
  return failures ? 1 : 0;
}

}  // namespace bracelet::hostsim
