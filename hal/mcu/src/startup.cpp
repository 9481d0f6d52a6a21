// Reset handler and vector table for Cortex-M3/M4(F) (mps2-an385 / mps2-an386 under QEMU): copy
// .data, zero .bss, paint the stack, enable the FPU where there is one, run the static
// constructors, call bracelet_main(); a fault prints its name through semihosting and exits
// with code 3.
// The no-heap hooks: _sbrk always fails (and counts); newlib's reentrant allocator entry points
// (_malloc_r, _calloc_r, _realloc_r: pulled in by snprintf's formatter, which the DW1000 driver
// uses for its error text, though formatting into a buffer never allocates) are replaced by ones
// that return nothing and count, so libc's allocator is not linked at all; operator delete traps.
#include <cstddef>
#include <cstdint>

#include "bracelet/hal/mcu/board.hpp"
#include "bracelet/hal/mcu/semihosting.hpp"

extern "C" {
extern std::uint32_t __data_load__[], __data_start__[], __data_end__[];
extern std::uint32_t __bss_start__[], __bss_end__[];
extern std::uint32_t __stack_bottom__[], __stack_top__[];
using InitFn = void (*)();
extern InitFn __init_array_start[], __init_array_end[];
int bracelet_main();  // the image's main (firmware/mcu); C++ forbids calling ::main
void Reset_Handler();
}

namespace {

constexpr std::uint32_t kStackPaint = 0xA5A5A5A5u;
std::uint32_t g_heap_requests = 0;

[[noreturn]] void fault(const char* what) {
  bracelet::hal::mcu::semihost::write0(what);
  bracelet::hal::mcu::semihost::exit(3);
}

void nmi_handler() {
  fault("fault: NMI\n");
}
void hardfault_handler() {
  fault("fault: HardFault\n");
}
void memmanage_handler() {
  fault("fault: MemManage\n");
}
void busfault_handler() {
  fault("fault: BusFault\n");
}
void usagefault_handler() {
  fault("fault: UsageFault\n");
}
void unexpected_handler() {
  fault("fault: unexpected interrupt\n");
}

using Handler = void (*)();
struct VectorTable {
  const void* initial_sp;
  Handler handlers[15];
};

}  // namespace

extern "C" __attribute__((used, section(".isr_vector"))) const VectorTable bracelet_vectors = {
    __stack_top__,
    {Reset_Handler, nmi_handler, hardfault_handler, memmanage_handler, busfault_handler,
     usagefault_handler, nullptr, nullptr, nullptr, nullptr, unexpected_handler /* SVC */,
     unexpected_handler /* DebugMon */, nullptr, unexpected_handler /* PendSV */,
     unexpected_handler /* SysTick */}};

extern "C" void Reset_Handler() {
  for (std::uint32_t *s = __data_load__, *d = __data_start__; d < __data_end__;) *d++ = *s++;
  for (std::uint32_t* d = __bss_start__; d < __bss_end__;) *d++ = 0;
  // Paint the stack below this frame (leave 64 bytes of margin).
  {
    std::uint32_t* sp = nullptr;
    asm volatile("mov %0, sp" : "=r"(sp));
    for (std::uint32_t* p = __stack_bottom__; p < sp - 16;) *p++ = kStackPaint;
  }
#if defined(__ARM_FP)
  // CPACR: full access to CP10 and CP11 (the FPU).
  auto* cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr = *cpacr | (0xFu << 20);
  asm volatile("dsb\n\tisb" ::: "memory");
#endif
  for (InitFn* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  bracelet::hal::mcu::semihost::exit(bracelet_main());
}

namespace bracelet::hal::mcu::board {

void cycle_counter_start() {
  auto* syst = reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
  syst[0] = 0;            // CSR: off
  syst[1] = 0x00FFFFFFu;  // RVR
  syst[2] = 0;            // CVR: any write clears
  syst[0] = 0x5u;         // CSR: enable, processor clock, no interrupt
}

std::uint32_t time_known_loop(std::uint32_t n) {
  const std::uint32_t t0 = cycle_counter_now();
  asm volatile(
      "1:\n\t"
      "subs %0, %0, #1\n\t"
      "bne 1b"
      : "+r"(n)
      :
      : "cc");
  const std::uint32_t t1 = cycle_counter_now();
  return cycle_counter_elapsed(t0, t1);
}

std::size_t stack_unused_bytes() {
  std::size_t n = 0;
  for (const std::uint32_t* p = __stack_bottom__; p < __stack_top__ && *p == kStackPaint; ++p) {
    n += 4;
  }
  return n;
}

std::size_t stack_size_bytes() {
  return static_cast<std::size_t>(reinterpret_cast<const char*>(__stack_top__) -
                                  reinterpret_cast<const char*>(__stack_bottom__));
}

std::uint32_t heap_requests() {
  return g_heap_requests;
}

}  // namespace bracelet::hal::mcu::board

// No heap: newlib's malloc gets nothing (errno ENOMEM), and the request is counted.
extern "C" void* _sbrk(std::ptrdiff_t) {
  ++g_heap_requests;
  return reinterpret_cast<void*>(-1);
}

// newlib's allocator, replaced (see the file comment; toolchain/footprint.py checks that libc's is
// not in the image).
extern "C" {
struct _reent;
void* _malloc_r(_reent*, std::size_t) {
  ++g_heap_requests;
  return nullptr;
}
void* _calloc_r(_reent*, std::size_t, std::size_t) {
  ++g_heap_requests;
  return nullptr;
}
void* _realloc_r(_reent*, void*, std::size_t) {
  ++g_heap_requests;
  return nullptr;
}
void _free_r(_reent*, void* p) {
  if (p != nullptr) fault("fault: free of a block the heap never gave (no heap)\n");
}
}

// Deleting destructors of the HAL interfaces reference operator delete; nothing is ever deleted.
void operator delete(void*) noexcept {
  fault("fault: operator delete called (no heap)\n");
}
void operator delete(void*, std::size_t) noexcept {
  fault("fault: operator delete called (no heap)\n");
}
extern "C" void __cxa_pure_virtual() {
  fault("fault: pure virtual call\n");
}
