// Bindings of the pipeline part: relalt.Pipeline, PipelineResult, PipelineStatus.
//
// Images as in bind_tracker.cpp: numpy uint8 (H, W), (H, W, 1) or (H, W, 3) BGR, wrapped without
// copying (rows may be strided, pixels within a row packed).
#include <pybind11/native_enum.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <optional>
#include <sstream>
#include <vector>
#include <string>

#include "common.hpp"
#include "image.hpp"
#include "pad_arg.hpp"
#include "shape_arg.hpp"
#include "track_error.hpp"
#include "relalt/markers.hpp"
#include "relalt/pipeline.hpp"

namespace relalt::bind {

namespace {


double nonneg(py::handle v, const char* name) {
  const double x = finite_scalar(v, name);
  if (x < 0) throw py::value_error(std::string(name) + " must be >= 0");
  return x;
}

py::array_t<double> mat(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  py::array_t<double> a({M.rows(), M.cols()});
  auto v = a.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index j = 0; j < M.cols(); ++j) v(i, j) = M(i, j);
  return a;
}

py::array_t<double> vec(const Vec3& x) {
  py::array_t<double> a(3);
  auto v = a.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) v(i) = x(i);
  return a;
}

struct PyPipeline {
  std::unique_ptr<Pipeline> p;
  bool has_detector = false;
};

}  // namespace

void bind_pipeline(py::module_& m) {
  py::native_enum<PipelineStatus>(m, "PipelineStatus", "enum.IntEnum",
                                  "What the pipeline could do with one frame (relalt::PipelineStatus).")
      .value("ok", PipelineStatus::ok, "estimate made and accepted by the filter")
      .value("not_started", PipelineStatus::not_started, "process() before a successful start()")
      .value("track_failed", PipelineStatus::track_failed, "the tracker returned an error")
      .value("point_lost", PipelineStatus::point_lost, "a point is lost: no estimate, the filter only predicts")
      .value("no_telemetry", PipelineStatus::no_telemetry, "no telemetry at the capture time")
      .value("estimate_failed", PipelineStatus::estimate_failed, "the geometry failed (estimate_status)")
      .value("rejected", PipelineStatus::rejected, "estimate made, rejected by the filter's gate")
      .value("bad_input", PipelineStatus::bad_input, "non-finite or decreasing time, or a bad frame")
      .value("inconsistent", PipelineStatus::inconsistent,
             "known shape: the chi-square test of its distances failed (p_value < min_p_value); not filtered")
      .value("not_detected", PipelineStatus::not_detected, "start_detect(): the target was not found")
      .finalize();

  using R = PipelineResult;
  py::class_<R>(m, "PipelineResult",
                "One frame's outcome: points and states, altitude and σ, target points, centroid and "
                "covariance, filtered position and velocity, ground elevation. NaN where not computed.")
      .def_readonly("status", &R::status)
      .def_readonly("frame", &R::frame, "frames processed before this one")
      .def_readonly("time", &R::time, "the frame's time stamp [s]")
      .def_readonly("capture_time", &R::capture_time, "time − latency [s]")
      .def_readonly("track_status", &R::track_status)
      .def_property_readonly("points", [](const R& r) {
        Eigen::Matrix2d P;
        for (int i = 0; i < 2; ++i) P.row(i) << r.points[static_cast<std::size_t>(i)].position.x,
                                                r.points[static_cast<std::size_t>(i)].position.y;
        return mat(P);
      }, "(2, 2) [[u1, v1], [u2, v2]] px")
      .def_property_readonly("states", [](const R& r) { return py::make_tuple(r.points[0].state, r.points[1].state); },
                             "(PointState, PointState)")
      .def_property_readonly("refine_offsets", [](const R& r) {
        Eigen::Matrix2d P;
        for (int i = 0; i < 2; ++i) P.row(i) << r.points[static_cast<std::size_t>(i)].refine_offset.x,
                                                r.points[static_cast<std::size_t>(i)].refine_offset.y;
        return mat(P);
      }, "(2, 2) px: what the tracker's refinement moved each seed by at start (zeros with refine='none')")
      .def_property_readonly("trackability", [](const R& r) {
        return py::make_tuple(r.points[0].trackability, r.points[1].trackability);
      }, "(float, float): smallest structure-tensor eigenvalue of each point's patch at start")
      .def_readonly("telemetry_status", &R::telemetry_status)
      .def_readonly("telemetry", &R::telemetry, "TelemetryState at the capture time")
      .def_property_readonly("C_cv", [](const R& r) { return mat(r.C_cv); }, "NED → camera (3, 3)")
      .def_property_readonly("camera_ned", [](const R& r) { return vec(r.camera_ned); }, "camera centre (3,) [m]")
      .def_readonly("estimate_status", &R::estimate_status)
      .def_readonly("altitude", &R::altitude, "h [m]")
      .def_readonly("altitude_sigma", &R::altitude_sigma, "σ_h [m]")
      .def_property_readonly("points_ned", [](const R& r) { return mat(r.points_ned); }, "(2, 3) [m]")
      .def_property_readonly("centroid_ned", [](const R& r) { return vec(r.centroid_ned); }, "(3,) [m]")
      .def_property_readonly("centroid_cov", [](const R& r) { return mat(r.centroid_cov); }, "(3, 3) [m²]")
      .def_property_readonly("relative_ned", [](const R& r) { return vec(r.relative_ned); },
                             "(3,) [m]: the centroid relative to the camera centre, NED; known also without a "
                             "position in the telemetry (then centroid_ned, points_ned and camera_ned are NaN)")
      .def_readonly("ground_raw", &R::ground_raw, "A_c − h [m, up]")
      .def_property_readonly("pixel_cov", [](const R& r) {
        py::array_t<double> a({py::ssize_t(2), py::ssize_t(2), py::ssize_t(2)});
        auto v = a.mutable_unchecked<3>();
        for (int i = 0; i < 2; ++i)
          for (int j = 0; j < 2; ++j)
            for (int k = 0; k < 2; ++k) v(i, j, k) = r.pixel_cov[static_cast<std::size_t>(i)](j, k);
        return a;
      }, "(2, 2, 2) [px²]: two points, the covariance of each pixel the estimate used (NaN without one)")
      .def_readonly("filter_update", &R::filter_update)
      .def_readonly("filter_valid", &R::filter_valid)
      .def_property_readonly("position_ned", [](const R& r) { return vec(r.position_ned); }, "filtered (3,) [m]")
      .def_property_readonly("velocity_ned", [](const R& r) { return vec(r.velocity_ned); }, "filtered (3,) [m/s]")
      .def_property_readonly("position_cov", [](const R& r) { return mat(r.position_cov); })
      .def_property_readonly("velocity_cov", [](const R& r) { return mat(r.velocity_cov); })
      .def_property_readonly("relative_velocity_ned", [](const R& r) { return vec(r.relative_velocity_ned); },
                             "(3,) [m/s]: without a position in the telemetry, the target's velocity relative to "
                             "the UAV, NED, from a second filter fed with relative_ned (NaN with a position)")
      .def_property_readonly("relative_velocity_cov", [](const R& r) { return mat(r.relative_velocity_cov); })
      .def_readonly("ground_elevation", &R::ground_elevation, "filtered ground elevation [m, up]")
      .def_readonly("ground_sigma", &R::ground_sigma)
      .def_property_readonly("has_estimate", &R::has_estimate)
      .def_readonly("n_points", &R::n_points,
                    "points of the target (2, or the known shape's N; a pad: the corners found in this frame, "
                    "all in the fit; shape_points has the first 8)")
      .def_property_readonly("shape_points", [](const R& r) {
        const int n = std::min(r.n_points, kMaxShapePoints);
        py::array_t<double> a({py::ssize_t(n), py::ssize_t(2)});
        auto v = a.mutable_unchecked<2>();
        for (int i = 0; i < n; ++i) {
          const cv::Point2d& q = r.shape_points[static_cast<std::size_t>(i)].position;
          v(i, 0) = q.x;
          v(i, 1) = q.y;
        }
        return a;
      }, "(N, 2) the target's points [px] in this frame (known shape; else the two points)")
      .def_property_readonly("shape_states", [](const R& r) {
        py::list l;
        for (int i = 0; i < std::min(r.n_points, kMaxShapePoints); ++i)
          l.append(r.shape_points[static_cast<std::size_t>(i)].state);
        return typed::PointStates(py::tuple(l));
      }, "the N points' PointStates (known shape)")
      .def_property_readonly("shape_points_ned", [](const R& r) {
        if (r.shape_points_ned.rows() == 0) {
          Eigen::MatrixXd nan = Eigen::MatrixXd::Constant(std::min(r.n_points, kMaxShapePoints), 3, std::numeric_limits<double>::quiet_NaN());
          return mat(nan);
        }
        return mat(r.shape_points_ned);
      }, "(N, 3) target points [m] (known shape; NaN without an estimate)")
      .def_readonly("chi2", &R::chi2, "known shape: chi-square of its distances (NaN without an estimate)")
      .def_readonly("dof", &R::dof)
      .def_readonly("p_value", &R::p_value)
      .def_readonly("detect_status", &R::detect_status, "the detector's status when it ran in this frame")
      .def_readonly("detected", &R::detected, "this frame's points come from the detector")
      .def_readonly("bridged", &R::bridged,
                    "redetect_every = 1: the detector failed in this frame and tracked points measure it")
      .def_readonly("n_pad_markers", &R::n_pad_markers, "a pad: its markers (0 for another Pipeline)")
      .def_property_readonly("pad_corners", [](const R& r) { return pad_corners_array(r.pad_corners, r.n_pad_markers); },
                             "a pad: (n_markers, 4, 2) the corners found in this frame [px], NaN for a marker not found")
      .def_property_readonly("markers_found", [](const R& r) { return marker_indices(r.markers_found, r.n_pad_markers); },
                             "a pad: the indices (in the pad) of the markers found in this frame")
      .def_property_readonly("markers_used", [](const R& r) { return marker_indices(r.markers_used, r.n_pad_markers); },
                             "a pad: the indices of the markers whose corners are in this frame's fit")
      .def_readonly("n_markers_used", &R::n_markers_used)
      .def_readonly("pad_yaw", &R::pad_yaw, "a pad: its x axis' heading (from north, clockwise) [rad]")
      .def("__repr__", [](const R& r) {
        std::ostringstream os;
        os << "PipelineResult(frame=" << r.frame << ", time=" << r.time << ", status=" << to_string(r.status)
           << ", altitude=" << r.altitude << ")";
        return os.str();
      });

  py::class_<PyPipeline>(
      m, "Pipeline",
      "Per-frame pipeline: tracker → telemetry at capture time (time − latency) → estimate with "
      "covariance → Kalman filter. Push telemetry with add_telemetry(); start(t, image, points) "
      "seeds the tracker; process(t, image) each further frame; process_points(t, points) for "
      "points tracked elsewhere. A landing pad (pad=relalt.MarkerPad): set_pad_detector(dictionary), "
      "start_detect() then process(); every found marker's corners in one fit, the target the pad's "
      "origin. Per-frame problems are a PipelineResult.status, not exceptions.")
      .def(py::init([](const Intrinsics& K, typed::OptFloat length, typed::OptTrackerOptions tracker,
                       typed::Float latency,
                       typed::Float max_gap, typed::Int capacity, typed::Float pixel_sigma, typed::Float attitude_sigma,
                       typed::Float gimbal_sigma, typed::Float length_sigma, typed::Float position_sigma,
                       typed::Float altitude_sigma, typed::Float accel_psd, typed::Float v0, typed::Float gate,
                       typed::Int max_rejections, typed::Float timeout, typed::Float ground_psd,
                       typed::Float ground_gate,
                       const std::string& mount, typed::ArrayLike lever_body, typed::ArrayLike lever_gimbal,
                       typed::ArrayLike plane_normal, typed::OptArrayLike shape, typed::OptArrayLike distances,
                       typed::Float scale_sigma,
                       typed::Float min_p_value, typed::Int redetect_every, typed::Float relative_accel_psd,
                       bool pixel_sigma_from_tracker, typed::OptMarkerPad pad) {
             PipelineOptions o;
             if (!tracker.is_none()) o.tracker = tracker.cast<TrackerOptions>();
             o.telemetry.latency = finite_scalar(latency, "latency");
             o.telemetry.max_gap = finite_scalar(max_gap, "max_gap");
             if (!(o.telemetry.max_gap > 0)) throw py::value_error("max_gap must be > 0");
             const long long cap = capacity.cast<long long>();
             if (cap < 2 || cap > (1LL << 26)) throw py::value_error("telemetry_capacity must be in [2, 2^26]");
             o.telemetry_capacity = static_cast<std::size_t>(cap);
             o.noise.pixel = nonneg(pixel_sigma, "pixel_sigma");
             o.noise.pixel_from_tracker = pixel_sigma_from_tracker;
             o.noise.attitude = nonneg(attitude_sigma, "attitude_sigma");
             o.noise.gimbal = nonneg(gimbal_sigma, "gimbal_sigma");
             o.noise.length = nonneg(length_sigma, "length_sigma");
             o.noise.position = nonneg(position_sigma, "position_sigma");
             o.noise.altitude = nonneg(altitude_sigma, "altitude_sigma");
             o.filter.accel_psd = nonneg(accel_psd, "accel_psd");
             o.relative_accel_psd = nonneg(relative_accel_psd, "relative_accel_psd");
             o.filter.initial_velocity_sigma = finite_scalar(v0, "initial_velocity_sigma");
             o.filter.gate = finite_scalar(gate, "gate");
             o.filter.max_rejections = max_rejections.cast<int>();
             o.filter.timeout = finite_scalar(timeout, "timeout");
             o.filter.ground_psd = nonneg(ground_psd, "ground_psd");
             o.filter.ground_gate = finite_scalar(ground_gate, "ground_gate");
             o.mount = parse_mount(mount);
             o.lever_body = vec3(lever_body, "lever_body");
             o.lever_gimbal = vec3(lever_gimbal, "lever_gimbal");
             o.plane_normal = vec3(plane_normal, "plane_normal");
             o.noise.scale = nonneg(scale_sigma, "scale_sigma");
             o.min_p_value = finite_scalar(min_p_value, "min_p_value");
             if (!(o.min_p_value >= 0 && o.min_p_value < 1)) throw py::value_error("min_p_value must be in [0, 1)");
             o.redetect_every = redetect_every.cast<int>();
             if (o.redetect_every < 0) throw py::value_error("redetect_every must be >= 0");
             if (!K.valid()) throw py::value_error("intrinsics are invalid");
             const bool known_shape = !shape.is_none() || !distances.is_none();
             if (int(known_shape) + int(!length.is_none()) + int(!pad.is_none()) != 1)
               throw py::value_error("give length (two points), shape / distances (a known shape) or pad (a "
                                     "MarkerPad), exactly one");
             const char* bad = o.describe_invalid();
             if (bad[0] != '\0') throw py::value_error(std::string("bad pipeline option: ") + bad);
             if (!pad.is_none()) {
               if (!py::isinstance<MarkerPad>(pad)) throw py::type_error("pad must be a relalt.MarkerPad");
               return PyPipeline{std::make_unique<Pipeline>(K, pad.cast<MarkerPad>(), o)};
             }
             if (known_shape) {
               const KnownShape ks = shape_arg(shape, distances, -1);
               try {
                 return PyPipeline{std::make_unique<Pipeline>(K, ks, o)};
               } catch (const std::invalid_argument& e) {
                 throw py::value_error(e.what());
               }
             }
             const double l = finite_scalar(length, "length");
             if (!(l > 0)) throw py::value_error("length must be > 0");
             return PyPipeline{std::make_unique<Pipeline>(K, l, o)};
           }),
           py::arg("intrinsics"), py::arg("length") = py::none(), py::kw_only(), py::arg("tracker") = py::none(),
           py::arg("latency") = 0.0, py::arg("max_gap") = 0.5, py::arg("telemetry_capacity") = 2048,
           py::arg("pixel_sigma") = 0.3, py::arg("attitude_sigma") = 0.0, py::arg("gimbal_sigma") = 0.0,
           py::arg("length_sigma") = 0.0, py::arg("position_sigma") = 0.0, py::arg("altitude_sigma") = 0.0,
           py::arg("accel_psd") = 0.05, py::arg("initial_velocity_sigma") = 3.0, py::arg("gate") = 11.345,
           py::arg("max_rejections") = 5, py::arg("timeout") = 2.0, py::arg("ground_psd") = 0.05,
           py::arg("ground_gate") = 6.635, py::arg("mount") = "opencv",
           py::arg("lever_body") = py::make_tuple(0, 0, 0), py::arg("lever_gimbal") = py::make_tuple(0, 0, 0),
           py::arg("plane_normal") = py::make_tuple(0, 0, 1), py::arg("shape") = py::none(),
           py::arg("distances") = py::none(), py::arg("scale_sigma") = 0.0, py::arg("min_p_value") = 1e-3,
           py::arg("redetect_every") = 30, py::arg("relative_accel_psd") = 2.0,
           py::arg("pixel_sigma_from_tracker") = false, py::arg("pad") = py::none())
      .def("add_telemetry", [](PyPipeline& self, typed::Float t, typed::OptArrayLike quaternion,
                               typed::OptArrayLike euler,
                               typed::Float az, typed::Float el, typed::OptArrayLike position,
                               typed::OptFloat altitude) {
        if (quaternion.is_none() == euler.is_none())
          throw py::value_error("give exactly one of quaternion=(w, x, y, z) or euler=(roll, pitch, yaw)");
        TelemetrySample s;
        const double tt = finite_scalar(t, "t");
        // None: no position (no fix): h needs none; the absolute outputs are then NaN.
        const Vec3 p = position.is_none() ? Vec3::Constant(std::numeric_limits<double>::quiet_NaN())
                                          : vec3(position, "position_ned");
        const double a = finite_scalar(az, "azimuth"), e = finite_scalar(el, "elevation");
        const double alt = altitude.is_none() ? std::numeric_limits<double>::quiet_NaN() : finite_scalar(altitude, "altitude");
        if (!euler.is_none()) {
          const Vec3 r = vec3(euler, "euler");
          s = TelemetrySample::from_euler(tt, r.x(), r.y(), r.z(), a, e, p, alt);
        } else {
          const DArray q = as_array(quaternion, "quaternion");
          check_shape(q, "quaternion", {4});
          check_finite(q, "quaternion");
          s.t = tt;
          s.q_vb = Eigen::Quaterniond(q.at(0), q.at(1), q.at(2), q.at(3));
          s.azimuth = a;
          s.elevation = e;
          s.p_ned = p;
          s.altitude = alt;
        }
        const Status st = self.p->add_telemetry(s);
        if (st == Status::bad_time) throw py::value_error("t must be later than the newest telemetry sample");
        if (st != Status::ok) raise_status(st, "add_telemetry");
      }, py::arg("t"), py::kw_only(), py::arg("quaternion") = py::none(), py::arg("euler") = py::none(),
      py::arg("azimuth") = 0.0, py::arg("elevation") = 0.0, py::arg("position_ned") = py::make_tuple(0, 0, 0),
      py::arg("altitude") = py::none(),
      "Push one sample: time [s], attitude as quaternion (w, x, y, z) body → NED or euler (roll, pitch, "
      "yaw) [rad], gimbal azimuth/elevation [rad], position NED [m] or None (no fix: h, altitude_sigma and "
      "relative_ned are still estimated), absolute altitude [m, up] or None.")
      .def("add_telemetry_table", [](PyPipeline& self, typed::ArrayLike t, typed::ArrayLike quaternion,
                                     typed::ArrayLike azimuth,
                                     typed::ArrayLike elevation, typed::OptArrayLike position,
                                     typed::OptArrayLike altitude) {
        const DArray T = as_array(t, "t");
        check_shape(T, "t", {-1});
        const py::ssize_t n = T.shape(0);
        const DArray Q = as_array(quaternion, "quaternion");
        check_shape(Q, "quaternion", {n, 4});
        const DArray A = as_array(azimuth, "azimuth"), E = as_array(elevation, "elevation");
        check_shape(A, "azimuth", {n});
        check_shape(E, "elevation", {n});
        DArray P;
        if (!position.is_none()) {  // None: no positions (rows of NaN are unknown ones too)
          P = as_array(position, "position_ned");
          check_shape(P, "position_ned", {n, 3});
        }
        DArray H;
        if (!altitude.is_none()) {
          H = as_array(altitude, "altitude");
          check_shape(H, "altitude", {n});
        }
        int pushed = 0;
        for (py::ssize_t i = 0; i < n; ++i) {
          TelemetrySample s;
          s.t = T.at(i);
          s.q_vb = Eigen::Quaterniond(Q.at(i, 0), Q.at(i, 1), Q.at(i, 2), Q.at(i, 3));
          s.azimuth = A.at(i);
          s.elevation = E.at(i);
          s.p_ned = position.is_none() ? Vec3::Constant(std::numeric_limits<double>::quiet_NaN())
                                       : Vec3(P.at(i, 0), P.at(i, 1), P.at(i, 2));
          s.altitude = altitude.is_none() ? std::numeric_limits<double>::quiet_NaN() : H.at(i);
          const Status st = self.p->add_telemetry(s);
          if (st == Status::bad_time)
            throw py::value_error("t must increase: row " + std::to_string(i) + " is not later than the newest sample");
          if (st != Status::ok)
            throw py::value_error("telemetry row " + std::to_string(i) + ": " + describe(st));
          ++pushed;
        }
        return pushed;
      }, py::arg("t"), py::arg("quaternion"), py::arg("azimuth"), py::arg("elevation"), py::arg("position_ned"),
      py::arg("altitude") = py::none(),
      "Push N samples from arrays: t (N,), quaternion (N, 4) (w, x, y, z), azimuth (N,), elevation (N,), "
      "position_ned (N, 3) (a row of NaN, or None for all: no position there), altitude (N,) or None. Returns N.")
      .def("start", [](PyPipeline& self, typed::Float t, typed::Image image, typed::ArrayLike points) {
        if (self.p->has_pad())
          throw py::value_error("start: a pad's markers are found, not given: set_pad_detector() and start_detect()");
        py::array keep;
        const cv::Mat frame = image_view(image, "image", &keep);
        const int n = self.p->has_shape() ? self.p->shape().n_points : 2;
        const DArray p = as_array(points, "points");
        check_shape(p, "points", {n, 2});
        check_finite(p, "points");
        const double tt = finite_scalar(t, "t");
        std::array<Vec2, kMaxShapePoints> uv;
        for (int i = 0; i < n; ++i) uv[static_cast<std::size_t>(i)] = Vec2(p.at(i, 0), p.at(i, 1));
        PipelineResult r;
        {
          py::gil_scoped_release nogil;
          r = self.p->has_shape() ? self.p->start(tt, frame, uv.data(), n)
                                  : self.p->start(tt, frame, cv::Point2d(uv[0].x(), uv[0].y()),
                                                  cv::Point2d(uv[1].x(), uv[1].y()));
        }
        if (r.status == PipelineStatus::track_failed) {
          // The failing pair of points (known shape: the tracker of points 2k, 2k+1).
          int k = 0;
          for (int i = 0; i < n && self.p->has_shape(); ++i)
            if (r.shape_points[static_cast<std::size_t>(i)].state != PointState::tracking) {
              k = i / 2;
              break;
            }
          const int a = 2 * k, b = 2 * k + 1 < n ? 2 * k + 1 : 0;
          TrackResult tr;
          tr.status = r.track_status;
          tr.points = self.p->has_shape() ? std::array<TrackedPoint, 2>{r.shape_points[static_cast<std::size_t>(a)],
                                                                       r.shape_points[static_cast<std::size_t>(b)]}
                                          : r.points;
          const cv::Point2d s0(uv[a].x(), uv[a].y()), s1(uv[b].x(), uv[b].y());
          std::string which = n == 2 ? "" : " (points " + std::to_string(a) + " and " + std::to_string(b) + ")";
          raise_track(tr, "start: the tracker could not start" + which + ": " +
                              init_failure(tr, s0, s1, self.p->tracker().options()));
        }
        if (r.status == PipelineStatus::bad_input) throw py::value_error("start: t must be finite");
        return r;
      }, py::arg("t"), py::arg("image"), py::arg("points"),
      "Seed the tracker at points (N, 2) [[u1, v1], [u2, v2], ...] in image (N = 2, or the known shape's N) "
      "and process it. Raises relalt.TrackerError (naming the point and the reason) when a point cannot "
      "be tracked.")
      .def("process", [](PyPipeline& self, typed::Float t, typed::Image image) {
        py::array keep;
        const cv::Mat frame = image_view(image, "image", &keep);
        const double tt = finite_scalar(t, "t");
        PipelineResult r;
        {
          py::gil_scoped_release nogil;
          r = self.p->process(tt, frame);
        }
        return r;
      }, py::arg("t"), py::arg("image"), "Track into the next image (time stamp t [s]) and process it.")
      .def("process_points", [](PyPipeline& self, typed::Float t, typed::ArrayLike points, typed::OptArrayLike pixel_cov) {
        if (self.p->has_pad()) {
          if (!pixel_cov.is_none()) throw py::value_error("pixel_cov: only for a two-point Pipeline");
          const PadCorners c = pad_corners_arg(self.p->pad(), points, "points");
          return self.p->process_pad(finite_scalar(t, "t"), c);
        }
        const int n = self.p->has_shape() ? self.p->shape().n_points : 2;
        const DArray p = as_array(points, "points");
        check_shape(p, "points", {n, 2});
        std::array<Vec2, kMaxShapePoints> uv;
        for (int i = 0; i < n; ++i) uv[static_cast<std::size_t>(i)] = Vec2(p.at(i, 0), p.at(i, 1));
        const double tt = finite_scalar(t, "t");
        if (self.p->has_shape()) {
          if (!pixel_cov.is_none()) throw py::value_error("pixel_cov: only for a two-point Pipeline");
          return self.p->process_points(tt, uv.data(), n);
        }
        if (pixel_cov.is_none()) return self.p->process_points(tt, uv[0], uv[1]);
        const DArray c = as_array(pixel_cov, "pixel_cov");  // NaN: that point has none
        check_shape(c, "pixel_cov", {2, 2, 2});
        Mat2 C[2];
        for (int i = 0; i < 2; ++i) C[i] << c.at(i, 0, 0), c.at(i, 0, 1), c.at(i, 1, 0), c.at(i, 1, 1);
        return self.p->process_points(tt, uv[0], uv[1], C[0], C[1]);
      }, py::arg("t"), py::arg("points"), py::arg("pixel_cov") = py::none(),
      "Process points (N, 2) tracked by other means (all measured); two points: pixel_cov (2, 2, 2) "
      "[px²] their covariances, used with pixel_sigma_from_tracker (NaN: none, pixel_sigma then). "
      "A pad: its markers' corners (n_markers, 4, 2), all NaN for a marker not found.")
      .def("start_detect", [](PyPipeline& self, typed::Float t, typed::Image image) {
        if (!self.p->has_shape() && !self.p->has_pad())
          throw py::value_error("start_detect: this Pipeline has no known shape or pad (give shape= or pad=)");
        if (!self.has_detector)
          throw py::value_error(self.p->has_pad() ? "start_detect: no detector (set_pad_detector() first)"
                                                  : "start_detect: no detector (set_marker() first)");
        py::array keep;
        const cv::Mat frame = image_view(image, "image", &keep);
        const double tt = finite_scalar(t, "t");
        PipelineResult r;
        {
          py::gil_scoped_release nogil;
          r = self.p->start_detect(tt, frame);
        }
        return r;
      }, py::arg("t"), py::arg("image"),
      "Find the target with the detector (set_marker) in image and start there. status not_detected "
      "(detect_status says why) when it is not in this image: try the next one.")
      .def("set_marker", [](PyPipeline& self, typed::Str dictionary, typed::Int id, const std::string& refinement,
                            bool search) {
        if (!self.p->has_shape() || self.p->shape().n_points != 4)
          throw py::value_error("set_marker: the Pipeline's shape must be the marker's 4 corners (shape=[[0, 0], [s, 0], [s, s], [0, s]])");
        if (!py::isinstance<py::str>(dictionary)) throw py::type_error("dictionary must be a str");
        const std::string dict = dictionary.cast<std::string>();
        const int size = marker_dictionary_size(dict);
        if (size == 0) throw py::value_error("dictionary: unknown marker dictionary '" + dict + "' (relalt.marker_dictionaries())");
        if (py::isinstance<py::bool_>(id) || !py::hasattr(id, "__index__")) throw py::type_error("id must be an int");
        const long long i = id.attr("__index__")().cast<long long>();
        if (i < 0 || i >= size)
          throw py::value_error("id must be in [0, " + std::to_string(size) + ") for " + dict + ", got " + std::to_string(i));
        MarkerOptions o;
        if (refinement == "apriltag") o.refinement = CornerRefinement::apriltag;
        else if (refinement == "contour") o.refinement = CornerRefinement::contour;
        else if (refinement == "subpix") o.refinement = CornerRefinement::subpix;
        else if (refinement == "none") o.refinement = CornerRefinement::none;
        else throw py::value_error("refinement must be 'apriltag', 'contour', 'subpix' or 'none', got '" + refinement + "'");
        if (search) {
          MarkerSearchOptions so;
          so.detect = o;
          self.p->set_detector(marker_search_detector(dict, static_cast<int>(i), so));
        } else {
          self.p->set_detector(marker_detector(dict, static_cast<int>(i), o));
        }
        self.has_detector = true;
      }, py::arg("dictionary"), py::arg("id"), py::kw_only(), py::arg("refinement") = "apriltag",
      py::arg("search") = true,
      "Find the target as marker `id` of `dictionary` (relalt.detect_markers): start_detect() starts on it, "
      "and process() finds it again every redetect_every frames, when a corner is lost and after an "
      "inconsistent frame. Corner order: the shape's, top-left, top-right, bottom-right, bottom-left. "
      "search=True (relalt.find_marker): it looks in a window around the predicted corners first, then "
      "in the whole frame; False: relalt.detect_markers on the whole frame each time.")
      .def("set_pad_detector", [](PyPipeline& self, typed::Str dictionary, typed::Float min_side, typed::Float edge_px) {
        if (!self.p->has_pad()) throw py::value_error("set_pad_detector: this Pipeline has no pad (give pad=)");
        const std::string dict = dictionary_arg(dictionary);
        check_pad_ids(self.p->pad(), dict);
        self.p->set_pad_detector(pad_detector(dict, self.p->pad(), pad_options(min_side, edge_px)));
        self.has_detector = true;
      }, py::arg("dictionary"), py::kw_only(), py::arg("min_side") = PadSearchOptions{}.min_side,
      py::arg("edge_px") = PadSearchOptions{}.edge_px,
      "Find the pad's markers (of `dictionary`) in every image with a relalt.PadTracker (its prediction "
      "from the images before; min_side, edge_px as find_pad): start_detect() starts at the first image "
      "with a marker, process() fits every found marker's corners (status not_detected: none found).")
      .def_property_readonly("pad", [](const PyPipeline& self) {
        return self.p->has_pad() ? std::optional<MarkerPad>(self.p->pad()) : std::nullopt;
      }, "the MarkerPad of a pad Pipeline, else None")
      .def_property_readonly("n_points", [](const PyPipeline& self) {
        return self.p->has_pad() ? 4 * self.p->pad().n_markers : self.p->has_shape() ? self.p->shape().n_points : 2;
      }, "the target's points: 2, the known shape's N, or a pad's 4 per marker")
      .def("reset", [](PyPipeline& self) { self.p->reset(); }, "Forget the track and the filter (telemetry is kept).")
      .def_property_readonly("started", [](const PyPipeline& self) { return self.p->started(); })
      .def_property_readonly("length", [](const PyPipeline& self) { return self.p->length(); })
      .def_property_readonly("latency", [](const PyPipeline& self) { return self.p->options().telemetry.latency; })
      .def_property_readonly("telemetry_size", [](const PyPipeline& self) { return self.p->telemetry().size(); })
      .def_property_readonly("telemetry_range", [](const PyPipeline& self) {
        return py::make_tuple(self.p->telemetry().oldest_time(), self.p->telemetry().newest_time());
      }, "(oldest, newest) sample times [s] (NaN when empty)");
}

}  // namespace relalt::bind
