// The MCU image: the node's IMU loop (firmware/app ImuNode, the same tick() as every target) on a
// bare-metal Cortex-M (mps2-an386 Cortex-M4F with float, mps2-an385 Cortex-M3 with fixed point),
// driven by the packed trace embedded in the image (hal/mcu PackedReplay), output records back
// through semihosting.
//
// Run (QEMU; toolchain/run_mcu.sh does it):
//   qemu-system-arm -M mps2-an386 -nographic -icount shift=0
//     -semihosting-config enable=on,target=native,arg=bracelet-mcu,arg=OUT.csv -kernel IMAGE
// OUT.csv gets t_s,qw,qx,qy,qz per sample tick, as `host-sim replay --out` writes it (no argument:
// the console). The console gets the loop's counters (as host-sim replay prints them), the cost of
// a tick in instructions and the stack used. Exit code (SYS_EXIT_EXTENDED): 0 the whole trace was
// replayed without divergence; 1 the replay diverged, ran past the end or left records over; 2 the
// embedded trace is not a packed trace; 3 a CPU fault; 4 the two units disagreed; 5 init failed.
//
// Two sensor units: the loop drives one MPU-9250 per ImuNode; the image runs two ImuNode instances
// (upper arm and forearm of a two-IMU node), each with its own driver and its own replay of the
// same embedded trace, ticked one after the other each 10 ms. The tick cost is measured with
// SysTick, which under `-icount shift=0` counts virtual time advanced one nanosecond per
// instruction; the counts per instruction are calibrated at start with a loop of known length.
#include <cstddef>
#include <cstdint>

#include "bracelet/app/imu_node.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/hal/mcu/board.hpp"
#include "bracelet/hal/mcu/packed_replay.hpp"
#include "bracelet/hal/mcu/semihosting.hpp"
#include "bracelet/hal/mcu/text.hpp"
#include "bracelet/kernels/madgwick.hpp"

extern "C" const std::uint8_t bracelet_trace[];
extern "C" const std::uint8_t bracelet_trace_end[];

namespace {

using namespace bracelet;
namespace mpu = drivers::mpu9250;
namespace mcu = hal::mcu;
namespace board = hal::mcu::board;
namespace sh = hal::mcu::semihost;

#if defined(BRACELET_MCU_FIXED)
using Scalar = fx::fixed_t;
constexpr const char* kScalarName = "fixed";
#else
using Scalar = float;
constexpr const char* kScalarName = "float";
#endif
#ifndef BRACELET_MCU_BOARD
#define BRACELET_MCU_BOARD "mps2"
#endif

/// Instructions of the SysTick calibration loop (2 per iteration).
constexpr std::uint32_t kCalibrationIterations = 1000000;
/// Cycle budget of one 10 ms tick on a 64 MHz Cortex-M4F.
constexpr std::uint64_t kCyclesPerTick64MHz = 640000;

mpu::Mpu9250 make_driver(const mcu::PackedTraceInfo& info, mcu::PackedReplay& r) {
  if (info.bus == mcu::PackedBus::kSpi) return mpu::Mpu9250(r.spi(), info.target, r.clock());
  return mpu::Mpu9250(r.i2c(), info.target, r.clock());
}

app::ImuNodeParams node_params(const mcu::PackedTraceInfo& info) {
  app::ImuNodeParams p;
  p.int_line = info.int_line;
  return p;
}

/// One sensor unit: its replay, driver and loop.
struct Unit {
  mcu::PackedReplay replay;
  mpu::Mpu9250 drv;
  app::ImuNode<Scalar> node;
  Unit(const std::uint8_t* data, std::size_t size)
      : replay(data, size),
        drv(make_driver(replay.info(), replay)),
        node(drv, replay.gpio(), replay.clock(), node_params(replay.info())) {}
};

/// Running statistics of tick costs [SysTick counts].
struct Cost {
  std::uint64_t sum = 0;
  std::uint32_t max = 0;
  std::uint32_t n = 0;
  void add(std::uint32_t c) {
    sum += c;
    if (c > max) max = c;
    ++n;
  }
};

void print(const mcu::TextBuf& t) {
  sh::write0(t.c_str());
}

}  // namespace

extern "C" int bracelet_main() {
  board::cycle_counter_start();
  const std::uint32_t calib_counts = board::time_known_loop(kCalibrationIterations);
  const std::uint64_t calib_instr = 2ull * kCalibrationIterations;
  // Instructions from counts, rounded.
  auto instr = [&](std::uint64_t counts) {
    return calib_counts ? (counts * calib_instr + calib_counts / 2) / calib_counts : 0;
  };

  mcu::Text<200> line;
  const std::size_t trace_size = static_cast<std::size_t>(bracelet_trace_end - bracelet_trace);
  Unit a(bracelet_trace, trace_size);
  Unit b(bracelet_trace, trace_size);
  if (!a.replay.valid()) {
    print(line.put("mcu: ").put(a.replay.error()).put("\n"));
    return 2;
  }
  const mcu::PackedTraceInfo& info = a.replay.info();
  print(line.put("mcu: board ")
            .put(BRACELET_MCU_BOARD)
            .put(", scalar ")
            .put(kScalarName)
            .put(", embedded trace ")
            .dec(trace_size)
            .put(" bytes, ")
            .dec(info.records)
            .put(" records, MPU-9250 on ")
            .put(info.bus == mcu::PackedBus::kSpi ? "SPI" : "I2C")
            .put("\n"));

  // Output: argv[1] of the semihosting command line, else the console.
  char cmdline[160];
  const char* out_path = ":tt";
  if (sh::get_cmdline(cmdline, sizeof cmdline)) {
    char* p = cmdline;
    while (*p && *p != ' ') ++p;
    while (*p == ' ') ++p;
    if (*p) {
      out_path = p;
      while (*p && *p != ' ') ++p;
      *p = '\0';
    }
  }
  const int out = sh::open(out_path, sh::Mode::kWrite);
  if (out < 0) {
    line.clear();
    print(line.put("mcu: cannot open ").put(out_path).put(" for writing\n"));
    return 1;
  }
  sh::Link link(out);
  const char kHeader[] = "t_s,qw,qx,qy,qz\n";
  bool link_ok = link.write(reinterpret_cast<const std::uint8_t*>(kHeader), sizeof kHeader - 1) ==
                 hal::Status::kOk;

  const mpu::Status init_a = a.node.init();
  const mpu::Status init_b = b.node.init();
  if (init_a != mpu::Status::kOk || init_b != mpu::Status::kOk) {
    line.clear();
    print(line.put("mcu: MPU-9250 init failed: ")
              .put(mpu::to_string(init_a))
              .put("; ")
              .put(a.replay.error())
              .put("\n"));
    return 5;
  }

  // The filter alone, on the same samples, to split the tick's cost.
  kernels::Madgwick<Scalar> filter_alone{kernels::MadgwickParams<Scalar>{}};
  Cost one_unit, two_units, filter_cost;
  std::uint32_t disagreements = 0, rows = 0;
  bool first = true;
  std::uint64_t t0_us = 0;
  mcu::Text<128> rec;
  for (;;) {
    const std::uint32_t c0 = board::cycle_counter_now();
    const app::TickResult ra = a.node.tick();
    const std::uint32_t c1 = board::cycle_counter_now();
    const app::TickResult rb = b.node.tick();
    const std::uint32_t c2 = board::cycle_counter_now();
    if (ra == app::TickResult::kStopped || rb == app::TickResult::kStopped) {
      if (ra != rb) ++disagreements;
      break;
    }
    if (ra != rb || !(a.node.q_nav_body() == b.node.q_nav_body())) ++disagreements;
    if (first) {
      t0_us = a.node.t_us();
      first = false;
    }
    if (ra != app::TickResult::kSample) continue;
    const bool steady = rows > 0;  // the first sample tick sets the orientation, not a filter step
    if (steady) {
      one_unit.add(board::cycle_counter_elapsed(c0, c1));
      two_units.add(board::cycle_counter_elapsed(c0, c2));
      const mpu::Sample& s = a.node.last_sample();
      using V = kernels::Vec3<Scalar>;
      const V gyr(Scalar(s.gyr_rad_s[0]), Scalar(s.gyr_rad_s[1]), Scalar(s.gyr_rad_s[2]));
      const V acc(Scalar(s.acc_m_s2[0]), Scalar(s.acc_m_s2[1]), Scalar(s.acc_m_s2[2]));
      const V mag = s.mag_valid ? V(Scalar(s.mag_uT[0]), Scalar(s.mag_uT[1]), Scalar(s.mag_uT[2]))
                                : V(Scalar(0), Scalar(0), Scalar(0));
      const std::uint32_t f0 = board::cycle_counter_now();
      filter_alone.update(gyr, acc, mag);
      filter_cost.add(board::cycle_counter_elapsed(f0, board::cycle_counter_now()));
    } else {
      filter_alone.reset(a.node.q_nav_body());
    }
    ++rows;
    // t_s with 2 decimals from microseconds (rounded), then the quaternion with 9.
    rec.clear();
    const std::uint64_t dt_us = a.node.t_us() - t0_us;
    rec.scaled(static_cast<std::int64_t>((dt_us + 5000u) / 10000u), 2);
    for (int i = 0; i < 4; ++i) rec.put(',').fixed(static_cast<double>(a.node.q_nav_body()(i)), 9);
    rec.put('\n');
    link_ok = link_ok && link.write(reinterpret_cast<const std::uint8_t*>(rec.c_str()),
                                    rec.size()) == hal::Status::kOk;
  }
  sh::close(out);

  const app::ImuNodeCounters& c = a.node.counters();
  line.clear();
  print(line.put("ticks ")
            .dec(c.ticks)
            .put(", samples ")
            .dec(c.samples)
            .put(", missed data-ready ")
            .dec(c.missed_data_ready)
            .put(", no new data ")
            .dec(c.no_new_data)
            .put(", bus faults ")
            .dec(c.bus_faults)
            .put(", stuck ")
            .dec(c.stuck)
            .put(", saturated ")
            .dec(c.saturated)
            .put(", mag overflow ")
            .dec(c.mag_overflow)
            .put(", recoveries ")
            .dec(c.recoveries)
            .put("\n"));
  line.clear();
  print(line.put("mcu: ")
            .dec(rows)
            .put(" output rows to ")
            .put(out_path)
            .put(link_ok ? "" : " (write FAILED)")
            .put("; SysTick calibration: ")
            .dec(calib_instr)
            .put(" instructions in ")
            .dec(calib_counts)
            .put(" counts\n"));
  if (one_unit.n && calib_counts) {
    const std::uint64_t mean1 = instr(one_unit.sum) / one_unit.n;
    const std::uint64_t mean2 = instr(two_units.sum) / two_units.n;
    line.clear();
    print(line.put("mcu: tick cost [instructions] over ")
              .dec(one_unit.n)
              .put(" filter ticks: 1 unit mean ")
              .dec(mean1)
              .put(" max ")
              .dec(instr(one_unit.max))
              .put("; 2 units mean ")
              .dec(mean2)
              .put(" max ")
              .dec(instr(two_units.max))
              .put("; Madgwick update alone mean ")
              .dec(instr(filter_cost.sum) / filter_cost.n)
              .put(" max ")
              .dec(instr(filter_cost.max))
              .put("\n"));
    line.clear();
    // Share at one cycle per instruction, in units of 0.01 %.
    print(line.put("mcu: 2 units, at 1 cycle per instruction: ")
              .scaled(static_cast<std::int64_t>((mean2 * 10000u + kCyclesPerTick64MHz / 2) /
                                                kCyclesPerTick64MHz),
                      2)
              .put(" % of 640000 cycles (10 ms at 64 MHz; mean), ")
              .scaled(static_cast<std::int64_t>(
                          (instr(two_units.max) * 10000u + kCyclesPerTick64MHz / 2) /
                          kCyclesPerTick64MHz),
                      2)
              .put(" % (max)\n"));
  }
  line.clear();
  print(line.put("mcu: stack used ")
            .dec(board::stack_size_bytes() - board::stack_unused_bytes())
            .put(" of ")
            .dec(board::stack_size_bytes())
            .put(" bytes; heap requests ")
            .dec(board::heap_requests())
            .put("\n"));

  int rc = 0;
  if (!a.replay.finished_cleanly() || !b.replay.finished_cleanly()) {
    line.clear();
    if (a.replay.error()[0]) {
      print(line.put("mcu: ").put(a.replay.error()).put("\n"));
    } else {
      print(line.put("mcu: ").dec(a.replay.remaining()).put(" trace records left over\n"));
    }
    rc = 1;
  } else if (disagreements) {
    line.clear();
    print(line.put("mcu: the two units disagreed on ").dec(disagreements).put(" ticks\n"));
    rc = 4;
  } else if (!link_ok) {
    rc = 1;
  }
  line.clear();
  print(line.put("mcu: exit ").sdec(rc).put("\n"));
  return rc;
}
