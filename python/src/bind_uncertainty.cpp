// Bindings of the uncertainty part: estimate() with optional noise arguments, its covariance
// result, and the attitude-noise helpers.
#include <pybind11/stl.h>

#include <array>
#include <sstream>

#include "common.hpp"
#include "noise_args.hpp"
#include "relalt/uncertainty.hpp"

namespace relalt::bind {

namespace {

using RowMat23 = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;

struct NoiseArgs {
  bool any = false;
  NoiseModel model;
};

NoiseArgs parse_noise(py::handle pixel_sigma, py::handle pixel_cov, py::handle attitude_cov,
                      py::handle angle_sigmas, py::handle angles, py::handle length_sigma,
                      py::handle camera_cov) {
  NoiseArgs r;
  NoiseModel& m = r.model;
  if (!pixel_sigma.is_none() && !pixel_cov.is_none())
    throw py::value_error("give pixel_sigma or pixel_cov, not both");
  if (!pixel_sigma.is_none()) {
    r.any = true;
    const DArray a = as_array(pixel_sigma, "pixel_sigma");
    check_sigmas(a, "pixel_sigma");
    const double* d = a.data();
    if (a.ndim() == 0) {
      m.pixel1_cov = m.pixel2_cov = Mat2::Identity() * d[0] * d[0];
    } else if (a.ndim() == 1) {
      check_shape(a, "pixel_sigma", {2});
      m.pixel1_cov = m.pixel2_cov = Eigen::Vector2d(d[0] * d[0], d[1] * d[1]).asDiagonal();
    } else {
      check_shape(a, "pixel_sigma", {2, 2});
      m.pixel1_cov = Eigen::Vector2d(d[0] * d[0], d[1] * d[1]).asDiagonal();
      m.pixel2_cov = Eigen::Vector2d(d[2] * d[2], d[3] * d[3]).asDiagonal();
    }
  }
  if (!pixel_cov.is_none()) {
    r.any = true;
    const DArray a = as_array(pixel_cov, "pixel_cov");
    if (a.ndim() == 2) {
      check_shape(a, "pixel_cov", {2, 2});
      check_finite(a, "pixel_cov");
      m.pixel1_cov = m.pixel2_cov = covariance_arg<2>("pixel_cov", a.data());
    } else {
      check_shape(a, "pixel_cov", {2, 2, 2});
      check_finite(a, "pixel_cov");
      m.pixel1_cov = covariance_arg<2>("pixel_cov[0]", a.data());
      m.pixel2_cov = covariance_arg<2>("pixel_cov[1]", a.data() + 4);
    }
  }
  bool att = false;
  m.attitude_cov = attitude_noise_arg(attitude_cov, angle_sigmas, angles, &att);
  r.any = r.any || att;
  if (!length_sigma.is_none()) {
    r.any = true;
    m.length_sigma = finite_scalar(length_sigma, "length_sigma");
    if (m.length_sigma < 0) throw py::value_error("length_sigma must be >= 0");
  }
  if (!camera_cov.is_none()) {
    r.any = true;
    m.camera_cov = cov3_arg(camera_cov, "camera_cov");
  }
  return r;
}

/// estimate()'s parameters in order: the first six may be positional, the rest are keyword-only.
constexpr std::array<const char*, 13> kEstimateArgs = {
    "pixels", "intrinsics", "C_cv", "length", "camera_ned", "plane_normal_ned", "pixel_sigma",
    "pixel_cov", "attitude_cov", "angle_sigmas", "angles", "length_sigma", "camera_cov"};
constexpr std::size_t kEstimatePositional = 6, kEstimateRequired = 4;

void clear_covariances(EstimateWithCovariance* e) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  e->altitude_sigma = nan;
  e->depths_cov.setConstant(nan);
  e->points_cov.setConstant(nan);
  e->centroid_cov.setConstant(nan);
  e->output_cov.setConstant(nan);
}

}  // namespace

void bind_uncertainty(py::module_& m) {
  py::class_<EstimateWithCovariance, Estimate>(
      m, "EstimateWithCovariance",
      "Result of estimate(): an Estimate with its first-order covariance.\n\n"
      "The covariances are NaN when estimate() was called without any noise argument (the "
      "uncertainty is then unknown, not zero); with noise arguments, sources not given count as "
      "exact. `jacobian` is always set.")
      .def_readonly("altitude_sigma", &EstimateWithCovariance::altitude_sigma, "σ of h [m]")
      .def_property_readonly("depths_cov", [](const EstimateWithCovariance& e) { return Mat2(e.depths_cov); },
                             "covariance (2, 2) of the depths λ1, λ2 [m²]")
      .def_property_readonly("points_cov", [](const EstimateWithCovariance& e) { return Mat6(e.points_cov); },
                             "joint covariance (6, 6) of the two points, order (P_N, P_E, P_D, Q_N, Q_E, Q_D) [m²]")
      .def_property_readonly("point_covs", [](const EstimateWithCovariance& e) {
        py::array_t<double> out({py::ssize_t(2), py::ssize_t(3), py::ssize_t(3)});
        auto o = out.mutable_unchecked<3>();
        for (int p = 0; p < 2; ++p)
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) o(p, i, j) = e.points_cov(3 * p + i, 3 * p + j);
        return out;
      }, "covariance (2, 3, 3) of each point, NED [m²] (the diagonal blocks of points_cov)")
      .def_property_readonly("centroid_cov", [](const EstimateWithCovariance& e) { return Mat3(e.centroid_cov); },
                             "covariance (3, 3) of the centroid, NED [m²]")
      .def_property_readonly("output_cov", [](const EstimateWithCovariance& e) { return OutputCov(e.output_cov); },
                             "joint covariance (12, 12) of (h, λ1, λ2, P, Q, centroid)")
      .def_property_readonly("jacobian", [](const EstimateWithCovariance& e) { return JacobianYZ(e.J_y_z); },
                             "J_y_z (12, 11): outputs (h, λ1, λ2, P_NED, Q_NED, centroid_NED) with respect to "
                             "inputs (u1, v1, u2, v2, δθ_N, δθ_E, δθ_D, l, p_c NED); δθ is the camera's "
                             "small rotation in NED axes, C_vc_true = Exp([δθ]×)·C_vc")
      .def("__repr__", [](const EstimateWithCovariance& e) {
        std::ostringstream os;
        os << "EstimateWithCovariance(status=" << to_string(e.status) << ", altitude=" << e.altitude
           << ", altitude_sigma=" << e.altitude_sigma << ")";
        return os.str();
      });

  // Arguments parsed here rather than by pybind11: its keyword path looks every one of the 13
  // names up in the kwargs dict (a new str each), ~1 µs per call with a single keyword.
  {
  py::options no_generated_signature;  // the docstring's first line is the real signature
  no_generated_signature.disable_function_signatures();
  m.def("estimate", [](py::args args, py::kwargs kwargs) {
    std::array<py::handle, kEstimateArgs.size()> a{};  // null: not given
    parse_arguments("estimate", kEstimateArgs.data(), kEstimateArgs.size(), kEstimatePositional, kEstimateRequired,
                    args, kwargs, a.data());
    const DArray px = as_array(a[0], "pixels");
    check_shape(px, "pixels", {2, 2});
    check_finite(px, "pixels");
    const Intrinsics& K = intrinsics_arg(a[1], "intrinsics");
    const Mat3 C = rotation(a[2], "C_cv");
    const double l = finite_scalar(a[3], "length");
    if (!(l > 0)) throw py::value_error("length must be > 0, got " + num(l));
    const Vec3 p_c = a[4] ? vec3(a[4], "camera_ned") : Vec3::Zero();
    const Vec3 n = a[5] ? vec3(a[5], "plane_normal_ned") : Vec3::UnitZ();
    if (!nonzero(n)) throw py::value_error("plane_normal_ned must be non-zero");
    const py::handle none = py::none();
    auto opt = [&](std::size_t i) { return a[i] ? a[i] : none; };
    const NoiseArgs noise = parse_noise(opt(6), opt(7), opt(8), opt(9), opt(10), opt(11), opt(12));
    const double* d = px.data();
    EstimateWithCovariance e;
    if (noise.any) {
      e = estimate_with_uncertainty(Vec2(d[0], d[1]), Vec2(d[2], d[3]), K, C, l, noise.model, p_c, n);
    } else {
      // No noise argument: the covariances are NaN (cleared below), so their propagation is
      // skipped; the estimate and its Jacobian are the same.
      static_cast<EstimateJacobian&>(e) = estimate_jacobian(Vec2(d[0], d[1]), Vec2(d[2], d[3]), K, C, l, p_c, n);
    }
    if (e.status != Status::ok) raise_status(e.status, "estimate", "length, camera_ned, pixels and the intrinsics");
    if (!noise.any) clear_covariances(&e);
    return e;
  },
  "estimate(pixels: numpy.typing.ArrayLike, intrinsics: Intrinsics, C_cv: numpy.typing.ArrayLike, "
  "length: typing.SupportsFloat, "
  "camera_ned: numpy.typing.ArrayLike = (0, 0, 0), plane_normal_ned: numpy.typing.ArrayLike = (0, 0, 1), *, "
  "pixel_sigma: numpy.typing.ArrayLike | None = None, pixel_cov: numpy.typing.ArrayLike | None = None, "
  "attitude_cov: numpy.typing.ArrayLike | None = None, angle_sigmas: numpy.typing.ArrayLike | None = None, "
  "angles: numpy.typing.ArrayLike | None = None, "
  "length_sigma: typing.SupportsFloat | None = None, "
  "camera_cov: numpy.typing.ArrayLike | None = None) -> EstimateWithCovariance\n\n"
  "Relative altitude and target position from two pixels (2, 2) of a target of known length [m], "
  "with their first-order uncertainty.\n\n"
  "C_cv rotates NED into camera axes (see camera_from_ned). Raises ValueError naming a bad argument, "
  "and GeometryError (a ValueError with .status) for degenerate geometry.\n\n"
  "Noise (keyword-only; any not given is taken as exact; with none given at all the returned "
  "covariances are NaN):\n"
  "  pixel_sigma   σ [px]: a scalar (u and v of both points), (2,) (σ_u, σ_v) or (2, 2) per point\n"
  "  pixel_cov     (2, 2) covariance [px²] for both points, or (2, 2, 2) per point\n"
  "  attitude_cov  (3, 3) covariance [rad²] of the camera's small rotation δθ in NED axes:\n"
  "                C_vc_true = Exp([δθ]×)·C_vc (a yaw error is δθ = (0, 0, δψ))\n"
  "  angle_sigmas  instead of attitude_cov: σ [rad] of (roll, pitch, yaw, azimuth, elevation), or of\n"
  "                (roll, pitch, yaw) for a fixed mount; needs angles= the same angles [rad]\n"
  "  length_sigma  σ of the target length [m]\n"
  "  camera_cov    (3, 3) covariance of camera_ned [m²]\n"
  "Returns an EstimateWithCovariance (.altitude_sigma, .depths_cov, .points_cov, .centroid_cov, ...).");
  }  // the generated signatures are back on for the rest

  m.def("attitude_jacobian_angles", [](typed::Float r, typed::Float p, typed::Float y, typed::Float az,
                                       typed::Float el) {
    return Eigen::Matrix<double, 3, 5>(attitude_jacobian_angles(
        finite_scalar(r, "roll"), finite_scalar(p, "pitch"), finite_scalar(y, "yaw"),
        finite_scalar(az, "azimuth"), finite_scalar(el, "elevation")));
  }, py::arg("roll"), py::arg("pitch"), py::arg("yaw"), py::arg("azimuth") = 0.0, py::arg("elevation") = 0.0,
  "J_theta_angles (3, 5): the camera's small rotation δθ (NED axes, C_vc_true = Exp([δθ]×)·C_vc) per "
  "unit error of (roll, pitch, yaw, azimuth, elevation) [rad].");

  m.def("attitude_cov_from_angles", [](typed::ArrayLike angles, typed::ArrayLike sigmas) {
    return attitude_cov_arg(sigmas, "sigmas", angles);
  }, py::arg("angles"), py::arg("sigmas"),
  "Covariance (3, 3) of δθ (NED axes) from independent σ of (roll, pitch, yaw[, azimuth, elevation]) "
  "[rad] at those angles [rad].");
}

}  // namespace relalt::bind
