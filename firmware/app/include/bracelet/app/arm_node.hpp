// The node loop: the one scheduler of the bracelet. One tick per MPU-9250 sample of the
// upper-arm unit (100 Hz, driven by its data-ready interrupt):
//
//   1. each unit: wait for its data-ready edge, read the sample (ImuUnit: faults counted, the
//      driver re-initialised after a run of failures);
//   2. the unit whose slot it is (upper arm at tick % 10 == 0, forearm at tick % 10 == 5): one
//      DS-TWR round with the four anchors, run inside the tick: start_round(), then wait for the
//      DW1000 IRQ (level: an IRQ already pending returns at once) and step the tag until the round
//      ends or its slot budget (8 ms) is spent. A round that is not over by then keeps running: the
//      tag is stepped once per tick until it ends (its late exchanges then fail and are gaps);
//      a round due while the previous one still runs is skipped and counted;
//   3. the fusion method's step with this tick's samples and the round's ranges;
//   4. one output record (node_record.hpp) on the link.
// Nothing blocks longer than a data-ready timeout (15 ms): a missed interrupt, a lost UWB round or
// a link that refuses a record is counted and the loop goes on. After a missed edge the tick polls
// the chip; a sample that was overwritten before it was read (the edge after a missed one comes
// 20 ms after the previous) is counted in samples_lost, the tick number skips it (so the UWB
// schedule stays on time) and the filters step once more with the sample held.
//
// Start: the calibration pose. The node waits until every unit has been at rest for
// `align_ticks` samples (2 s; the arm hanging still, the segment frames then equal to the
// navigation frame; kernels/calibration_pose.hpp detects the rest, and a unit that moves is
// flagged kUnitWaitingStill and restarts its wait). Over that rest the gyro bias (eq. 28's b) is
// the mean gyro, the initial orientation comes from the mean accelerometer and magnetometer (or is
// given, as the paper takes it from motion capture), and so does each unit's mounting q_seg_unit
// (its orientation in the hanging pose; `mount_calibration` false: identity, the paper's sensor =
// segment frame); every method then takes the segments' orientations through the mountings.
// During the alignment the record holds the pose of the running means, flagged kUnitAligning. The
// UWB EKF (for uwb and the imu_uwb methods, which use its fixes) runs from tick 0.
//
// Methods (ArmNodeParams::method; the paper's names):
//   imu_euler, imu_rk4     ArmImuOnly (Madgwick eq. 7/20 or 8/21 per segment, positions through the
//                          arm model; ArmNodeParams::orient_filter puts OrientEskf in Madgwick's
//                          place)
//   uwb                    the paper's UWB EKF (eq. 22-26) per tag, its position held between
//                          rounds, reported as the unit's position
//   imu_uwb                the paper's IMU/UWB KF per segment (eq. 27-37), eq. 29-30 rotating about
//                          the shoulder and the elbow, fed the EKF's tag positions
//   imu_uwb_literal        the same as written (eq. 29 about the anchor-frame origin)
//   imu_uwb_corrected      the same with every fix of imu_uwb.hpp
//   best                   ArmFusion: one tightly coupled filter over the arm, fed the
//                          raw DS-TWR ranges
// The same loop runs on host-sim (ArmBench device models, or a replayed trace), Linux and the MCU:
// only main() and the HAL differ. No heap, no exceptions, no I/O but the HAL.
//
// One unit: a node with only the upper-arm unit runs every method but `best` on that segment; the
// forearm fields of the record are zero. (The kernels step two segments; the node feeds the upper
// arm's sample to both and reports the upper arm only.)
#pragma once

#include <cstddef>
#include <cstdint>

#include "bracelet/app/imu_unit.hpp"
#include "bracelet/app/node_record.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "bracelet/hal/interfaces.hpp"
#include "bracelet/kernels/arm_fusion.hpp"
#include "bracelet/kernels/arm_imu_only.hpp"
#include "bracelet/kernels/arm_model.hpp"
#include "bracelet/kernels/calibration_pose.hpp"
#include "bracelet/kernels/imu_uwb.hpp"
#include "bracelet/kernels/orient_filter.hpp"
#include "bracelet/kernels/uwb_ekf.hpp"

namespace bracelet::app {

enum class ArmMethod : std::uint8_t {
  kImuEuler = 0,
  kImuRk4 = 1,
  kUwb = 2,
  kImuUwb = 3,
  kImuUwbCorrected = 4,
  kBest = 5,
  kImuUwbLiteral = 6,
};
inline constexpr int kArmMethodCount = 7;
/// "imu_euler", "imu_rk4", "uwb", "imu_uwb", "imu_uwb_corrected", "best", "imu_uwb_literal".
const char* to_string(ArmMethod m);
/// False for an unknown name (m untouched).
bool parse_arm_method(const char* name, ArmMethod& m);

/// Anchors the node ranges to (the paper: four, in a cube around the subject).
inline constexpr int kNodeAnchors = 4;

/// The hardware of one sensor unit, owned by main() (drivers constructed on the HAL).
struct UnitHardware {
  drivers::mpu9250::Mpu9250* imu = nullptr;
  std::uint32_t imu_int_line = 0;  ///< GPIO line of the MPU-9250 INT pin
  dw1000::Dw1000* radio = nullptr;
  dw1000::TwrTag* tag = nullptr;     ///< its DS-TWR initiator role (anchors in TagParams order)
  std::uint32_t radio_irq_line = 0;  ///< GPIO line of the DW1000 IRQ pin (active high, level)
};

template <typename T>
struct ArmNodeParams {
  ArmMethod method = ArmMethod::kImuUwbCorrected;
  /// Arm model: shoulder, segment lengths, unit and tag lever arms (arm.json).
  kernels::ArmParams<T> arm{};
  /// Anchor positions, navigation frame [m], in the order of the tags' TagParams::anchors.
  kernels::Vec3<T> anchors_nav_m[kNodeAnchors] = {
      kernels::Vec3<T>::Zero(), kernels::Vec3<T>::Zero(), kernels::Vec3<T>::Zero(),
      kernels::Vec3<T>::Zero()};
  /// Sample period of the IMUs [s] (100 Hz).
  T sample_period_s = T(0.01);
  /// The calibration pose's length [samples of rest of every unit]. 200 = 2 s (at least one rest
  /// block, RestParams::block_samples).
  std::uint16_t align_ticks = 200;
  /// Rest detection of the calibration pose (kernels/calibration_pose.hpp).
  kernels::RestParams<T> rest{};
  /// Each unit's mounting from the calibration pose (true) or identity, the paper's sensor =
  /// segment frame (false).
  bool mount_calibration = true;
  /// The elbow's axes as a prior for best (unit frames; arm.json elbow_axis_ua /
  /// pronation_axis_fa), when elbow_axes_given.
  bool elbow_axes_given = false;
  kernels::Vec3<T> elbow_axis_ua = kernels::Vec3<T>(T(1), T(0), T(0));
  kernels::Vec3<T> pronation_axis_fa = kernels::Vec3<T>(T(0), T(0), T(1));
  /// Initial orientations given (e.g. from motion capture) instead of the alignment's; the
  /// alignment still estimates the gyro bias.
  bool initial_pose_given = false;
  kernels::Quat<T> q0_nav_ua = kernels::quat_identity<T>();
  kernels::Quat<T> q0_nav_fa = kernels::quat_identity<T>();
  /// Initial unit positions with initial_pose_given (imu_uwb*: the paper's start); otherwise, and
  /// when not finite, from the arm model.
  kernels::Vec3<T> p0_ua_nav_m = kernels::Vec3<T>::Zero();
  kernels::Vec3<T> p0_fa_nav_m = kernels::Vec3<T>::Zero();
  bool initial_position_given = false;
  /// A DS-TWR round per unit every uwb_period_ticks, unit u in the tick with
  /// tick % period == uwb_phase_ticks[u].
  std::uint16_t uwb_period_ticks = 10;
  std::uint16_t uwb_phase_ticks[2] = {0, 5};
  /// A round's slot in its tick [us after the data-ready edge]; the next edge comes at 10 ms.
  std::uint32_t round_budget_us = 8000;
  /// Longest single wait for the DW1000 IRQ inside a round [us] (the tag's watchdog runs between).
  std::uint32_t radio_wait_us = 1000;
  ImuUnitParams imu{};  ///< int_line is taken from UnitHardware
  /// Wait for the second unit's data-ready edge after the first unit's [us]. The two MPU-9250s
  /// sample together on the bench (and on a bracelet whose IMUs share a sample clock); a short
  /// window keeps a lost edge of the second unit from being answered by its next one, a period
  /// later, which would leave it a tick ahead. Without an edge the tick polls the chip: a fresh
  /// sample is used, none holds the previous one (counted). Free-running IMUs: the newest sample is
  /// then up to one period old.
  std::uint32_t unit_sync_window_us = 2000;
  /// Most lost samples (gap between data-ready edges / period - 1) made up by held-sample filter
  /// steps in one tick; a longer gap is counted in full but stepped over only this far.
  std::uint32_t max_lost_samples = 10;
  kernels::MadgwickParams<T> madgwick{};  ///< beta; integration is the method's
  /// The segment orientation filter of imu_euler and imu_rk4: Madgwick (the paper's, default) or
  /// kBest, the project's OrientEskf in its place per unit (`orient_best`; sample period and
  /// magnetometer use from here and `madgwick`). imu_euler and imu_rk4 are then the same.
  /// imu_uwb* keep Madgwick (eq. 27's transition is Madgwick's integration); best has its own.
  kernels::OrientFilterKind orient_filter = kernels::OrientFilterKind::kMadgwick;
  kernels::OrientEskfParams<T> orient_best{};
  kernels::ImuUwbParams<T> imu_uwb{};  ///< fixes are the method's
  kernels::UwbPaperParams<T> uwb{};
  kernels::ArmFusionParams<T> best{};
};

/// What the loop counted since init (monotonic).
struct ArmNodeCounters {
  std::uint32_t ticks = 0;
  std::uint32_t ticks_without_sample = 0;  ///< ticks where some unit had no usable sample
  ImuNodeCounters imu[2];
  std::uint32_t rounds_started[2] = {0, 0};
  std::uint32_t rounds_done[2] = {0, 0};
  std::uint32_t rounds_over_budget[2] = {0, 0};  ///< rounds still running at the end of their slot
  std::uint32_t rounds_skipped[2] = {0, 0};      ///< due while the previous one still ran
  std::uint32_t ranges_ok[2] = {0, 0};
  std::uint32_t range_gaps[2] = {0, 0};  ///< anchors without a range in a finished round
  /// Rounds that gave a UWB measurement: an EKF fix (uwb, imu_uwb*), at least one range fused
  /// (best); imu_euler / imu_rk4 use none (0).
  std::uint32_t uwb_fixes[2] = {0, 0};
  std::uint32_t radio_faults[2] = {0, 0};  ///< GPIO faults while waiting for the DW1000
  std::uint32_t samples_lost = 0;   ///< samples overwritten before they were read (ticks skip them)
  std::uint32_t link_faults = 0;    ///< records the link refused
  std::uint32_t filter_faults = 0;  ///< filter steps that were skipped or kept their state
  /// Ticks before the start in which some unit was not at rest (the wait for the calibration pose).
  std::uint32_t ticks_waiting_still = 0;
};

enum class ArmTick : std::uint8_t {
  kRecord,   ///< a tick ran and a record was produced (record())
  kStopped,  ///< the HAL has nothing more: the loop ends
};

template <typename T>
class ArmNode {
 public:
  using V3 = kernels::Vec3<T>;
  using Quat = kernels::Quat<T>;

  /// units: 1 (upper arm) or 2 (upper arm, forearm). `link` may be null (no output).
  ArmNode(const UnitHardware* units, int n_units, hal::Gpio& gpio, hal::Clock& clock,
          hal::Link* link, const ArmNodeParams<T>& params);

  /// Initialises every driver (IMUs, radios). False on the first failure; `failed_unit` and
  /// `failed_radio` (true: the DW1000) say which.
  bool init(int& failed_unit, bool& failed_radio);
  /// One tick (see the file comment).
  ArmTick tick();

  const NodeRecord& record() const { return record_; }
  const ArmNodeCounters& counters() const { return counters_; }
  const ArmNodeParams<T>& params() const { return params_; }
  int units() const { return n_units_; }
  bool aligned() const { return aligned_; }
  /// The mountings in use (q_seg_unit of upper arm and forearm; identity before the start).
  const Quat& mount(int u) const { return mount_[u]; }
  /// The last finished round of unit u (valid after its kUnitUwbRound flag).
  const dw1000::RangingRound& last_round(int u) const { return round_[u]; }

 private:
  void service_radio(int u, std::uint32_t tick_in_period, std::uint64_t t_tick_us,
                     std::uint16_t& unit_flags);
  void finish_round(int u, std::uint16_t& unit_flags);
  void align_step();
  void start_filters();
  void filter_step(const bool fresh_fix[2], std::uint16_t unit_flags[2]);
  void fill_record(std::uint64_t t_us, const std::uint16_t unit_flags[2]);
  V3 tag_from_orientation(int u, const Quat& q) const;
  /// The arm model with the mountings the node holds (q_align_ while aligning, if calibrating).
  kernels::ArmParams<T> arm_mounted() const;

  UnitHardware hw_[2];
  int n_units_;
  hal::Gpio& gpio_;
  hal::Clock& clock_;
  hal::Link* link_;
  ArmNodeParams<T> params_;
  ImuUnit imu0_, imu1_;
  ImuUnit* imu_[2];
  kernels::ImuSample<T> sample_[2];
  bool mag_valid_[2] = {false, false};
  kernels::RestDetector<T> rest_[2];
  bool aligned_ = false;
  Quat q_align_[2];
  Quat mount_[2];
  V3 bias_[2] = {V3::Zero(), V3::Zero()};

  kernels::UwbPaperEkf<T> ekf_[2];
  bool ekf_started_ = false;
  bool ekf_has_fix_[2] = {false, false};
  dw1000::RangingRound round_[2];
  bool round_running_[2] = {false, false};
  V3 fix_[2] = {V3::Zero(), V3::Zero()};

  kernels::ArmImuOnly<T> imu_only_;
  kernels::ImuUwbArm<T> imu_uwb_;
  kernels::ArmFusion<T> best_;

  ArmNodeCounters counters_;
  NodeRecord record_;
  std::uint32_t tick_ = 0;
  std::uint64_t t_prev_tick_ = 0;
  std::uint64_t t_tick_us_ = 0;  ///< this tick's time (edge, or expected time after a missed one)
  std::uint64_t period_us_ = 10000;
  bool have_prev_tick_ = false;
};

// Definitions: arm_node_impl.hpp (include it to instantiate another scalar).
extern template class ArmNode<double>;
extern template class ArmNode<float>;

}  // namespace bracelet::app
