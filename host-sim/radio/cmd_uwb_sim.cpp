// host-sim uwb-sim: DS-TWR rounds between a tag and four anchors on the virtual radio, through the
// firmware's driver and roles; prints the DS-TWR and single-sided range errors per anchor and
// writes the tag's HAL traffic as a trace.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "commands.hpp"
#include "io/cli.hpp"
#include "radio/radio_sim.hpp"
#include "trace/recording.hpp"
#include "trace/trace.hpp"

namespace bracelet::hostsim {
namespace {

const char kHelp[] =
    "usage: host-sim uwb-sim [--rounds N] [--seed S] [--distance M] [--tag-ppm P] [--anchor-ppm "
    "P]\n"
    "                        [--noise M] [--loss P] [--nlos P] [--trace OUT.trace]\n"
    "\n"
    "A tag at the origin and four anchors at DISTANCE (default 10 m) along +x, +y, -x, -y, ranging "
    "by\n"
    "DS-TWR at 10 Hz through the firmware's DW1000 driver and TwrTag/TwrAnchor roles on "
    "register-level\n"
    "DW1000 models. Prints, per anchor, the DS-TWR error and the single-sided TWR error.\n"
    "  --rounds      rounds to run (default 100; at most 100000 with --trace)\n"
    "  --seed        random seed of the medium (default 1)\n"
    "  --tag-ppm     tag clock offset [ppm] (default +20)\n"
    "  --anchor-ppm  anchor clock offsets [ppm]: anchors get -P, +P, -P, +P (default 20)\n"
    "  --noise       RX timestamp noise, 1 sigma [m] (default 0)\n"
    "  --loss        frame loss probability per reception on every link (default 0)\n"
    "  --nlos        NLOS probability per 50 ms on every link, excess mean 0.3 m (default 0)\n"
    "  --trace       write the tag's SPI/GPIO/clock traffic (host-sim trace format v1)\n";

struct Stats {
  int n = 0;
  double sum_ds = 0, max_ds = 0, sum_ss = 0;
};

}  // namespace

int cmd_uwb_sim(int argc, char** argv) {
  int rounds = 100;
  std::uint64_t seed = 1;
  double distance = 10.0, tag_ppm = 20.0, anchor_ppm = 20.0, noise = 0.0, loss = 0.0, nlos = 0.0;
  std::string trace_path;
  struct Number {
    const char* name;
    double* value;
  };
  const Number numbers[] = {
      {"--distance", &distance}, {"--tag-ppm", &tag_ppm}, {"--anchor-ppm", &anchor_ppm},
      {"--noise", &noise},       {"--loss", &loss},       {"--nlos", &nlos}};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const Number* number = nullptr;
    for (const Number& n : numbers)
      if (a == n.name) number = &n;
    const bool counted = a == "--rounds" || a == "--seed";
    if ((number != nullptr || counted) && i + 1 >= argc) {
      std::fprintf(stderr, "uwb-sim: %s needs a value\n", a.c_str());
      return 2;
    }
    if (a == "--help" || a == "-h") {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (number != nullptr) {
      if (!parse_number(argv[++i], *number->value)) {
        std::fprintf(stderr, "uwb-sim: %s: '%s' is not a number\n", a.c_str(), argv[i]);
        return 2;
      }
    } else if (counted) {
      std::uint64_t v = 0;
      if (!parse_u64(argv[++i], v) || (a == "--rounds" && v > 1000000000u)) {
        std::fprintf(stderr, "uwb-sim: %s: '%s' is not an integer%s\n", a.c_str(), argv[i],
                     a == "--rounds" ? " in 0..1000000000" : " >= 0");
        return 2;
      }
      if (a == "--rounds") {
        rounds = static_cast<int>(v);
      } else {
        seed = v;
      }
    } else if (a == "--trace") {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "uwb-sim: --trace needs a path\n");
        return 2;
      }
      trace_path = argv[++i];
    } else {
      std::fprintf(stderr, "uwb-sim: unknown argument '%s'\n%s", a.c_str(), kHelp);
      return 2;
    }
  }
  if (rounds < 1 || distance <= 0 || loss < 0 || loss > 1 || nlos < 0 || nlos > 1 || noise < 0) {
    std::fprintf(stderr,
                 "uwb-sim: need rounds >= 1, distance > 0, 0 <= loss, nlos <= 1, noise >= 0\n");
    return 2;
  }
  // A trace is held in memory until written: about 160 records a round.
  constexpr int kMaxTracedRounds = 100000;
  if (!trace_path.empty() && rounds > kMaxTracedRounds) {
    std::fprintf(stderr,
                 "uwb-sim: --rounds %d with --trace: more than %d rounds (the trace is held in "
                 "memory)\n",
                 rounds, kMaxTracedRounds);
    return 1;
  }

  radio::MediumParams mp;
  mp.seed = seed;
  radio::RadioSim sim(mp);
  radio::NodeSpec tag;
  tag.chip.name = "tag";
  tag.chip.clock.offset_ppm = tag_ppm;
  tag.chip.rx_timestamp_noise_m = noise;
  tag.radio.short_address = 0x0B01;
  sim.add_tag(tag, dw1000::TagParams{});
  const Eigen::Vector3d dirs[4] = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  for (int k = 0; k < 4; ++k) {
    radio::NodeSpec an;
    an.chip.name = "anchor" + std::to_string(k + 1);
    an.chip.clock.offset_ppm = (k % 2 == 0) ? -anchor_ppm : anchor_ppm;
    an.chip.clock.start_ticks = 2.5e11 * (k + 1);
    an.chip.rx_timestamp_noise_m = noise;
    an.position_m = distance * dirs[k];
    an.radio.short_address = static_cast<std::uint16_t>(0x0A01 + k);
    radio::LinkParams link;
    link.frame_loss_probability = loss;
    link.nlos_probability = nlos;
    sim.add_anchor(an, dw1000::AnchorParams{}, link);
  }
  trace::Recorder rec(sim.host_clock(0));
  if (!trace_path.empty()) sim.record(0, rec);
  std::string err;
  if (!sim.init(err)) {
    std::fprintf(stderr, "uwb-sim: %s\n", err.c_str());
    return 1;
  }
  Stats st[4];
  int gaps = 0;
  for (int r = 0; r < rounds; ++r) {
    dw1000::RangingRound round;
    if (!sim.run_round(round)) {
      std::fprintf(stderr, "uwb-sim: round %d did not finish\n", r);
      return 1;
    }
    for (std::size_t k = 0; k < 4; ++k) {
      const dw1000::AnchorRange& a = round.anchors[k];
      if (!a.valid) {
        ++gaps;
        continue;
      }
      const double e_ds = a.range_m - distance;
      st[k].n++;
      st[k].sum_ds += e_ds;
      st[k].max_ds = std::max(st[k].max_ds, std::abs(e_ds));
      st[k].sum_ss += a.ss_range_m - distance;
    }
    sim.run_until(sim.now() + 0.1 - std::fmod(sim.now(), 0.1));
  }
  std::printf("uwb-sim: %d rounds, %.1f m, tag %+.1f ppm, noise %.3f m, loss %.2f, nlos %.2f\n",
              rounds, distance, tag_ppm, noise, loss, nlos);
  std::printf("anchor  ppm     n  DS mean err [m]  DS max |err| [m]  SS mean err [m]\n");
  for (int k = 0; k < 4; ++k) {
    const double ppm = (k % 2 == 0) ? -anchor_ppm : anchor_ppm;
    if (st[k].n == 0) {
      std::printf("%6d  %+5.1f  %4d  -\n", k + 1, ppm, 0);
      continue;
    }
    std::printf("%6d  %+5.1f  %4d  %15.4f  %16.4f  %15.3f\n", k + 1, ppm, st[k].n,
                st[k].sum_ds / st[k].n, st[k].max_ds, st[k].sum_ss / st[k].n);
  }
  const dw1000::TwrCounters& c = sim.tag().counters();
  const dw1000::Counters& d = sim.driver(0).counters();
  std::printf("gaps %d, tag rejected frames %u, tag RX timeouts %u, RX resets %u, late TX %u\n",
              gaps, c.rejected_total(), d.rx_frame_wait_timeout, d.rx_resets, c.tx_late);
  for (const std::string& e : sim.model_errors()) std::fprintf(stderr, "model: %s\n", e.c_str());
  if (!trace_path.empty()) {
    rec.trace().header.producer = "host-sim uwb-sim";
    rec.trace().header.devices.push_back(
        {"dw1000", {{"role", "tag"}, {"bus", "spi"}, {"cs", "0"}, {"irq_line", "0"}}});
    rec.trace().header.notes.push_back("DS-TWR tag, " + std::to_string(rounds) + " rounds, seed " +
                                       std::to_string(seed));
    if (!trace::save_trace(trace_path, rec.trace(), err)) {
      std::fprintf(stderr, "uwb-sim: %s\n", err.c_str());
      return 1;
    }
    std::printf("trace: %s (%zu records)\n", trace_path.c_str(), rec.trace().records.size());
  }
  return sim.model_errors().empty() ? 0 : 1;
}

}  // namespace bracelet::hostsim
