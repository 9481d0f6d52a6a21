// The host-sim subcommands. Each lives in its own file and is listed once in main.cpp's table.
// A command returns the process exit code: 0 success, 1 runtime failure (bad input data, ...),
// 2 usage error.
#pragma once

namespace bracelet::hostsim {

int cmd_orient(int argc, char** argv);
int cmd_eval_broad(int argc, char** argv);
int cmd_synth_orient(int argc, char** argv);
int cmd_record_broad(int argc, char** argv);
int cmd_replay(int argc, char** argv);
int cmd_eval_replay(int argc, char** argv);
int cmd_uwb_rcv(int argc, char** argv);
int cmd_eval_uwb_rcv(int argc, char** argv);
int cmd_uwb_static(int argc, char** argv);
int cmd_simulate(int argc, char** argv);
int cmd_eval_arm(int argc, char** argv);
int cmd_run_recording(int argc, char** argv);
int cmd_bundle_motions(int argc, char** argv);
int cmd_run_bundle(int argc, char** argv);
int cmd_eval_fusion(int argc, char** argv);
int cmd_uwb_sim(int argc, char** argv);
int cmd_calibrate_mag(int argc, char** argv);
int cmd_calibrate_gyro(int argc, char** argv);
int cmd_calibrate_acc(int argc, char** argv);
int cmd_eval_mag_cal(int argc, char** argv);
int cmd_monitor(int argc, char** argv);
int cmd_view(int argc, char** argv);
int cmd_eval_tag(int argc, char** argv);

}  // namespace bracelet::hostsim
