// DW1000 register map: the register file ids, sub-addresses, lengths and bits this driver uses,
// from the Decawave DW1000 User Manual (v2.x, section 7 "Register map"). Shared by the driver and
// by host-sim's register-level model of the chip, so that both read the same facts.
#pragma once

#include <cstdint>

namespace bracelet::dw1000::reg {

// ---- SPI transaction header (User Manual 2.2.1.2)
// --------------------------------------------------- Octet 0: bit 7 = 1 write / 0 read, bit 6 = 1
// a sub-index follows, bits 5..0 register file id. Octet 1 (if bit 6): bit 7 = 1 an extended
// address octet follows, bits 6..0 sub-address bits 6..0. Octet 2 (if extended): sub-address
// bits 14..7. Sub-addresses are thus 15 bits (0..32767).
constexpr std::uint8_t kHeaderWrite = 0x80;
constexpr std::uint8_t kHeaderSubIndex = 0x40;
constexpr std::uint8_t kHeaderExtended = 0x80;
constexpr std::uint8_t kFileIdMask = 0x3F;
constexpr std::uint16_t kMaxSubAddress = 0x7FFF;

// ---- Register files (id, length in octets)
// ----------------------------------------------------------
constexpr std::uint8_t kDevId = 0x00;                  ///< 4: device identifier
constexpr std::uint32_t kDevIdExpected = 0xDECA0130u;  ///< RIDTAG 0xDECA, model 0x01, ver 3, rev 0
constexpr std::uint8_t kEui = 0x01;                    ///< 8: extended unique identifier
constexpr std::uint8_t kPanAdr = 0x03;                 ///< 4: short address [15:0], PAN id [31:16]
constexpr std::uint8_t kSysCfg = 0x04;                 ///< 4: system configuration
constexpr std::uint8_t kSysTime = 0x06;   ///< 5: system time counter (40 bit, 15.65 ps ticks)
constexpr std::uint8_t kTxFctrl = 0x08;   ///< 5: transmit frame control
constexpr std::uint8_t kTxBuffer = 0x09;  ///< 1024: transmit data buffer
constexpr std::uint8_t kDxTime = 0x0A;    ///< 5: delayed send or receive time (40 bit)
constexpr std::uint8_t kRxFwto = 0x0C;   ///< 2: receive frame wait timeout (units of 512/499.2 MHz)
constexpr std::uint8_t kSysCtrl = 0x0D;  ///< 4: system control
constexpr std::uint8_t kSysMask = 0x0E;  ///< 4: system event mask (same bits as SYS_STATUS)
constexpr std::uint8_t kSysStatus = 0x0F;  ///< 5: system event status, write 1 to clear
constexpr std::uint8_t kRxFinfo = 0x10;    ///< 4: RX frame information
constexpr std::uint8_t kRxBuffer = 0x11;   ///< 1024: receive data buffer
constexpr std::uint8_t kRxFqual = 0x12;    ///< 8: RX frame quality
constexpr std::uint8_t kRxTime =
    0x15;  ///< 14: RX_STAMP [0..4], FP_INDEX, FP_AMPL1, RX_RAWST [9..13]
constexpr std::uint8_t kTxTime = 0x17;    ///< 10: TX_STAMP [0..4], TX_RAWST [5..9]
constexpr std::uint8_t kTxAntd = 0x18;    ///< 2: TX antenna delay (ticks)
constexpr std::uint8_t kTxPower = 0x1E;   ///< 4: TX power control
constexpr std::uint8_t kChanCtrl = 0x1F;  ///< 4: channel control
constexpr std::uint8_t kAgcCtrl = 0x23;   ///< 33: automatic gain control
constexpr std::uint8_t kDrxConf = 0x27;   ///< 44: digital receiver configuration
constexpr std::uint8_t kRfConf = 0x28;    ///< 58: analog RF configuration
constexpr std::uint8_t kTxCal = 0x2A;     ///< 52: transmitter calibration
constexpr std::uint8_t kFsCtrl = 0x2B;    ///< 21: frequency synthesiser control
constexpr std::uint8_t kOtpIf = 0x2D;     ///< 18: OTP memory interface
constexpr std::uint8_t kLdeIf = 0x2E;     ///< leading edge detection interface (sparse, to 0x2806)
constexpr std::uint8_t kPmsc = 0x36;      ///< 48: power management and system control

// ---- Sub-addresses
// ------------------------------------------------------------------------------------
constexpr std::uint16_t kRxTimeRawOffset = 9;  ///< RX_RAWST within RX_TIME
constexpr std::uint16_t kTxTimeRawOffset = 5;  ///< TX_RAWST within TX_TIME
constexpr std::uint16_t kAgcTune1 = 0x04;      ///< 2
constexpr std::uint16_t kAgcTune2 = 0x0C;      ///< 4
constexpr std::uint16_t kAgcTune3 = 0x12;      ///< 2
constexpr std::uint16_t kDrxTune0b = 0x02;     ///< 2
constexpr std::uint16_t kDrxTune1a = 0x04;     ///< 2
constexpr std::uint16_t kDrxTune1b = 0x06;     ///< 2
constexpr std::uint16_t kDrxTune2 = 0x08;      ///< 4
constexpr std::uint16_t kDrxSfdToc = 0x20;     ///< 2: SFD detection timeout (symbols)
constexpr std::uint16_t kDrxPreToc = 0x24;     ///< 2: preamble detection timeout (PACs), 0 = off
constexpr std::uint16_t kDrxTune4h = 0x26;     ///< 2
constexpr std::uint16_t kRfRxCtrlH = 0x0B;     ///< 1
constexpr std::uint16_t kRfTxCtrl = 0x0C;      ///< 4
constexpr std::uint16_t kTcPgDelay = 0x0B;     ///< 1
constexpr std::uint16_t kFsPllCfg = 0x07;      ///< 4
constexpr std::uint16_t kFsPllTune = 0x0B;     ///< 1
constexpr std::uint16_t kOtpCtrl = 0x06;       ///< 2
constexpr std::uint16_t kLdeCfg1 = 0x0806;     ///< 1
constexpr std::uint16_t kLdeRxAntd = 0x1804;   ///< 2: RX antenna delay (ticks)
constexpr std::uint16_t kLdeCfg2 = 0x1806;     ///< 2
constexpr std::uint16_t kLdeRepc = 0x2804;     ///< 2
constexpr std::uint16_t kPmscCtrl0 = 0x00;     ///< 4
constexpr std::uint16_t kPmscCtrl0SoftReset = 0x03;  ///< octet 3 of PMSC_CTRL0: SOFTRESET [31:28]

constexpr std::uint8_t kSoftResetAll = 0x00;    ///< SOFTRESET = 0000: reset HIF, TX, RX, PMSC
constexpr std::uint8_t kSoftResetRx = 0xE0;     ///< SOFTRESET = 1110: receiver only
constexpr std::uint8_t kSoftResetClear = 0xF0;  ///< SOFTRESET = 1111: out of reset
constexpr std::uint16_t kOtpCtrlLdeLoad = 0x8000;

// ---- SYS_CFG bits
// ---------------------------------------------------------------------------------------
constexpr std::uint32_t kSysCfgHirqPol = 1u << 9;   ///< IRQ line active high
constexpr std::uint32_t kSysCfgDisDrxb = 1u << 12;  ///< double buffering disabled
constexpr std::uint32_t kSysCfgRxwtoe = 1u << 28;   ///< receive wait timeout enable
constexpr std::uint32_t kSysCfgDefault = 0x00001200u;

// ---- SYS_CTRL bits
// --------------------------------------------------------------------------------------
constexpr std::uint32_t kSysCtrlTxStrt = 1u << 1;
constexpr std::uint32_t kSysCtrlTxDlys = 1u << 2;
constexpr std::uint32_t kSysCtrlTrxOff = 1u << 6;
constexpr std::uint32_t kSysCtrlWait4Resp = 1u << 7;
constexpr std::uint32_t kSysCtrlRxEnab = 1u << 8;

// ---- SYS_STATUS / SYS_MASK bits (40-bit register; only the low 32 bits are masked)
// --------------------
constexpr std::uint64_t kStatusIrqs = 1ull << 0;
constexpr std::uint64_t kStatusTxFrb = 1ull << 4;
constexpr std::uint64_t kStatusTxPrs = 1ull << 5;
constexpr std::uint64_t kStatusTxPhs = 1ull << 6;
constexpr std::uint64_t kStatusTxFrs = 1ull << 7;   ///< transmit frame sent
constexpr std::uint64_t kStatusRxPrd = 1ull << 8;   ///< preamble detected
constexpr std::uint64_t kStatusRxSfdd = 1ull << 9;  ///< SFD detected
constexpr std::uint64_t kStatusLdeDone = 1ull << 10;
constexpr std::uint64_t kStatusRxPhd = 1ull << 11;   ///< PHY header detected
constexpr std::uint64_t kStatusRxPhe = 1ull << 12;   ///< PHY header error
constexpr std::uint64_t kStatusRxDfr = 1ull << 13;   ///< data frame ready
constexpr std::uint64_t kStatusRxFcg = 1ull << 14;   ///< FCS good
constexpr std::uint64_t kStatusRxFce = 1ull << 15;   ///< FCS (CRC) error
constexpr std::uint64_t kStatusRxRfsl = 1ull << 16;  ///< Reed-Solomon frame sync loss
constexpr std::uint64_t kStatusRxRfto = 1ull << 17;  ///< frame wait timeout
constexpr std::uint64_t kStatusLdeErr = 1ull << 18;
constexpr std::uint64_t kStatusRxOvrr = 1ull << 20;   ///< receiver overrun
constexpr std::uint64_t kStatusRxPto = 1ull << 21;    ///< preamble detection timeout
constexpr std::uint64_t kStatusRxSfdTo = 1ull << 26;  ///< SFD timeout
constexpr std::uint64_t kStatusHpdWarn = 1ull
                                         << 27;  ///< half period delay warning (late delayed TX)
constexpr std::uint64_t kStatusTxBerr = 1ull << 28;

constexpr std::uint64_t kStatusAllTx = kStatusTxFrb | kStatusTxPrs | kStatusTxPhs | kStatusTxFrs;
constexpr std::uint64_t kStatusAllRxGood =
    kStatusRxPrd | kStatusRxSfdd | kStatusLdeDone | kStatusRxPhd | kStatusRxDfr | kStatusRxFcg;
constexpr std::uint64_t kStatusAllRxErr =
    kStatusRxPhe | kStatusRxFce | kStatusRxRfsl | kStatusRxOvrr | kStatusRxSfdTo | kStatusLdeErr;
constexpr std::uint64_t kStatusAllRxTo = kStatusRxRfto | kStatusRxPto;

// ---- TX_FCTRL fields
// ------------------------------------------------------------------------------------
constexpr unsigned kTxFctrlTxbrShift = 13;      ///< 00 110 kbps, 01 850 kbps, 10 6.8 Mbps
constexpr std::uint32_t kTxFctrlTr = 1u << 15;  ///< ranging bit in the PHR
constexpr unsigned kTxFctrlTxprfShift = 16;     ///< 01 16 MHz, 10 64 MHz
constexpr unsigned kTxFctrlTxpsrShift = 18;     ///< TXPSR (2 bits) and PE (2 bits): preamble length
constexpr std::uint32_t kTxFctrlTflenMask = 0x3FFu;  ///< TFLEN + TFLE, frame length incl. FCS

// ---- CHAN_CTRL fields
// ------------------------------------------------------------------------------------
constexpr unsigned kChanCtrlRxChanShift = 4;
constexpr unsigned kChanCtrlRxPrfShift = 18;
constexpr unsigned kChanCtrlTxPcodeShift = 22;
constexpr unsigned kChanCtrlRxPcodeShift = 27;

// ---- RX_FINFO fields
// -------------------------------------------------------------------------------------
constexpr std::uint32_t kRxFinfoLenMask = 0x3FFu;  ///< RXFLEN + RXFLE, frame length incl. FCS

}  // namespace bracelet::dw1000::reg
