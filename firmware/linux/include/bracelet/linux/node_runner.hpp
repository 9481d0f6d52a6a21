// The `bracelet` program's loop around firmware/app's ImuNode (the same tick() as every target):
// init, tick until the HAL stops or a stop is requested (SIGINT/SIGTERM set the flag), one output
// record per sample tick: `t_s,qw,qx,qy,qz` (t_s from the first tick, 2 decimals; as host-sim
// replay writes it). Independent of the backends, so tests run it on host-sim's device bench.
#pragma once

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>

#include "bracelet/app/imu_node.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/hal/interfaces.hpp"

namespace bracelet::linux_node {

struct RunOptions {
  std::FILE* out = nullptr;                          ///< output records (nullptr: none)
  const volatile std::sig_atomic_t* stop = nullptr;  ///< non-zero: finish the tick and stop
  std::uint64_t max_ticks = 0;                       ///< 0: no limit
  std::function<void()> after_init;                  ///< called once after a successful init
};

struct RunSummary {
  drivers::mpu9250::Status init_status = drivers::mpu9250::Status::kNotInitialised;
  app::ImuNodeCounters counters;
  std::uint64_t rows = 0;
  bool stopped_by_request = false;  ///< the stop flag ended the loop
};

/// False with `error` set when the driver could not init or writing the output failed.
bool run_imu_node(drivers::mpu9250::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock,
                  std::uint32_t int_line, const RunOptions& opt, RunSummary& summary,
                  std::string& error);

}  // namespace bracelet::linux_node
