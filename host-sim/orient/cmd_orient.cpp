// host-sim orient: one orientation filter over one recording, written as t_s,qw,qx,qy,qz.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "calibration/calibrate.hpp"
#include "commands.hpp"
#include "io/cli.hpp"
#include "io/imu_recording.hpp"
#include "orient/run_orientation.hpp"

namespace bracelet::hostsim {
namespace {

const char kOrientHelp[] =
    "usage: host-sim orient [--filter madgwick-euler|madgwick-rk4|best] [--beta B] [--scalar "
    "double|float|fixed] [--6d] [--best-params P] [--calibration CAL.json] IN --out OUT.csv\n"
    "\n"
    "Runs the orientation filter over IN at IN's own rate and writes OUT.csv with a header and one "
    "row\n"
    "per input sample: t_s,qw,qx,qy,qz (sensor to navigation frame ENU, scalar first).\n"
    "IN: a BROAD trial (.mat) or a CSV with columns t_s,gx,gy,gz,ax,ay,az,mx,my,mz (rad/s, m/s^2, "
    "uT).\n"
    "The filter starts from the orientation of the first accelerometer+magnetometer sample.\n"
    "IN is checked (README.md): .mat fields real numeric matrices of the right shape, numbers\n"
    "strict decimal, times increasing, at most 10^7 samples; an error names the file and field.\n"
    "  --filter   default madgwick-rk4 (the node's default filter)\n"
    "  --beta     gradient gain [rad/s], default 0.08\n"
    "  --scalar   arithmetic of the kernel, default double\n"
    "  --6d       ignore the magnetometer\n"
    "  --best-params name=value,...  overrides of the best filter's parameters "
    "(OrientEskfParams)\n"
    "  --calibration  apply CAL.json (firmware/hosted/README.md) to IN first, as the driver "
    "does\n";

}  // namespace

int cmd_orient(int argc, char** argv) {
  OrientOptions opt;
  std::string in, out, cal_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "orient: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kOrientHelp, stdout);
      return 0;
    } else if (a == "--filter") {
      const char* v = value("--filter");
      if (!parse_filter(v, opt.filter)) {
        std::fprintf(stderr, "orient: unknown filter '%s' (madgwick-euler, madgwick-rk4, best)\n",
                     v);
        return 2;
      }
    } else if (a == "--scalar") {
      const char* v = value("--scalar");
      if (!parse_scalar(v, opt.scalar)) {
        std::fprintf(stderr, "orient: unknown scalar '%s' (double, float, fixed)\n", v);
        return 2;
      }
    } else if (a == "--beta") {
      const char* v = value("--beta");
      if (!parse_number(v, opt.beta_rad_s) || !(opt.beta_rad_s >= 0.0)) {
        std::fprintf(stderr, "orient: --beta '%s' is not a non-negative number\n", v);
        return 2;
      }
    } else if (a == "--6d") {
      opt.use_magnetometer = false;
    } else if (a == "--best-params") {
      opt.best_params = value("--best-params");
      std::string err;
      if (!check_best_params(opt.best_params, err)) {
        std::fprintf(stderr, "orient: %s\n", err.c_str());
        return 2;
      }
    } else if (a == "--out") {
      out = value("--out");
    } else if (a == "--calibration") {
      cal_path = value("--calibration");
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "orient: unknown option '%s'\n%s", a.c_str(), kOrientHelp);
      return 2;
    } else if (in.empty()) {
      in = a;
    } else {
      std::fprintf(stderr, "orient: more than one input ('%s', '%s')\n", in.c_str(), a.c_str());
      return 2;
    }
  }
  if (in.empty() || out.empty()) {
    std::fprintf(stderr, "orient: IN and --out are required\n%s", kOrientHelp);
    return 2;
  }

  ImuRecording rec;
  std::string err;
  if (!load_imu_recording(in, rec, err) ||
      (!cal_path.empty() && !apply_calibration_file(rec, cal_path, err))) {
    std::fprintf(stderr, "orient: %s\n", err.c_str());
    return 1;
  }
  const OrientResult res = run_orientation(rec, opt);
  if (!res.initialised) {
    std::fprintf(stderr, "orient: %s: no sample with a usable accelerometer%s\n", in.c_str(),
                 opt.use_magnetometer ? " and magnetometer" : "");
    return 1;
  }
  std::FILE* f = std::fopen(out.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "orient: cannot write %s\n", out.c_str());
    return 1;
  }
  std::fprintf(f, "t_s,qw,qx,qy,qz\n");
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const Eigen::Vector4d& q = res.q_nav_body[i];
    std::fprintf(f, "%.6f,%.9f,%.9f,%.9f,%.9f\n", rec.t_s[i], q(0), q(1), q(2), q(3));
  }
  if (std::fclose(f) != 0) {
    std::fprintf(stderr, "orient: write error on %s\n", out.c_str());
    return 1;
  }
  std::fprintf(stderr, "orient: %s: %zu samples at %.3f Hz, %s %s beta %s -> %s\n", in.c_str(),
               rec.size(), rec.rate_hz, to_string(opt.filter), to_string(opt.scalar),
               opt.beta_rad_s >= 0 ? std::to_string(opt.beta_rad_s).c_str() : "default",
               out.c_str());
  if (rec.nonfinite_gyr || rec.nonfinite_acc || rec.nonfinite_mag) {
    std::fprintf(stderr,
                 "orient: %s: non-finite samples skipped: gyro %zu, accelerometer %zu, "
                 "magnetometer %zu\n",
                 in.c_str(), rec.nonfinite_gyr, rec.nonfinite_acc, rec.nonfinite_mag);
  }
  return 0;
}

}  // namespace bracelet::hostsim
