// The node's IMU loop (firmware/app ImuNode) on the PC: recorded against the virtual MPU-9250 fed
// with a recording, or replayed from a trace. Used by `host-sim record-broad`, `host-sim replay`
// and `host-sim eval-replay`, and by the replay tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bracelet/app/imu_node.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/kernels/orient_filter.hpp"
#include "io/imu_recording.hpp"
#include "orient/run_orientation.hpp"
#include "trace/trace.hpp"

namespace bracelet::hostsim {

enum class NodeBus : std::uint8_t { kSpi, kI2c };

struct NodeRecordOptions {
  NodeBus bus = NodeBus::kSpi;
  /// Scalar of the orientation loop while recording (the trace does not depend on it).
  ScalarKind scalar = ScalarKind::kFloat;
  /// Orientation filter of the loop while recording (the trace does not depend on it either).
  kernels::OrientFilterKind filter = kernels::OrientFilterKind::kMadgwick;
  std::string producer;  ///< header "producer" text
  /// The driver's calibration while recording (the identity by default); a `calibration mpu9250`
  /// header line records it when `calibrated`.
  bool calibrated = false;
  drivers::mpu9250::Calibration calibration{};
  std::string calibration_sensor;  ///< the calibration file's sensor id, for the header line
  /// > 0: no INT line; data-ready polled from INT_STATUS every this many us
  /// (app/polled_data_ready.hpp; the driver latches INT, Config::latch_int), recorded as
  /// `data_ready=poll poll_interval_us=N` in the device line.
  std::uint32_t poll_interval_us = 0;
};

struct NodeRunResult {
  std::vector<double> t_s;                  ///< sample time from the first tick [s]
  std::vector<Eigen::Vector4d> q_nav_body;  ///< orientation after each sample tick
  app::ImuNodeCounters counters;
  std::size_t ticks_without_sample = 0;
};

/// Feeds `rec` (already at 100 Hz) through the virtual MPU-9250 with the driver and the node loop
/// running, recording every HAL call. The trace header names the producer, the device model and
/// its settings, and the feed. False with `error` set on failure (the driver could not init, the
/// model threw, the recording's rate is not 100 Hz).
bool record_node(const ImuRecording& rec, const NodeRecordOptions& opt, trace::Trace& out,
                 NodeRunResult& result, std::string& error);

/// Replays a trace through the same driver and loop. The bus and wiring (spi cs / i2c address, INT
/// line, and `data_ready=poll poll_interval_us=N` for a polled loop) come from the trace's
/// `device mpu9250` header line, the driver's calibration from its
/// `calibration mpu9250` line (none: the identity) unless `calibration` overrides it. False with
/// `error` set when the replay diverged, ran past the end, or left records over (the message
/// names the trace line), or the calibration line is malformed.
/// `filter`: the loop's orientation filter (ImuNode's setting), Madgwick by default.
bool replay_node(const trace::Trace& t, const std::string& source, ScalarKind scalar,
                 NodeRunResult& result, std::string& error,
                 kernels::OrientFilterKind filter = kernels::OrientFilterKind::kMadgwick,
                 const drivers::mpu9250::Calibration* calibration = nullptr);

/// One orientation per sample of a 100 Hz recording of `n` samples from a run's (t_s, q): sample k
/// takes the output at t_s = k / 100; samples before the first output take the first one, gaps take
/// the previous one.
std::vector<Eigen::Vector4d> per_sample(const NodeRunResult& r, std::size_t n, double rate_hz);

/// Writes `t_s,qw,qx,qy,qz` (header line, one row per sample tick).
bool write_quaternion_csv(const std::string& path, const NodeRunResult& r, std::string& error);

}  // namespace bracelet::hostsim
