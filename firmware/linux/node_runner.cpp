#include "bracelet/linux/node_runner.hpp"

#include <memory>

#include "bracelet/hosted/record_json.hpp"

namespace bracelet::linux_node {

namespace mpu = drivers::mpu9250;

std::string mpu_init_error(const mpu::Mpu9250& drv, mpu::Status st) {
  return std::string("MPU-9250 init failed: ") + mpu::to_string(st) + " (WHO_AM_I read " +
         std::to_string(drv.who_am_i()) + ", bus status " + hal::to_string(drv.last_bus_status()) +
         ")";
}

bool run_imu_node(mpu::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock, std::uint32_t int_line,
                  const RunOptions& opt, RunSummary& summary, std::string& error) {
  summary = RunSummary{};
  app::ImuNodeParams p;
  p.int_line = int_line;
  kernels::OrientFilterParams<float> fp;
  fp.kind = opt.orient_filter;
  app::ImuNode<float> node(drv, gpio, clock, p, fp);
  summary.init_status = node.init();
  if (summary.init_status != mpu::Status::kOk) {
    error = mpu_init_error(drv, summary.init_status);
    return false;
  }
  if (opt.after_init) opt.after_init();
  if (opt.out) std::fputs("t_s,qw,qx,qy,qz\n", opt.out);
  bool first = true;
  std::uint64_t t0 = 0, ticks = 0, seq = 0;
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
    if (opt.udp) {
      const auto& qn = node.q_nav_body();
      const double q[4] = {static_cast<double>(qn(0)), static_cast<double>(qn(1)),
                           static_cast<double>(qn(2)), static_cast<double>(qn(3))};
      const std::string line = hosted::imu_record_json(seq++, ticks, node.t_us(), q);
      opt.udp->write(reinterpret_cast<const std::uint8_t*>(line.data()), line.size());
    }
    if (opt.out) {
      const auto& q = node.q_nav_body();
      // ImuUnit never lets the tick time go back (a clock step is held and counted), so the
      // difference does not wrap; the guard keeps that true whatever the HAL returns.
      const std::uint64_t dt_us = node.t_us() > t0 ? node.t_us() - t0 : 0;
      std::fprintf(opt.out, "%.2f,%.9f,%.9f,%.9f,%.9f\n", static_cast<double>(dt_us) * 1e-6,
                   static_cast<double>(q(0)), static_cast<double>(q(1)), static_cast<double>(q(2)),
                   static_cast<double>(q(3)));
    }
  }
  summary.counters = node.counters();
  if (opt.out && (std::fflush(opt.out) != 0 || std::ferror(opt.out))) {
    error = "writing the output records failed";
    return false;
  }
  return true;
}

namespace {

/// The loop's link: every record to the output file, binary or as a csv line, and to the live
/// output (RunOptions::udp), binary or as a JSON line.
class FileLink : public hal::Link {
 public:
  FileLink(std::FILE* f, OutputFormat format, hal::Link* udp = nullptr,
           UdpFormat udp_format = UdpFormat::kJson)
      : f_(f), format_(format), udp_(udp), udp_format_(udp_format) {}
  hal::Status write(const std::uint8_t* data, std::size_t len) override {
    if (udp_) send_live(data, len);
    if (f_ == nullptr) return hal::Status::kOk;
    if (format_ == OutputFormat::kBinary) {
      return std::fwrite(data, 1, len, f_) == len ? hal::Status::kOk : hal::Status::kBusError;
    }
    app::NodeRecord r;
    if (app::decode_node_record(data, len, r) != app::RecordError::kOk) {
      return hal::Status::kInvalidArg;
    }
    format_arm_csv(r, line_);
    return std::fputs(line_.c_str(), f_) >= 0 ? hal::Status::kOk : hal::Status::kBusError;
  }

 private:
  // The live copy: the record as it is (binary) or as a JSON line; never a fault of the loop.
  void send_live(const std::uint8_t* data, std::size_t len) {
    if (udp_format_ == UdpFormat::kBinary) {
      udp_->write(data, len);
      ++seq_;
      return;
    }
    app::NodeRecord r;
    if (app::decode_node_record(data, len, r) != app::RecordError::kOk) return;
    const std::string j = hosted::node_record_json(r, seq_++);
    udp_->write(reinterpret_cast<const std::uint8_t*>(j.data()), j.size());
  }

  std::FILE* f_;
  OutputFormat format_;
  hal::Link* udp_;
  UdpFormat udp_format_;
  std::uint64_t seq_ = 0;
  std::string line_;
};

kernels::Vec3<double> v3(const double (&v)[3]) {
  return kernels::Vec3<double>(v[0], v[1], v[2]);
}

}  // namespace

bool arm_node_params(const NodeConfig& cfg, app::ArmNodeParams<double>& p, std::string& error) {
  p = app::ArmNodeParams<double>{};
  if (!app::parse_arm_method(cfg.method.c_str(), p.method)) {
    error = "node.method: '" + cfg.method + "' is not a method";
    return false;
  }
  p.orient_filter = cfg.orient_filter;
  p.best = cfg.best;
  p.mount_calibration = cfg.mount_calibration;
  if (cfg.has_elbow_axes[0] != cfg.has_elbow_axes[1]) {
    error = "arm: elbow_axis_ua and pronation_axis_fa go together (one is missing)";
    return false;
  }
  p.elbow_axes_given = cfg.has_elbow_axes[0];
  p.elbow_axis_ua = v3(cfg.elbow_axis_ua);
  p.pronation_axis_fa = v3(cfg.pronation_axis_fa);
  if (cfg.anchors.size() != static_cast<std::size_t>(app::kNodeAnchors)) {
    error = "anchors: the arm loop ranges to exactly 4";
    return false;
  }
  p.arm.shoulder_nav_m = v3(cfg.shoulder_nominal_m);
  p.arm.upper_arm_length_m = cfg.upper_arm_length_m;
  p.arm.forearm_length_m = cfg.forearm_length_m;
  p.arm.upper_arm.offset_m = v3(cfg.ua_offset_m);
  p.arm.upper_arm.tag_offset_m = v3(cfg.ua_tag_offset_m);
  p.arm.forearm.offset_m = v3(cfg.fa_offset_m);
  p.arm.forearm.tag_offset_m = v3(cfg.fa_tag_offset_m);
  for (int a = 0; a < app::kNodeAnchors; ++a)
    p.anchors_nav_m[a] = v3(cfg.anchors[static_cast<std::size_t>(a)].p_nav_m);
  return true;
}

const char* arm_csv_header() {
  return "tick,t_us,flags,ua_qw,ua_qx,ua_qy,ua_qz,ua_x_m,ua_y_m,ua_z_m,ua_var_x,ua_var_y,ua_var_z,"
         "ua_flags,fa_qw,fa_qx,fa_qy,fa_qz,fa_x_m,fa_y_m,fa_z_m,fa_var_x,fa_var_y,fa_var_z,"
         "fa_flags\n";
}

void format_arm_csv(const app::NodeRecord& r, std::string& line) {
  char b[128];
  std::snprintf(b, sizeof b, "%u,%llu,%u", static_cast<unsigned>(r.tick),
                static_cast<unsigned long long>(r.t_us), static_cast<unsigned>(r.flags));
  line = b;
  for (const app::UnitRecord& u : r.unit) {
    for (float q : u.q_nav_body) {
      std::snprintf(b, sizeof b, ",%.7f", static_cast<double>(q));
      line += b;
    }
    for (float x : u.p_nav_m) {
      std::snprintf(b, sizeof b, ",%.5f", static_cast<double>(x));
      line += b;
    }
    for (float x : u.p_var_m2) {
      std::snprintf(b, sizeof b, ",%.4g", static_cast<double>(x));
      line += b;
    }
    std::snprintf(b, sizeof b, ",%u", static_cast<unsigned>(u.flags));
    line += b;
  }
  line += '\n';
}

bool run_arm_node(const app::UnitHardware* units, int n_units, hal::Gpio& gpio, hal::Clock& clock,
                  const app::ArmNodeParams<double>& params, OutputFormat format,
                  const RunOptions& opt, ArmRunSummary& summary, std::string& error) {
  summary = ArmRunSummary{};
  FileLink link(opt.out, format, opt.udp, opt.udp_format);
  // ArmNode holds the filters of every method: too large for a thread's stack.
  auto node = std::make_unique<app::ArmNode<double>>(units, n_units, gpio, clock, &link, params);
  summary.init_ok = node->init(summary.failed_unit, summary.failed_radio);
  if (!summary.init_ok) {
    const app::UnitHardware& hw = units[summary.failed_unit < 0 ? 0 : summary.failed_unit];
    error = std::string(summary.failed_unit == 1 ? "forearm" : "upper-arm") + " unit: " +
            (summary.failed_radio ? std::string("DW1000 init failed: ") + hw.radio->error_detail()
                                  : std::string("MPU-9250 init failed"));
    return false;
  }
  if (opt.after_init) opt.after_init();
  if (opt.out && format == OutputFormat::kCsv) std::fputs(arm_csv_header(), opt.out);
  for (;;) {
    if (opt.stop && *opt.stop) {
      summary.stopped_by_request = true;
      break;
    }
    if (opt.max_ticks && summary.records >= opt.max_ticks) break;
    if (node->tick() == app::ArmTick::kStopped) break;
    ++summary.records;
  }
  summary.counters = node->counters();
  if (summary.counters.link_faults ||
      (opt.out && (std::fflush(opt.out) != 0 || std::ferror(opt.out)))) {
    error = "writing the output records failed (" + std::to_string(summary.counters.link_faults) +
            " records refused)";
    return false;
  }
  return true;
}

}  // namespace bracelet::linux_node
