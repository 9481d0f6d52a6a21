// A tag and four anchors in the virtual radio, for the tests of tests/radio.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "radio/radio_sim.hpp"

namespace bracelet::hostsim::radio::testing {

struct WorldSpec {
  std::uint64_t seed = 1;
  double tag_ppm = 0.0;
  std::array<double, 4> anchor_ppm = {0.0, 0.0, 0.0, 0.0};
  double drift_ppm_per_s = 0.0;
  Eigen::Vector3d tag_position_m = Eigen::Vector3d(1.0, 0.5, 1.0);
  std::array<Eigen::Vector3d, 4> anchor_position_m = {
      Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(4, 0, 0.1), Eigen::Vector3d(4, 4, 0),
      Eigen::Vector3d(0, 4, 2.5)};
  std::array<LinkParams, 4> links{};
  double rx_noise_m = 0.0;
  std::array<double, 5> start_ticks = {1.0e5, 7.7e11, 3.1e10, 1.09e12, 5.5e11};
  /// Called after the nodes are added, before init (e.g. to attach a trace recorder).
  std::function<void(RadioSim&)> before_init;
};

inline std::unique_ptr<RadioSim> make_world(const WorldSpec& w, std::string& err) {
  MediumParams mp;
  mp.seed = w.seed;
  auto sim = std::make_unique<RadioSim>(mp);
  NodeSpec tag;
  tag.chip.name = "tag";
  tag.chip.clock.offset_ppm = w.tag_ppm;
  tag.chip.clock.drift_ppm_per_s = w.drift_ppm_per_s;
  tag.chip.clock.start_ticks = w.start_ticks[0];
  tag.chip.rx_timestamp_noise_m = w.rx_noise_m;
  tag.position_m = w.tag_position_m;
  tag.radio.short_address = 0x0B01;
  sim->add_tag(tag, dw1000::TagParams{});
  for (std::size_t k = 0; k < 4; ++k) {
    NodeSpec a;
    a.chip.name = "anchor" + std::to_string(k + 1);
    a.chip.clock.offset_ppm = w.anchor_ppm[k];
    a.chip.clock.drift_ppm_per_s = -w.drift_ppm_per_s;
    a.chip.clock.start_ticks = w.start_ticks[k + 1];
    a.chip.rx_timestamp_noise_m = w.rx_noise_m;
    a.position_m = w.anchor_position_m[k];
    a.radio.short_address = static_cast<std::uint16_t>(0x0A01 + k);
    sim->add_anchor(a, dw1000::AnchorParams{}, w.links[k]);
  }
  if (w.before_init) w.before_init(*sim);
  if (!sim->init(err)) return nullptr;
  return sim;
}

inline double true_range(RadioSim& sim, std::size_t k) {
  return (sim.position(0) - sim.position(sim.anchor_node(k))).norm();
}

}  // namespace bracelet::hostsim::radio::testing
