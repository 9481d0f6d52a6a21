#include "bracelet/linux/node_runner.hpp"

namespace bracelet::linux_node {

namespace mpu = drivers::mpu9250;

bool run_imu_node(mpu::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock, std::uint32_t int_line,
                  const RunOptions& opt, RunSummary& summary, std::string& error) {
  summary = RunSummary{};
  app::ImuNodeParams p;
  p.int_line = int_line;
  app::ImuNode<float> node(drv, gpio, clock, p);
  summary.init_status = node.init();
  if (summary.init_status != mpu::Status::kOk) {
    error = std::string("MPU-9250 init failed: ") + mpu::to_string(summary.init_status) +
            " (WHO_AM_I read " + std::to_string(drv.who_am_i()) + ", bus status " +
            hal::to_string(drv.last_bus_status()) + ")";
    return false;
  }
  if (opt.after_init) opt.after_init();
  if (opt.out) std::fputs("t_s,qw,qx,qy,qz\n", opt.out);
  bool first = true;
  std::uint64_t t0 = 0, ticks = 0;
  for (;;) {
    if (opt.stop && *opt.stop) {
      summary.stopped_by_request = true;
      break;
    }
    if (opt.max_ticks && ticks >= opt.max_ticks) break;
    const app::TickResult r = node.tick();
    if (r == app::TickResult::kStopped) break;
    ++ticks;
    if (first) {
      t0 = node.t_us();
      first = false;
    }
    if (r != app::TickResult::kSample) continue;
    ++summary.rows;
    if (opt.out) {
      const auto& q = node.q_nav_body();
      std::fprintf(opt.out, "%.2f,%.9f,%.9f,%.9f,%.9f\n",
                   static_cast<double>(node.t_us() - t0) * 1e-6, static_cast<double>(q(0)),
                   static_cast<double>(q(1)), static_cast<double>(q(2)), static_cast<double>(q(3)));
    }
  }
  summary.counters = node.counters();
  if (opt.out && (std::fflush(opt.out) != 0 || std::ferror(opt.out))) {
    error = "writing the output records failed";
    return false;
  }
  return true;
}

}  // namespace bracelet::linux_node
