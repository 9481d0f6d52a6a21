// The arm node loop (firmware/app ArmNode) on the PC, on the same drivers as on the bracelet:
//   live    a sensor-level recording fed through the virtual devices (node/arm_bench.hpp: two
//           MPU-9250 models, two DW1000 tags with their simulated anchors), optionally recording
//           every HAL call into a trace;
//   replay  such a trace served back (trace/replay.hpp): no device model, bit-exact.
// The HAL traffic does not depend on the fusion method (the method only changes arithmetic), so one
// trace per motion serves every method. The trace header carries the time mapping
// (`device arm-bench start_us=.. t0_s=..`): the record time t_us maps back to recording time as
// t_s = t0_s + (t_us - start_us) 1e-6.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "bracelet/app/arm_node.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "node/arm_bench.hpp"
#include "sim/eval_arm.hpp"
#include "sim/recording.hpp"
#include "trace/trace.hpp"

namespace bracelet::hostsim::armnode {

struct NodeRunOptions {
  app::ArmMethod method = app::ArmMethod::kImuUwbCorrected;
  /// Initial orientations and positions from the reference's first row (the paper starts from
  /// motion capture); the alignment still estimates the gyro bias.
  bool init_from_reference = false;
  /// The orientation filter of imu_euler and imu_rk4 (ArmNodeParams::orient_filter).
  kernels::OrientFilterKind orient_filter = kernels::OrientFilterKind::kMadgwick;
  /// The `best` filter's parameters (ArmNodeParams::best; --best-set).
  kernels::ArmFusionParams<double> best{};
  /// Each unit's mounting from the calibration pose (ArmNodeParams::mount_calibration); false:
  /// sensor = segment frame (--no-mount-calibration).
  bool mount_calibration = true;
  /// Trace header "producer" text (live runs that record).
  std::string producer = "host-sim";
  node::ArmBenchParams bench{};
  /// Delay from the end of the node's init to the first IMU sample [us].
  std::uint64_t first_sample_delay_us = 10000;
  /// Live runs: called on the bench before the node starts (fault injection in tests: drop_edge,
  /// dead_rounds).
  std::function<void(node::ArmBench&)> configure_bench;
};

struct NodeRunOutput {
  std::vector<app::NodeRecord> records;  ///< one per tick, decoded from the link
  std::vector<double> t_s;               ///< recording time of each record [s]
  app::ArmNodeCounters counters;
  std::size_t link_bytes = 0;
};

/// The two units' drivers and DS-TWR tag roles on one HAL, wired as on the bench
/// (node::ArmBenchWiring): what run_node_live() and run_node_replay() give the node.
struct NodeHardware {
  NodeHardware(hal::Spi& spi, hal::Gpio& gpio, hal::Clock& clock, const node::ArmBenchParams& p);
  NodeHardware(const NodeHardware&) = delete;
  NodeHardware& operator=(const NodeHardware&) = delete;
  drivers::mpu9250::Mpu9250 imu_ua, imu_fa;
  dw1000::Dw1000 dw_ua, dw_fa;
  dw1000::TwrTag tag_ua, tag_fa;
  app::UnitHardware units[2];
};

/// The node's parameters for a recording (arm model, anchors in anchors.csv order, the method and
/// the initial pose). False with `error` when the recording cannot drive the node (not 4 anchors,
/// --init-from-reference without a reference).
bool node_params(const Recording& rec, const NodeRunOptions& opt, app::ArmNodeParams<double>& out,
                 std::string& error);

/// Runs the node live on `rec`; with `trace_out`, records the HAL traffic into it.
bool run_node_live(const Recording& rec, const NodeRunOptions& opt, trace::Trace* trace_out,
                   NodeRunOutput& out, std::string& error);

/// Replays `t` (made by run_node_live) with `meta`'s arm, anchors and reference (for the initial
/// pose). False with `error` naming the trace line where the replay diverged, or records left over.
bool run_node_replay(const trace::Trace& t, const std::string& source, const Recording& meta,
                     const NodeRunOptions& opt, NodeRunOutput& out, std::string& error);

/// The unit positions of the records as an estimate for sim::arm_rmse().
sim::ArmEstimate estimate_of(const NodeRunOutput& out);

/// Writes `t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z` (header line, one row per tick).
bool write_estimate_csv(const std::string& path, const NodeRunOutput& out, std::string& error);

}  // namespace bracelet::hostsim::armnode
