// MPU-9250 and AK8963 register facts used by the driver and the virtual device (host-sim).
// Sources: InvenSense "MPU-9250 Register Map and Descriptions" RM-MPU-9250A-00 rev 1.6 and
// "MPU-9250 Product Specification" PS-MPU-9250A-01 rev 1.1 (sensitivities, start-up times); AKM
// AK8963 datasheet (register map, sensitivity adjustment, 16-bit output).
#pragma once

#include <cstdint>

namespace bracelet::drivers::mpu9250 {

namespace reg {
// MPU-9250 (decimal register number in the register map in brackets).
inline constexpr std::uint8_t kSmplrtDiv = 0x19;     // [25] sample rate = internal / (1 + div)
inline constexpr std::uint8_t kConfig = 0x1A;        // [26] DLPF_CFG bits 2:0
inline constexpr std::uint8_t kGyroConfig = 0x1B;    // [27] GYRO_FS_SEL bits 4:3, FCHOICE_B 1:0
inline constexpr std::uint8_t kAccelConfig = 0x1C;   // [28] ACCEL_FS_SEL bits 4:3
inline constexpr std::uint8_t kAccelConfig2 = 0x1D;  // [29] A_DLPFCFG bits 2:0, ACCEL_FCHOICE_B 3
inline constexpr std::uint8_t kI2cMstCtrl = 0x24;    // [36] I2C_MST_CLK bits 3:0
inline constexpr std::uint8_t kI2cSlv0Addr = 0x25;   // [37] bit 7: read, bits 6:0 address
inline constexpr std::uint8_t kI2cSlv0Reg = 0x26;    // [38]
inline constexpr std::uint8_t kI2cSlv0Ctrl = 0x27;   // [39] EN bit 7, LENG bits 3:0
inline constexpr std::uint8_t kIntPinCfg = 0x37;     // [55] BYPASS_EN bit 1, LATCH_INT_EN 5
inline constexpr std::uint8_t kIntEnable = 0x38;     // [56] RAW_RDY_EN bit 0
inline constexpr std::uint8_t kIntStatus = 0x3A;     // [58] RAW_DATA_RDY_INT bit 0, cleared on read
inline constexpr std::uint8_t kAccelXoutH = 0x3B;    // [59] .. ACCEL_ZOUT_L [64], big endian
inline constexpr std::uint8_t kTempOutH = 0x41;      // [65] .. [66]
inline constexpr std::uint8_t kGyroXoutH = 0x43;     // [67] .. GYRO_ZOUT_L [72]
inline constexpr std::uint8_t kExtSensData00 = 0x49;  // [73] .. EXT_SENS_DATA_23 [96]
inline constexpr std::uint8_t kExtSensData23 = 0x60;
inline constexpr std::uint8_t kI2cSlv0Do = 0x63;  // [99]
inline constexpr std::uint8_t kUserCtrl = 0x6A;   // [106] I2C_MST_EN bit 5, I2C_IF_DIS bit 4
inline constexpr std::uint8_t kPwrMgmt1 = 0x6B;   // [107] H_RESET bit 7, SLEEP 6, CLKSEL 2:0
inline constexpr std::uint8_t kPwrMgmt2 = 0x6C;   // [108] sensor disables
inline constexpr std::uint8_t kWhoAmI = 0x75;     // [117]
}  // namespace reg

namespace bits {
inline constexpr std::uint8_t kSpiRead = 0x80;  // SPI address byte: bit 7 set = read
inline constexpr std::uint8_t kPwr1HReset = 0x80;
inline constexpr std::uint8_t kPwr1Sleep = 0x40;
inline constexpr std::uint8_t kPwr1ClkAuto = 0x01;  // CLKSEL = 1: PLL when ready, else 20 MHz
inline constexpr std::uint8_t kUserI2cMstEn = 0x20;
inline constexpr std::uint8_t kUserI2cIfDis = 0x10;
inline constexpr std::uint8_t kIntPinBypassEn = 0x02;
inline constexpr std::uint8_t kIntPinLatchIntEn = 0x20;  // INT pin held until INT_STATUS is read
inline constexpr std::uint8_t kIntRawRdyEn = 0x01;
inline constexpr std::uint8_t kIntStatusRawDataRdy = 0x01;
inline constexpr std::uint8_t kSlvRead = 0x80;  // I2C_SLVx_ADDR bit 7
inline constexpr std::uint8_t kSlvEn = 0x80;    // I2C_SLVx_CTRL bit 7
inline constexpr std::uint8_t kSlvLenMask = 0x0F;
inline constexpr std::uint8_t kI2cMstClk400k = 0x0D;  // I2C_MST_CLK = 13: 400 kHz
}  // namespace bits

/// WHO_AM_I values accepted: MPU-9250 and MPU-9255 (same register map for what the driver uses).
inline constexpr std::uint8_t kWhoAmIMpu9250 = 0x71;
inline constexpr std::uint8_t kWhoAmIMpu9255 = 0x73;
/// 7-bit I2C address with AD0 low (0x69 with AD0 high).
inline constexpr std::uint8_t kMpuI2cAddr = 0x68;

namespace ak {
inline constexpr std::uint8_t kI2cAddr = 0x0C;  // AK8963 7-bit address
inline constexpr std::uint8_t kWia = 0x00;      // device ID, reads 0x48
inline constexpr std::uint8_t kSt1 = 0x02;      // DRDY bit 0, DOR bit 1
inline constexpr std::uint8_t kHxl = 0x03;      // HXL..HZH 0x03..0x08, little endian
inline constexpr std::uint8_t kSt2 = 0x09;      // HOFL bit 3, BITM bit 4; reading it ends a read
inline constexpr std::uint8_t kCntl1 = 0x0A;    // MODE bits 3:0, BIT (16-bit) bit 4
inline constexpr std::uint8_t kCntl2 = 0x0B;    // SRST bit 0
inline constexpr std::uint8_t kAsax = 0x10;     // ASAX, ASAY, ASAZ 0x10..0x12 (fuse ROM)
inline constexpr std::uint8_t kWiaValue = 0x48;
inline constexpr std::uint8_t kSt1Drdy = 0x01;
inline constexpr std::uint8_t kSt2Hofl = 0x08;
inline constexpr std::uint8_t kSt2Bitm = 0x10;
inline constexpr std::uint8_t kModePowerDown = 0x00;
inline constexpr std::uint8_t kModeContinuous2 = 0x06;  // 100 Hz
inline constexpr std::uint8_t kModeFuseRom = 0x0F;
inline constexpr std::uint8_t kBit16 = 0x10;
inline constexpr std::uint8_t kCntl2Srst = 0x01;
/// 16-bit output sensitivity: 0.15 uT per LSB.
inline constexpr float kUtPerLsb16 = 0.15f;
}  // namespace ak

/// Burst read per tick: INT_STATUS (1), ACCEL (6), TEMP (2), GYRO (6), then the 8 AK8963 bytes
/// ST1..ST2 that the I2C master (SLV0) copies into EXT_SENS_DATA_00..07: 23 bytes from INT_STATUS.
inline constexpr std::uint8_t kMagBytes = 8;  // ST1, HXL..HZH, ST2
inline constexpr std::uint8_t kImuBurstBytes = 15;
inline constexpr std::uint8_t kBurstBytes = kImuBurstBytes + kMagBytes;

/// Temperature: T_degC = TEMP_OUT / 333.87 + 21 (product specification, section 3.4.2).
inline constexpr float kTempLsbPerDegC = 333.87f;
inline constexpr float kTempOffsetDegC = 21.0f;

}  // namespace bracelet::drivers::mpu9250
