// Shared by the arm node tests: short simulated recordings (motion 1 of the `paper` profile, cut).
#pragma once

#include <cstring>
#include <map>
#include <utility>

#include "bracelet/app/node_record.hpp"
#include "sim/recording.hpp"
#include "sim/simulator.hpp"

namespace bracelet::hostsim::testing {

namespace app = bracelet::app;

/// The first `seconds` of a simulated motion (IMU, ranges and reference cut at that time).
inline Recording cut_recording(int motion, double seconds, std::uint64_t seed = 1) {
  static std::map<std::pair<int, std::uint64_t>, Recording> cache;
  auto it = cache.find({motion, seed});
  if (it == cache.end())
    it = cache
             .emplace(std::make_pair(motion, seed),
                      sim::simulate(sim::paper_profile(), motion, seed))
             .first;
  Recording r = it->second;
  auto cut = [seconds](auto& rows) {
    std::size_t n = 0;
    while (n < rows.size() && rows[n].t_s < seconds - 1e-9) ++n;
    rows.resize(n);
  };
  cut(r.imu_ua);
  cut(r.imu_fa);
  cut(r.uwb_ua);
  cut(r.uwb_fa);
  cut(r.reference);
  return r;
}

/// Two records are the same when their encoded bytes are (the structs have padding).
inline bool same_record(const app::NodeRecord& a, const app::NodeRecord& b) {
  std::uint8_t x[app::kNodeRecordBytes], y[app::kNodeRecordBytes];
  app::encode_node_record(a, x);
  app::encode_node_record(b, y);
  return std::memcmp(x, y, sizeof x) == 0;
}

}  // namespace bracelet::hostsim::testing
