#include "radio/radio_sim.hpp"

#include <algorithm>
#include <stdexcept>

#include "bracelet/dw1000/frame.hpp"

namespace bracelet::hostsim::radio {

class RadioSim::SimClock : public hal::Clock {
 public:
  explicit SimClock(RadioSim& sim) : sim_(sim) {}
  std::uint64_t now_us() override {
    return static_cast<std::uint64_t>(std::max(0.0, sim_.now_) * 1e6);
  }
  void sleep_us(std::uint32_t us) override {
    // Start-up delays (init) advance the simulation; inside an event the firmware must not block.
    if (sim_.dispatching_) {
      throw std::logic_error("radio sim: firmware slept inside an event (the loop must not block)");
    }
    sim_.run_until(sim_.now_ + 1e-6 * us);
  }

 private:
  RadioSim& sim_;
};

RadioSim::RadioSim(const MediumParams& params) : params_(params), rng_(params.seed) {}

RadioSim::~RadioSim() = default;

std::size_t RadioSim::add_node(const NodeSpec& spec) {
  Node n;
  n.chip = std::make_unique<VirtualDw1000>(*this, spec.chip);
  n.clock = std::make_unique<SimClock>(*this);
  n.position = spec.position_m;
  n.radio = spec.radio;
  n.spi = n.chip.get();
  n.gpio = n.chip.get();
  n.fw_clock = n.clock.get();
  nodes_.push_back(std::move(n));
  return nodes_.size() - 1;
}

void RadioSim::build_driver(Node& n) {
  n.tag.reset();
  n.anchor.reset();
  n.driver = std::make_unique<dw1000::Dw1000>(*n.spi, *n.gpio, *n.fw_clock, n.radio);
  if (n.is_tag) {
    n.tag = std::make_unique<dw1000::TwrTag>(*n.driver, *n.fw_clock, n.tag_params);
  } else {
    n.anchor = std::make_unique<dw1000::TwrAnchor>(*n.driver, *n.fw_clock, n.anchor_params);
  }
}

std::size_t RadioSim::add_tag(const NodeSpec& spec, const dw1000::TagParams& params) {
  if (tag_node_ != static_cast<std::size_t>(-1)) throw std::logic_error("radio sim: one tag only");
  const std::size_t i = add_node(spec);
  Node& n = nodes_[i];
  n.is_tag = true;
  n.tag_params = params;
  build_driver(n);
  tag_node_ = i;
  return i;
}

std::size_t RadioSim::add_anchor(const NodeSpec& spec, const dw1000::AnchorParams& params,
                                 const LinkParams& link) {
  const std::size_t i = add_node(spec);
  Node& n = nodes_[i];
  n.link = link;
  n.anchor_params = params;
  build_driver(n);
  anchor_nodes_.push_back(i);
  return i;
}

hal::Clock& RadioSim::host_clock(std::size_t node) {
  return *nodes_.at(node).clock;
}

void RadioSim::set_driver_spi(std::size_t node, hal::Spi& spi) {
  Node& n = nodes_.at(node);
  n.spi = &spi;
  build_driver(n);  // same configuration, new bus
}

void RadioSim::set_driver_gpio(std::size_t node, hal::Gpio& gpio) {
  Node& n = nodes_.at(node);
  n.gpio = &gpio;
  build_driver(n);
}

void RadioSim::record(std::size_t node, trace::Recorder& rec) {
  Node& n = nodes_.at(node);
  n.rec_spi = std::make_unique<trace::RecordingSpi>(*n.spi, rec);
  n.rec_gpio = std::make_unique<trace::RecordingGpio>(*n.gpio, rec);
  n.rec_clock = std::make_unique<trace::RecordingClock>(*n.fw_clock, rec);
  n.spi = n.rec_spi.get();
  n.gpio = n.rec_gpio.get();
  n.fw_clock = n.rec_clock.get();
  build_driver(n);
}

bool RadioSim::init(std::string& error) {
  for (Node& n : nodes_) {
    if (n.is_tag && params_.tag_firmware_external) continue;  // the external driver inits it
    const dw1000::Error e = n.driver->init();
    if (e != dw1000::Error::kOk) {
      error = n.chip->name() + ": " + dw1000::to_string(e) + ": " + n.driver->error_detail();
      return false;
    }
    if (n.anchor && params_.run_firmware && n.anchor->start() != dw1000::Error::kOk) {
      error = n.chip->name() + ": anchor start failed: " + n.driver->error_detail();
      return false;
    }
  }
  return true;
}

std::size_t RadioSim::node_of(const VirtualDw1000& chip) const {
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (nodes_[i].chip.get() == &chip) return i;
  }
  throw std::logic_error("radio sim: unknown chip");
}

void RadioSim::push(Ev ev) {
  ev.seq = seq_++;
  if (ev.t < now_) ev.t = now_;
  queue_.push(std::move(ev));
}

void RadioSim::schedule(VirtualDw1000& dev, double t_s, int kind, std::uint64_t gen) {
  Ev ev{};
  ev.t = t_s;
  ev.type = EvType::kChip;
  ev.node = node_of(dev);
  ev.kind = kind;
  ev.gen = gen;
  push(std::move(ev));
}

void RadioSim::irq_changed(VirtualDw1000& dev) {
  const std::size_t i = node_of(dev);
  Node& n = nodes_[i];
  if (n.is_tag && params_.tag_firmware_external) return;  // the external firmware reads the line
  if (n.wake_pending || !n.chip->irq()) return;
  n.wake_pending = true;
  Ev ev{};
  ev.t = now_ + params_.irq_latency_s;
  ev.type = EvType::kWake;
  ev.node = i;
  push(std::move(ev));
}

void RadioSim::transmit(VirtualDw1000& from, const TxFrame& frame) {
  ++frames_on_air_;
  const std::size_t fi = node_of(from);
  auto shared = std::make_shared<const TxFrame>(frame);
  const FrameTiming ft = frame_timing(frame.mode, frame.psdu.size());
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (std::size_t ri = 0; ri < nodes_.size(); ++ri) {
    if (ri == fi) continue;
    Node& rx = nodes_[ri];
    // Channel effects apply to the tag-anchor links; anchor-anchor links are clean geometry.
    Node* anchor = nullptr;
    if (fi == tag_node_ && rx.anchor) anchor = &rx;
    if (ri == tag_node_ && nodes_[fi].anchor) anchor = &nodes_[fi];
    double dist_m = (nodes_[fi].position - rx.position).norm();
    RxOutcome outcome = RxOutcome::kGood;
    double noise_m = rx.chip->params().rx_timestamp_noise_m * n01(rng_);
    if (anchor) {
      const LinkParams& L = anchor->link;
      if (L.use_range_override) {
        if (std::isnan(L.range_override_m)) outcome = RxOutcome::kLost;
        dist_m = L.range_override_m;
      }
      dist_m += L.range_bias_m;
      if (L.nlos_probability > 0 && now_ - anchor->nlos_drawn_s >= params_.nlos_coherence_s) {
        anchor->nlos_drawn_s = now_;
        anchor->nlos_excess_m = 0.0;
        if (u01(rng_) < L.nlos_probability) {
          anchor->nlos_excess_m =
              std::exponential_distribution<double>(1.0 / L.nlos_excess_mean_m)(rng_);
        }
      }
      if (L.nlos_probability > 0) dist_m += anchor->nlos_excess_m;
      if (L.outlier_probability > 0 && u01(rng_) < L.outlier_probability) {
        dist_m += L.outlier_max_m * u01(rng_);
      }
      noise_m += L.range_noise_m * n01(rng_);
      const double r = u01(rng_);
      if (outcome != RxOutcome::kLost) {
        if (r < L.frame_loss_probability) {
          outcome = RxOutcome::kLost;
        } else if (r < L.frame_loss_probability + L.phy_header_error_probability) {
          outcome = RxOutcome::kPhyHeaderError;
        } else if (r < L.frame_loss_probability + L.phy_header_error_probability +
                           L.crc_error_probability) {
          outcome = RxOutcome::kCrcError;
        }
      }
    }
    if (outcome == RxOutcome::kLost) continue;
    const double t_arr = frame.t_rmarker_s + dist_m / dw1000::kSpeedOfLightMps;
    rx.chip->preamble_incoming(t_arr - ft.shr_s, t_arr + ft.phr_s + ft.data_s);
    Ev ev{};
    ev.t = outcome == RxOutcome::kPhyHeaderError ? t_arr + ft.phr_s : t_arr + ft.phr_s + ft.data_s;
    ev.type = EvType::kDeliver;
    ev.node = ri;
    ev.frame = shared;
    ev.from = fi;
    ev.t_arrival = t_arr;
    ev.outcome = outcome;
    ev.noise_ticks = noise_m / dw1000::kSpeedOfLightMps * dw1000::kTickHz;
    push(std::move(ev));
  }
}

void RadioSim::inject_frame(std::size_t node, const std::vector<std::uint8_t>& mac_frame,
                            double t_arrival_s) {
  auto f = std::make_shared<TxFrame>();
  f->id = 0;
  f->mode = nodes_.at(node).chip->rx_mode();
  f->mode.preamble_symbols = nodes_[node].radio.preamble_symbols;
  f->mode.data_rate = static_cast<std::uint8_t>(nodes_[node].radio.data_rate);
  f->psdu = mac_frame;
  const std::uint16_t fcs = dw1000::fcs16(mac_frame.data(), mac_frame.size());
  f->psdu.push_back(static_cast<std::uint8_t>(fcs));
  f->psdu.push_back(static_cast<std::uint8_t>(fcs >> 8));
  const FrameTiming ft = frame_timing(f->mode, f->psdu.size());
  f->t_rmarker_s = t_arrival_s;
  nodes_[node].chip->preamble_incoming(t_arrival_s - ft.shr_s, t_arrival_s + ft.phr_s + ft.data_s);
  Ev ev{};
  ev.t = t_arrival_s + ft.phr_s + ft.data_s;
  ev.type = EvType::kDeliver;
  ev.node = node;
  ev.frame = f;
  ev.from = static_cast<std::size_t>(-1);
  ev.t_arrival = t_arrival_s;
  ev.outcome = RxOutcome::kGood;
  push(std::move(ev));
}

void RadioSim::wake(std::size_t node) {
  Node& n = nodes_[node];
  n.wake_pending = false;
  if (!params_.run_firmware) return;
  if (n.tag && !params_.tag_firmware_external) n.tag->step();
  if (n.anchor) n.anchor->step();
  if (n.chip->irq()) irq_changed(*n.chip);  // events left: run again
}

void RadioSim::dispatch(const Ev& ev) {
  switch (ev.type) {
    case EvType::kChip:
      nodes_[ev.node].chip->fire(ev.kind, ev.gen);
      break;
    case EvType::kDeliver:
      if (ev.from >= nodes_.size() || !nodes_[ev.from].chip->tx_cancelled(ev.frame->id)) {
        nodes_[ev.node].chip->receive(*ev.frame, ev.t_arrival, ev.outcome, ev.noise_ticks);
      }
      break;
    case EvType::kWake:
      wake(ev.node);
      break;
    case EvType::kTagLoop:
      if (tag_loop_running_ && ev.gen == tag_loop_gen_ && !params_.tag_firmware_external) {
        nodes_[tag_node_].tag->step();
        Ev next{};
        next.t = now_ + params_.tag_loop_period_s;
        next.type = EvType::kTagLoop;
        next.gen = tag_loop_gen_;
        push(std::move(next));
      }
      break;
  }
}

bool RadioSim::run_next_until(double t_s) {
  if (queue_.empty() || queue_.top().t > t_s) return false;
  const Ev ev = queue_.top();
  queue_.pop();
  now_ = std::max(now_, ev.t);
  dispatching_ = true;
  dispatch(ev);
  dispatching_ = false;
  return true;
}

void RadioSim::run_until(double t_s) {
  while (run_next_until(t_s)) {
  }
  now_ = std::max(now_, t_s);
}

bool RadioSim::run_until_irq(std::size_t node, double t_max_s) {
  const VirtualDw1000& chip = *nodes_.at(node).chip;
  if (chip.irq()) return true;
  while (run_next_until(t_max_s)) {
    if (chip.irq()) return true;
  }
  now_ = std::max(now_, t_max_s);
  return false;
}

bool RadioSim::run_round(dw1000::RangingRound& out, double timeout_s) {
  if (params_.tag_firmware_external) {
    throw std::logic_error(
        "radio sim: run_round() with tag_firmware_external (the tag's role "
        "runs outside the simulator)");
  }
  dw1000::TwrTag& t = tag();
  dispatching_ = true;
  const bool started = t.start_round();
  dispatching_ = false;
  if (!started) return false;
  tag_loop_running_ = true;
  ++tag_loop_gen_;
  Ev loop{};
  loop.t = now_ + params_.tag_loop_period_s;
  loop.type = EvType::kTagLoop;
  loop.gen = tag_loop_gen_;
  push(std::move(loop));
  const double t_end = now_ + timeout_s;
  while (!t.round_ready() && run_next_until(t_end)) {
  }
  tag_loop_running_ = false;  // the pending loop tick becomes a no-op
  return t.take_round(out);
}

std::vector<std::string> RadioSim::model_errors() const {
  std::vector<std::string> all;
  for (const Node& n : nodes_)
    all.insert(all.end(), n.chip->errors().begin(), n.chip->errors().end());
  return all;
}

}  // namespace bracelet::hostsim::radio
