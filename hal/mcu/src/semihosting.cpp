#include "bracelet/hal/mcu/semihosting.hpp"

namespace bracelet::hal::mcu::semihost {

namespace {

enum Op : std::uint32_t {
  kSysOpen = 0x01,
  kSysClose = 0x02,
  kSysWrite0 = 0x04,
  kSysWrite = 0x05,
  kSysRead = 0x06,
  kSysGetCmdline = 0x15,
  kSysExitExtended = 0x20,
};

std::uint32_t call(std::uint32_t op, const void* arg) {
  register std::uint32_t r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

std::size_t length(const char* s) {
  std::size_t n = 0;
  while (s[n]) ++n;
  return n;
}

}  // namespace

void write0(const char* s) {
  call(kSysWrite0, s);
}

int open(const char* path, Mode mode) {
  const std::uint32_t block[3] = {reinterpret_cast<std::uint32_t>(path),
                                  static_cast<std::uint32_t>(mode),
                                  static_cast<std::uint32_t>(length(path))};
  return static_cast<int>(call(kSysOpen, block));
}

int close(int handle) {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(handle)};
  return static_cast<int>(call(kSysClose, block));
}

std::size_t write(int handle, const void* data, std::size_t len) {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle),
                                  reinterpret_cast<std::uint32_t>(data),
                                  static_cast<std::uint32_t>(len)};
  return call(kSysWrite, block);
}

std::size_t read(int handle, void* data, std::size_t len) {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle),
                                  reinterpret_cast<std::uint32_t>(data),
                                  static_cast<std::uint32_t>(len)};
  const std::uint32_t not_read = call(kSysRead, block);
  return not_read <= len ? len - not_read : 0;
}

bool get_cmdline(char* buf, std::size_t len) {
  if (len == 0) return false;
  std::uint32_t block[2] = {reinterpret_cast<std::uint32_t>(buf), static_cast<std::uint32_t>(len)};
  if (call(kSysGetCmdline, block) != 0) return false;
  buf[len - 1] = '\0';
  return true;
}

void exit(int code) {
  constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;
  const std::uint32_t block[2] = {kAdpStoppedApplicationExit, static_cast<std::uint32_t>(code)};
  call(kSysExitExtended, block);
  for (;;) {
  }
}

hal::Status Link::write(const std::uint8_t* data, std::size_t len) {
  if (handle_ < 0) return hal::Status::kNotOpen;
  return semihost::write(handle_, data, len) == 0 ? hal::Status::kOk : hal::Status::kBusError;
}

}  // namespace bracelet::hal::mcu::semihost
