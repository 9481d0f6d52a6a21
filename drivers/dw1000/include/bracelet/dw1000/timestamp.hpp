// DW1000 time base: 40-bit counters of 1 / (128 * 499.2 MHz) = 15.65 ps ticks, which wrap every
// 2^40 ticks = 17.21 s, and the delayed-TX granularity (the low 9 bits of DX_TIME are ignored, so a
// delayed frame leaves on a 512-tick = 8.01 ns grid). Pure functions, shared by driver, roles and
// model.
#pragma once

#include <cstdint>

namespace bracelet::dw1000 {

constexpr double kTickHz = 128.0 * 499.2e6;          ///< 63.8976 GHz
constexpr double kTickS = 1.0 / kTickHz;             ///< 15.65 ps
constexpr double kSpeedOfLightMps = 299702547.0;     ///< in air (Decawave's value)
constexpr std::uint64_t kTsMask = (1ull << 40) - 1;  ///< 40-bit counter
constexpr std::uint64_t kDxTimeIgnoredMask = 0x1FF;  ///< DX_TIME bits 8..0 are ignored by the chip
constexpr std::uint64_t kTicksPerUs = 63898;         ///< floor(63.8976e3): for coarse windows only

/// a + b on the 40-bit counter.
constexpr std::uint64_t ts_add(std::uint64_t a, std::uint64_t b) {
  return (a + b) & kTsMask;
}

/// later - earlier on the 40-bit counter, wrap-around handled: correct for intervals below 2^40
/// ticks.
constexpr std::uint64_t ts_diff(std::uint64_t later, std::uint64_t earlier) {
  return (later - earlier) & kTsMask;
}

/// The TX timestamp a delayed transmission at `dx_time` will carry: the chip ignores the low 9 bits
/// of DX_TIME and adds the TX antenna delay (User Manual 3.3, "delayed transmission").
constexpr std::uint64_t delayed_tx_stamp(std::uint64_t dx_time, std::uint16_t tx_antenna_delay) {
  return ts_add(dx_time & ~kDxTimeIgnoredMask & kTsMask, tx_antenna_delay);
}

/// Microseconds to ticks (rounded to nearest).
constexpr std::uint64_t us_to_ticks(double us) {
  return static_cast<std::uint64_t>(us * 1e-6 * kTickHz + 0.5);
}

/// Ticks (a signed interval) to metres of one-way flight.
constexpr double ticks_to_m(double ticks) {
  return ticks * kTickS * kSpeedOfLightMps;
}

}  // namespace bracelet::dw1000
