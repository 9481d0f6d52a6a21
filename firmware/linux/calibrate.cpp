#include "bracelet/linux/calibrate.hpp"

#include <memory>

#include "bracelet/app/imu_unit.hpp"
#include "bracelet/hosted/calibration_results.hpp"
#include "bracelet/linux/node_runner.hpp"

namespace bracelet::linux_node {

namespace mpu = drivers::mpu9250;

namespace {

// What to do next, for the progress line.
const char* hint(const app::CalibrationSession<double>& s) {
  switch (s.mode()) {
    case app::CalibrationMode::kMag:
      return "turn the unit slowly through every orientation, away from steel and magnets";
    case app::CalibrationMode::kGyro:
      return "keep the unit still";
    case app::CalibrationMode::kAcc:
      return "hold the unit still with each axis up, then down, a few seconds each";
  }
  return "";
}

void print_progress(std::FILE* f, const app::CalibrationSession<double>& s, double t_s) {
  if (!f) return;
  switch (s.mode()) {
    case app::CalibrationMode::kMag: {
      const auto& m = s.mag();
      if (m.ok()) {
        std::fprintf(f,
                     "calibrate mag: %5.1f s, %u samples, coverage %3.0f %% of the %.0f %% "
                     "needed, field %.1f uT, residual %.2f uT: %s\n",
                     t_s, static_cast<unsigned>(s.samples()), 100 * m.coverage,
                     100 * s.params().mag.coverage_enough, m.field_uT, m.residual_uT, hint(s));
      } else {
        std::fprintf(f, "calibrate mag: %5.1f s, %u samples, no fit yet (%s): %s\n", t_s,
                     static_cast<unsigned>(s.samples()), kernels::to_string(m.status), hint(s));
      }
      break;
    }
    case app::CalibrationMode::kGyro:
      std::fprintf(
          f, "calibrate gyro: %5.1f s, %u of %u still seconds: %s\n", t_s,
          static_cast<unsigned>(s.gyro().still_samples / s.params().gyro.still.window_samples),
          static_cast<unsigned>(s.params().gyro.min_still_windows), hint(s));
      break;
    case app::CalibrationMode::kAcc: {
      const auto& a = s.acc_poses();
      const std::uint8_t missing = a.missing_axes();
      std::fprintf(f, "calibrate acc: %5.1f s, %d poses%s%s: %s\n", t_s, a.poses(),
                   missing ? ", still to hold up/down: " : ", every axis held up and down",
                   hosted::missing_axes_text(missing).c_str(), hint(s));
      break;
    }
  }
  std::fflush(f);
}

}  // namespace

bool run_calibration(mpu::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock,
                     const CalibrateOptions& opt, CalibrateResult& result, std::string& error) {
  result = CalibrateResult{};
  drv.set_calibration(mpu::Calibration{});  // the session needs the raw (SI) samples
  app::ImuUnitParams up;
  up.int_line = opt.int_line;
  app::ImuUnit unit(drv, gpio, clock, up);
  const mpu::Status st = unit.init();
  if (st != mpu::Status::kOk) {
    error = mpu_init_error(drv, st);
    return false;
  }
  // 4096 samples of three doubles: on the heap, not the stack.
  auto session = std::make_unique<app::CalibrationSession<double>>(opt.mode, opt.params);
  app::ImuNodeCounters counters;
  std::uint64_t t0 = 0, last_report = 0;
  bool first = true;
  for (;;) {
    if (opt.stop && *opt.stop) {
      result.stopped_by_request = true;
      break;
    }
    if (opt.max_ticks && result.ticks >= opt.max_ticks) break;
    const app::ImuRead r = unit.wait_and_read(counters);
    if (r == app::ImuRead::kStopped) break;
    ++result.ticks;
    if (first) {
      t0 = last_report = unit.t_us();
      first = false;
    }
    if (r == app::ImuRead::kSample) session->add(unit.sample());
    const std::uint64_t t = unit.t_us();
    if (t - last_report >= 1000000) {
      last_report = t;
      print_progress(opt.progress, *session, static_cast<double>(t - t0) * 1e-6);
    }
    if (session->enough()) {
      if (opt.progress) {
        std::fprintf(opt.progress, "calibrate %s: enough after %.1f s%s\n",
                     app::to_string(opt.mode), static_cast<double>(t - t0) * 1e-6,
                     opt.mode == app::CalibrationMode::kMag ? " (the coverage is enough)" : "");
      }
      break;
    }
    if (opt.max_seconds > 0 && static_cast<double>(t - t0) * 1e-6 >= opt.max_seconds) break;
  }
  if (opt.mode == app::CalibrationMode::kMag) session->refit();  // over every stored sample
  result.samples = session->samples();
  result.enough = session->enough();
  result.usable = hosted::session_result(*session, result.section, result.line);
  if (opt.mode == app::CalibrationMode::kMag && !result.enough) result.usable = false;
  result.section.sensor = hosted::sensor_id_from_chip(drv.who_am_i(), drv.mag_asa_raw());
  return true;
}

}  // namespace bracelet::linux_node
