// Range sources for the UWB commands: how a recorded or simulated true range reaches the filter.
#pragma once

#include <string>

#include "uwb/uwb_run.hpp"

namespace bracelet::hostsim {

/// The DS-TWR source: the range played through the virtual anchors and the tag's DS-TWR
/// computation (host-sim/radio). False with `why` set when that path is not available.
bool make_ds_twr_source(UwbRangeSourceFn& out, std::string& why);

}  // namespace bracelet::hostsim
