// ns per filter update: Madgwick Euler / RK4 x double / float / fixed (one 9D sample per
// iteration).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/madgwick.hpp"

namespace {

using namespace bracelet::kernels;

// A short ring of realistic samples (rotating body, noisy acc/mag), so that branches and values
// vary.
struct Samples {
  std::vector<Eigen::Vector3d> gyr, acc, mag;
  Samples() {
    for (int i = 0; i < 256; ++i) {
      const double t = i * 0.01;
      gyr.emplace_back(0.8 * std::sin(0.7 * t), 0.5 * std::cos(1.3 * t), 1.1 * std::sin(0.4 * t));
      acc.emplace_back(0.3 * std::sin(t), -0.2 * std::cos(2 * t), 9.7 + 0.1 * std::sin(3 * t));
      mag.emplace_back(3.0 * std::cos(t), 20.0 + std::sin(t), -44.0 + 0.5 * std::cos(5 * t));
    }
  }
};
const Samples& samples() {
  static const Samples s;
  return s;
}

template <typename T>
Vec3<T> cvt(const Eigen::Vector3d& v) {
  return Vec3<T>(T(v(0)), T(v(1)), T(v(2)));
}

template <typename T, Integration I>
void BM_MadgwickUpdate(benchmark::State& st) {
  const Samples& s = samples();
  std::vector<Vec3<T>> g, a, m;
  for (std::size_t i = 0; i < s.gyr.size(); ++i) {
    g.push_back(cvt<T>(s.gyr[i]));
    a.push_back(cvt<T>(s.acc[i]));
    m.push_back(cvt<T>(s.mag[i]));
  }
  MadgwickParams<T> p;
  p.integration = I;
  Madgwick<T> f(p);
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(f.update(g[i], a[i], m[i]));
    benchmark::DoNotOptimize(f.state().q_nav_body);
    i = (i + 1) & 255;
  }
}

using fixed_t = bracelet::fx::fixed_t;
BENCHMARK(BM_MadgwickUpdate<double, Integration::kEuler>)->Name("madgwick_euler/double");
BENCHMARK(BM_MadgwickUpdate<float, Integration::kEuler>)->Name("madgwick_euler/float");
BENCHMARK(BM_MadgwickUpdate<fixed_t, Integration::kEuler>)->Name("madgwick_euler/fixed");
BENCHMARK(BM_MadgwickUpdate<double, Integration::kRk4>)->Name("madgwick_rk4/double");
BENCHMARK(BM_MadgwickUpdate<float, Integration::kRk4>)->Name("madgwick_rk4/float");
BENCHMARK(BM_MadgwickUpdate<fixed_t, Integration::kRk4>)->Name("madgwick_rk4/fixed");

}  // namespace

BENCHMARK_MAIN();
