// MPU-9250 (+ AK8963 magnetometer) driver over SPI or I2C, written only against hal/ interfaces.
// No heap, no exceptions, no I/O: it builds for the node's targets.
//
// Init (init(), also the recovery path): H_RESET and 100 ms wait; WHO_AM_I must read 0x71
// (MPU-9250) or 0x73 (MPU-9255); clock source auto (PLL); all sensors on; on SPI the I2C interface
// is disabled and the internal I2C master is enabled (it reaches the AK8963), on I2C the bypass mux
// is opened (the AK8963 appears at 0x0C on the same bus). AK8963: soft reset, WIA must read 0x48,
// fuse ROM sensitivity adjustment (ASA) read, then 16-bit continuous mode 2 (100 Hz). Then DLPF,
// full scales, SMPLRT_DIV (100 Hz by default), on SPI the I2C master's SLV0 set to copy ST1..ST2
// into EXT_SENS_DATA every sample, and the data-ready interrupt enabled.
//
// Per tick (read()): on SPI one burst transfer of INT_STATUS, accel, temp, gyro and EXT_SENS_DATA
// (23 bytes) at the sensor clock; on I2C one write-read of the 15 MPU bytes and one of the 8
// AK8963 bytes (bypass: the AK8963 is another device on the bus, so two transactions).
// Counts are scaled to SI, the magnetometer is remapped into the accel/gyro frame
// (x_mpu = y_ak, y_mpu = x_ak, z_mpu = -z_ak) and the calibration (data, not code) is applied.
#pragma once

#include <cstddef>
#include <cstdint>

#include "bracelet/drivers/mpu9250/registers.hpp"
#include "bracelet/hal/interfaces.hpp"

namespace bracelet::drivers::mpu9250 {

enum class AccelRange : std::uint8_t { k2g = 0, k4g = 1, k8g = 2, k16g = 3 };
enum class GyroRange : std::uint8_t { k250dps = 0, k500dps = 1, k1000dps = 2, k2000dps = 3 };

/// Accelerometer sensitivity [LSB per g]: 16384, 8192, 4096, 2048.
constexpr float accel_lsb_per_g(AccelRange r) {
  return 16384.0f / static_cast<float>(1u << static_cast<unsigned>(r));
}
/// Gyro sensitivity [LSB per deg/s]: 131, 65.5, 32.8, 16.4 (the product specification's values).
constexpr float gyro_lsb_per_dps(GyroRange r) {
  return r == GyroRange::k250dps    ? 131.0f
         : r == GyroRange::k500dps  ? 65.5f
         : r == GyroRange::k1000dps ? 32.8f
                                    : 16.4f;
}
/// Standard gravity [m/s^2] used to scale the accelerometer.
inline constexpr float kStandardGravity_m_s2 = 9.80665f;

enum class Bus : std::uint8_t { kSpi, kI2c };

struct Config {
  AccelRange accel_range = AccelRange::k8g;    ///< +-8 g: fast hand motion stays in range
  GyroRange gyro_range = GyroRange::k2000dps;  ///< +-2000 deg/s
  /// CONFIG DLPF_CFG (gyro and temperature low-pass; 1..6 keep the 1 kHz internal rate that
  /// SMPLRT_DIV divides). 3: 41 Hz bandwidth, 5.9 ms delay.
  std::uint8_t gyro_dlpf_cfg = 3;
  /// ACCEL_CONFIG2 A_DLPFCFG (accelerometer low-pass). 3: 44.8 Hz bandwidth.
  std::uint8_t accel_dlpf_cfg = 3;
  /// SMPLRT_DIV: output rate = 1 kHz / (1 + div). 9: 100 Hz, the node's tick.
  std::uint8_t sample_rate_div = 9;
  /// false: the AK8963 is left alone, mag fields of a Sample stay zero and mag_valid false.
  bool use_magnetometer = true;
  /// SPI clock for configuration registers [Hz] (the MPU-9250 allows 1 MHz for all registers).
  std::uint32_t spi_config_clock_hz = 1000000;
  /// SPI clock for the sensor and interrupt registers [Hz] (up to 20 MHz).
  std::uint32_t spi_sensor_clock_hz = 20000000;
  /// Wait after H_RESET [us] (start-up time of the gyro and registers, 100 ms).
  std::uint32_t reset_delay_us = 100000;
  /// Wait after each AK8963 operation (through the I2C master on SPI, or mode changes) [us].
  std::uint32_t mag_op_delay_us = 10000;
  /// This many consecutive reads with identical accel and gyro bytes count as stuck data
  /// (a live sensor's noise changes the low bits every sample). The state survives init() and
  /// recover(): a stuck chip stays flagged until two reads in a row differ from the one before
  /// (the first read after a reset differs: zeros). 0 disables the check.
  std::uint16_t stuck_after_reads = 25;
  /// INT_PIN_CFG.LATCH_INT_EN: the INT pin held high until INT_STATUS is read, instead of a 50 us
  /// pulse, so that a slow reader of the pin (a USB bridge's GPIO) cannot miss it. Off: the
  /// driver's init traffic is as without the option (INT_PIN_CFG not written on SPI).
  bool latch_int = false;
};

/// Calibration, applied in the accel/gyro frame after scaling (and after the mag axis remap):
///   gyr = gyr_raw - gyro_bias;  acc = (acc_raw - accel_offset) .* accel_scale;
///   mag = mag_soft_iron (mag_raw - mag_hard_iron)   (a 3 x 3 matrix, row-major).
/// The defaults change nothing. The calibration file (firmware/hosted calibration_file.hpp) and
/// the kernels that find the values (kernels/mag_calibration.hpp, imu_calibration.hpp) use the
/// same model.
struct Calibration {
  float gyro_bias_rad_s[3] = {0.0f, 0.0f, 0.0f};
  float accel_offset_m_s2[3] = {0.0f, 0.0f, 0.0f};
  float accel_scale[3] = {1.0f, 1.0f, 1.0f};
  float mag_hard_iron_uT[3] = {0.0f, 0.0f, 0.0f};
  float mag_soft_iron[3][3] = {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}};
};

/// Driver results. Each fault has its own value so the app can count it and act.
enum class Status : std::uint8_t {
  kOk = 0,
  kWrongChip,       ///< WHO_AM_I is neither 0x71 nor 0x73 (who_am_i() holds what it read)
  kMagWrongChip,    ///< AK8963 WIA is not 0x48 (mag_wia() holds what it read)
  kNack,            ///< I2C: not acknowledged (device absent, wrong address, bus held)
  kBusTimeout,      ///< the bus did not complete in time
  kBusError,        ///< any other bus failure (hal status in last_bus_status())
  kNotInitialised,  ///< read() before a successful init()
  kNoNewData,       ///< INT_STATUS says no new sample since the last read (sample is stale)
  kStuckData,       ///< accel and gyro bytes identical for Config::stuck_after_reads reads
  kMagOverflow,     ///< AK8963 ST2 HOFL: magnetic sensor overflow, the mag sample is invalid
  kSaturated,  ///< an accel or gyro axis at full scale (raw +-32767/-32768, or calibrated at or
               ///< beyond the configured range): the sample is delivered, flagged, clipped
};

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kWrongChip:
      return "wrong-chip";
    case Status::kMagWrongChip:
      return "mag-wrong-chip";
    case Status::kNack:
      return "nack";
    case Status::kBusTimeout:
      return "bus-timeout";
    case Status::kBusError:
      return "bus-error";
    case Status::kNotInitialised:
      return "not-initialised";
    case Status::kNoNewData:
      return "no-new-data";
    case Status::kStuckData:
      return "stuck-data";
    case Status::kMagOverflow:
      return "mag-overflow";
    case Status::kSaturated:
      return "saturated";
  }
  return "unknown";
}

/// Sample flags (all that apply; read() returns the most severe as its Status).
enum SampleFlag : std::uint8_t {
  kSampleAccSaturated = 1u << 0,
  kSampleGyrSaturated = 1u << 1,
  kSampleMagOverflow = 1u << 2,
  kSampleMagStale = 1u << 3,  ///< ST1 DRDY clear: no new magnetometer sample since the last one
  kSampleNotNew = 1u << 4,    ///< INT_STATUS RAW_DATA_RDY clear
  kSampleStuck = 1u << 5,
};

/// One sample in SI units, accel/gyro frame, calibrated. Raw counts kept for logs and tests.
struct Sample {
  float acc_m_s2[3] = {0.0f, 0.0f, 0.0f};  ///< specific force
  float gyr_rad_s[3] = {0.0f, 0.0f, 0.0f};
  float mag_uT[3] = {0.0f, 0.0f, 0.0f};  ///< remapped into the accel/gyro frame, ASA applied
  float temp_c = 0.0f;
  bool mag_valid = false;  ///< false without magnetometer or on overflow
  std::uint8_t flags = 0;  ///< SampleFlag bits
  std::int16_t raw_acc[3] = {0, 0, 0};
  std::int16_t raw_gyr[3] = {0, 0, 0};
  std::int16_t raw_mag[3] = {0, 0, 0};  ///< AK8963 frame, before ASA
  std::int16_t raw_temp = 0;
};

class Mpu9250 {
 public:
  /// On SPI, `cs` is the chip select of the MPU-9250.
  Mpu9250(hal::Spi& spi, std::uint8_t cs, hal::Clock& clock, const Config& config = Config{});
  /// On I2C, `addr7` is 0x68 (AD0 low) or 0x69.
  Mpu9250(hal::I2c& i2c, std::uint8_t addr7, hal::Clock& clock, const Config& config = Config{});

  /// Resets and configures the MPU-9250 and the AK8963 (see the top of this file).
  Status init();
  /// Re-initialises after a fault (a chip that reset itself, a bus glitch, stuck data).
  Status recover() { return init(); }
  /// Reads one sample (one burst per tick, see above).
  Status read(Sample& out);
  /// Data-ready without an INT line: reads INT_STATUS (one register, sensor clock). Reading it
  /// clears RAW_DATA_RDY, so a ready seen here is kept and the next read() does not flag its
  /// sample stale (kSampleNotNew) for the cleared bit.
  Status poll_data_ready(bool& ready);

  const Config& config() const { return config_; }
  void set_calibration(const Calibration& c) { cal_ = c; }
  const Calibration& calibration() const { return cal_; }
  Bus bus() const { return spi_ ? Bus::kSpi : Bus::kI2c; }
  bool initialised() const { return initialised_; }
  /// What WHO_AM_I read at the last init (0 before).
  std::uint8_t who_am_i() const { return who_am_i_; }
  std::uint8_t mag_wia() const { return mag_wia_; }
  /// Raw fuse-ROM sensitivity adjustment values ASAX..ASAZ read at init.
  const std::uint8_t* mag_asa_raw() const { return asa_raw_; }
  /// Sensitivity adjustment factors (ASA - 128) / 256 + 1 (AK8963 datasheet 8.3.11).
  const float* mag_asa() const { return asa_; }
  /// The HAL status of the last bus call that failed (kOk if none has).
  hal::Status last_bus_status() const { return last_bus_status_; }

 private:
  Status write_reg(std::uint8_t reg, std::uint8_t value);
  Status read_regs(std::uint8_t reg, std::uint8_t* data, std::size_t len, bool sensor_clock);
  Status ak_write(std::uint8_t reg, std::uint8_t value);
  Status ak_read(std::uint8_t reg, std::uint8_t* data, std::size_t len);
  Status init_mag();
  Status from_hal(hal::Status s);
  void convert(const std::uint8_t* imu, const std::uint8_t* mag, Sample& out) const;

  hal::Spi* spi_ = nullptr;
  hal::I2c* i2c_ = nullptr;
  std::uint8_t target_ = 0;  ///< chip select or I2C address
  hal::Clock& clock_;
  Config config_;
  Calibration cal_;
  bool initialised_ = false;
  std::uint8_t who_am_i_ = 0;
  std::uint8_t mag_wia_ = 0;
  std::uint8_t asa_raw_[3] = {128, 128, 128};
  float asa_[3] = {1.0f, 1.0f, 1.0f};
  hal::Status last_bus_status_ = hal::Status::kOk;
  std::uint8_t last_motion_[12] = {};
  std::uint16_t identical_reads_ = 0;  ///< saturating
  std::uint8_t changes_in_a_row_ = 0;  ///< reads that differed from the one before, up to 2
  bool stuck_ = false;                 ///< flagged until two changes in a row
  bool have_last_motion_ = false;
  bool ready_polled_ = false;  ///< poll_data_ready() consumed a RAW_DATA_RDY not read yet
};

}  // namespace bracelet::drivers::mpu9250
