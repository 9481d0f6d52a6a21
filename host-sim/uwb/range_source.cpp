#include "uwb/range_source.hpp"

namespace bracelet::hostsim {

bool make_ds_twr_source(UwbRangeSourceFn& out, std::string& why) {
  out = nullptr;
  why =
      "the virtual radio's DS-TWR path (host-sim/radio) is not available yet; use --source direct";
  return false;
}

}  // namespace bracelet::hostsim
