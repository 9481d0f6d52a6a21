// One segment's orientation filter as a setting: the paper's Madgwick filter (madgwick.hpp, the
// baseline) or the project's error-state filter (orient_eskf.hpp, `best` in `host-sim orient`).
// The node loops hold one per unit and pick by OrientFilterKind; both filters are members (no heap,
// no virtual calls), the unused one is never stepped.
//
// Flags: bits 0-4 mean the same in both filters (acc used, mag used, acc skipped, mag skipped, gyro
// skipped), the rest are the filter's own (MadgwickFlag, OrientEskfFlag). Pure: no heap, no I/O.
#pragma once

#include <cstdint>
#include <cstring>
#include <initializer_list>

#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/orient_eskf.hpp"
#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::kernels {

enum class OrientFilterKind : std::uint8_t {
  kMadgwick = 0,  ///< the paper's filter (eq. 7-21), integration from MadgwickParams
  kBest = 1,      ///< OrientEskf (orient_eskf.hpp): the project's error-state filter
};

/// "madgwick", "best".
inline const char* to_string(OrientFilterKind k) {
  return k == OrientFilterKind::kBest ? "best" : "madgwick";
}

/// Parses "madgwick" or "best"; false (k untouched) for anything else.
inline bool parse_orient_filter(const char* s, OrientFilterKind& k) {
  if (s == nullptr) return false;
  for (OrientFilterKind c : {OrientFilterKind::kMadgwick, OrientFilterKind::kBest}) {
    if (std::strcmp(s, to_string(c)) == 0) {
      k = c;
      return true;
    }
  }
  return false;
}

template <typename T>
struct OrientFilterParams {
  OrientFilterKind kind = OrientFilterKind::kMadgwick;
  MadgwickParams<T> madgwick{};
  OrientEskfParams<T> best{};
};

template <typename T>
class OrientFilter {
 public:
  using Params = OrientFilterParams<T>;

  explicit OrientFilter(const Params& p = Params{})
      : kind_(p.kind), madgwick_(p.madgwick), best_(p.best) {}

  OrientFilterKind kind() const { return kind_; }
  /// Whether the selected filter uses the magnetometer (9D) or not (6D).
  bool use_magnetometer() const {
    return kind_ == OrientFilterKind::kBest ? best_.params().use_magnetometer
                                            : madgwick_.params().use_magnetometer;
  }

  void reset(const Quat<T>& q_nav_body) {
    if (kind_ == OrientFilterKind::kBest) {
      best_.reset(q_nav_body);
    } else {
      madgwick_.reset(q_nav_body);
    }
  }

  /// One sample: gyro [rad/s], specific force [m/s^2], magnetic field [uT] (a zero vector: no
  /// magnetometer this sample). Returns the selected filter's flags.
  std::uint16_t update(const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2, const Vec3<T>& mag_uT) {
    if (kind_ == OrientFilterKind::kBest) return best_.update(gyr_rad_s, acc_m_s2, mag_uT);
    return madgwick_.update(gyr_rad_s, acc_m_s2, mag_uT);
  }

  const Quat<T>& q_nav_body() const {
    return kind_ == OrientFilterKind::kBest ? best_.state().q_nav_body
                                            : madgwick_.state().q_nav_body;
  }

  const Madgwick<T>& madgwick() const { return madgwick_; }
  const OrientEskf<T>& best() const { return best_; }

 private:
  OrientFilterKind kind_;
  Madgwick<T> madgwick_;
  OrientEskf<T> best_;
};

}  // namespace bracelet::kernels
