// Strict numbers for command-line options and NAME=VALUE settings (and every other number host-sim
// reads from text): hal/text's (bracelet/hal/text/number.hpp), shared with the `bracelet` program,
// under host-sim's names. The whole text is the number, decimal, finite, in range; the callers
// name the option and the text in their error messages.
#pragma once

#include "bracelet/hal/text/number.hpp"

namespace bracelet::hostsim {
using ::bracelet::hal::text::parse_integer;
using ::bracelet::hal::text::parse_number;
using ::bracelet::hal::text::parse_u64;
using ::bracelet::hal::text::parse_u64_list;
using ::bracelet::hal::text::parse_uint_dec_or_hex;
}  // namespace bracelet::hostsim
