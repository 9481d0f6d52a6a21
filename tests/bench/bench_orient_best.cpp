// ns per update of the project's own orientation filter (OrientEskf, "best"): 9D and 6D x double /
// float / fixed, one sample per iteration (6D runs the gyro scale-factor estimation, 9D does not,
// as by default; best_9d_scale turns it on in 9D). The budget is VQF's ~310 ns per 9D sample.
// On a shared machine the wall time ("Time") includes the time other processes held the core;
// the CPU time is the filter's cost. Each row reports the 1-minute load average at its end
// (counter load1) so that a reader can tell the two apart: run with --benchmark_repetitions=5 and
// compare medians, and run `uptime` next to it.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/orient_eskf.hpp"

namespace {

using namespace bracelet::kernels;

// A ring of realistic samples (rotating body, noisy acc/mag; a few still samples so that every
// branch runs), 285.714 Hz like BROAD.
struct BestSamples {
  std::vector<Eigen::Vector3d> gyr, acc, mag;
  BestSamples() {
    for (int i = 0; i < 256; ++i) {
      const double t = i * 0.0035;
      const double k = i < 64 ? 0.0 : 1.0;  // the first quarter still (rest detection runs)
      gyr.emplace_back(k * 0.8 * std::sin(7 * t), k * 0.5 * std::cos(13 * t) + 0.002,
                       k * 1.1 * std::sin(4 * t));
      acc.emplace_back(0.3 * k * std::sin(10 * t), -0.2 * k * std::cos(20 * t),
                       9.7 + 0.1 * k * std::sin(30 * t));
      mag.emplace_back(3.0 * std::cos(t), 20.0 + std::sin(t), -44.0 + 0.5 * std::cos(5 * t));
    }
  }
};

template <typename T>
Vec3<T> to_vec(const Eigen::Vector3d& v) {
  return Vec3<T>(T(v(0)), T(v(1)), T(v(2)));
}

template <typename T, bool kNineD, bool kScaleIn9d = false>
void BM_BestUpdate(benchmark::State& st) {
  static const BestSamples s;
  std::vector<Vec3<T>> g, a, m;
  for (std::size_t i = 0; i < s.gyr.size(); ++i) {
    g.push_back(to_vec<T>(s.gyr[i]));
    a.push_back(to_vec<T>(s.acc[i]));
    m.push_back(to_vec<T>(s.mag[i]));
  }
  OrientEskfParams<T> p;
  p.sample_period_s = T(1.0 / 285.714);
  p.use_magnetometer = kNineD;
  p.gyr_scale_with_magnetometer = kScaleIn9d;
  OrientEskf<T> f(p);
  Quat<T> q0;
  if (quat_from_acc_mag(a[0], m[0], q0)) f.reset(q0);
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(f.update(g[i], a[i], m[i]));
    benchmark::DoNotOptimize(f.state().q_nav_body);
    i = (i + 1) & 255;
  }
  double load[1] = {0.0};
  if (getloadavg(load, 1) == 1) st.counters["load1"] = load[0];
}

using fixed_t = bracelet::fx::fixed_t;
BENCHMARK(BM_BestUpdate<double, true>)->Name("best_9d/double");
BENCHMARK(BM_BestUpdate<float, true>)->Name("best_9d/float");
BENCHMARK(BM_BestUpdate<fixed_t, true>)->Name("best_9d/fixed");
BENCHMARK(BM_BestUpdate<double, true, true>)->Name("best_9d_scale/double");
BENCHMARK(BM_BestUpdate<float, true, true>)->Name("best_9d_scale/float");
BENCHMARK(BM_BestUpdate<double, false>)->Name("best_6d/double");
BENCHMARK(BM_BestUpdate<float, false>)->Name("best_6d/float");
BENCHMARK(BM_BestUpdate<fixed_t, false>)->Name("best_6d/fixed");

}  // namespace
