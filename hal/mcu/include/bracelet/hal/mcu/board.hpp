// The MCU board support the image needs beyond semihosting: a SysTick-based cycle counter (under
// QEMU with `-icount shift=0` every instruction advances virtual time by 1 ns, so SysTick counts
// instructions in units that calibrate_instructions_per_count() measures), stack high-water mark
// and the failing heap hook. Arm-none-eabi builds only.
#pragma once

#include <cstddef>
#include <cstdint>

namespace bracelet::hal::mcu::board {

/// Starts SysTick free-running (24 bit, processor clock, no interrupt).
void cycle_counter_start();
/// Current SysTick value (counts down).
inline std::uint32_t cycle_counter_now() {
  return *reinterpret_cast<volatile std::uint32_t*>(0xE000E018u);
}
/// Counts elapsed from `start` to `end` (two cycle_counter_now() values less than 2^24 apart).
inline std::uint32_t cycle_counter_elapsed(std::uint32_t start, std::uint32_t end) {
  return (start - end) & 0x00FFFFFFu;
}
/// Runs a loop of exactly 2 * `n` instructions (subs, bne) and returns the SysTick counts it took.
std::uint32_t time_known_loop(std::uint32_t n);

/// Bytes of the stack never written since start (the stack is painted before main).
std::size_t stack_unused_bytes();
std::size_t stack_size_bytes();
/// How often something asked for heap (_sbrk, which always fails: the image has no heap).
std::uint32_t heap_requests();

}  // namespace bracelet::hal::mcu::board
