// ARM semihosting (the debugger or QEMU serves these calls; `bkpt 0xab` on M-profile): console and
// file I/O for the MCU image under QEMU, and the exit code (SYS_EXIT_EXTENDED). QEMU needs
// `-semihosting-config enable=on,target=native`. Arm-none-eabi builds only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "bracelet/hal/interfaces.hpp"

namespace bracelet::hal::mcu::semihost {

/// Open modes of SYS_OPEN (ISO C fopen modes by index).
enum class Mode : std::uint32_t { kRead = 0, kReadBinary = 1, kWrite = 4, kWriteBinary = 5 };

/// SYS_WRITE0: a NUL-terminated string to the console.
void write0(const char* s);
/// SYS_OPEN: a file handle, or -1. ":tt" is the console (read: stdin, write: stdout).
int open(const char* path, Mode mode);
int close(int handle);
/// SYS_WRITE: returns the number of bytes NOT written (0 on success).
std::size_t write(int handle, const void* data, std::size_t len);
/// SYS_READ: returns the number of bytes read.
std::size_t read(int handle, void* data, std::size_t len);
/// SYS_GET_CMDLINE (QEMU: the -semihosting-config arg=... values, space separated).
/// Returns false when none is available.
bool get_cmdline(char* buf, std::size_t len);
/// SYS_EXIT_EXTENDED with ADP_Stopped_ApplicationExit: QEMU exits with `code`.
[[noreturn]] void exit(int code);

/// A hal::Link over a semihosting file handle.
class Link : public hal::Link {
 public:
  explicit Link(int handle) : handle_(handle) {}
  hal::Status write(const std::uint8_t* data, std::size_t len) override;

 private:
  int handle_;
};

}  // namespace bracelet::hal::mcu::semihost
