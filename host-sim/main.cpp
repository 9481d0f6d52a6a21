// host-sim: the PC side of the bracelet node. `host-sim help` lists the commands.
#include <cstdio>
#include <cstring>

#include "commands.hpp"

namespace {

struct Command {
  const char* name;
  int (*run)(int argc, char** argv);
  const char* usage;
};

using namespace bracelet::hostsim;

const Command kCommands[] = {
    {"orient", cmd_orient,
     "orient [--filter madgwick-euler|madgwick-rk4|best] [--beta B] "
     "[--scalar double|float|fixed] [--6d] IN --out OUT.csv"},
    {"eval-broad", cmd_eval_broad,
     "eval-broad [DIR] [--json OUT.json] [--beta-grid B1,B2,...] [--scalars double,float,fixed]"},
    {"synth-orient", cmd_synth_orient,
     "synth-orient --out DIR [--seconds S] [--rate HZ] [--seed N]"},
    {"record-broad", cmd_record_broad,
     "record-broad TRIAL --out TRACE [--bus spi|i2c] [--start S] [--seconds S]"},
    {"replay", cmd_replay, "replay TRACE --out OUT.csv [--scalar float|double|fixed]"},
    {"eval-replay", cmd_eval_replay, "eval-replay [DIR] [--bus spi|i2c] [--scalar S] [--tol DEG]"},
    {"uwb-rcv", cmd_uwb_rcv,
     "uwb-rcv SEQDIR --out OUT.csv [--filter robust|paper] [--source direct|ds-twr] "
     "[--bias calib|none|M] [--motion cv|rw] [--diag DIAG.csv]"},
    {"eval-uwb-rcv", cmd_eval_uwb_rcv, "eval-uwb-rcv [DATADIR] [--source direct|ds-twr]"},
    {"uwb-static", cmd_uwb_static,
     "uwb-static [--sigma M] [--trials N] [--seconds S] [--cube M] [--seed N] [--source ...]"},
    {"simulate", cmd_simulate,
     "simulate --motion 1|2|3 --profile paper|paper-real|worn|worn-real|ideal [--seed N] "
     "--out DIR"},
    {"eval-arm", cmd_eval_arm,
     "eval-arm DIR --method imu_euler|imu_rk4|imu_uwb|imu_uwb_literal|imu_uwb_corrected|uwb "
     "[--init-from-reference] [--no-mount-calibration | --mount-truth]"},
    {"eval-fusion", cmd_eval_fusion,
     "eval-fusion [DIR ...] [--simulate] [--seeds N,..] [--nlos P] [--mag-disturbance UT] "
     "[--smooth]"},
    {"run-recording", cmd_run_recording,
     "run-recording DIR --method M --out OUTDIR [--init-from-reference] [--trace-out FILE]"},
    {"bundle-motions", cmd_bundle_motions,
     "bundle-motions --out DIR [--profile paper] [--seed N] [--motions 1,2,3]"},
    {"run-bundle", cmd_run_bundle,
     "run-bundle DIR --out OUTDIR [--methods a,b,..] [--init-from-reference] [--no-plots]"},
    {"uwb-sim", cmd_uwb_sim,
     "uwb-sim [--rounds N] [--seed S] [--distance M] [--tag-ppm P] [--anchor-ppm P] [--noise M] "
     "[--loss P] [--nlos P] [--trace OUT.trace]"},
    {"calibrate-mag", cmd_calibrate_mag,
     "calibrate-mag RECORDING --out CAL.json [--sensor ID] [--coverage F] [--trim K] [--passes N]"},
    {"calibrate-gyro", cmd_calibrate_gyro, "calibrate-gyro RECORDING --out CAL.json [--sensor ID]"},
    {"calibrate-acc", cmd_calibrate_acc, "calibrate-acc RECORDING --out CAL.json [--sensor ID]"},
    {"eval-mag-cal", cmd_eval_mag_cal, "eval-mag-cal [DIR] [--json OUT.json]"},
    {"monitor", cmd_monitor, "monitor PORT [--bind ADDR] [--seconds S] [--count N]"},
    {"view", cmd_view,
     "view OUTDIR --out VIEW.html [--recording DIR] [--method M | --estimate F] [--rate HZ]"},
    {"eval-tag", cmd_eval_tag,
     "eval-tag DIR [--method uwb|uwb_robust|best|all] [--out OUTDIR] [--oracle-bias] [--set "
     "NAME=VALUE]"},
};

void print_usage(std::FILE* f) {
  std::fprintf(f, "usage: host-sim COMMAND [ARGS]\n\ncommands:\n");
  for (const Command& c : kCommands) std::fprintf(f, "  host-sim %s\n", c.usage);
  std::fprintf(f, "\n`host-sim COMMAND --help` describes one command. See README.md.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "help") || !std::strcmp(argv[1], "--help") ||
      !std::strcmp(argv[1], "-h")) {
    print_usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  for (const Command& c : kCommands) {
    if (!std::strcmp(argv[1], c.name)) return c.run(argc - 1, argv + 1);
  }
  std::fprintf(stderr, "host-sim: unknown command '%s'\n\n", argv[1]);
  print_usage(stderr);
  return 2;
}
