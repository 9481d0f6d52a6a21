#include "io/cli.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

namespace bracelet::hostsim {

namespace {
bool starts_blank(const char* s) {
  return s == nullptr || *s == '\0' || std::isspace(static_cast<unsigned char>(*s)) != 0;
}
}  // namespace

bool parse_number(const char* s, double& out) {
  if (starts_blank(s)) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || !std::isfinite(v) || errno == ERANGE) return false;
  out = v;
  return true;
}

bool parse_integer(const char* s, long& out) {
  if (starts_blank(s)) return false;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s, &end, 10);
  if (end == s || *end != '\0' || errno == ERANGE) return false;
  out = v;
  return true;
}

bool parse_u64(const char* s, std::uint64_t& out) {
  if (starts_blank(s)) return false;
  for (const char* c = s; *c != '\0'; ++c)
    if (*c < '0' || *c > '9') return false;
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
  const std::string text(s);
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? comma : comma - start);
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

}  // namespace bracelet::hostsim
