// Bindings of the landing pad (pad.hpp): MarkerPad, estimate_planar() and estimate_pad().
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>
#include <string>

#include "common.hpp"
#include "pad_arg.hpp"
#include "relalt/pad.hpp"
#include "relalt/uncertainty.hpp"

namespace relalt::bind {

namespace {

MarkerPad pad_from(py::handle markers) {
  if (py::isinstance<py::str>(markers) || !py::isinstance<py::sequence>(markers))
    throw py::type_error("markers must be a sequence of (id, side, x, y[, yaw]) tuples");
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(markers);
  MarkerPad pad;
  const auto n = static_cast<int>(py::len(seq));
  if (n < 1 || n > kMaxPadMarkers)
    throw py::value_error("markers: a pad has 1 to " + std::to_string(kMaxPadMarkers) + " markers, got " + std::to_string(n));
  pad.n_markers = n;
  for (int m = 0; m < n; ++m) {
    const py::handle row = seq[static_cast<std::size_t>(m)];
    if (py::isinstance<py::str>(row) || !py::isinstance<py::sequence>(row))
      throw py::type_error("markers[" + std::to_string(m) + "] must be (id, side, x, y[, yaw])");
    const py::sequence r = py::reinterpret_borrow<py::sequence>(row);
    const auto k = py::len(r);
    if (k != 4 && k != 5) throw py::value_error("markers[" + std::to_string(m) + "] must be (id, side, x, y[, yaw])");
    PadMarker& p = pad.markers[static_cast<std::size_t>(m)];
    const py::handle id = r[0];
    if (py::isinstance<py::bool_>(id) || !py::hasattr(id, "__index__"))
      throw py::type_error("markers[" + std::to_string(m) + "]: id must be an int");
    p.id = id.attr("__index__")().cast<int>();
    p.side = finite_scalar(r[1], "side");
    p.x = finite_scalar(r[2], "x");
    p.y = finite_scalar(r[3], "y");
    p.yaw = k == 5 ? finite_scalar(r[4], "yaw") : 0.0;
  }
  switch (check_pad(pad)) {
    case Status::ok: break;
    case Status::bad_length: throw py::value_error("markers: every side must be > 0 [m]");
    case Status::bad_shape: throw py::value_error("markers: ids must be >= 0 and distinct");
    default: throw py::value_error("markers: invalid pad");
  }
  return pad;
}

PlanarFitOptions fit_options(py::handle pixel_sigma, py::handle attitude_cov, py::handle min_p_value) {
  PlanarFitOptions o;
  o.pixel_sigma = finite_scalar(pixel_sigma, "pixel_sigma");
  if (o.pixel_sigma < 0.0) throw py::value_error("pixel_sigma must be >= 0 [px]");
  if (!attitude_cov.is_none()) {
    o.attitude_cov = mat3(attitude_cov, "attitude_cov");
    if (!is_covariance(o.attitude_cov)) throw py::value_error("attitude_cov must be a symmetric positive semi-definite (3, 3)");
  }
  o.min_p_value = finite_scalar(min_p_value, "min_p_value");
  if (!(o.min_p_value >= 0.0 && o.min_p_value < 1.0)) throw py::value_error("min_p_value must be in [0, 1)");
  return o;
}

Vec3 normal_arg(py::handle v) {
  const Vec3 n = vec3(v, "plane_normal_ned");
  if (!nonzero(n)) throw py::value_error("plane_normal_ned must not be zero");
  return n;
}

py::array_t<double> xy_array(const MarkerPad& p) {
  py::array_t<double> a({py::ssize_t(p.n_markers), py::ssize_t(4), py::ssize_t(2)});
  auto v = a.mutable_unchecked<3>();
  for (int m = 0; m < p.n_markers; ++m)
    for (int k = 0; k < 4; ++k) {
      const Vec2 c = p.corner(m, k);
      v(m, k, 0) = c.x();
      v(m, k, 1) = c.y();
    }
  return a;
}

}  // namespace

std::vector<int> marker_indices(std::uint32_t mask, int n) {
  std::vector<int> v;
  for (int i = 0; i < n; ++i)
    if ((mask >> i) & 1U) v.push_back(i);
  return v;
}

PadCorners pad_corners_arg(const MarkerPad& pad, py::handle corners, const char* name) {
  const DArray c = as_array(corners, name);
  check_shape(c, name, {pad.n_markers, 4, 2});
  PadCorners pc;
  for (int i = 0; i < pad.n_markers; ++i) {
    bool all = true, none = true;
    for (int k = 0; k < 4; ++k) {
      const Vec2 v(c.at(i, k, 0), c.at(i, k, 1));
      pc.corners[std::size_t(i)][std::size_t(k)] = v;
      all = all && v.allFinite();
      none = none && std::isnan(v.x()) && std::isnan(v.y());
    }
    if (!all && !none)
      throw py::value_error(std::string(name) + ": marker " + std::to_string(i) +
                            " must have 4 finite corners or be all NaN (not found)");
    pc.found[std::size_t(i)] = all;
  }
  return pc;
}

void bind_pad(py::module_& m) {
  py::class_<MarkerPad>(m, "MarkerPad",
                        "A landing pad of 1..8 square markers of one dictionary (pad.hpp). Pad frame: origin at "
                        "the pad's reference point, x towards the top of the prints of markers with yaw 0, y to "
                        "their right, z down (a pad laid with x to the north: pad coordinates = NED offsets). "
                        "Each marker: id, side [m] (outer border), centre (x, y) [m], yaw [rad] about z (x "
                        "towards y).")
      .def(py::init([](typed::ArrayLike markers) { return pad_from(markers); }), py::arg("markers"),
           "MarkerPad([(id, side, x, y[, yaw]), ...]): yaw in radians (default 0).")
      .def_property_readonly("ids", [](const MarkerPad& p) {
        std::vector<int> v;
        for (int i = 0; i < p.n_markers; ++i) v.push_back(p.markers[std::size_t(i)].id);
        return v;
      })
      .def_property_readonly("sides", [](const MarkerPad& p) {
        std::vector<double> v;
        for (int i = 0; i < p.n_markers; ++i) v.push_back(p.markers[std::size_t(i)].side);
        return v;
      }, "[m]")
      .def_property_readonly("centers", [](const MarkerPad& p) {
        py::array_t<double> a({py::ssize_t(p.n_markers), py::ssize_t(2)});
        auto v = a.mutable_unchecked<2>();
        for (int i = 0; i < p.n_markers; ++i) {
          v(i, 0) = p.markers[std::size_t(i)].x;
          v(i, 1) = p.markers[std::size_t(i)].y;
        }
        return a;
      }, "(n, 2) marker centres, pad coordinates [m]")
      .def_property_readonly("yaws", [](const MarkerPad& p) {
        std::vector<double> v;
        for (int i = 0; i < p.n_markers; ++i) v.push_back(p.markers[std::size_t(i)].yaw);
        return v;
      }, "[rad]")
      .def_property_readonly("corners", &xy_array,
                             "(n, 4, 2) every marker's corners in pad coordinates [m], markers.hpp's order "
                             "(top-left, top-right, bottom-right, bottom-left of the print)")
      .def("index_of", [](const MarkerPad& p, int id) { return p.index_of(id); }, py::arg("id"),
           "the marker index with this id, or -1")
      .def("__len__", [](const MarkerPad& p) { return p.n_markers; })
      .def("__repr__", [](const MarkerPad& p) {
        std::ostringstream os;
        os << "MarkerPad([";
        for (int i = 0; i < p.n_markers; ++i) {
          const PadMarker& k = p.markers[std::size_t(i)];
          os << (i ? ", " : "") << "(" << k.id << ", " << num(k.side) << ", " << num(k.x) << ", " << num(k.y) << ", "
             << num(k.yaw) << ")";
        }
        os << "])";
        return os.str();
      });

  py::class_<PlanarFit>(m, "PlanarFit",
                        "Result of estimate_planar() / estimate_pad(): h from every point of a known planar "
                        "shape in one fit (pad.hpp).")
      .def_readonly("status", &PlanarFit::status)
      .def_readonly("n_points", &PlanarFit::n_points)
      .def_readonly("altitude", &PlanarFit::altitude, "h [m] along the plane normal")
      .def_readonly("altitude_sigma", &PlanarFit::altitude_sigma, "σ of h [m] (pixel and attitude noise, first order)")
      .def_readonly("yaw", &PlanarFit::yaw, "the pad's x axis from the plane's first axis (level: from north) [rad]")
      .def_property_readonly("origin_ned", [](const PlanarFit& f) { return Vec3(f.origin_ned); }, "pad origin, NED [m]")
      .def_property_readonly("origin_cov", [](const PlanarFit& f) { return Mat3(f.origin_cov); },
                             "its covariance (3, 3) [m²] from the fit's (not the camera position's)")
      .def_readonly("rms_residual", &PlanarFit::rms_residual, "of the fit in the plane [m]")
      .def_readonly("chi2", &PlanarFit::chi2)
      .def_readonly("dof", &PlanarFit::dof, "2N - 4 (0 without pixel_sigma: no test)")
      .def_readonly("p_value", &PlanarFit::p_value);

  py::class_<PadEstimate>(m, "PadEstimate", "Result of estimate_pad(): the fit and which markers were in it.")
      .def_readonly("fit", &PadEstimate::fit)
      .def_property_readonly("status", [](const PadEstimate& e) { return e.fit.status; })
      .def_property_readonly("altitude", [](const PadEstimate& e) { return e.fit.altitude; }, "h [m]")
      .def_property_readonly("altitude_sigma", [](const PadEstimate& e) { return e.fit.altitude_sigma; }, "σ_h [m]")
      .def_readonly("n_markers_used", &PadEstimate::n_markers_used)
      .def_property_readonly("markers_used", [](const PadEstimate& e) { return marker_indices(e.markers_used, kMaxPadMarkers); },
                             "the indices (in the pad) of the markers whose corners are in the fit");

  m.def("estimate_planar", [](typed::ArrayLike pixels, typed::ArrayLike plane_xy, typed::IntrinsicsArg intrinsics,
                              typed::ArrayLike C_cv, typed::ArrayLike camera_ned, typed::ArrayLike plane_normal_ned,
                              typed::Float pixel_sigma, typed::OptArrayLike attitude_cov, typed::Float min_p_value) {
    const DArray px = as_array(pixels, "pixels"), xy = as_array(plane_xy, "plane_xy");
    if (px.ndim() != 2 || px.shape(1) != 2 || px.shape(0) < 2 || px.shape(0) > kMaxPadPoints)
      shape_error(px, "pixels", ("(N, 2) with 2 <= N <= " + std::to_string(kMaxPadPoints)).c_str());
    check_shape(xy, "plane_xy", {px.shape(0), 2});
    check_finite(px, "pixels");
    check_finite(xy, "plane_xy");
    const Intrinsics& K = intrinsics_arg(intrinsics, "intrinsics");
    const Mat3 C = rotation(C_cv, "C_cv");
    const Vec3 p_c = vec3(camera_ned, "camera_ned");
    const Vec3 n = normal_arg(plane_normal_ned);
    const PlanarFitOptions o = fit_options(pixel_sigma, attitude_cov, min_p_value);
    const int np = static_cast<int>(px.shape(0));
    std::array<Vec2, kMaxPadPoints> uv, pl;
    for (int i = 0; i < np; ++i) {
      uv[std::size_t(i)] = Vec2(px.at(i, 0), px.at(i, 1));
      pl[std::size_t(i)] = Vec2(xy.at(i, 0), xy.at(i, 1));
    }
    const PlanarFit f = estimate_planar(uv.data(), pl.data(), np, K, C, p_c, n, o);
    if (f.status == Status::degenerate_shape) throw py::value_error("plane_xy: two points coincide");
    if (f.status != Status::ok) raise_status(f.status, "estimate_planar", "camera_ned, pixels and the intrinsics");
    return f;
  }, py::arg("pixels"), py::arg("plane_xy"), py::arg("intrinsics"), py::arg("C_cv"), py::kw_only(),
  py::arg("camera_ned") = Vec3::Zero().eval(), py::arg("plane_normal_ned") = Vec3::UnitZ().eval(),
  py::arg("pixel_sigma") = 0.0, py::arg("attitude_cov") = py::none(), py::arg("min_p_value") = 0.0,
  "h from N (2..32) pixels (N, 2) of points of known plane coordinates plane_xy (N, 2) [m] (the pad "
  "frame of pad.hpp: x, y in the plane, z along its normal): one weighted least-squares fit of the 2-D "
  "similarity (scale 1/h, rotation, translation) between the plane and the rays at unit depth. "
  "Raises GeometryError / ValueError like estimate_shape().");

  m.def("estimate_pad", [](const MarkerPad& pad, typed::ArrayLike corners, typed::IntrinsicsArg intrinsics,
                           typed::ArrayLike C_cv, typed::ArrayLike camera_ned, typed::ArrayLike plane_normal_ned,
                           typed::Float pixel_sigma, typed::OptArrayLike attitude_cov, typed::Float min_p_value) {
    const PadCorners pc = pad_corners_arg(pad, corners, "corners");
    const Intrinsics& K = intrinsics_arg(intrinsics, "intrinsics");
    const Mat3 C = rotation(C_cv, "C_cv");
    const Vec3 p_c = vec3(camera_ned, "camera_ned");
    const Vec3 n = normal_arg(plane_normal_ned);
    const PlanarFitOptions o = fit_options(pixel_sigma, attitude_cov, min_p_value);
    const PadEstimate e = estimate_pad(pad, pc, K, C, p_c, n, o);
    if (e.fit.status == Status::too_few_points) throw py::value_error("corners: no marker of the pad is found (all NaN)");
    if (e.fit.status != Status::ok) raise_status(e.fit.status, "estimate_pad", "camera_ned, corners and the intrinsics");
    return e;
  }, py::arg("pad"), py::arg("corners"), py::arg("intrinsics"), py::arg("C_cv"), py::kw_only(),
  py::arg("camera_ned") = Vec3::Zero().eval(), py::arg("plane_normal_ned") = Vec3::UnitZ().eval(),
  py::arg("pixel_sigma") = 0.0, py::arg("attitude_cov") = py::none(), py::arg("min_p_value") = 0.0,
  "h from every found marker of `pad`: corners (n_markers, 4, 2) [px] (a marker not found: all NaN; "
  "PadFind.corners), all their corners in one estimate_planar() fit with their pad coordinates. A "
  "PadEstimate: fit (PlanarFit), altitude, altitude_sigma, markers_used.");
}

}  // namespace relalt::bind
