// Cost of one 100 Hz tick of the tightly coupled arm filter (arm_fusion.hpp, method `best`) with
// two units: propagation, two accelerometer tilts, two magnetometer headings, the elbow
// constraint, and on average 0.8 UWB ranges (a DS-TWR round of 4 anchors per tag every 10 ticks),
// double and float; plus the parts alone, and the tick with the human-subject settings (girdle and
// mounting states on: 50 error states; app/best_settings.hpp).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "bracelet/app/best_settings.hpp"
#include "bracelet/kernels/arm_fusion.hpp"

namespace {

using namespace bracelet::kernels;

template <typename T>
ArmFusionParams<T> rig_params(bool human) {
  ArmFusionParams<T> p;
  if (human) bracelet::app::set_best_human_subject(p);
  return p;
}

template <typename T>
struct Rig {
  explicit Rig(bool human = false) : f(arm, rig_params<T>(human)) { init(); }
  ArmParams<T> arm;
  ArmFusion<T> f;
  Vec3<T> anchors[4] = {Vec3<T>(T(0), T(0), T(0.5)), Vec3<T>(T(3), T(3), T(0.5)),
                        Vec3<T>(T(3), T(0), T(2.5)), Vec3<T>(T(0), T(3), T(2.5))};
  std::vector<Vec3<T>> gyr;
  Vec3<T> acc{T(0.05), T(-0.03), T(9.8)};
  Vec3<T> mag{T(0.2), T(28.7), T(-41.0)};
  T range_ua[4], range_fa[4];
  void init() {
    UwbAnchor<T> a[4];
    for (int i = 0; i < 4; ++i) a[i].p_nav_m = anchors[i];
    f.set_anchors(a, 4);
    f.reset(quat_identity<T>(), quat_identity<T>(), Vec3<T>::Zero(), Vec3<T>::Zero(), mag);
    const ArmPose<T> p = arm_forward(arm, quat_identity<T>(), quat_identity<T>());
    for (int i = 0; i < 4; ++i) {
      range_ua[i] = Vec3<T>(p.tag_ua_m - anchors[i]).norm();
      range_fa[i] = Vec3<T>(p.tag_fa_m - anchors[i]).norm();
    }
    for (int i = 0; i < 256; ++i) {
      const double t = i * 0.01;
      gyr.emplace_back(T(0.002 * std::sin(0.7 * t)), T(0.001 * std::cos(1.3 * t)),
                       T(-0.002 * std::sin(0.4 * t)));
    }
  }
};

template <typename T>
void arm_fusion_ticks(benchmark::State& st, bool human) {
  Rig<T> r(human);
  std::size_t i = 0;
  for (auto _ : st) {
    const Vec3<T>& g = r.gyr[i & 255];
    r.f.propagate(g, g);
    r.f.update_accelerometer(Segment::kUpperArm, r.acc);
    r.f.update_accelerometer(Segment::kForearm, r.acc);
    r.f.update_magnetometer(Segment::kUpperArm, r.mag);
    r.f.update_magnetometer(Segment::kForearm, r.mag);
    r.f.update_elbow();
    const int k = static_cast<int>(i % 10);
    if (k < 4) r.f.update_range(Segment::kUpperArm, k, r.range_ua[k], T(0.003));
    if (k >= 5 && k < 9) r.f.update_range(Segment::kForearm, k - 5, r.range_fa[k - 5], T(0.003));
    benchmark::DoNotOptimize(r.f.state().x.q_nav_fa);
    ++i;
  }
  st.SetLabel(human ? "one 100 Hz tick, two units, 0.8 ranges, girdle and mounting states"
                    : "one 100 Hz tick, two units, 0.8 ranges");
}

template <typename T>
void BM_ArmFusionTick(benchmark::State& st) {
  arm_fusion_ticks<T>(st, false);
}

template <typename T>
void BM_ArmFusionTickHumanSubject(benchmark::State& st) {
  arm_fusion_ticks<T>(st, true);
}

template <typename T>
void BM_ArmFusionPropagate(benchmark::State& st) {
  Rig<T> r;
  std::size_t i = 0;
  for (auto _ : st) {
    r.f.propagate(r.gyr[i & 255], r.gyr[(i + 7) & 255]);
    benchmark::DoNotOptimize(r.f.state().P(0, 0));
    ++i;
  }
}

template <typename T>
void BM_ArmFusionRange(benchmark::State& st) {
  Rig<T> r;
  std::size_t i = 0;
  for (auto _ : st) {
    const int k = static_cast<int>(i & 3);
    r.f.update_range(Segment::kForearm, k, r.range_fa[k], T(0.003));
    benchmark::DoNotOptimize(r.f.state().x.shoulder_nav_m);
    ++i;
  }
}

BENCHMARK_TEMPLATE(BM_ArmFusionTick, double);
BENCHMARK_TEMPLATE(BM_ArmFusionTick, float);
BENCHMARK_TEMPLATE(BM_ArmFusionTickHumanSubject, double);
BENCHMARK_TEMPLATE(BM_ArmFusionTickHumanSubject, float);
BENCHMARK_TEMPLATE(BM_ArmFusionPropagate, double);
BENCHMARK_TEMPLATE(BM_ArmFusionPropagate, float);
BENCHMARK_TEMPLATE(BM_ArmFusionRange, double);
BENCHMARK_TEMPLATE(BM_ArmFusionRange, float);

}  // namespace
