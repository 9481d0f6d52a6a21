#include "bracelet/hal/linux/udp_link.hpp"

#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace bracelet::hal::linux_backend {

UdpLink::~UdpLink() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpLink::open(const std::string& host, std::uint16_t port, std::string& error,
                   int send_buffer_bytes) {
  const std::string where = host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const int rc = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res);
  if (rc != 0) {
    error = "UDP " + where + ": cannot resolve the host (" + gai_strerror(rc) + ")";
    return false;
  }
  int fd = -1;
  int err = 0;
  for (addrinfo* a = res; a; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      err = errno;
      continue;
    }
    if (send_buffer_bytes > 0) {
      ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &send_buffer_bytes, sizeof send_buffer_bytes);
    }
    if (::connect(fd, a->ai_addr, a->ai_addrlen) == 0) break;
    err = errno;
    ::close(fd);
    fd = -1;
  }
  freeaddrinfo(res);
  if (fd < 0) {
    error = "UDP " + where + ": " + std::strerror(err);
    return false;
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
  return true;
}

Status UdpLink::write(const std::uint8_t* data, std::size_t len) {
  if (fd_ < 0) return Status::kNotOpen;
  const ssize_t n = ::send(fd_, data, len, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(len)) {
    ++counters_.sent;
    return Status::kOk;
  }
  last_errno_ = n < 0 ? errno : EMSGSIZE;
  if (last_errno_ == EAGAIN || last_errno_ == EWOULDBLOCK || last_errno_ == ENOBUFS) {
    ++counters_.dropped;
  } else if (last_errno_ == ECONNREFUSED) {
    ++counters_.refused;
  } else {
    ++counters_.failed;
  }
  return Status::kOk;
}

}  // namespace bracelet::hal::linux_backend
