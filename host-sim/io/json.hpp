// The JSON value of firmware/hosted (bracelet/hosted/json.hpp), under host-sim's name.
#pragma once

#include "bracelet/hosted/json.hpp"

namespace bracelet::hostsim {
using hosted::Json;
}  // namespace bracelet::hostsim
