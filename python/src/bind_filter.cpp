// Bindings of the filter part: relalt.TargetFilter (constant-velocity Kalman filter of the target
// and random-walk filter of the ground elevation) and its FilterUpdate.
#include <Eigen/Cholesky>
#include <sstream>

#include "common.hpp"
#include "relalt/filter.hpp"

namespace relalt::bind {

namespace {

Mat3 measurement_cov(py::handle obj, const char* name) {
  const Mat3 R = mat3(obj, name);
  if (!is_covariance(R) || Eigen::LLT<Mat3>(R).info() != Eigen::Success)
    throw py::value_error(std::string(name) + " must be a symmetric positive definite covariance");
  return R;
}

/// Python errors for statuses that mean a bad argument; gating results pass through.
const FilterUpdate& checked(const FilterUpdate& u, const char* t_name) {
  switch (u.status) {
    case Status::bad_time:
      throw py::value_error(std::string(t_name) + " is earlier than the filter's time");
    case Status::non_finite_input:
      throw py::value_error("the measurement contains NaN or Inf");
    default:
      return u;
  }
}

const EstimateWithCovariance& estimate_with_cov(py::handle obj) {
  if (!py::isinstance<EstimateWithCovariance>(obj))
    throw py::type_error("estimate must be a relalt.EstimateWithCovariance (the result of relalt.estimate)");
  const auto& e = obj.cast<const EstimateWithCovariance&>();
  if (!e.centroid_cov.allFinite())
    throw py::value_error("estimate has no covariance: pass noise arguments (pixel_sigma=..., ...) to relalt.estimate");
  return e;
}

struct Track {
  py::array_t<std::uint8_t> status;
  py::array_t<bool> accepted;
  py::array_t<double> nis, position, velocity, position_cov, velocity_cov;
};

}  // namespace

void bind_filter(py::module_& m) {
  py::class_<FilterUpdate>(m, "FilterUpdate", "Outcome of one TargetFilter measurement.")
      .def_readonly("status", &FilterUpdate::status,
                    "Status.ok (accepted or re-initialized) or Status.rejected_outlier (gated out)")
      .def_readonly("accepted", &FilterUpdate::accepted, "the measurement entered the state")
      .def_readonly("initialized", &FilterUpdate::initialized,
                    "it (re)initialized the state: first fix, after a timeout or after max_rejections rejections")
      .def_readonly("nis", &FilterUpdate::nis, "normalized innovation squared (NaN when not gated)")
      .def_readonly("rejections", &FilterUpdate::rejections, "consecutive rejections after this measurement")
      .def("__repr__", [](const FilterUpdate& u) {
        std::ostringstream os;
        os << "FilterUpdate(status=" << to_string(u.status) << ", accepted=" << (u.accepted ? "True" : "False")
           << ", initialized=" << (u.initialized ? "True" : "False") << ", nis=" << u.nis
           << ", rejections=" << u.rejections << ")";
        return os.str();
      });

  py::class_<TargetFilter>(
      m, "TargetFilter",
      "Constant-velocity Kalman filter of the target's NED position and velocity (white-noise "
      "acceleration of PSD accel_psd [m²/s³] per axis), fed with estimate() centroids and their "
      "covariance; plus a 1-D random-walk filter of the ground elevation.\n\n"
      "A measurement whose NIS exceeds `gate` (χ²₃ 99 % = 11.345) is rejected; after "
      "`max_rejections` in a row the filter re-initializes on the last one; with no accepted "
      "measurement for `timeout` s the state becomes invalid and the next one re-initializes it. "
      "Time stamps may repeat but never decrease.")
      .def(py::init([](typed::Float q, typed::Float sv, typed::Float gate, typed::Integer maxrej, typed::Float timeout,
                       typed::Float gq, typed::Float ggate) {
             FilterOptions o;
             o.accel_psd = finite_scalar(q, "accel_psd");
             if (o.accel_psd < 0) throw py::value_error("accel_psd must be >= 0");
             o.initial_velocity_sigma = finite_scalar(sv, "initial_velocity_sigma");
             if (!(o.initial_velocity_sigma > 0)) throw py::value_error("initial_velocity_sigma must be > 0");
             o.gate = finite_scalar(gate, "gate");
             if (!(o.gate > 0)) throw py::value_error("gate must be > 0");
             if (!py::isinstance<py::int_>(maxrej) || py::isinstance<py::bool_>(maxrej))
               throw py::type_error("max_rejections must be an int");
             o.max_rejections = maxrej.cast<int>();
             if (o.max_rejections < 1) throw py::value_error("max_rejections must be >= 1");
             o.timeout = finite_scalar(timeout, "timeout");
             if (!(o.timeout > 0)) throw py::value_error("timeout must be > 0");
             o.ground_psd = finite_scalar(gq, "ground_psd");
             if (o.ground_psd < 0) throw py::value_error("ground_psd must be >= 0");
             o.ground_gate = finite_scalar(ggate, "ground_gate");
             if (!(o.ground_gate > 0)) throw py::value_error("ground_gate must be > 0");
             return TargetFilter(o);
           }),
           py::kw_only(), py::arg("accel_psd") = FilterOptions{}.accel_psd,
           py::arg("initial_velocity_sigma") = FilterOptions{}.initial_velocity_sigma,
           py::arg("gate") = FilterOptions{}.gate, py::arg("max_rejections") = FilterOptions{}.max_rejections,
           py::arg("timeout") = FilterOptions{}.timeout, py::arg("ground_psd") = FilterOptions{}.ground_psd,
           py::arg("ground_gate") = FilterOptions{}.ground_gate)
      .def("update", [](TargetFilter& f, typed::Float t, typed::ArrayLikeOrEstimate z, typed::OptArrayLike R) {
        const double tt = finite_scalar(t, "t");
        if (py::isinstance<EstimateWithCovariance>(z)) {
          if (!R.is_none()) throw py::value_error("centroid_cov must not be given with an estimate");
          return checked(f.update(tt, estimate_with_cov(z)), "t");
        }
        if (R.is_none()) throw py::value_error("centroid_cov is required with a centroid array");
        return checked(f.update(tt, vec3(z, "centroid_ned"), measurement_cov(R, "centroid_cov")), "t");
      }, py::arg("t"), py::arg("centroid_ned"), py::arg("centroid_cov") = py::none(),
      "Predict to time t [s] and fuse a centroid (3,) NED [m] with its covariance (3, 3) [m²], or an "
      "EstimateWithCovariance from relalt.estimate(..., noise arguments). Returns a FilterUpdate; a "
      "gated-out measurement is not an error (status rejected_outlier). ValueError for a time earlier "
      "than the filter's, NaN, or a covariance that is not symmetric positive definite.")
      .def("predict", [](TargetFilter& f, typed::Float t) {
        const Status s = f.predict(finite_scalar(t, "t"));
        if (s == Status::bad_time) throw py::value_error("t is earlier than the filter's time");
        return s;
      }, py::arg("t"),
      "Propagate the target state to t [s]. Returns Status.ok, or Status.not_initialized when there is "
      "no valid state (never updated, reset, or t past the timeout, which invalidates it).")
      .def("update_ground", [](TargetFilter& f, typed::Float t, typed::Float z, typed::Float var) {
        const double v = finite_scalar(var, "variance");
        if (!(v > 0)) throw py::value_error("variance must be > 0");
        return checked(f.update_ground(finite_scalar(t, "t"), finite_scalar(z, "elevation"), v), "t");
      }, py::arg("t"), py::arg("elevation"), py::arg("variance"),
      "Fuse a ground-elevation measurement [m, up] with its variance [m²] at time t [s].")
      .def("update_ground_from_estimate", [](TargetFilter& f, typed::Float t, typed::Estimate est, typed::Float A,
                                             typed::Float sA) {
        const EstimateWithCovariance& e = estimate_with_cov(est);
        const double sig = finite_scalar(sA, "camera_altitude_sigma");
        if (sig < 0) throw py::value_error("camera_altitude_sigma must be >= 0");
        return checked(f.update_ground(finite_scalar(t, "t"), finite_scalar(A, "camera_altitude"), sig, e), "t");
      }, py::arg("t"), py::arg("estimate"), py::arg("camera_altitude"), py::arg("camera_altitude_sigma") = 0.0,
      "Ground elevation from an estimate and the camera's absolute altitude A_c [m, up]: A_c − h with "
      "variance σ_A² + σ_h².")
      .def("reset", &TargetFilter::reset, "Forget the target and the ground state.")
      .def("run", [](TargetFilter& f, typed::ArrayLike times, typed::ArrayLike centroids, typed::ArrayLike covs) {
        const DArray T = as_array(times, "times");
        check_shape(T, "times", {-1});
        const py::ssize_t n = T.shape(0);
        const DArray Z = as_array(centroids, "centroids_ned");
        check_shape(Z, "centroids_ned", {n, 3});
        const DArray R = as_array(covs, "centroid_covs");
        check_shape(R, "centroid_covs", {n, 3, 3});
        Track out{py::array_t<std::uint8_t>(n), py::array_t<bool>(n), py::array_t<double>(n),
                  py::array_t<double>({n, py::ssize_t(3)}), py::array_t<double>({n, py::ssize_t(3)}),
                  py::array_t<double>({n, py::ssize_t(3), py::ssize_t(3)}),
                  py::array_t<double>({n, py::ssize_t(3), py::ssize_t(3)})};
        std::uint8_t* st = out.status.mutable_data();
        bool* acc = out.accepted.mutable_data();
        double *nis = out.nis.mutable_data(), *p = out.position.mutable_data(), *v = out.velocity.mutable_data(),
               *Pp = out.position_cov.mutable_data(), *Pv = out.velocity_cov.mutable_data();
        const double *t = T.data(), *z = Z.data(), *r = R.data();
        {
          py::gil_scoped_release nogil;
          using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
          for (py::ssize_t i = 0; i < n; ++i) {
            const FilterUpdate u = f.update(t[i], Eigen::Map<const Vec3>(z + 3 * i),
                                            Mat3(Eigen::Map<const RowMat3>(r + 9 * i)));
            st[i] = static_cast<std::uint8_t>(u.status);
            acc[i] = u.accepted;
            nis[i] = u.nis;
            const bool ok = f.valid() && (u.status == Status::ok || u.status == Status::rejected_outlier);
            const double nan = std::numeric_limits<double>::quiet_NaN();
            Eigen::Map<Vec3>(p + 3 * i) = ok ? f.position() : Vec3::Constant(nan);
            Eigen::Map<Vec3>(v + 3 * i) = ok ? f.velocity() : Vec3::Constant(nan);
            Eigen::Map<RowMat3>(Pp + 9 * i) = ok ? f.position_cov() : Mat3::Constant(nan);
            Eigen::Map<RowMat3>(Pv + 9 * i) = ok ? f.velocity_cov() : Mat3::Constant(nan);
          }
        }
        py::dict d;
        d["status"] = out.status;
        d["accepted"] = out.accepted;
        d["nis"] = out.nis;
        d["position_ned"] = out.position;
        d["velocity_ned"] = out.velocity;
        d["position_cov"] = out.position_cov;
        d["velocity_cov"] = out.velocity_cov;
        return typed::ArrayDict(std::move(d));
      }, py::arg("times"), py::arg("centroids_ned"), py::arg("centroid_covs"),
      "update() over N measurements in C++ without the GIL (for replaying logs): times (N,), "
      "centroids_ned (N, 3), centroid_covs (N, 3, 3). Never raises for a bad measurement: returns a "
      "dict of arrays status (N,) uint8, accepted (N,), nis (N,), position_ned (N, 3), velocity_ned "
      "(N, 3), position_cov and velocity_cov (N, 3, 3), the state after each measurement (NaN where "
      "the measurement failed with an error status).")
      .def_property_readonly("valid", &TargetFilter::valid, "the target state is initialized and not timed out")
      .def_property_readonly("time", &TargetFilter::time, "time of the target state [s]")
      .def_property_readonly("last_update_time", &TargetFilter::last_update_time,
                             "time of the last accepted measurement [s]")
      .def_property_readonly("state", [](const TargetFilter& f) { return Vec6(f.state()); },
                             "(6,) [p_ned; v_ned]")
      .def_property_readonly("covariance", [](const TargetFilter& f) { return Mat6(f.covariance()); },
                             "(6, 6) covariance of state")
      .def_property_readonly("position", &TargetFilter::position, "(3,) NED [m]")
      .def_property_readonly("velocity", &TargetFilter::velocity, "(3,) NED [m/s]")
      .def_property_readonly("position_cov", &TargetFilter::position_cov, "(3, 3) [m²]")
      .def_property_readonly("velocity_cov", &TargetFilter::velocity_cov, "(3, 3) [m²/s²]")
      .def_property_readonly("last_nis", &TargetFilter::last_nis, "NIS of the last gated centroid")
      .def_property_readonly("rejections", &TargetFilter::rejections, "consecutive rejections so far")
      .def_property_readonly("ground_valid", &TargetFilter::ground_valid, "the ground state is initialized")
      .def_property_readonly("ground_time", &TargetFilter::ground_time, "time of the ground state [s]")
      .def_property_readonly("ground_elevation", &TargetFilter::ground_elevation, "[m, up]; NaN while invalid")
      .def_property_readonly("ground_variance", &TargetFilter::ground_variance, "[m²]")
      .def_property_readonly("ground_last_nis", &TargetFilter::ground_last_nis, "NIS of the last ground measurement")
      .def_property_readonly("accel_psd", [](const TargetFilter& f) { return f.options().accel_psd; }, "white-acceleration PSD q per NED axis [m²/s³]")
      .def_property_readonly("initial_velocity_sigma", [](const TargetFilter& f) { return f.options().initial_velocity_sigma; }, "σ of each velocity component at (re)initialization [m/s]")
      .def_property_readonly("gate", [](const TargetFilter& f) { return f.options().gate; }, "NIS threshold of the centroid gate (default χ²₃ 99 % = 11.345)")
      .def_property_readonly("max_rejections", [](const TargetFilter& f) { return f.options().max_rejections; }, "consecutive rejections that force a re-initialization")
      .def_property_readonly("timeout", [](const TargetFilter& f) { return f.options().timeout; }, "[s] without an accepted measurement before the state becomes invalid")
      .def_property_readonly("ground_psd", [](const TargetFilter& f) { return f.options().ground_psd; }, "ground-elevation random-walk PSD [m²/s]")
      .def_property_readonly("ground_gate", [](const TargetFilter& f) { return f.options().ground_gate; }, "NIS threshold of the ground gate (default χ²₁ 99 % = 6.635)")
      .def("__repr__", [](const TargetFilter& f) {
        std::ostringstream os;
        os << "TargetFilter(valid=" << (f.valid() ? "True" : "False") << ", time=" << f.time()
           << ", position=[" << f.position().transpose() << "], velocity=[" << f.velocity().transpose() << "])";
        return os.str();
      });
}

}  // namespace relalt::bind
