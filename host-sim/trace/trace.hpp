// Bus-traffic traces in host-sim: the format, its reader and writer and the replay backend are
// hal/replay's (bracelet/hal/replay/trace.hpp, replay.hpp; format: hal/replay/TRACE_FORMAT.md),
// shared with the `bracelet` program; host-sim names them hostsim::trace::, beside its recording
// wrappers (trace/recording.hpp).
#pragma once

#include "bracelet/hal/replay/trace.hpp"

namespace bracelet::hostsim::trace {
using namespace ::bracelet::hal::replay;
}  // namespace bracelet::hostsim::trace
