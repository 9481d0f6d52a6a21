// The `bracelet` program's loops: run_arm_node around firmware/app's ArmNode (node.loop = arm:
// init, tick until the HAL stops or a stop is requested, one record per tick in csv or binary),
// and run_imu_node around firmware/app's ImuNode (the same tick() as every target):
// init, tick until the HAL stops or a stop is requested (SIGINT/SIGTERM set the flag), one output
// record per sample tick: `t_s,qw,qx,qy,qz` (t_s from the first tick, 2 decimals; as host-sim
// replay writes it). Independent of the backends, so tests run it on host-sim's device bench.
#pragma once

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>

#include "bracelet/app/arm_node.hpp"
#include "bracelet/app/imu_node.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/hal/interfaces.hpp"
#include "bracelet/linux/config.hpp"

namespace bracelet::linux_node {

struct RunOptions {
  std::FILE* out = nullptr;                          ///< output records (nullptr: none)
  const volatile std::sig_atomic_t* stop = nullptr;  ///< non-zero: finish the tick and stop
  std::uint64_t max_ticks = 0;                       ///< 0: no limit
  std::function<void()> after_init;                  ///< called once after a successful init
  /// The IMU loop's orientation filter (node.orient_filter).
  kernels::OrientFilterKind orient_filter = kernels::OrientFilterKind::kMadgwick;
  /// Live output (output.udp): every record also goes here, as a JSON line (hosted/record_json.hpp)
  /// or, arm loop only, the binary NodeRecord. nullptr: none. The link must not block.
  hal::Link* udp = nullptr;
  UdpFormat udp_format = UdpFormat::kJson;
};

struct RunSummary {
  drivers::mpu9250::Status init_status = drivers::mpu9250::Status::kNotInitialised;
  app::ImuNodeCounters counters;
  std::uint64_t rows = 0;
  bool stopped_by_request = false;  ///< the stop flag ended the loop
};

/// "MPU-9250 init failed: wrong-chip (WHO_AM_I read 112, bus status ok)": why init() gave `st`.
std::string mpu_init_error(const drivers::mpu9250::Mpu9250& drv, drivers::mpu9250::Status st);

/// False with `error` set when the driver could not init or writing the output failed.
bool run_imu_node(drivers::mpu9250::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock,
                  std::uint32_t int_line, const RunOptions& opt, RunSummary& summary,
                  std::string& error);

/// The arm loop's parameters from a configuration (loop = arm): method, arm model, anchors.
/// False with `error` for a method name parse_config did not check.
bool arm_node_params(const NodeConfig& cfg, app::ArmNodeParams<double>& out, std::string& error);

/// A csv line per record: the header, then `tick,t_us,flags` and per unit (ua, fa)
/// `qw,qx,qy,qz,x_m,y_m,z_m,var_x,var_y,var_z,flags` (the fields of node_record.hpp).
const char* arm_csv_header();
void format_arm_csv(const app::NodeRecord& r, std::string& line);

struct ArmRunSummary {
  bool init_ok = false;
  int failed_unit = -1;
  bool failed_radio = false;
  app::ArmNodeCounters counters;
  std::uint64_t records = 0;
  bool stopped_by_request = false;
};

/// Runs ArmNode<double> on `units` (n_units 1 or 2) until the HAL stops, opt.max_ticks or a stop
/// request; records to opt.out in `format`. False with `error` when init or writing failed.
bool run_arm_node(const app::UnitHardware* units, int n_units, hal::Gpio& gpio, hal::Clock& clock,
                  const app::ArmNodeParams<double>& params, OutputFormat format,
                  const RunOptions& opt, ArmRunSummary& summary, std::string& error);

}  // namespace bracelet::linux_node
