// The virtual radio: one tag and N anchors, each a register-level DW1000 model (virtual_dw1000.hpp)
// driven by the firmware's own driver (drivers/dw1000) and DS-TWR role (TwrTag / TwrAnchor), on a
// discrete-event medium.
//
// Each device has its own clock (offset ppm, drift) and physical antenna delays; the medium
// delivers a frame at RMARKER + time of flight from geometry, plus, on the tag-anchor links, a
// per-anchor range bias, NLOS excess path (a state that holds for nlos_coherence_s, so a whole
// exchange sees it), outliers, timestamp noise, frame loss, CRC and PHY header errors. Firmware
// runs when its IRQ line rises (after irq_latency_s) and on the tag's loop ticks. Seeded: the same
// seed and inputs give the same frames, timestamps and ranges.
//
// Limits: SPI transactions take no simulated time; overlapping frames do not collide.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "radio/virtual_dw1000.hpp"
#include "trace/recording.hpp"

namespace bracelet::hostsim::radio {

/// Channel effects on the frames between the tag and one anchor (both directions).
struct LinkParams {
  double range_bias_m = 0.0;         ///< constant extra path [m] (e.g. uncalibrated antenna delay)
  double range_noise_m = 0.0;        ///< timestamp noise per reception, 1 sigma [m]
  double nlos_probability = 0.0;     ///< share of coherence intervals the link is NLOS
  double nlos_excess_mean_m = 0.3;   ///< NLOS excess path, exponential with this mean [m]
  double outlier_probability = 0.0;  ///< per reception: a gross timing error
  double outlier_max_m = 20.0;       ///< outlier excess path, uniform in [0, max] [m]
  double frame_loss_probability = 0.0;        ///< per reception: nothing heard
  double crc_error_probability = 0.0;         ///< per reception: frame received with a bad FCS
  double phy_header_error_probability = 0.0;  ///< per reception: PHY header error
  /// Range used instead of the geometry (playback of recorded ranges); NaN = the link is dead.
  bool use_range_override = false;
  double range_override_m = 0.0;
};

struct MediumParams {
  std::uint64_t seed = 1;
  double irq_latency_s = 5e-6;      ///< IRQ edge to firmware running
  double nlos_coherence_s = 0.05;   ///< how long an NLOS draw holds
  double tag_loop_period_s = 0.01;  ///< the node's 100 Hz loop: tag step() ticks during a round
  /// false: the roles are not stepped on IRQ (driver-level tests drive the Dw1000 objects
  /// directly).
  bool run_firmware = true;
  /// true: the tag's firmware (its Dw1000 driver and TwrTag) runs outside the simulator, e.g. the
  /// node loop on a bench (host-sim/node/arm_bench.hpp) talking to chip(tag) through its own SPI
  /// and reading its IRQ level. Then init() leaves the tag chip alone (the external driver
  /// initialises it), the tag's IRQ schedules no wake, wake() and the loop ticks never step the
  /// internal tag role, and run_round() must not be used (it throws std::logic_error). The anchors'
  /// roles still run inside the simulator.
  bool tag_firmware_external = false;
};

struct NodeSpec {
  VirtualDw1000Params chip;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  dw1000::Config radio;
};

class RadioSim : public Air {
 public:
  explicit RadioSim(const MediumParams& params = {});
  ~RadioSim() override;
  RadioSim(const RadioSim&) = delete;
  RadioSim& operator=(const RadioSim&) = delete;

  /// The tag (exactly one, added first). Returns its node index.
  std::size_t add_tag(const NodeSpec& spec, const dw1000::TagParams& params);
  /// An anchor and its link to the tag. Returns its node index.
  std::size_t add_anchor(const NodeSpec& spec, const dw1000::AnchorParams& params,
                         const LinkParams& link = {});
  /// Runs Dw1000::init() on every node (DEV_ID check, configuration) and starts the anchors. On
  /// failure `error` names the node and the driver's detail.
  bool init(std::string& error);

  /// Processes every event up to true time t [s].
  void run_until(double t_s);
  /// Like run_until(t_max_s), but stops as soon as chip(node)'s IRQ line is high (checked before
  /// the first event and after each one): returns true with now() = the time of the event that
  /// raised it (unchanged if it was high already). false: the line stayed low, now() = t_max_s.
  bool run_until_irq(std::size_t node, double t_max_s);
  /// Starts a tag round now and runs until it is complete (or timeout_s passes: false).
  bool run_round(dw1000::RangingRound& out, double timeout_s = 0.1);

  void set_position(std::size_t node, const Eigen::Vector3d& p_m) { nodes_[node].position = p_m; }
  const Eigen::Vector3d& position(std::size_t node) const { return nodes_[node].position; }
  /// Link of anchor number k (0-based, in add order).
  LinkParams& link(std::size_t k) { return nodes_[anchor_nodes_.at(k)].link; }

  std::size_t node_count() const { return nodes_.size(); }
  std::size_t anchor_count() const { return anchor_nodes_.size(); }
  std::size_t anchor_node(std::size_t k) const { return anchor_nodes_.at(k); }
  VirtualDw1000& chip(std::size_t node) { return *nodes_[node].chip; }
  dw1000::Dw1000& driver(std::size_t node) { return *nodes_[node].driver; }
  dw1000::TwrTag& tag() { return *nodes_[tag_node_].tag; }
  dw1000::TwrAnchor& anchor(std::size_t k) { return *nodes_[anchor_nodes_.at(k)].anchor; }
  /// The host clock the firmware of a node sees (true time; the MCU clock is not modelled).
  hal::Clock& host_clock(std::size_t node);
  /// Interposes `spi` (e.g. a trace recorder wrapping chip(node)) between the driver and the chip.
  /// Call before init(); the wrapper must outlive the simulator.
  void set_driver_spi(std::size_t node, hal::Spi& spi);
  void set_driver_gpio(std::size_t node, hal::Gpio& gpio);
  /// Records everything the firmware of `node` does on its HAL (SPI, GPIO, clock) into `rec`, in
  /// the trace format of host-sim/trace. Call before init(); `rec` must outlive the simulator. The
  /// recorder's time source should be host_clock(node).
  void record(std::size_t node, trace::Recorder& rec);

  /// A rogue transmitter: `mac_frame` (without FCS; the FCS is added) reaches `node`'s antenna with
  /// its RMARKER at true time t_arrival_s, in the mode that node listens to (replay and spoofing
  /// tests).
  void inject_frame(std::size_t node, const std::vector<std::uint8_t>& mac_frame,
                    double t_arrival_s);

  /// Every error any chip model recorded, prefixed by the chip name.
  std::vector<std::string> model_errors() const;
  std::uint64_t frames_on_air() const { return frames_on_air_; }

  // Air
  double now() const override { return now_; }
  void transmit(VirtualDw1000& from, const TxFrame& frame) override;
  void schedule(VirtualDw1000& dev, double t_s, int kind, std::uint64_t gen) override;
  void irq_changed(VirtualDw1000& dev) override;

 private:
  class SimClock;
  struct Node {
    std::unique_ptr<VirtualDw1000> chip;
    std::unique_ptr<SimClock> clock;
    std::unique_ptr<dw1000::Dw1000> driver;
    std::unique_ptr<dw1000::TwrTag> tag;
    std::unique_ptr<dw1000::TwrAnchor> anchor;
    Eigen::Vector3d position;
    dw1000::Config radio;
    bool is_tag = false;
    dw1000::TagParams tag_params;
    dw1000::AnchorParams anchor_params;
    LinkParams link;
    hal::Spi* spi = nullptr;
    hal::Gpio* gpio = nullptr;
    hal::Clock* fw_clock = nullptr;
    std::unique_ptr<trace::RecordingSpi> rec_spi;
    std::unique_ptr<trace::RecordingGpio> rec_gpio;
    std::unique_ptr<trace::RecordingClock> rec_clock;
    bool wake_pending = false;
    double nlos_drawn_s = -std::numeric_limits<double>::infinity();
    double nlos_excess_m = 0.0;
  };
  enum class EvType : std::uint8_t { kChip, kDeliver, kWake, kTagLoop };
  struct Ev {
    double t;
    std::uint64_t seq;
    EvType type;
    std::size_t node;
    int kind;
    std::uint64_t gen;
    std::shared_ptr<const TxFrame> frame;
    std::size_t from;
    double t_arrival;
    RxOutcome outcome;
    double noise_ticks;
  };
  struct Later {
    bool operator()(const Ev& a, const Ev& b) const {
      return a.t > b.t || (a.t == b.t && a.seq > b.seq);
    }
  };

  std::size_t add_node(const NodeSpec& spec);
  std::size_t node_of(const VirtualDw1000& chip) const;
  void push(Ev ev);
  void dispatch(const Ev& ev);
  /// Processes the next event if it is due at or before t_s; false when none is.
  bool run_next_until(double t_s);
  void wake(std::size_t node);
  void build_driver(Node& n);

  MediumParams params_;
  std::vector<Node> nodes_;
  std::vector<std::size_t> anchor_nodes_;
  std::size_t tag_node_ = static_cast<std::size_t>(-1);
  std::priority_queue<Ev, std::vector<Ev>, Later> queue_;
  double now_ = 0.0;
  std::uint64_t seq_ = 0;
  std::uint64_t frames_on_air_ = 0;
  bool dispatching_ = false;
  bool tag_loop_running_ = false;
  std::uint64_t tag_loop_gen_ = 0;
  std::mt19937_64 rng_;
};

}  // namespace bracelet::hostsim::radio
