#include "node/arm_bench.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>

namespace bracelet::hostsim::node {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char* unit_name(std::size_t unit) {
  return unit == kUnitUa ? "ua" : "fa";
}
const char* imu_file(std::size_t unit) {
  return unit == kUnitUa ? "imu_upper_arm" : "imu_forearm";
}
const char* uwb_file(std::size_t unit) {
  return unit == kUnitUa ? "uwb_upper_arm" : "uwb_forearm";
}

std::uint64_t us_from_s(double t_s) {
  return static_cast<std::uint64_t>(std::llround(t_s * 1e6));
}

}  // namespace

ArmBench::ArmBench(const Recording& rec, const ArmBenchParams& params) : params_(params) {
  if (rec.anchors.size() != 4) {
    throw std::invalid_argument("arm bench: anchors.csv has " + std::to_string(rec.anchors.size()) +
                                " anchors; the bench simulates exactly 4");
  }
  for (std::size_t u = 0; u < kUnits; ++u) {
    const auto& rows = u == kUnitUa ? rec.imu_ua : rec.imu_fa;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!std::isfinite(rows[i].t_s) || (i > 0 && rows[i].t_s < rows[i - 1].t_s)) {
        throw std::invalid_argument("arm bench: " + std::string(imu_file(u)) + " row " +
                                    std::to_string(i) + ": t_s " + std::to_string(rows[i].t_s) +
                                    " is not finite or before the previous row");
      }
      devices::ImuSampleSi s;
      s.gyr_rad_s = rows[i].gyr_rad_s;
      s.acc_m_s2 = rows[i].acc_m_s2;
      s.mag_uT = rows[i].mag_uT;
      imu_[u].push_back(s);
      imu_t_s_[u].push_back(rows[i].t_s);
    }
    // Rounds: the grouping of eval_arm.cpp uwb_fixes().
    const auto& ranges = u == kUnitUa ? rec.uwb_ua : rec.uwb_fa;
    for (std::size_t i = 0; i < ranges.size(); ++i) {
      bool known = false;
      for (const RecAnchor& a : rec.anchors) known = known || a.id == ranges[i].anchor;
      if (!known || !std::isfinite(ranges[i].t_s) || (i > 0 && ranges[i].t_s < ranges[i - 1].t_s)) {
        throw std::invalid_argument(
            "arm bench: " + std::string(uwb_file(u)) + " row " + std::to_string(i) +
            (known ? ": t_s is not finite or before the previous row"
                   : ": anchor id " + std::to_string(ranges[i].anchor) + " is not in anchors.csv"));
      }
    }
    std::size_t i = 0;
    while (i < ranges.size()) {
      BenchUwbRound r;
      r.t_s = ranges[i].t_s;
      r.first_row = i;
      r.range_m.fill(kNaN);
      std::array<bool, 4> have{};
      while (i < ranges.size() && ranges[i].t_s - r.t_s < params_.round_window_s) {
        std::size_t slot = 0;
        while (rec.anchors[slot].id != ranges[i].anchor) ++slot;
        if (have[slot]) break;  // a second range of one anchor starts the next round
        have[slot] = true;
        r.range_m[slot] = ranges[i].range_m;
        ++i;
      }
      rounds_[u].push_back(r);
    }
  }
  t0_s_ = 0.0;
  if (!imu_t_s_[kUnitUa].empty() || !imu_t_s_[kUnitFa].empty()) {
    t0_s_ = std::numeric_limits<double>::infinity();
    for (std::size_t u = 0; u < kUnits; ++u)
      if (!imu_t_s_[u].empty()) t0_s_ = std::min(t0_s_, imu_t_s_[u].front());
  }

  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const RecAnchor& a : rec.anchors) centroid += 0.25 * a.p_nav_m;
  std::uint64_t t_boot_us = 0;
  for (std::size_t u = 0; u < kUnits; ++u) {
    mpu_[u] = std::make_unique<devices::Mpu9250Model>(params_.mpu[u]);
    radio::MediumParams mp;
    mp.seed = params_.seed + u;
    mp.tag_firmware_external = true;
    radio_[u] = std::make_unique<radio::RadioSim>(mp);
    radio::NodeSpec tag;
    tag.chip.name = std::string(unit_name(u)) + " tag";
    tag.chip.clock.offset_ppm = params_.tag_clock_ppm[u];
    tag.chip.clock.start_ticks = u == kUnitUa ? 4.2e11 : 2.9e11;  // range_playback.cpp: 4.2e11
    tag.radio = tag_radio_config(u);
    tag.position_m = centroid;  // irrelevant: the tag-anchor links use the range overrides
    radio_[u]->add_tag(tag, tag_params());
    for (std::size_t k = 0; k < 4; ++k) {
      radio::NodeSpec a;
      a.chip.name = std::string(unit_name(u)) + " anchor" + std::to_string(rec.anchors[k].id);
      a.chip.clock.offset_ppm = params_.anchor_clock_ppm[k];
      a.chip.clock.start_ticks = 1.3e11 * static_cast<double>(k + 1);
      a.position_m = rec.anchors[k].p_nav_m;
      a.radio.short_address = params_.anchor_addresses[k];
      radio::LinkParams link;
      link.use_range_override = true;
      link.range_override_m = kNaN;
      radio_[u]->add_anchor(a, dw1000::AnchorParams{}, link);
    }
    std::string err;
    if (!radio_[u]->init(err)) {
      throw std::runtime_error("arm bench: " + std::string(unit_name(u)) + " radio: " + err);
    }
    override_round_[u] = kNoRound;
    t_boot_us = std::max(t_boot_us, static_cast<std::uint64_t>(std::ceil(radio_[u]->now() * 1e6)));
  }
  advance_to(t_boot_us);
}

ArmBench::~ArmBench() = default;

dw1000::Config bench_tag_radio_config(const ArmBenchParams& p, std::size_t unit) {
  dw1000::Config c;
  c.spi_cs = ArmBenchWiring::dw_cs(unit);
  c.irq_line = ArmBenchWiring::dw_irq_line(unit);
  c.short_address = p.tag_addresses.at(unit);
  return c;
}

dw1000::TagParams bench_tag_params(const ArmBenchParams& p) {
  dw1000::TagParams tp;
  tp.n_anchors = 4;
  for (std::size_t k = 0; k < 4; ++k) tp.anchors[k] = p.anchor_addresses[k];
  return tp;
}

dw1000::Config ArmBench::tag_radio_config(std::size_t unit) const {
  return bench_tag_radio_config(params_, unit);
}

dw1000::TagParams ArmBench::tag_params() const {
  return bench_tag_params(params_);
}

void ArmBench::start(std::uint64_t first_delay_us) {
  start_us_ = now_us_ + first_delay_us;
  started_ = true;
  for (std::size_t u = 0; u < kUnits; ++u) {
    next_row_[u] = 0;
    pending_edges_us_[u].clear();
    round_start_us_[u].clear();
    window_edges_us_[u].clear();
    const auto lead_us = static_cast<std::int64_t>(std::llround(params_.round_lead_s * 1e6));
    const auto hold_us = static_cast<std::int64_t>(std::llround(params_.round_hold_s * 1e6));
    for (const BenchUwbRound& r : rounds_[u]) {
      const auto t = static_cast<std::int64_t>(world_time_us(r.t_s));
      round_start_us_[u].push_back(
          static_cast<std::uint64_t>(std::max<std::int64_t>(0, t - lead_us)));
      window_edges_us_[u].push_back(round_start_us_[u].back());
      window_edges_us_[u].push_back(
          static_cast<std::uint64_t>(std::max<std::int64_t>(0, t + hold_us)));
    }
    std::sort(window_edges_us_[u].begin(), window_edges_us_[u].end());
  }
  advance_to(now_us_);  // rows due now (first_delay_us = 0) and the overrides of now
}

double ArmBench::recording_time_s(std::uint64_t world_us) const {
  const double d_us = world_us >= start_us_ ? static_cast<double>(world_us - start_us_)
                                            : -static_cast<double>(start_us_ - world_us);
  return t0_s_ + d_us * 1e-6;
}

std::uint64_t ArmBench::world_time_us(double t_s) const {
  const double d_us = std::round((t_s - t0_s_) * 1e6);
  if (d_us < 0 && -d_us > static_cast<double>(start_us_)) return 0;
  return d_us >= 0 ? start_us_ + static_cast<std::uint64_t>(d_us)
                   : start_us_ - static_cast<std::uint64_t>(-d_us);
}

std::uint64_t ArmBench::imu_edge_time_us(std::size_t unit, std::size_t row) const {
  return world_time_us(imu_t_s_.at(unit).at(row));
}

std::size_t ArmBench::current_round(std::size_t unit, std::uint64_t world_us) const {
  if (!started_) return kNoRound;
  const auto& starts = round_start_us_.at(unit);
  // Windows have equal lengths: the last one started is current if it has not ended.
  auto it = std::upper_bound(starts.begin(), starts.end(), world_us);
  if (it == starts.begin()) return kNoRound;
  const auto i = static_cast<std::size_t>(it - starts.begin()) - 1;
  const auto hold_us = us_from_s(params_.round_hold_s);
  const std::uint64_t t_r = world_time_us(rounds_[unit][i].t_s);
  return world_us < t_r + hold_us ? i : kNoRound;
}

void ArmBench::apply_overrides(std::size_t unit, std::uint64_t world_us) {
  const std::size_t i = current_round(unit, world_us);
  const bool dead = i != kNoRound && dead_rounds.count({unit, i}) != 0;
  if (i != override_round_[unit] && i != kNoRound) ++counters_.unit[unit].rounds_current;
  override_round_[unit] = i;
  radio::RadioSim& sim = *radio_[unit];
  for (std::size_t k = 0; k < 4; ++k) {
    radio::LinkParams& l = sim.link(k);
    l.use_range_override = true;
    l.range_override_m = (i == kNoRound || dead) ? kNaN : rounds_[unit][i].range_m[k];
  }
}

bool ArmBench::run_radio(std::size_t unit, std::uint64_t t_us, bool stop_on_irq,
                         std::uint64_t& t_irq_us) {
  radio::RadioSim& sim = *radio_[unit];
  const auto& edges = window_edges_us_[unit];
  for (;;) {
    const std::uint64_t cur = radio_us_[unit];
    apply_overrides(unit, cur);
    const auto it = std::upper_bound(edges.begin(), edges.end(), cur);
    const bool last = it == edges.end() || *it > t_us;
    // Events strictly before the next window edge see this window's overrides.
    const double seg_end_s = last ? static_cast<double>(t_us) * 1e-6
                                  : std::nextafter(static_cast<double>(*it) * 1e-6, 0.0);
    if (stop_on_irq) {
      if (sim.run_until_irq(kTagNode, seg_end_s)) {
        const auto w = static_cast<std::uint64_t>(std::ceil(sim.now() * 1e6));
        t_irq_us = std::min(std::max(w, now_us_), t_us);
        return true;
      }
    } else {
      sim.run_until(seg_end_s);
    }
    if (last) {
      radio_us_[unit] = std::max(cur, t_us);
      return false;
    }
    radio_us_[unit] = *it;
  }
}

void ArmBench::latch_rows(std::size_t unit, std::uint64_t t_us) {
  if (!started_) return;
  ArmBenchUnitCounters& c = counters_.unit[unit];
  while (next_row_[unit] < imu_[unit].size()) {
    const std::size_t i = next_row_[unit];
    const std::uint64_t t = imu_edge_time_us(unit, i);
    if (t > t_us) break;
    mpu_[unit]->push_sample(imu_[unit][i]);
    ++next_row_[unit];
    ++c.rows_latched;
    if (!mpu_[unit]->data_ready_interrupt_enabled()) {
      ++c.edges_disabled;
    } else if (drop_edge[unit].count(i)) {
      ++c.edges_dropped;
    } else {
      ++c.edges_raised;
      pending_edges_us_[unit].push_back(t);
    }
  }
}

bool ArmBench::advance_to(std::uint64_t t_us) {
  if (t_us < now_us_) t_us = now_us_;
  bool ok = true;
  for (std::size_t u = 0; u < kUnits; ++u) {
    try {
      std::uint64_t unused = 0;
      run_radio(u, t_us, false, unused);
    } catch (const std::exception& e) {
      record_error(std::string(unit_name(u)) + " radio: " + e.what());
      ok = false;
    }
    ok = !collect_radio_errors(u) && ok;
    try {
      latch_rows(u, t_us);
    } catch (const std::exception& e) {
      record_error(std::string(unit_name(u)) + " mpu9250: " + e.what());
      ok = false;
    }
  }
  now_us_ = t_us;
  return ok;
}

bool ArmBench::collect_radio_errors(std::size_t unit) {
  // Chips only append to their error lists: what lies beyond each chip's count seen is new.
  std::vector<std::size_t>& seen = chip_errors_seen_[unit];
  seen.resize(radio_[unit]->node_count(), 0);
  bool any = false;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const std::vector<std::string>& e = radio_[unit]->chip(i).errors();
    for (std::size_t j = seen[i]; j < e.size(); ++j) {
      record_error(std::string(unit_name(unit)) + " radio: " + e[j]);
      any = true;
    }
    seen[i] = e.size();
  }
  return any;
}

void ArmBench::record_error(std::string msg) {
  errors_.push_back(std::move(msg));
}

hal::Status ArmBench::take_edge(std::size_t unit, std::uint64_t& t_us) {
  auto& pend = pending_edges_us_[unit];
  ArmBenchUnitCounters& c = counters_.unit[unit];
  t_us = pend.back();
  c.overruns += pend.size() - 1;
  ++c.edges_returned;
  pend.clear();
  return hal::Status::kOk;
}

hal::Status ArmBench::wait_mpu(std::size_t unit, std::uint32_t timeout_us, std::uint64_t& t_us) {
  if (!started_) {
    record_error(std::string(unit_name(unit)) +
                 " bench: wait for data-ready before start() (call start() after the node's init)");
    return hal::Status::kBusError;
  }
  if (!pending_edges_us_[unit].empty()) return take_edge(unit, t_us);
  const std::uint64_t deadline = now_us_ + timeout_us;
  while (next_row_[unit] < imu_[unit].size()) {
    const std::uint64_t t = imu_edge_time_us(unit, next_row_[unit]);
    if (t > deadline) break;
    if (!advance_to(t)) return hal::Status::kBusError;
    if (!pending_edges_us_[unit].empty()) return take_edge(unit, t_us);
  }
  if (next_row_[unit] >= imu_[unit].size()) return hal::Status::kEndOfTrace;
  if (!advance_to(deadline)) return hal::Status::kBusError;
  ++counters_.unit[unit].mpu_timeouts;
  return hal::Status::kTimeout;
}

hal::Status ArmBench::wait_irq(std::size_t unit, std::uint32_t timeout_us, std::uint64_t& t_us) {
  ++counters_.unit[unit].irq_waits;
  if (tag_chip(unit).irq()) {
    t_us = now_us_;
    return hal::Status::kOk;
  }
  const std::uint64_t deadline = now_us_ + timeout_us;
  std::uint64_t t_irq = 0;
  bool raised = false;
  try {
    raised = run_radio(unit, deadline, true, t_irq);
  } catch (const std::exception& e) {
    record_error(std::string(unit_name(unit)) + " radio: " + e.what());
    return hal::Status::kBusError;
  }
  if (!advance_to(raised ? t_irq : deadline)) return hal::Status::kBusError;
  if (raised) {
    t_us = t_irq;
    return hal::Status::kOk;
  }
  ++counters_.unit[unit].irq_timeouts;
  return hal::Status::kTimeout;
}

// ---- HAL adapters ---------------------------------------------------------------------------

hal::Status ArmBench::BenchSpi::transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx,
                                         std::size_t len, std::uint32_t clock_hz) {
  for (std::size_t u = 0; u < kUnits; ++u) {
    if (cs == ArmBenchWiring::mpu_cs(u)) {
      try {
        return b_.mpu_[u]->spi_transfer(tx, rx, len, clock_hz);
      } catch (const std::exception& e) {
        b_.record_error(std::string(unit_name(u)) + " mpu9250: " + e.what());
        return hal::Status::kBusError;
      }
    }
    if (cs == ArmBenchWiring::dw_cs(u)) {
      hal::Status s = hal::Status::kOk;
      try {
        s = b_.tag_chip(u).transfer(cs, tx, rx, len, clock_hz);
      } catch (const std::exception& e) {
        b_.record_error(std::string(unit_name(u)) + " radio: " + e.what());
        return hal::Status::kBusError;
      }
      if (b_.collect_radio_errors(u)) return hal::Status::kBusError;
      return s;
    }
  }
  b_.record_error("arm bench: SPI transfer on chip select " + std::to_string(cs) +
                  ": nothing wired there (0/1 MPU-9250 ua/fa, 2/3 DW1000 ua/fa)");
  return hal::Status::kInvalidArg;
}

hal::Status ArmBench::BenchGpio::set(std::uint32_t line, bool /*level*/) {
  for (std::size_t u = 0; u < kUnits; ++u)
    if (line == ArmBenchWiring::dw_irq_line(u)) return hal::Status::kOk;  // RSTn / WAKEUP: ignored
  b_.record_error("arm bench: GPIO set on line " + std::to_string(line) +
                  ": not an output (0/1 are the MPU-9250 INT inputs)");
  return hal::Status::kInvalidArg;
}

hal::Status ArmBench::BenchGpio::get(std::uint32_t line, bool& level) {
  for (std::size_t u = 0; u < kUnits; ++u) {
    if (line == ArmBenchWiring::mpu_int_line(u)) {
      level = false;  // INT is a 50 us pulse: low whenever the firmware looks
      return hal::Status::kOk;
    }
    if (line == ArmBenchWiring::dw_irq_line(u)) {
      level = b_.tag_chip(u).irq();
      return hal::Status::kOk;
    }
  }
  b_.record_error("arm bench: GPIO get on line " + std::to_string(line) +
                  ": nothing wired there (0/1 MPU INT, 2/3 DW1000 IRQ)");
  return hal::Status::kInvalidArg;
}

hal::Status ArmBench::BenchGpio::wait_edge(std::uint32_t line, hal::Edge edge,
                                           std::uint32_t timeout_us, std::uint64_t& t_us) {
  for (std::size_t u = 0; u < kUnits; ++u) {
    const bool mpu = line == ArmBenchWiring::mpu_int_line(u);
    const bool dw = line == ArmBenchWiring::dw_irq_line(u);
    if (!mpu && !dw) continue;
    if (edge == hal::Edge::kFalling) {
      b_.record_error("arm bench: wait for a falling edge on line " + std::to_string(line) +
                      ": only rising edges are simulated");
      return hal::Status::kInvalidArg;
    }
    return mpu ? b_.wait_mpu(u, timeout_us, t_us) : b_.wait_irq(u, timeout_us, t_us);
  }
  b_.record_error("arm bench: wait_edge on line " + std::to_string(line) +
                  ": nothing wired there (0/1 MPU INT, 2/3 DW1000 IRQ)");
  return hal::Status::kInvalidArg;
}

void ArmBench::BenchClock::sleep_us(std::uint32_t us) {
  b_.advance_to(b_.now_us_ + us);
}

}  // namespace bracelet::hostsim::node
