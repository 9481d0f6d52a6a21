// A hal::Link that sends every record as one UDP datagram to HOST:PORT, never blocking: the
// socket is non-blocking, and a record the kernel cannot take now (a full send buffer), or one
// the receiver refused (nobody listening: ECONNREFUSED from the ICMP reply), is dropped and
// counted; write() still succeeds, so the loop never sees a network loss as its own fault. Any
// Linux (no libgpiod needed): library bracelet_hal_udp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "bracelet/hal/interfaces.hpp"

namespace bracelet::hal::linux_backend {

struct UdpCounters {
  std::uint64_t sent = 0;     ///< datagrams the kernel took
  std::uint64_t dropped = 0;  ///< not taken: send buffer full (EAGAIN, ENOBUFS)
  std::uint64_t refused = 0;  ///< the receiver's port was closed (ECONNREFUSED)
  std::uint64_t failed = 0;   ///< any other error (EMSGSIZE, ...); last_errno() says which
};

class UdpLink : public Link {
 public:
  UdpLink() = default;
  ~UdpLink() override;
  UdpLink(const UdpLink&) = delete;
  UdpLink& operator=(const UdpLink&) = delete;

  /// Resolves `host` (a name or an address, IPv4 or IPv6) and connects a datagram socket to
  /// host:port. `send_buffer_bytes` > 0 sets SO_SNDBUF (tests use a small one). False with
  /// `error` naming host:port and the reason.
  bool open(const std::string& host, std::uint16_t port, std::string& error,
            int send_buffer_bytes = 0);
  bool is_open() const { return fd_ >= 0; }
  /// One datagram; kOk also when it was dropped (counters()), kNotOpen before open().
  Status write(const std::uint8_t* data, std::size_t len) override;
  const UdpCounters& counters() const { return counters_; }
  int last_errno() const { return last_errno_; }

 private:
  int fd_ = -1;
  UdpCounters counters_;
  int last_errno_ = 0;
};

}  // namespace bracelet::hal::linux_backend
