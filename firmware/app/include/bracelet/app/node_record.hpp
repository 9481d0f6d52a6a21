// The node's output record: one per 100 Hz tick on the hal::Link (UART, socket, file,
// semihosting). Little-endian, fixed layout, framed and checked so that a reader can resynchronise
// on a byte stream:
//
//   offset size  field
//   0      2     magic 0x42 0x4e ("BN")
//   2      1     version (kNodeRecordVersion)
//   3      1     payload length N (kNodeRecordPayload)
//   4      N     payload:
//                  u32 tick, u64 t_us (HAL clock, the tick's data-ready edge), u8 method
//                  (ArmMethod), u8 units (1 or 2), u16 node flags (NodeFlag),
//                  then per unit (upper arm, forearm; a node with one unit fills the forearm with
//                  zeros): f32 q_nav_body[4] (w x y z), f32 p_nav_m[3], f32 p_var_m2[3] (covariance
//                  diagonal of the position; 0 when the method has none), u16 unit flags (UnitFlag)
//   4+N    2     CRC-16/CCITT-FALSE over bytes 0 .. 3+N
//
// decode_node_record() treats its input as untrusted: wrong magic, version, length or CRC are
// rejected with a reason; it never reads past `len`.
#pragma once

#include <cstddef>
#include <cstdint>

namespace bracelet::app {

inline constexpr std::uint8_t kNodeRecordVersion = 1;
inline constexpr std::size_t kUnitRecordBytes = 4 * 4 + 3 * 4 + 3 * 4 + 2;                   // 42
inline constexpr std::size_t kNodeRecordPayload = 4 + 8 + 1 + 1 + 2 + 2 * kUnitRecordBytes;  // 100
inline constexpr std::size_t kNodeRecordBytes = 4 + kNodeRecordPayload + 2;                  // 106

/// Per-unit status bits.
enum UnitFlag : std::uint16_t {
  kUnitImuSample = 1u << 0,     ///< a new IMU sample was used this tick
  kUnitImuMissed = 1u << 1,     ///< no usable IMU sample this tick (see the counters)
  kUnitUwbRound = 1u << 2,      ///< a DS-TWR round of this unit ended this tick
  kUnitUwbGap = 1u << 3,        ///< ... with at least one anchor missing
  kUnitUwbFix = 1u << 4,        ///< a UWB measurement was fused this tick (EKF fix; best: ranges)
  kUnitUwbRejected = 1u << 5,   ///< a round gave no usable measurement (not for imu_euler/rk4)
  kUnitAligning = 1u << 6,      ///< still in the initial alignment (pose from the running mean)
  kUnitFilterFault = 1u << 7,   ///< the filter skipped an update or kept its state (non-finite)
  kUnitNoCovariance = 1u << 8,  ///< the method has no position covariance: p_var_m2 is 0
  kUnitMagInvalid = 1u << 9,    ///< magnetometer sample invalid (overflow, missing)
  /// Before the start: the unit is not at rest; the node waits for the calibration pose (the arm
  /// hanging still) before it starts the filters.
  kUnitWaitingStill = 1u << 10,
  kUnitElbowActive = 1u << 11,  ///< best: the elbow constraint was applied (its latest window)
};

/// Node status bits.
enum NodeFlag : std::uint16_t {
  kNodeRoundOverBudget = 1u << 0,  ///< a DS-TWR round did not end within its slot (continues)
  kNodeRoundSkipped = 1u << 1,     ///< a round was due while the previous one still ran
  kNodeOrientBest = 1u << 2,  ///< imu_euler/imu_rk4 ran OrientEskf in Madgwick's place (setting)
};

struct UnitRecord {
  float q_nav_body[4] = {1.0f, 0.0f, 0.0f, 0.0f};
  float p_nav_m[3] = {0.0f, 0.0f, 0.0f};
  float p_var_m2[3] = {0.0f, 0.0f, 0.0f};
  std::uint16_t flags = 0;
};

struct NodeRecord {
  std::uint32_t tick = 0;
  std::uint64_t t_us = 0;
  std::uint8_t method = 0;
  std::uint8_t units = 0;
  std::uint16_t flags = 0;
  UnitRecord unit[2];
};

enum class RecordError : std::uint8_t { kOk, kShort, kMagic, kVersion, kLength, kCrc };
const char* to_string(RecordError e);

/// CRC-16/CCITT-FALSE (poly 0x1021, init 0xffff, no reflection, no final xor).
std::uint16_t crc16_ccitt(const std::uint8_t* data, std::size_t len);

/// Writes exactly kNodeRecordBytes into `out`.
void encode_node_record(const NodeRecord& r, std::uint8_t (&out)[kNodeRecordBytes]);
/// Reads one record from the start of `data`.
RecordError decode_node_record(const std::uint8_t* data, std::size_t len, NodeRecord& r);

}  // namespace bracelet::app
