// Bindings of the estimator: status, frames, camera, altitude, localization, batch, paper.
#include <pybind11/native_enum.h>
#include <pybind11/stl.h>

#include <sstream>

#include "common.hpp"
#include "relalt/relalt.hpp"

namespace relalt::bind {

namespace {

using RowMat23 = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;

Intrinsics make_intrinsics(typed::Float fx, typed::Float fy, typed::Float cx, typed::Float cy,
                           typed::ArrayLike dist) {
  Intrinsics K;
  K.fx = finite_scalar(fx, "fx");
  K.fy = finite_scalar(fy, "fy");
  K.cx = finite_scalar(cx, "cx");
  K.cy = finite_scalar(cy, "cy");
  if (!(K.fx > 0)) throw py::value_error("fx must be > 0, got " + num(K.fx));
  if (!(K.fy > 0)) throw py::value_error("fy must be > 0, got " + num(K.fy));
  const DArray d = as_array(dist, "distortion");
  if (!(d.ndim() == 1 && (d.size() == 4 || d.size() == 5)) && !(d.ndim() == 2 && d.size() == 5))
    throw py::value_error("distortion must hold 4 or 5 OpenCV coefficients (k1, k2, p1, p2[, k3]), got shape " +
                          shape_str(d));
  check_finite(d, "distortion");
  for (py::ssize_t i = 0; i < d.size(); ++i) K.distortion[static_cast<std::size_t>(i)] = d.data()[i];
  return K;
}

// Single-frame estimate with Python errors; shared by estimate() and estimate_from_bearings().
void check_estimate(const Estimate& e, const char* what, const char* range_args) {
  if (e.status != Status::ok) raise_status(e.status, what, range_args);
}

struct BatchEstimate {
  py::array_t<std::uint8_t> status;
  py::array_t<double> altitude, depths, points_ned, centroid_ned;
};

}  // namespace

void bind_estimator(py::module_& m) {
  py::native_enum<Status>(m, "Status", "enum.IntEnum",
                          "Outcome of a relalt computation (relalt::Status); 0 is ok.")
      .value("ok", Status::ok)
      .value("non_finite_input", Status::non_finite_input)
      .value("bad_length", Status::bad_length)
      .value("bad_intrinsics", Status::bad_intrinsics)
      .value("bad_rotation", Status::bad_rotation)
      .value("bad_plane_normal", Status::bad_plane_normal)
      .value("bad_altitude", Status::bad_altitude)
      .value("bad_time", Status::bad_time)
      .value("undistort_failed", Status::undistort_failed)
      .value("behind_camera", Status::behind_camera)
      .value("ray_above_horizon", Status::ray_above_horizon)
      .value("coincident_points", Status::coincident_points)
      .value("singular", Status::singular)
      .value("bad_covariance", Status::bad_covariance)
      .value("rejected_outlier", Status::rejected_outlier)
      .value("not_initialized", Status::not_initialized)
      .value("stale_telemetry", Status::stale_telemetry)
      .value("telemetry_gap", Status::telemetry_gap)
      .value("too_few_points", Status::too_few_points)
      .value("bad_shape", Status::bad_shape)
      .value("degenerate_shape", Status::degenerate_shape)
      .value("inconsistent_shape", Status::inconsistent_shape)
      .value("unknown_dictionary", Status::unknown_dictionary)
      .value("marker_not_found", Status::marker_not_found)
      .finalize();
  m.def("describe", [](Status s) { return std::string(describe(s)); }, py::arg("status"),
        "One-sentence description of a Status.");

  // ---- camera ------------------------------------------------------------------------------
  py::class_<Intrinsics>(m, "Intrinsics",
                         "Pinhole intrinsics with OpenCV distortion (k1, k2, p1, p2, k3).\n\n"
                         "Pixels (u, v) have their origin at the centre of the top-left pixel, as OpenCV.")
      .def(py::init(&make_intrinsics), py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"),
           py::arg("distortion") = py::make_tuple(0, 0, 0, 0, 0))
      .def_readonly("fx", &Intrinsics::fx)
      .def_readonly("fy", &Intrinsics::fy)
      .def_readonly("cx", &Intrinsics::cx)
      .def_readonly("cy", &Intrinsics::cy)
      .def_property_readonly("distortion", [](const Intrinsics& K) {
        return py::make_tuple(K.distortion[0], K.distortion[1], K.distortion[2], K.distortion[3], K.distortion[4]);
      })
      .def_property_readonly("camera_matrix", [](const Intrinsics& K) {
        Mat3 A;
        A << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1;
        return A;
      }, "The 3×3 OpenCV camera matrix.")
      .def("project", [](const Intrinsics& K, typed::ArrayLike pts) {
        const DArray a = as_array(pts, "points_camera");
        if (a.ndim() == 1) {
          const Vec3 X = vec3(pts, "points_camera");
          Vec2 uv;
          const Status s = project(K, X, &uv);
          if (s != Status::ok) raise_status(s, "project", "points_camera and the intrinsics");
          return typed::F64(py::array(py::cast(uv)));
        }
        if (!(a.ndim() == 2 && a.shape(1) == 3)) shape_error(a, "points_camera", "(N, 3) or (3,)");
        py::array_t<double> out({a.shape(0), py::ssize_t(2)});
        auto o = out.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < a.shape(0); ++i) {
          Vec2 uv = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
          if (project(K, Vec3(a.at(i, 0), a.at(i, 1), a.at(i, 2)), &uv) != Status::ok)
            uv.setConstant(std::numeric_limits<double>::quiet_NaN());
          o(i, 0) = uv.x();
          o(i, 1) = uv.y();
        }
        return typed::F64(py::array(out));
      }, py::arg("points_camera"),
      "Camera-frame points (3,) or (N, 3) → pixels (2,) or (N, 2). A single point behind the camera "
      "raises GeometryError; in a batch its row is NaN.")
      .def("unproject", [](const Intrinsics& K, typed::ArrayLike px) {
        const DArray a = as_array(px, "pixels");
        if (a.ndim() == 1) {
          const Vec2 uv = vec2(px, "pixels");
          Vec3 b;
          const Status s = unproject(K, uv, &b);
          if (s != Status::ok) raise_status(s, "unproject", "pixels and the intrinsics");
          return typed::F64(py::array(py::cast(b)));
        }
        if (!(a.ndim() == 2 && a.shape(1) == 2)) shape_error(a, "pixels", "(N, 2) or (2,)");
        py::array_t<double> out({a.shape(0), py::ssize_t(3)});
        auto o = out.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < a.shape(0); ++i) {
          Vec3 b = Vec3::Zero();  // GCC cannot see that unproject writes it on success
          if (unproject(K, Vec2(a.at(i, 0), a.at(i, 1)), &b) != Status::ok)
            b.setConstant(std::numeric_limits<double>::quiet_NaN());
          for (int k = 0; k < 3; ++k) o(i, k) = b[k];
        }
        return typed::F64(py::array(out));
      }, py::arg("pixels"),
      "Pixels (2,) or (N, 2) → unit bearings in camera axes (3,) or (N, 3), undistorted.")
      .def("__repr__", [](const Intrinsics& K) {
        auto r = [](double v) { return std::string(py::repr(py::float_(v))); };
        return "Intrinsics(fx=" + r(K.fx) + ", fy=" + r(K.fy) + ", cx=" + r(K.cx) + ", cy=" + r(K.cy) +
               ", distortion=(" + r(K.distortion[0]) + ", " + r(K.distortion[1]) + ", " + r(K.distortion[2]) +
               ", " + r(K.distortion[3]) + ", " + r(K.distortion[4]) + "))";
      })
      .def("__eq__", [](const Intrinsics& a, const Intrinsics& b) {
        return a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy && a.distortion == b.distortion;
      })
      .def(py::pickle(
          [](const Intrinsics& K) {
            return py::make_tuple(K.fx, K.fy, K.cx, K.cy,
                                  py::make_tuple(K.distortion[0], K.distortion[1], K.distortion[2],
                                                 K.distortion[3], K.distortion[4]));
          },
          [](const py::tuple& t) {
            if (t.size() != 5) throw py::value_error("bad Intrinsics pickle");
            return make_intrinsics(t[0], t[1], t[2], t[3], t[4]);
          }));

  // ---- frames ------------------------------------------------------------------------------
  m.def("body_from_ned", [](typed::Float r, typed::Float p, typed::Float y) {
    return body_from_ned(finite_scalar(r, "roll"), finite_scalar(p, "pitch"), finite_scalar(y, "yaw"));
  }, py::arg("roll"), py::arg("pitch"), py::arg("yaw"),
  "C_bv (paper Eq. 13): NED → body (FRD) from 3-2-1 Euler angles [rad].");
  m.def("body_from_ned_quaternion", [](typed::Float w, typed::Float x, typed::Float y, typed::Float z) {
    const double qw = finite_scalar(w, "w"), qx = finite_scalar(x, "x"), qy = finite_scalar(y, "y"),
                 qz = finite_scalar(z, "z");
    const double n = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
    if (!(n > 1e-12)) throw py::value_error("quaternion (w, x, y, z) must be non-zero");
    return body_from_ned_quaternion(qw, qx, qy, qz);
  }, py::arg("w"), py::arg("x"), py::arg("y"), py::arg("z"),
  "C_bv from the Hamilton quaternion q_vb = (w, x, y, z) rotating body into NED (PX4's "
  "vehicle_attitude.q). Normalized here.");
  m.def("gimbal_from_body", [](typed::Float az, typed::Float el) {
    return gimbal_from_body(finite_scalar(az, "azimuth"), finite_scalar(el, "elevation"));
  }, py::arg("azimuth"), py::arg("elevation"),
  "C_gb (paper Eq. 12) [rad]. Positive elevation tilts the optical axis down: +pi/2 is nadir "
  "(Beard & McLain's code uses the opposite sign).");
  m.def("camera_from_gimbal", [](const std::string& mount) { return camera_from_gimbal(parse_mount(mount)); },
        py::arg("mount") = "opencv",
        "C_cg: 'opencv' (x right, y down, z optical axis; default) or 'paper' (Eq. 11).");
  m.def("camera_from_ned", [](typed::Float r, typed::Float p, typed::Float y, typed::Float az, typed::Float el,
                              const std::string& mount) {
    return camera_from_ned(finite_scalar(r, "roll"), finite_scalar(p, "pitch"), finite_scalar(y, "yaw"),
                           finite_scalar(az, "azimuth"), finite_scalar(el, "elevation"), parse_mount(mount));
  }, py::arg("roll"), py::arg("pitch"), py::arg("yaw"), py::arg("azimuth"), py::arg("elevation"),
  py::arg("mount") = "opencv", "C_cv = C_cg · C_gb · C_bv (paper Eq. 10) [rad].");
  m.def("camera_position", [](typed::ArrayLike uav, typed::ArrayLike C_bv, typed::ArrayLike r_b,
                              typed::OptArrayLike C_gb, typed::OptArrayLike r_g) {
    const Vec3 p = vec3(uav, "uav_ned");
    const Mat3 Cbv = rotation(C_bv, "C_bv");
    const Vec3 rb = vec3(r_b, "lever_arm_body");
    if (C_gb.is_none() != r_g.is_none())
      throw py::value_error("C_gb and offset_gimbal must be given together");
    if (C_gb.is_none()) return camera_position(p, Cbv, rb);
    return camera_position(p, Cbv, rb, rotation(C_gb, "C_gb"), vec3(r_g, "offset_gimbal"));
  }, py::arg("uav_ned"), py::arg("C_bv"), py::arg("lever_arm_body"), py::arg("C_gb") = py::none(),
  py::arg("offset_gimbal") = py::none(),
  "Camera centre in NED: p_uav + C_vb·r_b (+ C_vg·r_g with a gimbal offset) [m].");

  // ---- estimate ----------------------------------------------------------------------------
  py::class_<Estimate>(m, "Estimate", "Result of estimate(): relative altitude and target in NED.")
      .def_property_readonly("status", [](const Estimate& e) { return e.status; })
      .def_readonly("altitude", &Estimate::altitude, "h [m]: camera height above the target plane")
      .def_property_readonly("depths", [](const Estimate& e) { return Vec2(e.depths); },
                             "ranges camera→points (2,) [m] (the paper's λ1, λ2)")
      .def_property_readonly("points_ned", [](const Estimate& e) { return RowMat23(e.points_ned); },
                             "the two target points (2, 3), NED [m]")
      .def_property_readonly("centroid_ned", [](const Estimate& e) { return Vec3(e.centroid_ned); },
                             "their midpoint (3,), NED [m]")
      .def("__repr__", [](const Estimate& e) {
        std::ostringstream os;
        os << "Estimate(status=" << to_string(e.status) << ", altitude=" << e.altitude << ")";
        return os.str();
      });

  // estimate() itself (with its optional noise arguments) is bound in bind_uncertainty.cpp.

  m.def("estimate_from_bearings", [](typed::ArrayLike bearings, typed::ArrayLike C_cv, typed::Float length,
                                     typed::ArrayLike camera_ned, typed::ArrayLike plane_normal) {
    const DArray b = as_array(bearings, "bearings");
    check_shape(b, "bearings", {2, 3});
    check_finite(b, "bearings");
    const Mat3 C = rotation(C_cv, "C_cv");
    const double l = finite_scalar(length, "length");
    if (!(l > 0)) throw py::value_error("length must be > 0, got " + num(l));
    const Vec3 n = vec3(plane_normal, "plane_normal_ned");
    if (!nonzero(n)) throw py::value_error("plane_normal_ned must be non-zero");
    const double* d = b.data();
    const Estimate e = estimate_from_bearings(Vec3(d[0], d[1], d[2]), Vec3(d[3], d[4], d[5]), C, l,
                                              vec3(camera_ned, "camera_ned"), n);
    check_estimate(e, "estimate_from_bearings", "length, camera_ned and bearings");
    return e;
  }, py::arg("bearings"), py::arg("C_cv"), py::arg("length"), py::arg("camera_ned") = py::make_tuple(0, 0, 0),
  py::arg("plane_normal_ned") = py::make_tuple(0, 0, 1),
  "As estimate(), from two bearings (2, 3) in camera axes (any length, z > 0).");

  py::class_<BatchEstimate>(m, "BatchEstimate", "Result of estimate_batch(): arrays over N frames.")
      .def_readonly("status", &BatchEstimate::status, "(N,) uint8 Status values; 0 = ok")
      .def_readonly("altitude", &BatchEstimate::altitude, "(N,) [m], NaN where status != ok")
      .def_readonly("depths", &BatchEstimate::depths, "(N, 2) [m]")
      .def_readonly("points_ned", &BatchEstimate::points_ned, "(N, 2, 3) [m]")
      .def_readonly("centroid_ned", &BatchEstimate::centroid_ned, "(N, 3) [m]")
      .def_property_readonly("ok", [](const BatchEstimate& b) {
        py::array_t<bool> ok(b.status.size());
        auto s = b.status.unchecked<1>();
        auto o = ok.mutable_unchecked<1>();
        for (py::ssize_t i = 0; i < s.shape(0); ++i) o(i) = s(i) == 0;
        return ok;
      }, "(N,) bool: status == ok")
      .def("__len__", [](const BatchEstimate& b) { return b.status.size(); });

  m.def("estimate_batch", [](typed::ArrayLike pixels, const Intrinsics& K, typed::ArrayLike C_cv,
                             typed::ArrayLike length,
                             typed::OptArrayLike camera_ned, typed::ArrayLike plane_normal) {
    const DArray px = as_array(pixels, "pixels");
    check_shape(px, "pixels", {-1, 2, 2});
    const py::ssize_t n = px.shape(0);
    const std::string N = std::to_string(n);
    const DArray C = as_array(C_cv, "C_cv");
    if (!(C.ndim() == 2 && C.shape(0) == 3 && C.shape(1) == 3) &&
        !(C.ndim() == 3 && C.shape(0) == n && C.shape(1) == 3 && C.shape(2) == 3))
      shape_error(C, "C_cv", ("(" + N + ", 3, 3) or (3, 3)").c_str());
    const DArray L = as_array(length, "length");
    if (!(L.ndim() == 0 || (L.ndim() == 1 && L.shape(0) == n)))
      shape_error(L, "length", ("(" + N + ",) or () (a scalar)").c_str());
    DArray P;
    if (!camera_ned.is_none()) {
      P = as_array(camera_ned, "camera_ned");
      if (!(P.ndim() == 1 && P.shape(0) == 3) && !(P.ndim() == 2 && P.shape(0) == n && P.shape(1) == 3))
        shape_error(P, "camera_ned", ("(" + N + ", 3) or (3,) (or None)").c_str());
    }
    // Shared by every frame, so checked like estimate()'s: a bad one raises.
    const Vec3 nrm = vec3(plane_normal, "plane_normal_ned");
    if (!nonzero(nrm)) throw py::value_error("plane_normal_ned must be non-zero");
    BatchEstimate out{py::array_t<std::uint8_t>(n), py::array_t<double>(n),
                      py::array_t<double>({n, py::ssize_t(2)}), py::array_t<double>({n, py::ssize_t(2), py::ssize_t(3)}),
                      py::array_t<double>({n, py::ssize_t(3)})};
    BatchInput in;
    in.n = static_cast<std::size_t>(n);
    in.pixels = px.data();
    in.C_cv = C.data();
    in.C_cv_stride = C.ndim() == 2 ? 0 : 9;
    in.length = L.data();
    in.length_stride = L.ndim() == 0 ? 0 : 1;
    in.camera_ned = camera_ned.is_none() ? nullptr : P.data();
    in.camera_stride = (!camera_ned.is_none() && P.ndim() == 1) ? 0 : 3;
    in.plane_normal_ned = nrm;
    BatchOutput o;
    o.status = reinterpret_cast<Status*>(out.status.mutable_data());
    o.altitude = out.altitude.mutable_data();
    o.depths = out.depths.mutable_data();
    o.points_ned = out.points_ned.mutable_data();
    o.centroid_ned = out.centroid_ned.mutable_data();
    {
      py::gil_scoped_release nogil;
      estimate_batch(K, in, o);
    }
    return out;
  }, py::arg("pixels"), py::arg("intrinsics"), py::arg("C_cv"), py::arg("length"),
  py::arg("camera_ned") = py::none(), py::arg("plane_normal_ned") = py::make_tuple(0, 0, 1),
  "estimate() over N frames, looped in C++ without the GIL.\n\n"
  "pixels (N, 2, 2); C_cv (N, 3, 3) or one (3, 3); length scalar or (N,); camera_ned None, (3,) or "
  "(N, 3). Never raises for a bad frame: its status says why and its outputs are NaN.");

  // ---- localization ------------------------------------------------------------------------
  m.def("localize_flat", [](typed::ArrayLike pixel, const Intrinsics& K, typed::ArrayLike C_cv, typed::Float altitude,
                            typed::ArrayLike camera_ned, typed::ArrayLike plane_normal) {
    const Vec2 uv = vec2(pixel, "pixel");
    const Mat3 C = rotation(C_cv, "C_cv");
    const double h = finite_scalar(altitude, "altitude");
    if (!(h > 0)) throw py::value_error("altitude must be > 0, got " + num(h));
    const Vec3 n = vec3(plane_normal, "plane_normal_ned");
    if (!nonzero(n)) throw py::value_error("plane_normal_ned must be non-zero");
    const Fix f = localize_flat(uv, K, C, h, vec3(camera_ned, "camera_ned"), n);
    if (f.status != Status::ok) raise_status(f.status, "localize_flat", "altitude, camera_ned, pixel and the intrinsics");
    return f.p_ned;
  }, py::arg("pixel"), py::arg("intrinsics"), py::arg("C_cv"), py::arg("altitude"),
  py::arg("camera_ned") = py::make_tuple(0, 0, 0), py::arg("plane_normal_ned") = py::make_tuple(0, 0, 1),
  "Flat-earth localization (Redding/Barber/Beard): the NED point (3,) seen at `pixel` with the "
  "camera `altitude` [m] above the plane known.");
  m.def("ground_elevation", [](typed::Float A, typed::Float h) {
    return ground_elevation(finite_scalar(A, "camera_altitude"), finite_scalar(h, "altitude"));
  }, py::arg("camera_altitude"), py::arg("altitude"),
  "Ground elevation under the target [m, up]: camera absolute altitude minus h.");
  m.def("velocity_from_fixes", [](typed::ArrayLike p0, typed::Float t0, typed::ArrayLike p1, typed::Float t1) {
    const Velocity v = velocity_from_fixes(vec3(p0, "p0_ned"), finite_scalar(t0, "t0"), vec3(p1, "p1_ned"),
                                           finite_scalar(t1, "t1"));
    if (v.status == Status::bad_time) throw py::value_error("t1 must be later than t0");
    if (v.status != Status::ok) raise_status(v.status, "velocity_from_fixes", "p0_ned, p1_ned, t0 and t1");
    return v.v_ned;
  }, py::arg("p0_ned"), py::arg("t0"), py::arg("p1_ned"), py::arg("t1"),
  "Finite-difference velocity (3,) [m/s] between two fixes.");

  m.def("paper_altitude", [](typed::ArrayLike s, typed::ArrayLike t, typed::ArrayLike C_cv, typed::Float f,
                             typed::Float length) {
    const PaperResult r = paper_altitude(vec3(s, "s"), vec3(t, "t"), mat3(C_cv, "C_cv"), finite_scalar(f, "f"),
                                         finite_scalar(length, "length"));
    if (r.status != Status::ok) raise_status(r.status, "paper_altitude", "s, t, C_cv, f and length");
    return r.altitude;
  }, py::arg("s"), py::arg("t"), py::arg("C_cv"), py::arg("f"), py::arg("length"),
  "REFERENCE ONLY: the paper's literal Eqs. 14-15, which return -h whenever tr C_cv < 1. "
  "s, t are image-plane vectors [s_x, s_y, f].");
}

}  // namespace relalt::bind
