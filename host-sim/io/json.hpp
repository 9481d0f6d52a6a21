// The JSON value of firmware/hosted (bracelet/hosted/json.hpp), under host-sim's name. Its parser
// is strict RFC 8259 (see that header); files are read bounded (hal/text).
#pragma once

#include "bracelet/hosted/json.hpp"

namespace bracelet::hostsim {
using hosted::Json;
}  // namespace bracelet::hostsim
