// Strict numbers for command-line options and NAME=VALUE settings: the whole text is the number
// (no blank, no sign where none is allowed, no trailing characters), finite, in range. The callers
// name the option and the text in their error messages.
#pragma once

#include <cstdint>
#include <vector>

namespace bracelet::hostsim {

/// A finite decimal number (strtod's syntax) that is all of s.
bool parse_number(const char* s, double& out);
/// A base-10 integer, optionally signed, that is all of s and fits a long.
bool parse_integer(const char* s, long& out);
/// Decimal digits only (no sign), fitting 64 bits: a seed or a count.
bool parse_u64(const char* s, std::uint64_t& out);
/// A comma list of parse_u64 items ("1,2,3"), none empty, at least one.
bool parse_u64_list(const char* s, std::vector<long>& out);

}  // namespace bracelet::hostsim
