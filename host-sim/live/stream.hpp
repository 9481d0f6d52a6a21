// host-sim run-recording --udp HOST:PORT: the node's records sent as its live output
// (`[output] udp`) would send them, after the run (the node runner keeps its link), paced at the
// records' own times unless told not to: one datagram per record, JSON lines
// (hosted/record_json.hpp) or binary NodeRecords, through hal/linux's non-blocking UDP link.
#pragma once

#include <string>
#include <vector>

#include "bracelet/app/node_record.hpp"
#include "bracelet/hal/linux/udp_link.hpp"

namespace bracelet::hostsim::live {

struct StreamOptions {
  std::string host;
  std::uint16_t port = 0;
  bool binary = false;
  bool paced = true;  ///< false: as fast as the link takes them (drops counted)
};

/// False with `error` when the destination cannot be resolved or connected.
bool stream_records(const std::vector<app::NodeRecord>& records, const StreamOptions& opt,
                    hal::linux_backend::UdpCounters& counters, std::string& error);

}  // namespace bracelet::hostsim::live
