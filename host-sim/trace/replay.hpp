// The replay backend (hal/replay/include/bracelet/hal/replay/replay.hpp) under host-sim's name,
// hostsim::trace::Replay.
#pragma once

#include "bracelet/hal/replay/replay.hpp"
#include "trace/trace.hpp"
