// A DW1000's own 63.9 GHz time base against the simulation's true time: offset, frequency error
// (ppm) and its drift. The 40-bit counter is floor(ticks(t)) mod 2^40.
#pragma once

#include <cmath>
#include <cstdint>

#include "bracelet/dw1000/timestamp.hpp"

namespace bracelet::hostsim::radio {

struct ClockParams {
  double offset_ppm = 0.0;       ///< frequency error [ppm], + runs fast
  double drift_ppm_per_s = 0.0;  ///< rate of change of the frequency error [ppm/s]
  double start_ticks = 0.0;      ///< counter value at t = 0 [ticks] (any phase, wraps at 2^40)
};

class DeviceClock {
 public:
  explicit DeviceClock(const ClockParams& p = {}) : p_(p) {}

  /// Unwrapped counter value at true time t [s].
  double ticks(double t_s) const {
    return p_.start_ticks + dw1000::kTickHz * (t_s * (1.0 + 1e-6 * p_.offset_ppm) +
                                               0.5e-6 * p_.drift_ppm_per_s * t_s * t_s);
  }
  /// True time [s] at which the unwrapped counter reads `ticks` (Newton on ticks(t)).
  double time_at(double ticks_value, double t_guess_s) const {
    double t = t_guess_s;
    for (int i = 0; i < 4; ++i) {
      const double rate =
          dw1000::kTickHz * (1.0 + 1e-6 * p_.offset_ppm + 1e-6 * p_.drift_ppm_per_s * t);
      t -= (ticks(t) - ticks_value) / rate;
    }
    return t;
  }
  /// The 40-bit register value at t.
  std::uint64_t counter(double t_s) const {
    return static_cast<std::uint64_t>(std::floor(ticks(t_s))) & dw1000::kTsMask;
  }
  const ClockParams& params() const { return p_; }

 private:
  ClockParams p_;
};

}  // namespace bracelet::hostsim::radio
