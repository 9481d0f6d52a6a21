// `import bracelet`: the pybind11 bindings of python/adapter.hpp (python/README.md). Only numpy
// and dict conversions live here; what each call does is the adapter's.
#include <optional>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "adapter.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
namespace api = bracelet::python_api;

namespace {

using Vec9 = Eigen::Matrix<double, 9, 1>;

py::array_t<std::uint16_t> flags_array(const std::vector<std::uint16_t>& f) {
  py::array_t<std::uint16_t> a(static_cast<py::ssize_t>(f.size()));
  std::copy(f.begin(), f.end(), a.mutable_data());
  return a;
}

py::dict batch_dict(const api::OrientBatch& b) {
  return py::dict("q_nav_body"_a = b.q_nav_body, "flags"_a = flags_array(b.flags));
}

py::dict diag_dict(const api::RangeDiag& d) {
  return py::dict("innovation_m"_a = d.innovation_m, "innovation_var_m2"_a = d.innovation_var_m2,
                  "test_ratio"_a = d.test_ratio, "weight"_a = d.weight, "rejected"_a = d.rejected,
                  "status"_a = d.status);
}

py::object rows_or_none(const api::Rows& r) {
  if (r.rows() == 0) return py::none();
  return py::cast(r);
}

api::RecordingArrays recording_arrays(const py::dict& d) {
  api::RecordingArrays a;
  const auto take = [&](const char* key, api::Rows& out, bool required) {
    if (!d.contains(key) || d[key].is_none()) {
      if (required) throw py::value_error(std::string("recording: no '") + key + "'");
      return;
    }
    out = d[key].cast<api::Rows>();
  };
  take("anchors", a.anchors, true);
  take("imu_upper_arm", a.imu_upper_arm, true);
  take("imu_forearm", a.imu_forearm, true);
  take("uwb_upper_arm", a.uwb_upper_arm, true);
  take("uwb_forearm", a.uwb_forearm, true);
  take("reference", a.reference, false);
  if (d.contains("arm")) a.arm = d["arm"].cast<api::ArmGeometry>();
  return a;
}

py::dict recording_dict(const api::RecordingArrays& a) {
  return py::dict("anchors"_a = a.anchors, "arm"_a = a.arm, "imu_upper_arm"_a = a.imu_upper_arm,
                  "imu_forearm"_a = a.imu_forearm, "uwb_upper_arm"_a = a.uwb_upper_arm,
                  "uwb_forearm"_a = a.uwb_forearm, "reference"_a = rows_or_none(a.reference));
}

const Eigen::Vector3d kZero = Eigen::Vector3d::Zero();

}  // namespace

PYBIND11_MODULE(bracelet, m) {
  m.doc() =
      "The bracelet node's filters on numpy arrays: orientation (Madgwick, OrientEskf), UWB "
      "(UwbPaperEkf, UwbRobustEkf), arm (ArmImuOnly, ImuUwbArm, ArmFusion), sample by sample or "
      "a whole recording at once (orient, run_arm). SI units, quaternions scalar first (body to "
      "navigation frame, ENU). See python/README.md.";
  m.attr("__version__") = BRACELET_VERSION;

  // ---- orientation
  py::class_<api::Madgwick>(m, "Madgwick", "The paper's Madgwick filter (kernels/madgwick.hpp).")
      .def(py::init<double, double, const std::string&, bool>(), "sample_period_s"_a = 0.01,
           "beta_rad_s"_a = 0.08, "integration"_a = "rk4", "use_magnetometer"_a = true)
      .def("reset", &api::Madgwick::reset, "q_nav_body"_a)
      .def("update", &api::Madgwick::update, "gyr_rad_s"_a, "acc_m_s2"_a, "mag_uT"_a,
           "One sample; returns the MadgwickFlag bits.")
      .def(
          "update_batch",
          [](api::Madgwick& f, const api::Rows& g, const api::Rows& a, const api::Rows& mg) {
            return batch_dict(f.update_batch(g, a, mg));
          },
          "gyr_rad_s"_a, "acc_m_s2"_a, "mag_uT"_a,
          "Every row of the N x 3 arrays: {'q_nav_body': N x 4, 'flags': N}.")
      .def_property_readonly("q_nav_body", &api::Madgwick::q_nav_body);

  py::class_<api::OrientEskf>(m, "OrientEskf",
                              "The project's orientation filter best (kernels/orient_eskf.hpp).")
      .def(py::init<double, bool, const api::Settings&>(), "sample_period_s"_a = 0.01,
           "use_magnetometer"_a = true, "settings"_a = api::Settings{})
      .def("reset", &api::OrientEskf::reset, "q_nav_body"_a)
      .def("update", &api::OrientEskf::update, "gyr_rad_s"_a, "acc_m_s2"_a, "mag_uT"_a)
      .def(
          "update_batch",
          [](api::OrientEskf& f, const api::Rows& g, const api::Rows& a, const api::Rows& mg) {
            return batch_dict(f.update_batch(g, a, mg));
          },
          "gyr_rad_s"_a, "acc_m_s2"_a, "mag_uT"_a)
      .def_property_readonly("q_nav_body", &api::OrientEskf::q_nav_body)
      .def_property_readonly("gyr_bias_rad_s", &api::OrientEskf::gyr_bias_rad_s)
      .def_property_readonly("rest", &api::OrientEskf::rest);

  m.def(
      "quat_from_acc_mag",
      [](const Eigen::Vector3d& acc, const Eigen::Vector3d& mag) -> py::object {
        Eigen::Vector4d q;
        if (!api::quat_from_acc_mag(acc, mag, q)) return py::none();
        return py::cast(q);
      },
      "acc_m_s2"_a, "mag_uT"_a, "Orientation from one sample (up = a, east = m x up), or None.");
  m.def(
      "quat_from_acc",
      [](const Eigen::Vector3d& acc) -> py::object {
        Eigen::Vector4d q;
        if (!api::quat_from_acc(acc, q)) return py::none();
        return py::cast(q);
      },
      "acc_m_s2"_a);
  m.def(
      "orient",
      [](const api::Rows& g, const api::Rows& a, const api::Rows& mg, double rate_hz,
         const std::string& filter, const std::string& scalar, std::optional<double> beta,
         bool use_mag, const api::Settings& settings) {
        const api::OrientRun r =
            api::orient(g, a, mg, rate_hz, filter, scalar, beta ? *beta : -1.0, use_mag, settings);
        return py::dict("q_nav_body"_a = r.q_nav_body, "init_sample"_a = r.init_sample,
                        "skipped_gyr"_a = r.skipped_gyr, "skipped_acc"_a = r.skipped_acc,
                        "skipped_mag"_a = r.skipped_mag);
      },
      "gyr_rad_s"_a, "acc_m_s2"_a, "mag_uT"_a, "rate_hz"_a, "filter"_a = "madgwick-rk4",
      "scalar"_a = "double", "beta_rad_s"_a = py::none(), "use_magnetometer"_a = true,
      "settings"_a = api::Settings{},
      "A whole recording as `host-sim orient` runs it (initial orientation from the first usable "
      "sample).");
  m.def(
      "read_imu_recording",
      [](const std::string& path) {
        const api::ImuRecordingArrays r = api::read_imu_recording(path);
        return py::dict(
            "name"_a = r.name, "rate_hz"_a = r.rate_hz, "t_s"_a = py::array(py::cast(r.t_s)),
            "gyr_rad_s"_a = r.gyr_rad_s, "acc_m_s2"_a = r.acc_m_s2, "mag_uT"_a = r.mag_uT,
            "ref_q_nav_body"_a = rows_or_none(r.ref_q_nav_body),
            "movement"_a = r.movement.empty() ? py::object(py::none())
                                              : py::object(py::array(py::cast(r.movement))));
      },
      "path"_a, "A BROAD trial (.mat) or an IMU CSV, as host-sim reads it.");

  // ---- UWB
  py::class_<api::UwbPaperEkf>(m, "UwbPaperEkf", "The paper's UWB EKF, eq. 22-26.")
      .def(py::init<const api::Rows&, const api::Settings&>(), "anchors_nav_m"_a,
           "settings"_a = api::Settings{})
      .def("reset", &api::UwbPaperEkf::reset, "p0_nav_m"_a)
      .def("update_round", &api::UwbPaperEkf::update_round, "ranges_m"_a, "have"_a)
      .def_property_readonly("p_nav_m", &api::UwbPaperEkf::p_nav_m)
      .def_property_readonly("P_m2", &api::UwbPaperEkf::P_m2)
      .def_property_readonly("last_diag", [](const api::UwbPaperEkf& f) {
        py::list l;
        for (const api::RangeDiag& d : f.last_diag()) l.append(diag_dict(d));
        return l;
      });

  py::class_<api::UwbRobustEkf>(m, "UwbRobustEkf", "The robust UWB EKF for real ranges.")
      .def(py::init([](const api::Rows& anchors, std::optional<std::vector<double>> bias,
                       const api::Settings& settings) {
             return api::UwbRobustEkf(anchors, bias ? *bias : std::vector<double>{}, settings);
           }),
           "anchors_nav_m"_a, "range_bias_m"_a = py::none(), "settings"_a = api::Settings{})
      .def("start_at", &api::UwbRobustEkf::start_at, "p_nav_m"_a)
      .def("reset", &api::UwbRobustEkf::reset)
      .def(
          "step",
          [](api::UwbRobustEkf& f, double dt, int anchor, double r, double scale) {
            return diag_dict(f.step(dt, anchor, r, scale));
          },
          "dt_s"_a, "anchor"_a, "range_m"_a, "sigma_scale"_a = 1.0)
      .def(
          "update_batch",
          [](api::UwbRobustEkf& f, const std::vector<double>& dt, const std::vector<int>& anchor,
             const std::vector<double>& r, std::optional<std::vector<double>> scale) {
            const auto b = f.update_batch(dt, anchor, r, scale ? *scale : std::vector<double>{});
            std::vector<std::string> status;
            std::vector<double> innov, weight;
            for (const api::RangeDiag& d : b.diag) {
              status.push_back(d.status);
              innov.push_back(d.innovation_m);
              weight.push_back(d.weight);
            }
            return py::dict("p_nav_m"_a = b.p_nav_m, "status"_a = status,
                            "innovation_m"_a = py::array(py::cast(innov)),
                            "weight"_a = py::array(py::cast(weight)));
          },
          "dt_s"_a, "anchor"_a, "range_m"_a, "sigma_scale"_a = py::none())
      .def_property_readonly("position", &api::UwbRobustEkf::position)
      .def_property_readonly("velocity", &api::UwbRobustEkf::velocity)
      .def_property_readonly("initialised", &api::UwbRobustEkf::initialised);

  // ---- arm
  m.def("arm_forward", &api::arm_forward, "arm"_a, "q_nav_ua"_a, "q_nav_fa"_a,
        "Every point of the arm (shoulder, elbow, wrist, unit_ua, unit_fa, tag_ua, tag_fa).");
  m.def(
      "default_arm", []() { return api::arm_geometry(bracelet::kernels::ArmParams<double>{}); },
      "The default arm geometry (arm.json's keys).");

  py::class_<api::ArmImuOnly>(m, "ArmImuOnly", "The paper's IMU-only arm methods.")
      .def(py::init([](const api::ArmGeometry& arm, double dt, std::optional<double> beta,
                       const std::string& integration, const std::string& orient_filter,
                       const Eigen::Vector3d& b_ua, const Eigen::Vector3d& b_fa) {
             return api::ArmImuOnly(arm, dt, beta ? *beta : -1.0, integration, orient_filter, b_ua,
                                    b_fa);
           }),
           "arm"_a, "sample_period_s"_a = 0.01, "beta_rad_s"_a = py::none(),
           "integration"_a = "rk4", "orient_filter"_a = "madgwick", "gyr_bias_ua_rad_s"_a = kZero,
           "gyr_bias_fa_rad_s"_a = kZero)
      .def("reset", &api::ArmImuOnly::reset, "q_nav_ua"_a, "q_nav_fa"_a)
      .def("step", &api::ArmImuOnly::step, "imu_ua"_a, "imu_fa"_a,
           "One tick; imu_*: gx gy gz ax ay az mx my mz.")
      .def_property_readonly("q_nav_ua", &api::ArmImuOnly::q_nav_ua)
      .def_property_readonly("q_nav_fa", &api::ArmImuOnly::q_nav_fa)
      .def("pose", &api::ArmImuOnly::pose);

  py::class_<api::ImuUwbArm>(m, "ImuUwbArm", "The paper's IMU/UWB filter, eq. 27-37.")
      .def(py::init([](const api::ArmGeometry& arm, double dt, std::optional<double> beta,
                       const std::string& fixes, const Eigen::Vector3d& b_ua,
                       const Eigen::Vector3d& b_fa) {
             return api::ImuUwbArm(arm, dt, beta ? *beta : -1.0, fixes, b_ua, b_fa);
           }),
           "arm"_a, "sample_period_s"_a = 0.01, "beta_rad_s"_a = py::none(),
           "fixes"_a = "corrected", "gyr_bias_ua_rad_s"_a = kZero, "gyr_bias_fa_rad_s"_a = kZero)
      .def("reset", &api::ImuUwbArm::reset, "p_ua_m"_a, "q_nav_ua"_a, "p_fa_m"_a, "q_nav_fa"_a)
      .def(
          "step",
          [](api::ImuUwbArm& f, const Vec9& ua, const Vec9& fa, std::optional<Eigen::Vector3d> zu,
             std::optional<Eigen::Vector3d> zf) {
            return f.step(ua, fa, zu ? &*zu : nullptr, zf ? &*zf : nullptr);
          },
          "imu_ua"_a, "imu_fa"_a, "uwb_ua"_a = py::none(), "uwb_fa"_a = py::none())
      .def_property_readonly("p_ua_m", &api::ImuUwbArm::p_ua_m)
      .def_property_readonly("p_fa_m", &api::ImuUwbArm::p_fa_m)
      .def_property_readonly("q_nav_ua", &api::ImuUwbArm::q_nav_ua)
      .def_property_readonly("q_nav_fa", &api::ImuUwbArm::q_nav_fa);

  py::class_<api::ArmFusion>(m, "ArmFusion", "The tightly coupled arm filter best.")
      .def(py::init<const api::ArmGeometry&, const api::Rows&, double, const api::Settings&>(),
           "arm"_a, "anchors_nav_m"_a, "sample_period_s"_a = 0.01, "settings"_a = api::Settings{})
      .def(
          "reset",
          [](api::ArmFusion& f, const Eigen::Vector4d& q_ua, const Eigen::Vector4d& q_fa,
             const Eigen::Vector3d& b_ua, const Eigen::Vector3d& b_fa,
             const Eigen::Vector3d& mag_ref, std::optional<Eigen::Vector3d> g_ua,
             std::optional<Eigen::Vector3d> g_fa) {
            f.reset(q_ua, q_fa, b_ua, b_fa, mag_ref, g_ua ? &*g_ua : nullptr,
                    g_fa ? &*g_fa : nullptr);
          },
          "q_nav_ua"_a, "q_nav_fa"_a, "gyr_bias_ua_rad_s"_a = kZero, "gyr_bias_fa_rad_s"_a = kZero,
          "mag_ref_uT"_a = kZero, "gyr_ua_rad_s"_a = py::none(), "gyr_fa_rad_s"_a = py::none())
      .def("propagate", &api::ArmFusion::propagate, "gyr_ua_rad_s"_a, "gyr_fa_rad_s"_a)
      .def("update_accelerometer", &api::ArmFusion::update_accelerometer, "segment"_a, "acc_m_s2"_a)
      .def("update_magnetometer", &api::ArmFusion::update_magnetometer, "segment"_a, "mag_uT"_a)
      .def("update_elbow", &api::ArmFusion::update_elbow)
      .def(
          "update_range",
          [](api::ArmFusion& f, const std::string& tag, int anchor, double r, double age) {
            return diag_dict(f.update_range(tag, anchor, r, age));
          },
          "tag"_a, "anchor"_a, "range_m"_a, "age_s"_a = 0.0)
      .def("pose", &api::ArmFusion::pose)
      .def("state", &api::ArmFusion::state)
      .def("covariance", &api::ArmFusion::covariance)
      .def("counters", &api::ArmFusion::counters);

  m.def(
      "read_recording",
      [](const std::string& dir) { return recording_dict(api::read_recording(dir)); }, "dir"_a,
      "A sensor-level recording folder (host-sim simulate) as arrays.");
  m.def(
      "run_arm",
      [](const py::dict& rec, const std::string& method, bool init_ref, double still_s,
         std::optional<double> beta, const api::Settings& settings, bool mount_calibration) {
        const api::ArmRun r = api::run_arm(recording_arrays(rec), method, init_ref, still_s,
                                           beta ? *beta : -1.0, settings, mount_calibration);
        return py::dict("t_s"_a = py::array(py::cast(r.t_s)), "p_ua_m"_a = r.p_ua_m,
                        "p_fa_m"_a = r.p_fa_m, "q_nav_ua"_a = rows_or_none(r.q_nav_ua),
                        "q_nav_fa"_a = rows_or_none(r.q_nav_fa));
      },
      "recording"_a, "method"_a, "init_from_reference"_a = false, "still_s"_a = 0.0,
      "beta_rad_s"_a = py::none(), "settings"_a = api::Settings{}, "mount_calibration"_a = true,
      "A whole recording through one arm method, as host-sim eval-arm / eval-fusion run it "
      "(still_s 0: the recording's arm still_s, else detected; mount_calibration False: sensor = "
      "segment frame).");
}
