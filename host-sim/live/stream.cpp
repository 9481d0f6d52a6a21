#include "live/stream.hpp"

#include <chrono>
#include <thread>

#include "bracelet/hosted/record_json.hpp"

namespace bracelet::hostsim::live {

bool stream_records(const std::vector<app::NodeRecord>& records, const StreamOptions& opt,
                    hal::linux_backend::UdpCounters& counters, std::string& error) {
  hal::linux_backend::UdpLink link;
  if (!link.open(opt.host, opt.port, error)) return false;
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t seq = 0;
  for (const app::NodeRecord& r : records) {
    if (opt.paced) {
      const auto due = t0 + std::chrono::microseconds(r.t_us - records.front().t_us);
      std::this_thread::sleep_until(due);
    }
    if (opt.binary) {
      std::uint8_t b[app::kNodeRecordBytes];
      app::encode_node_record(r, b);
      link.write(b, sizeof b);
    } else {
      const std::string j = hosted::node_record_json(r, seq);
      link.write(reinterpret_cast<const std::uint8_t*>(j.data()), j.size());
    }
    ++seq;
  }
  counters = link.counters();
  return true;
}

}  // namespace bracelet::hostsim::live
