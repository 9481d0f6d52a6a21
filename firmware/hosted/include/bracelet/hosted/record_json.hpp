// The node's records as JSON lines, the live output's text form (`[output] udp_format = json`,
// host-sim run-recording --udp; host-sim monitor reads them). One object per record, one line,
// no spaces, versioned by "v" (kRecordJsonVersion; a change of a field's meaning raises it, new
// fields do not):
//   arm loop: {"v":1,"kind":"arm","seq":S,"tick":N,"t_us":T,"method":"best","units":2,"flags":F,
//              "ua":{"q":[w,x,y,z],"p_m":[x,y,z],"p_var_m2":[x,y,z],"flags":F},"fa":{...}}
//   IMU loop: {"v":1,"kind":"imu","seq":S,"tick":N,"t_us":T,"q":[w,x,y,z]}
// seq: the record's number from 0 (a gap is a lost record); tick, t_us, flags, q, p_m, p_var_m2:
// the NodeRecord's fields (app/node_record.hpp; q_nav_body scalar first, navigation frame, m,
// m^2); units: 1 or 2 ("fa" only with 2); the IMU loop's tick is its tick count at the sample.
#pragma once

#include <cstdint>
#include <string>

#include "bracelet/app/node_record.hpp"

namespace bracelet::hosted {

inline constexpr int kRecordJsonVersion = 1;

/// One arm-loop record as a JSON line (with its trailing newline).
std::string node_record_json(const app::NodeRecord& r, std::uint64_t seq);
/// "HOST:PORT" of the live output (a name or address, then a port 1..65535; an IPv6 address in
/// brackets, "[::1]:9750"). False when it is not that.
bool parse_host_port(const std::string& s, std::string& host, std::uint16_t& port);

/// One IMU-loop sample as a JSON line (with its trailing newline); q scalar first.
std::string imu_record_json(std::uint64_t seq, std::uint64_t tick, std::uint64_t t_us,
                            const double (&q)[4]);

}  // namespace bracelet::hosted
