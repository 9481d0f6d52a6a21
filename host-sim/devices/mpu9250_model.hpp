// Virtual MPU-9250 with its AK8963: a register-level model on host-sim's SPI and I2C buses.
//
// What is modelled (the registers the driver uses, with reset values from the register map):
//   SMPLRT_DIV, CONFIG, GYRO_CONFIG, ACCEL_CONFIG, ACCEL_CONFIG2, I2C_MST_CTRL, I2C_SLV0_ADDR/REG/
//   CTRL/DO, INT_PIN_CFG, INT_ENABLE, INT_STATUS (RAW_DATA_RDY, cleared on read), ACCEL/TEMP/GYRO
//   output (read only), EXT_SENS_DATA_00..23 (read only), USER_CTRL, PWR_MGMT_1 (H_RESET, SLEEP,
//   reset value 0x01), PWR_MGMT_2, WHO_AM_I (0x71). SPI: address byte bit 7 = read, auto-increment;
//   1 MHz for every register, up to 20 MHz only for the sensor and interrupt registers. I2C at 0x68
//   (NACK once USER_CTRL.I2C_IF_DIS is set). The I2C master: with USER_CTRL.I2C_MST_EN and
//   I2C_SLV0_CTRL.EN, SLV0 performs its read (into EXT_SENS_DATA) or write (I2C_SLV0_DO) when
//   SLV0_CTRL is written and again every sample. Bypass: with INT_PIN_CFG.BYPASS_EN and the master
//   off, the AK8963 answers at 0x0C on the I2C bus.
//   AK8963: WIA 0x48, INFO, ST1 (DRDY, DOR), HXL..HZH, ST2 (HOFL, BITM; reading it ends the data
//   read and clears DRDY), CNTL1 (mode, BIT), CNTL2 (SRST), ASAX..ASAZ (readable in fuse-ROM mode
//   only). A mode change other than to power-down needs power-down first.
// Anything else (a register it does not model, a write to a read-only register, a read of fuse ROM
// outside fuse-ROM mode, a fast SPI clock on a configuration register) throws ModelError naming the
// register: the model is loud rather than plausible.
//
// Samples (SI, accel/gyro frame) are converted to counts with the configured full scale (accel
// 16384/8192/4096/2048 LSB/g, gyro 131/65.5/32.8/16.4 LSB/(deg/s), mag 0.15 uT/LSB in 16-bit mode,
// 0.6 in 14-bit, divided by the ASA factor the driver multiplies back), rounded and saturated to
// the int16 range (the AK8963 to +-32760, with HOFL set when |x|+|y|+|z| >= 4912 uT). The DLPF is
// not simulated: fed samples are taken as the filter's output.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "bracelet/hal/status.hpp"

namespace bracelet::hostsim::devices {

/// A model was used in a way it does not model (or the real chip would not allow).
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Mpu9250ModelParams {
  std::uint8_t who_am_i = 0x71;  ///< 0x71 MPU-9250, 0x73 MPU-9255
  /// AK8963 fuse-ROM sensitivity adjustment ASAX..ASAZ (typical values of real parts).
  std::array<std::uint8_t, 3> asa = {176, 177, 165};
  double temp_c = 25.0;  ///< die temperature reported [deg C]
};

/// One sample fed to the model, SI units, accel/gyro frame.
struct ImuSampleSi {
  Eigen::Vector3d gyr_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_m_s2 = Eigen::Vector3d::Zero();  ///< specific force
  Eigen::Vector3d mag_uT = Eigen::Vector3d::Zero();
};

/// Faults to inject; each stays in effect until cleared.
struct Mpu9250Faults {
  bool wrong_who_am_i = false;  ///< WHO_AM_I reads `wrong_who_am_i_value`
  std::uint8_t wrong_who_am_i_value = 0x70;
  bool nack = false;          ///< every I2C transaction is not acknowledged
  bool timeout = false;       ///< every SPI and I2C transaction times out
  bool stuck = false;         ///< output registers freeze (data-ready still raised)
  bool saturate = false;      ///< ACCEL_X and GYRO_Z read full scale (32767)
  bool mag_overflow = false;  ///< AK8963 ST2 reports HOFL
};

class Mpu9250Model {
 public:
  explicit Mpu9250Model(const Mpu9250ModelParams& params = Mpu9250ModelParams{});

  // ---- Bus side -------------------------------------------------------------------------------
  /// One SPI transfer with chip select asserted: tx[0] is the address byte.
  hal::Status spi_transfer(const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                           std::uint32_t clock_hz);
  /// I2C transactions; the MPU-9250 answers at `mpu_addr`, the AK8963 at 0x0C in bypass.
  hal::Status i2c_write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len);
  hal::Status i2c_read(std::uint8_t addr7, std::uint8_t* data, std::size_t len);
  hal::Status i2c_write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                             std::uint8_t* rdata, std::size_t rlen);

  // ---- Data side ------------------------------------------------------------------------------
  /// A new sample: latched into the output registers (unless asleep or stuck), RAW_DATA_RDY set,
  /// the AK8963 measures (in a continuous mode) and SLV0 runs.
  void push_sample(const ImuSampleSi& s);
  /// True when INT_ENABLE.RAW_RDY_EN is set and the chip is awake: a sample raises the INT pin.
  bool data_ready_interrupt_enabled() const;
  /// Output data rate the registers select [Hz] (1 kHz / (1 + SMPLRT_DIV) with DLPF_CFG 1..6).
  double output_rate_hz() const;
  /// A brown-out: every register back to its reset value (the AK8963 too).
  void power_on_reset();

  Mpu9250Faults& faults() { return faults_; }
  const Mpu9250ModelParams& params() const { return params_; }
  std::uint8_t mpu_addr = 0x68;  ///< I2C address (AD0 low)

  /// Register peek for tests (no side effects, no checks).
  std::uint8_t reg(std::uint8_t r) const { return regs_[r & 0x7F]; }
  std::uint8_t ak_reg(std::uint8_t r) const { return ak_regs_[r & 0x1F]; }
  std::size_t samples_latched() const { return samples_latched_; }

  /// Register name for messages ("PWR_MGMT_1 (0x6b)").
  static std::string reg_name(std::uint8_t r);
  static std::string ak_reg_name(std::uint8_t r);

 private:
  std::uint8_t read_reg(std::uint8_t r);
  void write_reg(std::uint8_t r, std::uint8_t v);
  std::uint8_t ak_read_reg(std::uint8_t r);
  void ak_write_reg(std::uint8_t r, std::uint8_t v);
  void run_slv0();
  bool bypass_open() const;
  void reset_mpu();
  void reset_ak();
  void ak_measure(const Eigen::Vector3d& mag_mpu_uT);

  Mpu9250ModelParams params_;
  Mpu9250Faults faults_;
  std::array<std::uint8_t, 128> regs_{};
  std::array<std::uint8_t, 32> ak_regs_{};
  std::size_t samples_latched_ = 0;
};

}  // namespace bracelet::hostsim::devices
