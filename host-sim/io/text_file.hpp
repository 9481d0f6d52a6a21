// Whole-file text I/O, transparent to compression and bounded: hal/text's
// (bracelet/hal/text/text_file.hpp), shared with the `bracelet` program, under host-sim's names.
#pragma once

#include "bracelet/hal/text/text_file.hpp"

namespace bracelet::hostsim {
using ::bracelet::hal::text::kMaxTextBytes;
using ::bracelet::hal::text::read_text_file;
using ::bracelet::hal::text::write_text_file;
}  // namespace bracelet::hostsim
