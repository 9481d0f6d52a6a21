#include "devices/mpu9250_model.hpp"

#include <cmath>
#include <cstdio>

#include "bracelet/drivers/mpu9250/registers.hpp"

namespace bracelet::hostsim::devices {

namespace reg = drivers::mpu9250::reg;
namespace bits = drivers::mpu9250::bits;
namespace ak = drivers::mpu9250::ak;

namespace {

enum class Access : std::uint8_t { kNone, kReadOnly, kReadWrite };

struct RegInfo {
  std::uint8_t first, last;
  Access access;
  const char* name;
};

constexpr RegInfo kMpuRegs[] = {
    {reg::kSmplrtDiv, reg::kSmplrtDiv, Access::kReadWrite, "SMPLRT_DIV"},
    {reg::kConfig, reg::kConfig, Access::kReadWrite, "CONFIG"},
    {reg::kGyroConfig, reg::kGyroConfig, Access::kReadWrite, "GYRO_CONFIG"},
    {reg::kAccelConfig, reg::kAccelConfig, Access::kReadWrite, "ACCEL_CONFIG"},
    {reg::kAccelConfig2, reg::kAccelConfig2, Access::kReadWrite, "ACCEL_CONFIG2"},
    {reg::kI2cMstCtrl, reg::kI2cMstCtrl, Access::kReadWrite, "I2C_MST_CTRL"},
    {reg::kI2cSlv0Addr, reg::kI2cSlv0Addr, Access::kReadWrite, "I2C_SLV0_ADDR"},
    {reg::kI2cSlv0Reg, reg::kI2cSlv0Reg, Access::kReadWrite, "I2C_SLV0_REG"},
    {reg::kI2cSlv0Ctrl, reg::kI2cSlv0Ctrl, Access::kReadWrite, "I2C_SLV0_CTRL"},
    {reg::kIntPinCfg, reg::kIntPinCfg, Access::kReadWrite, "INT_PIN_CFG"},
    {reg::kIntEnable, reg::kIntEnable, Access::kReadWrite, "INT_ENABLE"},
    {reg::kIntStatus, reg::kIntStatus, Access::kReadOnly, "INT_STATUS"},
    {reg::kAccelXoutH, 0x40, Access::kReadOnly, "ACCEL_OUT"},
    {reg::kTempOutH, 0x42, Access::kReadOnly, "TEMP_OUT"},
    {reg::kGyroXoutH, 0x48, Access::kReadOnly, "GYRO_OUT"},
    {reg::kExtSensData00, reg::kExtSensData23, Access::kReadOnly, "EXT_SENS_DATA"},
    {reg::kI2cSlv0Do, reg::kI2cSlv0Do, Access::kReadWrite, "I2C_SLV0_DO"},
    {reg::kUserCtrl, reg::kUserCtrl, Access::kReadWrite, "USER_CTRL"},
    {reg::kPwrMgmt1, reg::kPwrMgmt1, Access::kReadWrite, "PWR_MGMT_1"},
    {reg::kPwrMgmt2, reg::kPwrMgmt2, Access::kReadWrite, "PWR_MGMT_2"},
    {reg::kWhoAmI, reg::kWhoAmI, Access::kReadOnly, "WHO_AM_I"},
};

constexpr RegInfo kAkRegs[] = {
    {ak::kWia, ak::kWia, Access::kReadOnly, "WIA"},
    {0x01, 0x01, Access::kReadOnly, "INFO"},
    {ak::kSt1, ak::kSt1, Access::kReadOnly, "ST1"},
    {ak::kHxl, 0x08, Access::kReadOnly, "HXL..HZH"},
    {ak::kSt2, ak::kSt2, Access::kReadOnly, "ST2"},
    {ak::kCntl1, ak::kCntl1, Access::kReadWrite, "CNTL1"},
    {ak::kCntl2, ak::kCntl2, Access::kReadWrite, "CNTL2"},
    {ak::kAsax, 0x12, Access::kReadOnly, "ASA"},
};

template <std::size_t N>
const RegInfo* find(const RegInfo (&table)[N], std::uint8_t r) {
  for (const RegInfo& i : table) {
    if (r >= i.first && r <= i.last) return &i;
  }
  return nullptr;
}

std::string hex2(unsigned v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02x", v & 0xFFu);
  return buf;
}

std::int16_t to_counts(double v, double lsb_per_unit, double limit = 32767.0) {
  double c = std::round(v * lsb_per_unit);
  if (!std::isfinite(c)) c = 0.0;
  if (c > limit) c = limit;
  if (c < -limit - (limit == 32767.0 ? 1.0 : 0.0)) c = -limit - (limit == 32767.0 ? 1.0 : 0.0);
  return static_cast<std::int16_t>(c);
}

void put_be16(std::uint8_t* p, std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  p[0] = static_cast<std::uint8_t>(u >> 8);
  p[1] = static_cast<std::uint8_t>(u & 0xFF);
}
void put_le16(std::uint8_t* p, std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  p[0] = static_cast<std::uint8_t>(u & 0xFF);
  p[1] = static_cast<std::uint8_t>(u >> 8);
}

constexpr double kG = 9.80665;
constexpr double kRadToDeg = 57.29577951308232;
constexpr std::uint32_t kSpiSlowMaxHz = 1000000;
constexpr std::uint32_t kSpiFastMaxHz = 20000000;

}  // namespace

std::string Mpu9250Model::reg_name(std::uint8_t r) {
  const RegInfo* i = find(kMpuRegs, r);
  return std::string(i ? i->name : "unmodelled register") + " (" + hex2(r) + ")";
}

std::string Mpu9250Model::ak_reg_name(std::uint8_t r) {
  const RegInfo* i = find(kAkRegs, r);
  return std::string("AK8963 ") + (i ? i->name : "unmodelled register") + " (" + hex2(r) + ")";
}

Mpu9250Model::Mpu9250Model(const Mpu9250ModelParams& params) : params_(params) {
  power_on_reset();
}

void Mpu9250Model::reset_mpu() {
  regs_.fill(0);
  regs_[reg::kPwrMgmt1] = 0x01;  // register map: reset value 0x01 (not 0x40 as on the MPU-6050)
  regs_[reg::kWhoAmI] = params_.who_am_i;
}

void Mpu9250Model::reset_ak() {
  ak_regs_.fill(0);
  ak_regs_[ak::kWia] = ak::kWiaValue;
  ak_regs_[0x01] = 0x9A;  // INFO: device information (value not specified by AKM)
  for (int i = 0; i < 3; ++i) ak_regs_[ak::kAsax + i] = params_.asa[static_cast<std::size_t>(i)];
}

void Mpu9250Model::power_on_reset() {
  reset_mpu();
  reset_ak();
}

bool Mpu9250Model::bypass_open() const {
  return (regs_[reg::kIntPinCfg] & bits::kIntPinBypassEn) &&
         !(regs_[reg::kUserCtrl] & bits::kUserI2cMstEn);
}

bool Mpu9250Model::data_ready_interrupt_enabled() const {
  return (regs_[reg::kIntEnable] & bits::kIntRawRdyEn) &&
         !(regs_[reg::kPwrMgmt1] & bits::kPwr1Sleep);
}

double Mpu9250Model::output_rate_hz() const {
  const unsigned dlpf = regs_[reg::kConfig] & 0x07u;
  const bool fchoice_bypass = (regs_[reg::kGyroConfig] & 0x03u) != 0;
  const double internal = (dlpf >= 1 && dlpf <= 6 && !fchoice_bypass) ? 1000.0 : 8000.0;
  return internal / (1.0 + regs_[reg::kSmplrtDiv]);
}

std::uint8_t Mpu9250Model::read_reg(std::uint8_t r) {
  const RegInfo* i = find(kMpuRegs, r);
  if (!i) throw ModelError("mpu9250 model: read of " + reg_name(r));
  std::uint8_t v = regs_[r];
  if (r == reg::kWhoAmI && faults_.wrong_who_am_i) v = faults_.wrong_who_am_i_value;
  if (r == reg::kIntStatus)
    regs_[reg::kIntStatus] &= static_cast<std::uint8_t>(~bits::kIntStatusRawDataRdy);
  if (regs_[reg::kIntPinCfg] & 0x10u) {  // INT_ANYRD_2CLEAR: any read clears the status
    regs_[reg::kIntStatus] &= static_cast<std::uint8_t>(~bits::kIntStatusRawDataRdy);
  }
  return v;
}

void Mpu9250Model::write_reg(std::uint8_t r, std::uint8_t v) {
  const RegInfo* i = find(kMpuRegs, r);
  if (!i) throw ModelError("mpu9250 model: write of " + hex2(v) + " to " + reg_name(r));
  if (i->access != Access::kReadWrite) {
    throw ModelError("mpu9250 model: write of " + hex2(v) + " to read-only " + reg_name(r));
  }
  if (r == reg::kPwrMgmt1 && (v & bits::kPwr1HReset)) {
    reset_mpu();
    return;
  }
  if (r == reg::kUserCtrl) v &= static_cast<std::uint8_t>(~0x07u);  // the reset bits self-clear
  regs_[r] = v;
  if (r == reg::kI2cSlv0Ctrl) run_slv0();
}

std::uint8_t Mpu9250Model::ak_read_reg(std::uint8_t r) {
  const RegInfo* i = find(kAkRegs, r);
  if (!i) throw ModelError("mpu9250 model: read of " + ak_reg_name(r));
  const unsigned mode = ak_regs_[ak::kCntl1] & 0x0Fu;
  if (r >= ak::kAsax && r <= 0x12 && mode != ak::kModeFuseRom) {
    throw ModelError("mpu9250 model: read of " + ak_reg_name(r) +
                     " outside fuse-ROM access mode (CNTL1 = " + hex2(ak_regs_[ak::kCntl1]) + ")");
  }
  const std::uint8_t v = ak_regs_[r];
  if (r == ak::kSt2) ak_regs_[ak::kSt1] = 0;  // reading ST2 ends the data read: DRDY, DOR clear
  return v;
}

void Mpu9250Model::ak_write_reg(std::uint8_t r, std::uint8_t v) {
  const RegInfo* i = find(kAkRegs, r);
  if (!i) throw ModelError("mpu9250 model: write of " + hex2(v) + " to " + ak_reg_name(r));
  if (i->access != Access::kReadWrite) {
    throw ModelError("mpu9250 model: write of " + hex2(v) + " to read-only " + ak_reg_name(r));
  }
  if (r == ak::kCntl2) {
    if (v & ak::kCntl2Srst) reset_ak();
    return;
  }
  // CNTL1
  const unsigned mode = v & 0x0Fu, cur = ak_regs_[ak::kCntl1] & 0x0Fu;
  if (mode != 0x00 && mode != 0x01 && mode != 0x02 && mode != 0x04 && mode != 0x06 &&
      mode != 0x08 && mode != 0x0F) {
    throw ModelError("mpu9250 model: AK8963 CNTL1 mode " + hex2(mode) + " does not exist");
  }
  if (mode != 0 && cur != 0 &&
      !(mode == cur && (v & ak::kBit16) == (ak_regs_[ak::kCntl1] & ak::kBit16))) {
    throw ModelError("mpu9250 model: AK8963 CNTL1 mode change " + hex2(ak_regs_[ak::kCntl1]) +
                     " -> " + hex2(v) + " without power-down in between");
  }
  ak_regs_[ak::kCntl1] = static_cast<std::uint8_t>(v & 0x1Fu);
}

void Mpu9250Model::run_slv0() {
  if (!(regs_[reg::kUserCtrl] & bits::kUserI2cMstEn)) return;
  const std::uint8_t ctrl = regs_[reg::kI2cSlv0Ctrl];
  if (!(ctrl & bits::kSlvEn)) return;
  const std::uint8_t addr = regs_[reg::kI2cSlv0Addr] & 0x7F;
  if (addr != ak::kI2cAddr) {
    throw ModelError("mpu9250 model: I2C master SLV0 addresses " + hex2(addr) +
                     ": no device there on the auxiliary bus (the AK8963 is at 0x0c)");
  }
  const std::uint8_t start = regs_[reg::kI2cSlv0Reg];
  const unsigned n = ctrl & bits::kSlvLenMask;
  if (regs_[reg::kI2cSlv0Addr] & bits::kSlvRead) {
    for (unsigned k = 0; k < n; ++k) {
      regs_[reg::kExtSensData00 + k] = ak_read_reg(static_cast<std::uint8_t>(start + k));
    }
  } else if (n > 0) {
    ak_write_reg(start, regs_[reg::kI2cSlv0Do]);
  }
}

void Mpu9250Model::ak_measure(const Eigen::Vector3d& m_mpu_uT) {
  const unsigned mode = ak_regs_[ak::kCntl1] & 0x0Fu;
  if (mode != 0x01 && mode != 0x02 && mode != 0x06) return;
  const bool bit16 = ak_regs_[ak::kCntl1] & ak::kBit16;
  const double ut_per_lsb = bit16 ? 0.15 : 0.6;
  const double limit = bit16 ? 32760.0 : 8190.0;
  // Accel/gyro frame -> AK8963 frame: x_ak = y_mpu, y_ak = x_mpu, z_ak = -z_mpu.
  const Eigen::Vector3d m_ak(m_mpu_uT.y(), m_mpu_uT.x(), -m_mpu_uT.z());
  for (int i = 0; i < 3; ++i) {
    const double adj = (params_.asa[static_cast<std::size_t>(i)] - 128.0) / 256.0 + 1.0;
    put_le16(&ak_regs_[ak::kHxl + 2 * i], to_counts(m_ak(i) / adj, 1.0 / ut_per_lsb, limit));
  }
  const bool overflow = faults_.mag_overflow || m_ak.cwiseAbs().sum() >= 4912.0;
  std::uint8_t st1 = ak::kSt1Drdy;
  if (ak_regs_[ak::kSt1] & ak::kSt1Drdy) st1 |= 0x02;  // DOR: the last sample was not read
  ak_regs_[ak::kSt1] = st1;
  ak_regs_[ak::kSt2] =
      static_cast<std::uint8_t>((bit16 ? ak::kSt2Bitm : 0) | (overflow ? ak::kSt2Hofl : 0));
  if (mode == 0x01) ak_regs_[ak::kCntl1] &= static_cast<std::uint8_t>(~0x0Fu);  // single: done
}

void Mpu9250Model::push_sample(const ImuSampleSi& s) {
  if (regs_[reg::kPwrMgmt1] & bits::kPwr1Sleep) return;
  if (!faults_.stuck) {
    const unsigned afs = (regs_[reg::kAccelConfig] >> 3) & 0x03u;
    const unsigned gfs = (regs_[reg::kGyroConfig] >> 3) & 0x03u;
    const double acc_lsb_per_m_s2 = (16384.0 / static_cast<double>(1u << afs)) / kG;
    const double gyr_lsb_dps[4] = {131.0, 65.5, 32.8, 16.4};
    const double gyr_lsb_per_rad_s = gyr_lsb_dps[gfs] * kRadToDeg;
    for (int i = 0; i < 3; ++i) {
      put_be16(&regs_[reg::kAccelXoutH + 2 * i], to_counts(s.acc_m_s2(i), acc_lsb_per_m_s2));
      put_be16(&regs_[reg::kGyroXoutH + 2 * i], to_counts(s.gyr_rad_s(i), gyr_lsb_per_rad_s));
    }
    put_be16(&regs_[reg::kTempOutH], to_counts(params_.temp_c - 21.0, 333.87));
    if (faults_.saturate) {
      put_be16(&regs_[reg::kAccelXoutH], 32767);
      put_be16(&regs_[reg::kGyroXoutH + 4], 32767);
    }
    ak_measure(s.mag_uT);
  } else if (faults_.mag_overflow) {
    ak_regs_[ak::kSt2] |= ak::kSt2Hofl;
  }
  regs_[reg::kIntStatus] |= bits::kIntStatusRawDataRdy;
  run_slv0();
  ++samples_latched_;
}

hal::Status Mpu9250Model::spi_transfer(const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                                       std::uint32_t clock_hz) {
  if (faults_.timeout) return hal::Status::kTimeout;
  if (len == 0) return hal::Status::kInvalidArg;
  const std::uint8_t a0 = tx ? tx[0] : 0;
  const bool is_read = a0 & bits::kSpiRead;
  const std::uint8_t start = a0 & 0x7F;
  if (clock_hz > kSpiFastMaxHz) {
    throw ModelError("mpu9250 model: SPI clock " + std::to_string(clock_hz) + " Hz above 20 MHz (" +
                     reg_name(start) + ")");
  }
  if (rx) rx[0] = 0;
  for (std::size_t k = 1; k < len; ++k) {
    const auto r = static_cast<std::uint8_t>(start + k - 1);
    const bool fast_ok = is_read && r >= reg::kIntStatus && r <= reg::kExtSensData23;
    if (clock_hz > kSpiSlowMaxHz && !fast_ok) {
      throw ModelError("mpu9250 model: SPI " + std::string(is_read ? "read" : "write") + " of " +
                       reg_name(r) + " at " + std::to_string(clock_hz) +
                       " Hz (1 MHz for all but the sensor and interrupt registers)");
    }
    if (r > 0x7F) throw ModelError("mpu9250 model: SPI access runs past register 0x7f");
    if (is_read) {
      const std::uint8_t v = read_reg(r);
      if (rx) rx[k] = v;
    } else {
      write_reg(r, tx ? tx[k] : 0);
      if (rx) rx[k] = 0;
    }
  }
  return hal::Status::kOk;
}

hal::Status Mpu9250Model::i2c_write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) {
  return i2c_write_read(addr7, data, len, nullptr, 0);
}

hal::Status Mpu9250Model::i2c_read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) {
  (void)addr7;
  (void)data;
  (void)len;
  throw ModelError(
      "mpu9250 model: I2C read without a register address first (the driver uses write-read)");
}

hal::Status Mpu9250Model::i2c_write_read(std::uint8_t addr7, const std::uint8_t* wdata,
                                         std::size_t wlen, std::uint8_t* rdata, std::size_t rlen) {
  if (faults_.timeout) return hal::Status::kTimeout;
  if (faults_.nack) return hal::Status::kNack;
  const bool to_mpu = addr7 == mpu_addr && !(regs_[reg::kUserCtrl] & bits::kUserI2cIfDis);
  const bool to_ak = addr7 == ak::kI2cAddr && bypass_open();
  if (!to_mpu && !to_ak) return hal::Status::kNack;
  if (wlen == 0) throw ModelError("mpu9250 model: I2C transaction without a register address");
  const std::uint8_t start = wdata[0];
  for (std::size_t k = 1; k < wlen; ++k) {
    const auto r = static_cast<std::uint8_t>(start + k - 1);
    if (to_mpu)
      write_reg(r, wdata[k]);
    else
      ak_write_reg(r, wdata[k]);
  }
  for (std::size_t k = 0; k < rlen; ++k) {
    const auto r = static_cast<std::uint8_t>(start + k);
    rdata[k] = to_mpu ? read_reg(r) : ak_read_reg(r);
  }
  return hal::Status::kOk;
}

}  // namespace bracelet::hostsim::devices
