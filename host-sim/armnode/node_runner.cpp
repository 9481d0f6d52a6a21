#include "armnode/node_runner.hpp"

#include <cinttypes>
#include <cstdio>
#include <exception>
#include <functional>
#include <memory>

#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "io/cli.hpp"
#include "io/text_file.hpp"
#include "trace/recording.hpp"
#include "trace/replay.hpp"

namespace bracelet::hostsim::armnode {

namespace {

using node::ArmBenchWiring;

/// The link: every record's bytes, in order.
class VectorLink : public hal::Link {
 public:
  hal::Status write(const std::uint8_t* data, std::size_t len) override {
    bytes.insert(bytes.end(), data, data + len);
    return hal::Status::kOk;
  }
  std::vector<std::uint8_t> bytes;
};

/// The node on a HAL: drivers, roles, loop. Runs until the HAL stops.
bool run_on_hal(hal::Spi& spi, hal::Gpio& gpio, hal::Clock& clock, const Recording& rec,
                const NodeRunOptions& opt, const std::function<void()>& after_init,
                NodeRunOutput& out, std::string& error) {
  app::ArmNodeParams<double> prm;
  if (!node_params(rec, opt, prm, error)) return false;
  NodeHardware hw(spi, gpio, clock, opt.bench);
  VectorLink link;
  auto node = std::make_unique<app::ArmNode<double>>(hw.units, 2, gpio, clock, &link, prm);
  int failed_unit = -1;
  bool failed_radio = false;
  if (!node->init(failed_unit, failed_radio)) {
    const dw1000::Dw1000& dw = failed_unit == 0 ? hw.dw_ua : hw.dw_fa;
    error = std::string(failed_unit == 0 ? "upper-arm" : "forearm") + " unit: " +
            (failed_radio ? "DW1000 init failed: " + std::string(dw.error_detail())
                          : std::string("MPU-9250 init failed"));
    return false;
  }
  after_init();
  link.bytes.reserve(rec.imu_ua.size() * app::kNodeRecordBytes + 1024);
  while (node->tick() == app::ArmTick::kRecord) {
  }
  out.counters = node->counters();
  out.link_bytes = link.bytes.size();
  for (std::size_t off = 0; off + app::kNodeRecordBytes <= link.bytes.size();
       off += app::kNodeRecordBytes) {
    app::NodeRecord r;
    const app::RecordError e =
        app::decode_node_record(link.bytes.data() + off, link.bytes.size() - off, r);
    if (e != app::RecordError::kOk) {
      error = "link byte " + std::to_string(off) + ": " + app::to_string(e);
      return false;
    }
    out.records.push_back(r);
  }
  if (link.bytes.size() % app::kNodeRecordBytes != 0) {
    error = "link: " + std::to_string(link.bytes.size() % app::kNodeRecordBytes) +
            " bytes of a partial record at the end";
    return false;
  }
  return true;
}

void map_times(NodeRunOutput& out, std::uint64_t start_us, double t0_s) {
  out.t_s.clear();
  for (const app::NodeRecord& r : out.records)
    out.t_s.push_back(t0_s + (static_cast<double>(r.t_us) - static_cast<double>(start_us)) * 1e-6);
}

}  // namespace

NodeHardware::NodeHardware(hal::Spi& spi, hal::Gpio& gpio, hal::Clock& clock,
                           const node::ArmBenchParams& p)
    : imu_ua(spi, ArmBenchWiring::mpu_cs(0), clock),
      imu_fa(spi, ArmBenchWiring::mpu_cs(1), clock),
      dw_ua(spi, gpio, clock, node::bench_tag_radio_config(p, 0)),
      dw_fa(spi, gpio, clock, node::bench_tag_radio_config(p, 1)),
      tag_ua(dw_ua, clock, node::bench_tag_params(p)),
      tag_fa(dw_fa, clock, node::bench_tag_params(p)),
      units{{&imu_ua, ArmBenchWiring::mpu_int_line(0), &dw_ua, &tag_ua,
             ArmBenchWiring::dw_irq_line(0)},
            {&imu_fa, ArmBenchWiring::mpu_int_line(1), &dw_fa, &tag_fa,
             ArmBenchWiring::dw_irq_line(1)}} {}

bool node_params(const Recording& rec, const NodeRunOptions& opt, app::ArmNodeParams<double>& p,
                 std::string& error) {
  if (rec.anchors.size() != static_cast<std::size_t>(app::kNodeAnchors)) {
    error = "anchors.csv: the node ranges to exactly 4 anchors, the recording has " +
            std::to_string(rec.anchors.size());
    return false;
  }
  p = app::ArmNodeParams<double>{};
  p.method = opt.method;
  p.orient_filter = opt.orient_filter;
  p.best = opt.best;
  p.arm = rec.arm;
  p.mount_calibration = opt.mount_calibration;
  p.elbow_axes_given = rec.has_axes;
  p.elbow_axis_ua = rec.elbow_axis_ua;
  p.pronation_axis_fa = rec.pronation_axis_fa;
  for (int a = 0; a < app::kNodeAnchors; ++a)
    p.anchors_nav_m[a] = rec.anchors[static_cast<std::size_t>(a)].p_nav_m;
  if (opt.init_from_reference) {
    if (rec.reference.empty()) {
      error = "--init-from-reference: the recording has no reference.csv";
      return false;
    }
    const RecRefRow& r = rec.reference.front();
    p.initial_pose_given = true;
    p.q0_nav_ua = r.q_nav_ua;
    p.q0_nav_fa = r.q_nav_fa;
    p.initial_position_given = true;
    p.p0_ua_nav_m = r.p_ua_m;
    p.p0_fa_nav_m = r.p_fa_m;
  }
  return true;
}

bool run_node_live(const Recording& rec, const NodeRunOptions& opt, trace::Trace* trace_out,
                   NodeRunOutput& out, std::string& error) {
  out = NodeRunOutput{};
  if (!check_imu_streams_paired(rec, error)) return false;
  std::unique_ptr<node::ArmBench> bench;
  try {
    bench = std::make_unique<node::ArmBench>(rec, opt.bench);
  } catch (const std::exception& e) {
    error = e.what();
    return false;
  }
  if (opt.configure_bench) opt.configure_bench(*bench);
  trace::Recorder recorder(bench->clock());
  trace::RecordingSpi rspi(bench->spi(), recorder);
  trace::RecordingGpio rgpio(bench->gpio(), recorder);
  trace::RecordingClock rclock(bench->clock(), recorder);
  hal::Spi& spi = trace_out ? static_cast<hal::Spi&>(rspi) : bench->spi();
  hal::Gpio& gpio = trace_out ? static_cast<hal::Gpio&>(rgpio) : bench->gpio();
  hal::Clock& clock = trace_out ? static_cast<hal::Clock&>(rclock) : bench->clock();
  const bool ok = run_on_hal(
      spi, gpio, clock, rec, opt, [&] { bench->start(opt.first_sample_delay_us); }, out, error);
  if (!bench->errors().empty()) {
    error = "device model: " + bench->errors().front() +
            (bench->errors().size() > 1
                 ? " (and " + std::to_string(bench->errors().size() - 1) + " more)"
                 : "");
    return false;
  }
  if (!ok) return false;
  const double t0 = rec.imu_ua.front().t_s;
  const std::uint64_t start_us = bench->world_time_us(t0);
  map_times(out, start_us, t0);
  if (trace_out) {
    *trace_out = recorder.trace();
    trace_out->header.producer = opt.producer;
    trace::DeviceInfo d;
    d.name = "arm-bench";
    d.settings = {{"units", "2"},
                  {"mpu_cs", "0,1"},
                  {"mpu_int_line", "0,1"},
                  {"dw_cs", "2,3"},
                  {"dw_irq_line", "2,3"},
                  {"start_us", std::to_string(start_us)},
                  {"t0_s", [&] {
                     char b[40];
                     std::snprintf(b, sizeof b, "%.9g", t0);
                     return std::string(b);
                   }()}};
    trace_out->header.devices.push_back(d);
    trace_out->header.notes.push_back(
        "the HAL traffic of the arm node loop (firmware/app ArmNode) on node/arm_bench: two "
        "MPU-9250 and two DW1000 tags; replay with any fusion method");
  }
  return true;
}

bool run_node_replay(const trace::Trace& t, const std::string& source, const Recording& meta,
                     const NodeRunOptions& opt, NodeRunOutput& out, std::string& error) {
  out = NodeRunOutput{};
  const trace::DeviceInfo* dev = nullptr;
  for (const trace::DeviceInfo& d : t.header.devices)
    if (d.name == "arm-bench") dev = &d;
  if (dev == nullptr) {
    error = source + ": no `device arm-bench` header line (not an arm node trace)";
    return false;
  }
  const std::string su = dev->get("start_us"), st = dev->get("t0_s");
  std::uint64_t start_us = 0;
  if (!parse_u64(su.c_str(), start_us)) {
    error = source + ": device arm-bench: start_us '" + su + "' is not a number";
    return false;
  }
  double t0 = 0.0;
  if (!parse_number(st.c_str(), t0)) {
    error = source + ": device arm-bench: t0_s '" + st + "' is not a finite number";
    return false;
  }
  trace::Replay rp(t, source);
  // The trace's own HAL; no device model. (The arm's IMU row count bounds the output reserve.)
  Recording rec = meta;
  const bool ok = run_on_hal(
      rp.spi(), rp.gpio(), rp.clock(), rec, opt, [] {}, out, error);
  if (rp.diverged()) {
    error = rp.error();
    return false;
  }
  if (!ok) return false;
  if (rp.remaining() > 0) {
    error = rp.finish_report();
    return false;
  }
  map_times(out, start_us, t0);
  return true;
}

sim::ArmEstimate estimate_of(const NodeRunOutput& out) {
  sim::ArmEstimate e;
  for (std::size_t i = 0; i < out.records.size(); ++i) {
    const app::NodeRecord& r = out.records[i];
    e.t_s.push_back(out.t_s[i]);
    e.p_ua_m.emplace_back(r.unit[0].p_nav_m[0], r.unit[0].p_nav_m[1], r.unit[0].p_nav_m[2]);
    e.p_fa_m.emplace_back(r.unit[1].p_nav_m[0], r.unit[1].p_nav_m[1], r.unit[1].p_nav_m[2]);
  }
  return e;
}

bool write_estimate_csv(const std::string& path, const NodeRunOutput& out, std::string& error) {
  std::string s = "t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z\n";
  s.reserve(out.records.size() * 64 + 64);
  char b[160];
  for (std::size_t i = 0; i < out.records.size(); ++i) {
    const app::NodeRecord& r = out.records[i];
    std::snprintf(
        b, sizeof b, "%.6f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f\n", out.t_s[i],
        static_cast<double>(r.unit[0].p_nav_m[0]), static_cast<double>(r.unit[0].p_nav_m[1]),
        static_cast<double>(r.unit[0].p_nav_m[2]), static_cast<double>(r.unit[1].p_nav_m[0]),
        static_cast<double>(r.unit[1].p_nav_m[1]), static_cast<double>(r.unit[1].p_nav_m[2]));
    s += b;
  }
  return write_text_file(path, s, error);
}

}  // namespace bracelet::hostsim::armnode
