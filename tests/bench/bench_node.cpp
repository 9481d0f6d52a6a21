// The full node loop's cost per simulated second: firmware/app ArmNode with two units
// replaying the bundled trace of motion 1 (63 s, host-sim/data/motion1/node.trace.xz), per fusion
// method. The time includes the trace replay HAL (matching every recorded SPI/GPIO/clock call,
// about 43 per tick), so it is an upper bound of the loop's own work; the loop alone on the MCU
// builds is counted in instructions by `make targets`. Counter us_per_sim_s: microseconds of CPU
// per simulated second (100 ticks); core_pct: that as a percentage of one core.
#include <benchmark/benchmark.h>

#include <string>

#include "armnode/node_runner.hpp"
#include "sim/recording.hpp"
#include "trace/trace.hpp"

namespace app = bracelet::app;
namespace hs = bracelet::hostsim;

namespace {

struct Motion1 {
  hs::Recording meta;
  hs::trace::Trace trace;
  bool ok = false;
  std::string error;
  Motion1() {
    const std::string d = std::string(BRACELET_SOURCE_DIR) + "/host-sim/data/motion1";
    ok = hs::read_recording_meta(d, meta, error) &&
         hs::trace::load_trace(d + "/node.trace.xz", trace, error);
  }
};

const Motion1& motion1() {
  static const Motion1 m;
  return m;
}

void BM_NodeLoopReplay(benchmark::State& state) {
  const Motion1& m = motion1();
  if (!m.ok) {
    state.SkipWithError(m.error.c_str());
    return;
  }
  hs::armnode::NodeRunOptions opt;
  opt.method = static_cast<app::ArmMethod>(state.range(0));
  opt.init_from_reference = true;
  state.SetLabel(app::to_string(opt.method));
  double sim_s = 0;
  for (auto _ : state) {
    hs::armnode::NodeRunOutput out;
    std::string error;
    if (!hs::armnode::run_node_replay(m.trace, "motion1", m.meta, opt, out, error)) {
      state.SkipWithError(error.c_str());
      return;
    }
    sim_s += static_cast<double>(out.records.size()) * 0.01;
    benchmark::DoNotOptimize(out.records.back());
  }
  // kIsRate | kInvert: (measured time) / value; value = simulated seconds / 1e6 gives us per
  // simulated second, and per 1e4 the percentage of one core.
  state.counters["us_per_sim_s"] =
      benchmark::Counter(sim_s / 1e6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["core_pct"] =
      benchmark::Counter(sim_s / 100.0, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

BENCHMARK(BM_NodeLoopReplay)
    ->DenseRange(0, app::kArmMethodCount - 1)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

BENCHMARK_MAIN();
