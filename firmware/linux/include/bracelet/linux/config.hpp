// Configuration file of the `bracelet` Linux program. INI syntax: `[section]` lines, `key = value`
// lines, `#` or `;` comments, blank lines. Keys are named `section.key` in messages; every error
// names the file, the line and the key: "node.conf:7: imu.bus: 'usb' is not spi or i2c".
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
//   path = -                    orientation records (t_s,qw,qx,qy,qz); - is stdout  default -
//
// The UWB and arm keys are read and checked now; the node loop uses them once it runs the UWB
// round (the node-loop issue).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace bracelet::linux_node {

enum class ImuBus : std::uint8_t { kSpi, kI2c };
enum class ArmSegment : std::uint8_t { kUpperArm, kForearm };

struct Anchor {
  std::uint16_t id = 0;
  double p_nav_m[3] = {0.0, 0.0, 0.0};
};

struct NodeConfig {
  static constexpr std::size_t kMaxAnchors = 8;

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

  std::string output_path = "-";
};

/// Parses `text`; `source` names it in messages. False with `error` set at the first problem.
bool parse_config(const std::string& text, const std::string& source, NodeConfig& out,
                  std::string& error);
/// Reads and parses the file at `path`.
bool load_config(const std::string& path, NodeConfig& out, std::string& error);

}  // namespace bracelet::linux_node
