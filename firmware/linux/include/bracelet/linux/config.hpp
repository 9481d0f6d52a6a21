// Configuration file of the `bracelet` Linux program. INI syntax: `[section]` lines, `key = value`
// lines, `#` or `;` comments, blank lines. Keys are named `section.key` in messages; every error
// names the file, the line and the key: "node.conf:7: imu.bus: 'usb' is not spi or i2c".
// Numbers are strict: integers decimal without a leading zero or hex with 0x ("017" is refused:
// C reads it as octal 15), real numbers decimal and finite (no hex, inf, nan). The file is at most
// kMaxConfigBytes (1 MiB). [anchors] go through the geometry check (kernels/uwb_geometry.hpp):
// coincident or collinear anchors are an error; coplanar ones a warning that the height is
// unobservable.
//
//   [imu]                       the MPU-9250
//   bus = spi                   spi | i2c                                   (required)
//   spi_device = /dev/spidev0.0 spidev node                         (required with bus = spi)
//   spi_mode = 0                SPI mode 0..3 (the MPU-9250 takes 0 or 3)          default 0
//   i2c_device = /dev/i2c-1     i2c-dev node                        (required with bus = i2c)
//   i2c_address = 0x68          7-bit address, 0x68 (AD0 low) or 0x69           default 0x68
//   [gpio]
//   chip = /dev/gpiochip0       gpiochip of the lines below                       (required)
//   imu_int = 17                offset of the MPU-9250 INT line (rising edge)     (required)
//   uwb_irq = 22                offset of the DW1000 IRQ line                       optional
//   uwb_reset = 27              offset of the DW1000 RSTn line (driven)             optional
//   [uwb]
//   spi_device = /dev/spidev0.1 spidev node of the DW1000                           optional
//   [anchors]                   ID = x y z, the anchor position in the navigation frame [m],
//   1 = 0.0 0.0 2.5             ID 1..65535, up to kMaxAnchors; ranging needs 4 or more
//   [arm]
//   segment = forearm           upper_arm | forearm: where this node is worn   default forearm
//   upper_arm_length_m = 0.30   shoulder to elbow [m], (0, 1]                     default 0.30
//   forearm_length_m = 0.25     elbow to wrist [m], (0, 1]                        default 0.25
//   [output]
//   path = -                    records; - is stdout                                default -
//   format = csv                arm loop: csv (one line per tick, header line) or binary (the
//                               106-byte NodeRecord of node_record.hpp)           default csv
//
// The arm node loop (firmware/app ArmNode: one or two units, each an MPU-9250 and a DW1000 tag on
// SPI, DS-TWR with four anchors, a fusion method):
//   [node]
//   loop = arm                  imu (the IMU-only loop, keys above) | arm        default imu
//   units = 2                   1 (upper arm only) | 2 (upper arm, forearm)        default 2
//   method = imu_uwb_corrected  imu_euler | imu_rk4 | uwb | imu_uwb | imu_uwb_literal |
//                               imu_uwb_corrected | best (best needs units = 2)
//                                                                    default imu_uwb_corrected
//   mount_calibration = true    true: each unit's mounting from the calibration pose (the node
//                               waits until the arm hangs still for 2 s); false: sensor frame =
//                               segment frame, the paper's assumption           default true
//   orient_filter = madgwick    the orientation filter per unit of the imu loop and of the arm
//                               loop's imu_euler / imu_rk4: madgwick (the paper's) | best (the
//                               project's OrientEskf, kernels/orient_filter.hpp)  default madgwick
//   [upper_arm], [forearm]      one section per unit (forearm only with units = 2); gpio.chip
//                               holds every line
//   mpu_spi_device = /dev/spidev0.0   spidev node of the unit's MPU-9250                (required)
//   mpu_spi_mode = 0            SPI mode 0..3                                      default 0
//   mpu_int = 17                GPIO offset of the MPU-9250 INT line (rising edge)  (required)
//   dw_spi_device = /dev/spidev1.0    spidev node of the unit's DW1000                  (required)
//   dw_irq = 22                 GPIO offset of the DW1000 IRQ line (rising edge)    (required)
//   dw_reset = 27               GPIO offset of the DW1000 RSTn line (driven high: released)
//                               optional
//   tag_address = 0x0B01        the tag's 16-bit short address; default 0x0B01 (upper arm),
//                               0x0B02 (forearm)
//   [anchors] with loop = arm: exactly 4, ID = the anchor's 16-bit short address (e.g.
//                               0x0A01 = 0 0 0.5), in the order of the lines
//   [arm] with loop = arm (arm.json's keys; defaults those of kernels/arm_model.hpp):
//   shoulder_nominal_m = 1.5 1.5 1.4   shoulder joint, navigation frame [m]   default 1.5 1.5 1.4
//   upper_arm_length_m, forearm_length_m   as above
//   upper_arm.offset_m = 0.04 0 -0.24  the unit from the shoulder, segment frame [m]
//   upper_arm.tag_offset_m = 0 -0.03 0 the tag from the unit [m]
//   forearm.offset_m = 0.03 0 -0.22    the unit from the elbow [m]
//   forearm.tag_offset_m = 0 -0.03 0   the tag from the unit [m]
//   (offsets: each coordinate within +-1 m)
//   elbow_axis_ua = 1 0 0       optional, with pronation_axis_fa: the elbow's flexion axis in the
//   pronation_axis_fa = 0 0 1   upper-arm unit's frame and the pronation axis in the forearm
//                               unit's (best's priors; estimated from the motion without them)
//   [best] with method = best: the filter's parameters by name, NAME = NUMBER (SI units, within
//                               the limits declared beside the names in app/best_settings.hpp,
//                               listed in host-sim/fusion/
//                               README.md), e.g. girdle = 1 (the optional shoulder-girdle
//                               states), mount = 1 (mounting errors); a human subject:
//                               girdle = 1, mount = 1, acc_sigma = 0.4, elbow_sigma = 0.05
//                               (app::kBestHumanSubject); switches take 0 or 1
//                                                                         defaults ArmFusionParams'
//
// The bus, the calibration and the live output (firmware/linux/README.md has the wiring):
//   [bus]
//   backend = spidev            spidev (spidev and i2c-dev nodes, the keys above) | cp2130 (a
//                               USB-to-SPI bridge: the SPI devices on its channels, the HAL's chip
//                               selects: IMU loop channel 0; arm loop 0/1 the MPU-9250s, 2/3 the
//                               DW1000s) | mcp2221a (a USB-to-I2C bridge: the IMU loop with
//                               imu.bus = i2c)                                default spidev
//   usb_vid = 0x10c4            the bridge's USB vendor id        default the chip's (CP2130
//                               0x10c4, MCP2221A 0x04d8)
//   usb_pid = 0x87a0            its product id                    default 0x87a0, 0x00dd
//   usb_serial = 0001A1B2       its serial number string: which one of several; default the
//                               only one plugged in
//   data_ready = gpio           gpio (the INT/IRQ lines of [gpio] or the units) | poll (no wire:
//                               the MPU-9250's INT_STATUS and the DW1000's SYS_STATUS read over
//                               the bus, app/polled_data_ready.hpp)
//                                             default gpio with spidev, poll with a USB bridge
//   poll_interval_us = 1000     data_ready = poll: time between two status reads [us], 100..10000;
//                               a sample is time-stamped up to this late          default 1000
//   i2c_clock_hz = 400000       mcp2221a: the I2C clock [Hz], 50000..400000       default 400000
//   [calibration]               calibration files (firmware/hosted/README.md), applied by the
//                               driver; none: uncalibrated
//   file = cal.json             node.loop = imu: the MPU-9250's
//   upper_arm = ua.json         node.loop = arm: each unit's
//   forearm = fa.json
//   [output] (besides path and format)
//   udp = 192.168.1.20:9750     also send every record to HOST:PORT over UDP, never blocking the
//                               loop (a record the socket cannot take is dropped and counted)
//   udp_format = json           json (one JSON object a line and datagram, fields in
//                               firmware/linux/README.md, "v": 1) | binary (the NodeRecord)
//                                                                                 default json
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bracelet/kernels/arm_fusion.hpp"
#include "bracelet/kernels/orient_filter.hpp"

namespace bracelet::linux_node {

enum class ImuBus : std::uint8_t { kSpi, kI2c };
enum class ArmSegment : std::uint8_t { kUpperArm, kForearm };

struct Anchor {
  std::uint16_t id = 0;
  double p_nav_m[3] = {0.0, 0.0, 0.0};
};

enum class NodeLoop : std::uint8_t { kImu, kArm };
enum class OutputFormat : std::uint8_t { kCsv, kBinary };
enum class BusBackend : std::uint8_t { kSpidev, kCp2130, kMcp2221a };
enum class DataReadyMode : std::uint8_t { kGpio, kPoll };
enum class UdpFormat : std::uint8_t { kJson, kBinary };

/// [bus] (keys above).
struct BusConfig {
  BusBackend backend = BusBackend::kSpidev;
  std::uint16_t usb_vid = 0;  ///< 0: the bridge's own
  std::uint16_t usb_pid = 0;  ///< 0: the bridge's own
  std::string usb_serial;     ///< empty: the only one plugged in
  DataReadyMode data_ready = DataReadyMode::kGpio;
  std::uint32_t poll_interval_us = 1000;
  std::uint32_t i2c_clock_hz = 400000;
};

/// [calibration]: file (IMU loop), per unit (arm loop); empty: none.
struct CalibrationConfig {
  std::string file;
  std::string unit_file[2];  ///< upper arm, forearm
};

/// [output] udp, udp_format.
struct UdpOutputConfig {
  std::string host;
  std::uint16_t port = 0;  ///< 0: no UDP output
  UdpFormat format = UdpFormat::kJson;
  bool enabled() const { return port != 0; }
};

const char* to_string(BusBackend b);
const char* to_string(DataReadyMode d);

/// One unit of the arm loop ([upper_arm] or [forearm]).
struct UnitConfig {
  std::string mpu_spi_device;
  std::uint8_t mpu_spi_mode = 0;
  unsigned mpu_int_offset = 0;
  std::string dw_spi_device;
  unsigned dw_irq_offset = 0;
  bool has_dw_reset = false;
  unsigned dw_reset_offset = 0;
  std::uint16_t tag_address = 0;
};

struct NodeConfig {
  static constexpr std::size_t kMaxAnchors = 8;

  NodeLoop loop = NodeLoop::kImu;
  int units = 2;
  std::string method = "imu_uwb_corrected";  ///< checked with app::parse_arm_method
  kernels::OrientFilterKind orient_filter = kernels::OrientFilterKind::kMadgwick;
  UnitConfig unit[2];  ///< upper arm, forearm
  double shoulder_nominal_m[3] = {1.5, 1.5, 1.4};
  double ua_offset_m[3] = {0.04, 0.0, -0.24};
  double ua_tag_offset_m[3] = {0.0, -0.03, 0.0};
  double fa_offset_m[3] = {0.03, 0.0, -0.22};
  double fa_tag_offset_m[3] = {0.0, -0.03, 0.0};
  bool mount_calibration = true;
  bool has_elbow_axes[2] = {false, false};  ///< elbow_axis_ua, pronation_axis_fa given
  double elbow_axis_ua[3] = {1.0, 0.0, 0.0};
  double pronation_axis_fa[3] = {0.0, 0.0, 1.0};
  OutputFormat output_format = OutputFormat::kCsv;

  ImuBus imu_bus = ImuBus::kSpi;
  std::string imu_spi_device;
  std::uint8_t imu_spi_mode = 0;
  std::string imu_i2c_device;
  std::uint8_t imu_i2c_address = 0x68;

  std::string gpio_chip;
  unsigned imu_int_offset = 0;
  bool has_uwb_irq = false;
  unsigned uwb_irq_offset = 0;
  bool has_uwb_reset = false;
  unsigned uwb_reset_offset = 0;

  std::string uwb_spi_device;
  std::vector<Anchor> anchors;

  ArmSegment arm_segment = ArmSegment::kForearm;
  double upper_arm_length_m = 0.30;
  double forearm_length_m = 0.25;
  /// [best]: the best filter's parameters (set_best_param).
  kernels::ArmFusionParams<double> best{};
  /// [best] as given, in order (format_config() writes them back).
  std::vector<std::pair<std::string, double>> best_set;

  std::string output_path = "-";

  BusConfig bus;
  CalibrationConfig calibration;
  UdpOutputConfig udp;

  /// What the file is allowed but should know (coplanar anchors), one message each, naming the
  /// file; main() prints them on stderr.
  std::vector<std::string> warnings;
};

/// Largest configuration file [bytes]; a longer one (or /dev/zero) is an error.
inline constexpr std::size_t kMaxConfigBytes = std::size_t{1} << 20;

/// Parses `text`; `source` names it in messages. False with `error` set at the first problem.
bool parse_config(const std::string& text, const std::string& source, NodeConfig& out,
                  std::string& error);
/// Reads and parses the file at `path`.
bool load_config(const std::string& path, NodeConfig& out, std::string& error);

/// The effective configuration as a configuration file: every key of the loop's sections with its
/// value, defaults included (`bracelet --print-config`). parse_config() of it gives `c` again.
std::string format_config(const NodeConfig& c);

}  // namespace bracelet::linux_node
