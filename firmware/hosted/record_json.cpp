#include "bracelet/hosted/record_json.hpp"

#include <cstdio>

#include "bracelet/app/arm_node.hpp"

namespace bracelet::hosted {

namespace {

template <std::size_t N>
void floats(std::string& s, const char* key, const float (&v)[N]) {
  char b[32];
  s += "\"";
  s += key;
  s += "\":[";
  for (std::size_t i = 0; i < N; ++i) {
    std::snprintf(b, sizeof b, "%s%.7g", i ? "," : "", static_cast<double>(v[i]));
    s += b;
  }
  s += "]";
}

}  // namespace

std::string node_record_json(const app::NodeRecord& r, std::uint64_t seq) {
  char b[200];
  std::snprintf(
      b, sizeof b,
      "{\"v\":%d,\"kind\":\"arm\",\"seq\":%llu,\"tick\":%u,\"t_us\":%llu,\"method\":\"%s\","
      "\"units\":%u,\"flags\":%u",
      kRecordJsonVersion, static_cast<unsigned long long>(seq), static_cast<unsigned>(r.tick),
      static_cast<unsigned long long>(r.t_us),
      app::to_string(static_cast<app::ArmMethod>(r.method)), static_cast<unsigned>(r.units),
      static_cast<unsigned>(r.flags));
  std::string s = b;
  for (unsigned u = 0; u < r.units && u < 2; ++u) {
    const app::UnitRecord& x = r.unit[u];
    s += u == 0 ? ",\"ua\":{" : ",\"fa\":{";
    floats(s, "q", x.q_nav_body);
    s += ",";
    floats(s, "p_m", x.p_nav_m);
    s += ",";
    floats(s, "p_var_m2", x.p_var_m2);
    std::snprintf(b, sizeof b, ",\"flags\":%u}", static_cast<unsigned>(x.flags));
    s += b;
  }
  s += "}\n";
  return s;
}

bool parse_host_port(const std::string& s, std::string& host, std::uint16_t& port) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size() || colon + 6 < s.size()) {
    return false;
  }
  unsigned long p = 0;
  for (std::size_t i = colon + 1; i < s.size(); ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    p = p * 10 + static_cast<unsigned long>(s[i] - '0');
  }
  if (p == 0 || p > 65535) return false;
  host = s.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  port = static_cast<std::uint16_t>(p);
  return true;
}

std::string imu_record_json(std::uint64_t seq, std::uint64_t tick, std::uint64_t t_us,
                            const double (&q)[4]) {
  char b[240];
  std::snprintf(b, sizeof b,
                "{\"v\":%d,\"kind\":\"imu\",\"seq\":%llu,\"tick\":%llu,\"t_us\":%llu,"
                "\"q\":[%.9g,%.9g,%.9g,%.9g]}\n",
                kRecordJsonVersion, static_cast<unsigned long long>(seq),
                static_cast<unsigned long long>(tick), static_cast<unsigned long long>(t_us), q[0],
                q[1], q[2], q[3]);
  return b;
}

}  // namespace bracelet::hosted
