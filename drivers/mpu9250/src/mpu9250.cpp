#include "bracelet/drivers/mpu9250/mpu9250.hpp"

#include <cmath>

namespace bracelet::drivers::mpu9250 {

namespace {

constexpr float kDegToRad = 0.017453292519943295f;
constexpr std::size_t kMaxRead = 32;  // longest register read the driver makes (burst: 23)

std::int16_t be16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>((p[0] << 8) | p[1]));
}
std::int16_t le16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>((p[1] << 8) | p[0]));
}
bool at_full_scale(std::int16_t v) {
  return v == 32767 || v == -32768;
}

}  // namespace

Mpu9250::Mpu9250(hal::Spi& spi, std::uint8_t cs, hal::Clock& clock, const Config& config)
    : spi_(&spi), target_(cs), clock_(clock), config_(config) {}

Mpu9250::Mpu9250(hal::I2c& i2c, std::uint8_t addr7, hal::Clock& clock, const Config& config)
    : i2c_(&i2c), target_(addr7), clock_(clock), config_(config) {}

Status Mpu9250::from_hal(hal::Status s) {
  if (s == hal::Status::kOk) return Status::kOk;
  last_bus_status_ = s;
  switch (s) {
    case hal::Status::kNack:
      return Status::kNack;
    case hal::Status::kTimeout:
      return Status::kBusTimeout;
    default:
      return Status::kBusError;
  }
}

Status Mpu9250::write_reg(std::uint8_t reg, std::uint8_t value) {
  const std::uint8_t buf[2] = {static_cast<std::uint8_t>(reg & 0x7F), value};
  if (spi_) return from_hal(spi_->transfer(target_, buf, nullptr, 2, config_.spi_config_clock_hz));
  return from_hal(i2c_->write(target_, buf, 2));
}

Status Mpu9250::read_regs(std::uint8_t reg, std::uint8_t* data, std::size_t len,
                          bool sensor_clock) {
  if (len == 0 || len > kMaxRead) return Status::kBusError;
  if (spi_) {
    std::uint8_t tx[kMaxRead + 1] = {};
    std::uint8_t rx[kMaxRead + 1] = {};
    tx[0] = static_cast<std::uint8_t>(reg | bits::kSpiRead);
    const std::uint32_t clk =
        sensor_clock ? config_.spi_sensor_clock_hz : config_.spi_config_clock_hz;
    const Status st = from_hal(spi_->transfer(target_, tx, rx, len + 1, clk));
    if (st != Status::kOk) return st;
    for (std::size_t i = 0; i < len; ++i) data[i] = rx[i + 1];
    return Status::kOk;
  }
  return from_hal(i2c_->write_read(target_, &reg, 1, data, len));
}

// The AK8963 sits behind the MPU-9250's I2C master on SPI (SLV0 does one write or read per sample
// period; the driver waits mag_op_delay_us for it) and on the same bus in bypass mode on I2C.
Status Mpu9250::ak_write(std::uint8_t reg, std::uint8_t value) {
  Status st;
  if (spi_) {
    if ((st = write_reg(reg::kI2cSlv0Addr, ak::kI2cAddr)) != Status::kOk) return st;
    if ((st = write_reg(reg::kI2cSlv0Reg, reg)) != Status::kOk) return st;
    if ((st = write_reg(reg::kI2cSlv0Do, value)) != Status::kOk) return st;
    if ((st = write_reg(reg::kI2cSlv0Ctrl, bits::kSlvEn | 1u)) != Status::kOk) return st;
  } else {
    const std::uint8_t buf[2] = {reg, value};
    if ((st = from_hal(i2c_->write(ak::kI2cAddr, buf, 2))) != Status::kOk) return st;
  }
  clock_.sleep_us(config_.mag_op_delay_us);
  return Status::kOk;
}

Status Mpu9250::ak_read(std::uint8_t reg, std::uint8_t* data, std::size_t len) {
  if (len == 0 || len > bits::kSlvLenMask) return Status::kBusError;
  if (!spi_) return from_hal(i2c_->write_read(ak::kI2cAddr, &reg, 1, data, len));
  Status st;
  if ((st = write_reg(reg::kI2cSlv0Addr, bits::kSlvRead | ak::kI2cAddr)) != Status::kOk) return st;
  if ((st = write_reg(reg::kI2cSlv0Reg, reg)) != Status::kOk) return st;
  if ((st = write_reg(reg::kI2cSlv0Ctrl, static_cast<std::uint8_t>(bits::kSlvEn | len))) !=
      Status::kOk) {
    return st;
  }
  clock_.sleep_us(config_.mag_op_delay_us);
  return read_regs(reg::kExtSensData00, data, len, false);
}

Status Mpu9250::init_mag() {
  Status st;
  if (spi_ && (st = write_reg(reg::kI2cMstCtrl, bits::kI2cMstClk400k)) != Status::kOk) return st;
  if ((st = ak_write(ak::kCntl2, ak::kCntl2Srst)) != Status::kOk) return st;
  if ((st = ak_read(ak::kWia, &mag_wia_, 1)) != Status::kOk) return st;
  if (mag_wia_ != ak::kWiaValue) return Status::kMagWrongChip;
  if ((st = ak_write(ak::kCntl1, ak::kModePowerDown)) != Status::kOk) return st;
  if ((st = ak_write(ak::kCntl1, ak::kModeFuseRom)) != Status::kOk) return st;
  if ((st = ak_read(ak::kAsax, asa_raw_, 3)) != Status::kOk) return st;
  for (int i = 0; i < 3; ++i) {
    asa_[i] = (static_cast<float>(asa_raw_[i]) - 128.0f) / 256.0f + 1.0f;  // AK8963 8.3.11
  }
  if ((st = ak_write(ak::kCntl1, ak::kModePowerDown)) != Status::kOk) return st;
  if ((st = ak_write(ak::kCntl1, ak::kBit16 | ak::kModeContinuous2)) != Status::kOk) return st;
  if (spi_) {
    // SLV0 copies ST1..ST2 into EXT_SENS_DATA_00..07 every sample from now on.
    if ((st = write_reg(reg::kI2cSlv0Addr, bits::kSlvRead | ak::kI2cAddr)) != Status::kOk)
      return st;
    if ((st = write_reg(reg::kI2cSlv0Reg, ak::kSt1)) != Status::kOk) return st;
    if ((st = write_reg(reg::kI2cSlv0Ctrl, bits::kSlvEn | kMagBytes)) != Status::kOk) return st;
  }
  return Status::kOk;
}

Status Mpu9250::init() {
  // The stuck detector (last_motion_, identical_reads_) is kept: a chip whose registers froze stays
  // flagged through re-initialisations until it delivers changing data.
  initialised_ = false;
  ready_polled_ = false;
  who_am_i_ = 0;
  mag_wia_ = 0;
  Status st;
  if ((st = write_reg(reg::kPwrMgmt1, bits::kPwr1HReset)) != Status::kOk) return st;
  clock_.sleep_us(config_.reset_delay_us);
  if ((st = read_regs(reg::kWhoAmI, &who_am_i_, 1, false)) != Status::kOk) return st;
  if (who_am_i_ != kWhoAmIMpu9250 && who_am_i_ != kWhoAmIMpu9255) return Status::kWrongChip;
  if ((st = write_reg(reg::kPwrMgmt1, bits::kPwr1ClkAuto)) != Status::kOk) return st;
  if ((st = write_reg(reg::kPwrMgmt2, 0x00)) != Status::kOk) return st;
  const std::uint8_t latch = config_.latch_int ? bits::kIntPinLatchIntEn : 0;
  if (spi_) {
    st = write_reg(reg::kUserCtrl, bits::kUserI2cMstEn | bits::kUserI2cIfDis);
    if (st == Status::kOk && latch) st = write_reg(reg::kIntPinCfg, latch);
  } else {
    if ((st = write_reg(reg::kUserCtrl, 0x00)) != Status::kOk) return st;
    st = write_reg(reg::kIntPinCfg, static_cast<std::uint8_t>(bits::kIntPinBypassEn | latch));
  }
  if (st != Status::kOk) return st;
  if (config_.use_magnetometer && (st = init_mag()) != Status::kOk) return st;
  if ((st = write_reg(reg::kConfig, config_.gyro_dlpf_cfg & 0x07u)) != Status::kOk) return st;
  if ((st = write_reg(reg::kGyroConfig,
                      static_cast<std::uint8_t>(static_cast<unsigned>(config_.gyro_range) << 3))) !=
      Status::kOk) {
    return st;
  }
  if ((st = write_reg(reg::kAccelConfig, static_cast<std::uint8_t>(
                                             static_cast<unsigned>(config_.accel_range) << 3))) !=
      Status::kOk) {
    return st;
  }
  if ((st = write_reg(reg::kAccelConfig2, config_.accel_dlpf_cfg & 0x07u)) != Status::kOk)
    return st;
  if ((st = write_reg(reg::kSmplrtDiv, config_.sample_rate_div)) != Status::kOk) return st;
  if ((st = write_reg(reg::kIntEnable, bits::kIntRawRdyEn)) != Status::kOk) return st;
  initialised_ = true;
  return Status::kOk;
}

void Mpu9250::convert(const std::uint8_t* imu, const std::uint8_t* mag, Sample& out) const {
  // imu: INT_STATUS, ACCEL_X/Y/Z (H, L), TEMP (H, L), GYRO_X/Y/Z (H, L).
  const float acc_scale = kStandardGravity_m_s2 / accel_lsb_per_g(config_.accel_range);
  const float gyr_scale = kDegToRad / gyro_lsb_per_dps(config_.gyro_range);
  // The full scales in SI: a calibrated value at or beyond them is no measurement either.
  const float acc_fs = 32768.0f * acc_scale, gyr_fs = 32768.0f * gyr_scale;
  out.flags = 0;
  if (!(imu[0] & bits::kIntStatusRawDataRdy) && !ready_polled_) out.flags |= kSampleNotNew;
  for (int i = 0; i < 3; ++i) {
    out.raw_acc[i] = be16(imu + 1 + 2 * i);
    out.raw_gyr[i] = be16(imu + 9 + 2 * i);
    out.acc_m_s2[i] = (static_cast<float>(out.raw_acc[i]) * acc_scale - cal_.accel_offset_m_s2[i]) *
                      cal_.accel_scale[i];
    out.gyr_rad_s[i] = static_cast<float>(out.raw_gyr[i]) * gyr_scale - cal_.gyro_bias_rad_s[i];
    if (at_full_scale(out.raw_acc[i]) || !(std::fabs(out.acc_m_s2[i]) < acc_fs))
      out.flags |= kSampleAccSaturated;
    if (at_full_scale(out.raw_gyr[i]) || !(std::fabs(out.gyr_rad_s[i]) < gyr_fs))
      out.flags |= kSampleGyrSaturated;
  }
  out.raw_temp = be16(imu + 7);
  out.temp_c = static_cast<float>(out.raw_temp) / kTempLsbPerDegC + kTempOffsetDegC;

  out.mag_valid = false;
  for (int i = 0; i < 3; ++i) out.mag_uT[i] = 0.0f;
  if (!mag) return;
  // mag: ST1, HXL, HXH, HYL, HYH, HZL, HZH, ST2.
  if (!(mag[0] & ak::kSt1Drdy)) out.flags |= kSampleMagStale;
  float m_ak[3];
  for (int i = 0; i < 3; ++i) {
    out.raw_mag[i] = le16(mag + 1 + 2 * i);
    m_ak[i] = static_cast<float>(out.raw_mag[i]) * asa_[i] * ak::kUtPerLsb16;
  }
  if (mag[7] & ak::kSt2Hofl) {
    out.flags |= kSampleMagOverflow;
    return;
  }
  // AK8963 axes in the accel/gyro frame: x_mpu = y_ak, y_mpu = x_ak, z_mpu = -z_ak.
  const float m_mpu[3] = {m_ak[1], m_ak[0], -m_ak[2]};
  const float d[3] = {m_mpu[0] - cal_.mag_hard_iron_uT[0], m_mpu[1] - cal_.mag_hard_iron_uT[1],
                      m_mpu[2] - cal_.mag_hard_iron_uT[2]};
  for (int i = 0; i < 3; ++i) {
    const float* w = cal_.mag_soft_iron[i];
    out.mag_uT[i] = w[0] * d[0] + w[1] * d[1] + w[2] * d[2];
  }
  out.mag_valid = true;
}

Status Mpu9250::poll_data_ready(bool& ready) {
  ready = false;
  if (!initialised_) return Status::kNotInitialised;
  std::uint8_t status = 0;
  const Status st = read_regs(reg::kIntStatus, &status, 1, true);
  if (st != Status::kOk) return st;
  if (status & bits::kIntStatusRawDataRdy) ready_polled_ = true;
  ready = ready_polled_;
  return Status::kOk;
}

Status Mpu9250::read(Sample& out) {
  if (!initialised_) return Status::kNotInitialised;
  std::uint8_t buf[kBurstBytes] = {};
  const bool with_mag = config_.use_magnetometer;
  Status st;
  if (spi_) {
    st = read_regs(reg::kIntStatus, buf, with_mag ? kBurstBytes : kImuBurstBytes, true);
  } else {
    st = read_regs(reg::kIntStatus, buf, kImuBurstBytes, true);
    if (st == Status::kOk && with_mag) st = ak_read(ak::kSt1, buf + kImuBurstBytes, kMagBytes);
  }
  if (st != Status::kOk) return st;
  convert(buf, with_mag ? buf + kImuBurstBytes : nullptr, out);
  ready_polled_ = false;

  // Stuck: the same accel and gyro bytes read after read.
  const std::uint8_t* motion_bytes[2] = {buf + 1, buf + 9};
  bool same = have_last_motion_;
  for (int k = 0; k < 2; ++k) {
    for (int i = 0; i < 6; ++i) {
      if (last_motion_[6 * k + i] != motion_bytes[k][i]) same = false;
      last_motion_[6 * k + i] = motion_bytes[k][i];
    }
  }
  have_last_motion_ = true;
  if (!same) {
    identical_reads_ = 0;
    if (changes_in_a_row_ < 2) ++changes_in_a_row_;
  } else {
    if (identical_reads_ < 0xFFFF) ++identical_reads_;  // saturates: stuck for 11 min stays stuck
    changes_in_a_row_ = 0;
  }
  if (config_.stuck_after_reads == 0) {
    stuck_ = false;
  } else if (identical_reads_ + 1 >= config_.stuck_after_reads) {
    stuck_ = true;
  } else if (changes_in_a_row_ >= 2) {
    // Two changes in a row: live data again. One is not enough: a re-initialised chip's output
    // registers read zeros until its first sample, a change from the frozen values.
    stuck_ = false;
  }
  if (stuck_) out.flags |= kSampleStuck;

  if (out.flags & kSampleNotNew) return Status::kNoNewData;
  if (out.flags & kSampleStuck) return Status::kStuckData;
  if (out.flags & kSampleMagOverflow) return Status::kMagOverflow;
  if (out.flags & (kSampleAccSaturated | kSampleGyrSaturated)) return Status::kSaturated;
  return Status::kOk;
}

}  // namespace bracelet::drivers::mpu9250
