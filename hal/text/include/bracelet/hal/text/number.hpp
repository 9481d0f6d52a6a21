// Strict numbers for text read from outside: command-line options, configuration files, CSV and
// JSON fields, trace headers. The whole text is the number (no blank, no trailing characters, no
// sign where none is allowed), finite and in range; decimal only unless hex is asked for by name.
// strtod alone takes "0x10" (16), "inf", "nan", " 5" and "5abc" (with an end pointer); strtoul
// with base 0 reads "017" as octal 15. The callers name the field and the text in their messages.
#pragma once

#include <cstdint>
#include <vector>

namespace bracelet::hal::text {

/// A finite decimal number that is all of s: [+-] digits [. [digits]] [(e|E) [+-] digits], or
/// [+-] . digits [...]. No hex, no "inf"/"nan" words, no blanks.
bool parse_number(const char* s, double& out);
/// A base-10 integer, optionally signed, that is all of s and fits a long.
bool parse_integer(const char* s, long& out);
/// Decimal digits only (no sign), fitting 64 bits: a seed or a count.
bool parse_u64(const char* s, std::uint64_t& out);
/// A comma list of parse_u64 items ("1,2,3"), none empty, at least one, each fitting a long.
bool parse_u64_list(const char* s, std::vector<long>& out);
/// An unsigned integer <= max written in decimal without leading zeros ("0", "17") or in hex with
/// a 0x prefix ("0x0A01"). "017" is refused: read as octal by C, as 17 by people.
bool parse_uint_dec_or_hex(const char* s, std::uint64_t max, std::uint64_t& out);

}  // namespace bracelet::hal::text
