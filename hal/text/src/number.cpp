#include "bracelet/hal/text/number.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

namespace bracelet::hal::text {

namespace {

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

int hex_value(char c) {
  if (is_digit(c)) return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The decimal syntax of parse_number(), checked before strtod sees the text.
bool decimal_syntax(const char* s) {
  const char* p = s;
  if (*p == '+' || *p == '-') ++p;
  int mantissa_digits = 0;
  while (is_digit(*p)) ++p, ++mantissa_digits;
  if (*p == '.') {
    ++p;
    while (is_digit(*p)) ++p, ++mantissa_digits;
  }
  if (mantissa_digits == 0) return false;
  if (*p == 'e' || *p == 'E') {
    ++p;
    if (*p == '+' || *p == '-') ++p;
    if (!is_digit(*p)) return false;
    while (is_digit(*p)) ++p;
  }
  return *p == '\0';
}

bool all_digits(const char* s) {
  if (s == nullptr || *s == '\0') return false;
  for (const char* c = s; *c != '\0'; ++c)
    if (!is_digit(*c)) return false;
  return true;
}

}  // namespace

bool parse_number(const char* s, double& out) {
  if (s == nullptr || !decimal_syntax(s)) return false;
  errno = 0;
  const double v = std::strtod(s, nullptr);  // the syntax check makes strtod read all of s
  if (!std::isfinite(v) || errno == ERANGE) return false;
  out = v;
  return true;
}

bool parse_integer(const char* s, long& out) {
  if (s == nullptr) return false;
  const char* digits = (*s == '+' || *s == '-') ? s + 1 : s;
  if (!all_digits(digits)) return false;
  errno = 0;
  const long v = std::strtol(s, nullptr, 10);
  if (errno == ERANGE) return false;
  out = v;
  return true;
}

bool parse_u64(const char* s, std::uint64_t& out) {
  if (!all_digits(s)) return false;
  static_assert(sizeof(unsigned long long) == sizeof(std::uint64_t), "strtoull is 64 bits");
  errno = 0;
  const unsigned long long v = std::strtoull(s, nullptr, 10);  // digits only: all of s is read
  if (errno == ERANGE) return false;
  out = static_cast<std::uint64_t>(v);
  return true;
}

bool parse_u64_list(const char* s, std::vector<long>& out) {
  out.clear();
  if (s == nullptr) return false;
  const std::string list(s);
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = list.find(',', start);
    const std::string item = list.substr(start, comma == std::string::npos ? comma : comma - start);
    std::uint64_t v = 0;
    if (!parse_u64(item.c_str(), v) ||
        v > static_cast<std::uint64_t>(std::numeric_limits<long>::max()))
      return false;
    out.push_back(static_cast<long>(v));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return true;
}

bool parse_uint_dec_or_hex(const char* s, std::uint64_t max, std::uint64_t& out) {
  if (s == nullptr) return false;
  std::uint64_t v = 0;
  if (s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    const char* h = s + 2;
    if (*h == '\0') return false;
    for (; *h != '\0'; ++h) {
      const int d = hex_value(*h);
      if (d < 0 || v > (std::numeric_limits<std::uint64_t>::max() >> 4)) return false;
      v = (v << 4) | static_cast<std::uint64_t>(d);
    }
  } else {
    if (s[0] == '0' && s[1] != '\0') return false;  // a leading zero
    if (!parse_u64(s, v)) return false;
  }
  if (v > max) return false;
  out = v;
  return true;
}

}  // namespace bracelet::hal::text
