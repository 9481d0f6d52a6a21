#include "uwb/range_source.hpp"

#include <array>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>

#if __has_include("radio/range_playback.hpp")
#include "radio/range_playback.hpp"
#define BRACELET_UWB_HAVE_PLAYBACK 1
#endif

namespace bracelet::hostsim {

bool make_ds_twr_source(UwbRangeSourceFn& out, std::string& why) {
  out = nullptr;
#ifdef BRACELET_UWB_HAVE_PLAYBACK
  std::shared_ptr<radio::RangePlayback> pb;
  try {
    pb = std::make_shared<radio::RangePlayback>();
  } catch (const std::exception& e) {
    why = std::string("the virtual radio failed to start: ") + e.what();
    return false;
  }
  // One DS-TWR exchange per recorded range: a round in which only that anchor answers (the
  // others' frames vanish), so each range keeps its own timestamp. The tag's driver computes the
  // range from the 40-bit timestamps of the virtual DW1000s.
  out = [pb](const RcvRange& r, double& range_out_m) {
    if (r.anchor < 0 || r.anchor >= 4) return false;
    std::array<double, 4> ranges;
    ranges.fill(std::numeric_limits<double>::quiet_NaN());
    ranges[static_cast<size_t>(r.anchor)] = r.range_m;
    const radio::PlayedRound round = pb->ranging_round_from_ranges(r.t_s, ranges);
    const radio::PlayedRange& p = round.ranges[static_cast<size_t>(r.anchor)];
    if (!p.valid || !std::isfinite(p.range_m)) return false;
    range_out_m = p.range_m;
    return true;
  };
  return true;
#else
  why =
      "the virtual radio's DS-TWR path (host-sim/radio) is not in this build; use --source direct";
  return false;
#endif
}

}  // namespace bracelet::hostsim
