#include "radio/range_playback.hpp"

#include <cmath>
#include <stdexcept>

namespace bracelet::hostsim::radio {

RangePlayback::RangePlayback(const RangePlaybackParams& params) {
  MediumParams mp;
  mp.seed = params.seed;
  sim_ = std::make_unique<RadioSim>(mp);
  NodeSpec tag;
  tag.chip.name = "tag";
  tag.chip.clock.offset_ppm = params.tag_clock_ppm;
  tag.chip.clock.start_ticks = 4.2e11;
  tag.radio.short_address = params.tag_address;
  dw1000::TagParams tp;
  tp.n_anchors = 4;
  for (std::size_t k = 0; k < 4; ++k) tp.anchors[k] = params.anchor_addresses[k];
  sim_->add_tag(tag, tp);
  for (std::size_t k = 0; k < 4; ++k) {
    NodeSpec a;
    a.chip.name = "anchor" + std::to_string(k + 1);
    a.chip.clock.offset_ppm = params.anchor_clock_ppm[k];
    a.chip.clock.start_ticks = 1.3e11 * static_cast<double>(k + 1);
    // Anchors 3 m apart (they only hear each other's frames, which they reject).
    a.position_m =
        Eigen::Vector3d(3.0 * static_cast<double>(k & 1), 3.0 * static_cast<double>(k >> 1), 2.0);
    a.radio.short_address = params.anchor_addresses[k];
    LinkParams link;
    link.use_range_override = true;
    link.range_override_m = std::numeric_limits<double>::quiet_NaN();
    sim_->add_anchor(a, dw1000::AnchorParams{}, link);
  }
  std::string err;
  if (!sim_->init(err)) throw std::runtime_error("range playback: " + err);
}

PlayedRound RangePlayback::ranging_round_from_ranges(double t_s,
                                                     const std::array<double, 4>& ranges_m) {
  if (!have_origin_) {
    have_origin_ = true;
    origin_s_ = t_s;
  }
  const double rel = t_s - origin_s_;
  if (rel > sim_->now()) sim_->run_until(rel);
  for (std::size_t k = 0; k < 4; ++k) {
    LinkParams& l = sim_->link(k);
    l.use_range_override = true;
    l.range_override_m =
        std::isfinite(ranges_m[k]) ? ranges_m[k] : std::numeric_limits<double>::quiet_NaN();
  }
  PlayedRound out;
  out.t_s = t_s;
  dw1000::RangingRound r;
  if (!sim_->run_round(r)) return out;  // every range stays a gap
  for (std::size_t k = 0; k < 4; ++k) {
    out.ranges[k].valid = r.anchors[k].valid;
    out.ranges[k].range_m = r.anchors[k].valid ? r.anchors[k].range_m : 0.0;
    out.ranges[k].status = r.anchors[k].status;
  }
  return out;
}

}  // namespace bracelet::hostsim::radio
