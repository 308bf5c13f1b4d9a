// Bindings of the known-shape part (shape.hpp): estimate_shape() for one frame, and
// estimate_shape_batch() over many frames in one C++ loop.
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "common.hpp"
#include "noise_args.hpp"
#include "shape_arg.hpp"
#include "relalt/shape.hpp"

namespace relalt::bind {

/// The shape from `shape` (N, 2) [m] or `distances` (M, 3) rows (i, j, l); exactly one given.
KnownShape shape_arg(py::handle shape, py::handle distances, int n) {
  if (shape.is_none() == distances.is_none())
    throw py::value_error("give shape (N, 2) points [m] or distances (M, 3) rows (i, j, length), exactly one");
  if (n < 0) {  // N from the shape itself
    if (!shape.is_none()) {
      const DArray a = as_array(shape, "shape");
      if (!(a.ndim() == 2 && a.shape(1) == 2)) shape_error(a, "shape", "(N, 2) (the target's points [m])");
      n = static_cast<int>(a.shape(0));
    } else {
      const DArray d = as_array(distances, "distances");
      if (!(d.ndim() == 2 && d.shape(1) == 3 && d.shape(0) >= 1))
        shape_error(d, "distances", "(M, 3) rows (i, j, length [m])");
      check_finite(d, "distances");
      double top = 0;
      for (py::ssize_t k = 0; k < d.shape(0); ++k) top = std::max({top, d.at(k, 0), d.at(k, 1)});
      n = static_cast<int>(std::min(top, 1e6)) + 1;
    }
    if (n < 2 || n > kMaxShapePoints)
      throw py::value_error("shape: a known shape needs 2 to " + std::to_string(kMaxShapePoints) + " points, got " +
                            std::to_string(n));
  }
  const std::string N = std::to_string(n);
  if (!shape.is_none()) {
    const DArray a = as_array(shape, "shape");
    if (!(a.ndim() == 2 && a.shape(1) == 2 && a.shape(0) == n))
      shape_error(a, "shape", ("(" + N + ", 2) (one point per pixel)").c_str());
    check_finite(a, "shape");
    std::array<Vec2, kMaxShapePoints> xy;
    for (int i = 0; i < n; ++i) xy[static_cast<std::size_t>(i)] = Vec2(a.data()[2 * i], a.data()[2 * i + 1]);
    const KnownShape s = KnownShape::from_points(xy.data(), n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < i; ++j)
        if (xy[static_cast<std::size_t>(i)] == xy[static_cast<std::size_t>(j)])
          throw py::value_error("shape: points " + std::to_string(j) + " and " + std::to_string(i) + " coincide");
    return s;
  }
  const DArray d = as_array(distances, "distances");
  if (!(d.ndim() == 2 && d.shape(1) == 3 && d.shape(0) >= 1 && d.shape(0) <= kMaxShapePairs))
    shape_error(d, "distances", ("(M, 3) rows (i, j, length [m]) with 1 <= M <= " + std::to_string(kMaxShapePairs)).c_str());
  check_finite(d, "distances");
  std::array<ShapePair, kMaxShapePairs> pairs;
  std::array<std::array<bool, kMaxShapePoints>, kMaxShapePoints> seen{};
  std::array<bool, kMaxShapePoints> used{};
  const int m = static_cast<int>(d.shape(0));
  for (int k = 0; k < m; ++k) {
    const double* r = d.data() + 3 * k;
    const std::string row = "distances[" + std::to_string(k) + "]";
    for (int c = 0; c < 2; ++c)
      if (!(r[c] == std::floor(r[c]) && r[c] >= 0 && r[c] < n))
        throw py::value_error(row + ": point indices must be integers in [0, " + N + "), got " + num(r[c]));
    const int i = static_cast<int>(r[0]), j = static_cast<int>(r[1]);
    if (i == j)
      throw py::value_error(row + ": a distance joins two different points, got (" + std::to_string(i) + ", " +
                            std::to_string(j) + ")");
    const auto lo = static_cast<std::size_t>(std::min(i, j)), hi = static_cast<std::size_t>(std::max(i, j));
    if (seen[lo][hi]) throw py::value_error(row + ": the pair (" + std::to_string(lo) + ", " + std::to_string(hi) + ") is given twice");
    seen[lo][hi] = used[lo] = used[hi] = true;
    if (!(r[2] > 0)) throw py::value_error(row + ": the length must be > 0, got " + num(r[2]));
    pairs[static_cast<std::size_t>(k)] = ShapePair{i, j, r[2]};
  }
  for (int i = 0; i < n; ++i)
    if (!used[static_cast<std::size_t>(i)])
      throw py::value_error("distances: point " + std::to_string(i) + " is in no pair (every pixel needs a known distance)");
  return KnownShape::from_pairs(pairs.data(), m, n);
}

namespace {

const std::string kMaxN = std::to_string(kMaxShapePoints);

/// Per-point pixel covariances from pixel_sigma (scalar, (2,), (N, 2)) or pixel_cov ((2, 2), (N, 2, 2)).
void pixel_noise_arg(py::handle sigma, py::handle cov, int n, ShapeNoise* m, bool* any) {
  if (!sigma.is_none() && !cov.is_none()) throw py::value_error("give pixel_sigma or pixel_cov, not both");
  const std::string N = std::to_string(n);
  if (!sigma.is_none()) {
    *any = true;
    const DArray a = as_array(sigma, "pixel_sigma");
    check_sigmas(a, "pixel_sigma");
    const double* d = a.data();
    if (a.ndim() == 0 || (a.ndim() == 1 && a.shape(0) == 2)) {
      const double su = d[0], sv = a.ndim() == 0 ? d[0] : d[1];
      for (int i = 0; i < n; ++i) m->pixel_cov[static_cast<std::size_t>(i)] = Eigen::Vector2d(su * su, sv * sv).asDiagonal();
    } else if (a.ndim() == 2 && a.shape(0) == n && a.shape(1) == 2) {
      for (int i = 0; i < n; ++i)
        m->pixel_cov[static_cast<std::size_t>(i)] = Eigen::Vector2d(d[2 * i] * d[2 * i], d[2 * i + 1] * d[2 * i + 1]).asDiagonal();
    } else {
      shape_error(a, "pixel_sigma", ("() (a scalar), (2,) or (" + N + ", 2)").c_str());
    }
  }
  if (!cov.is_none()) {
    *any = true;
    const DArray a = as_array(cov, "pixel_cov");
    check_finite(a, "pixel_cov");
    if (a.ndim() == 2 && a.shape(0) == 2 && a.shape(1) == 2) {
      const Mat2 c = covariance_arg<2>("pixel_cov", a.data());
      for (int i = 0; i < n; ++i) m->pixel_cov[static_cast<std::size_t>(i)] = c;
    } else if (a.ndim() == 3 && a.shape(0) == n && a.shape(1) == 2 && a.shape(2) == 2) {
      for (int i = 0; i < n; ++i)
        m->pixel_cov[static_cast<std::size_t>(i)] =
            covariance_arg<2>(("pixel_cov[" + std::to_string(i) + "]").c_str(), a.data() + 4 * i);
    } else {
      shape_error(a, "pixel_cov", ("(2, 2) or (" + N + ", 2, 2)").c_str());
    }
  }
}

/// estimate_shape()'s keyword arguments after the positional ones, parsed once per call.
struct ShapeArgs {
  KnownShape shape;
  ShapeOptions options;
  bool noise = false;  ///< any noise argument given (else the covariances are NaN: unknown)
  Vec3 normal = Vec3::UnitZ();
};

constexpr std::array<const char*, 16> kShapeArgs = {
    "pixels", "intrinsics", "C_cv", "shape", "distances", "camera_ned", "plane_normal_ned", "pixel_sigma",
    "pixel_cov", "attitude_cov", "angle_sigmas", "angles", "length_sigma", "scale_sigma", "camera_cov",
    "min_p_value"};
constexpr std::size_t kShapePositional = 4, kShapeRequired = 3;
// The keyword-only noise parameters' part of both docstring signatures (the generated stub's;
// tests/python/test_stubs.py compares the two).
#define RELALT_SHAPE_NOISE_SIGNATURE \
  "pixel_sigma: numpy.typing.ArrayLike | None = None, pixel_cov: numpy.typing.ArrayLike | None = None, " \
  "attitude_cov: numpy.typing.ArrayLike | None = None, angle_sigmas: numpy.typing.ArrayLike | None = None, " \
  "angles: numpy.typing.ArrayLike | None = None, length_sigma: typing.SupportsFloat | None = None, " \
  "scale_sigma: typing.SupportsFloat | None = None, camera_cov: numpy.typing.ArrayLike | None = None, " \
  "min_p_value: typing.SupportsFloat = 0.0)"

ShapeArgs parse_shape_args(const std::array<py::handle, kShapeArgs.size()>& a, int n) {
  const py::handle none = py::none();
  auto opt = [&](std::size_t i) { return a[i] ? a[i] : none; };
  ShapeArgs r;
  r.shape = shape_arg(opt(3), opt(4), n);
  if (a[6]) r.normal = vec3(a[6], "plane_normal_ned");
  if (!nonzero(r.normal)) throw py::value_error("plane_normal_ned must be non-zero");
  ShapeNoise& m = r.options.noise;
  pixel_noise_arg(opt(7), opt(8), n, &m, &r.noise);
  m.attitude_cov = attitude_noise_arg(opt(9), opt(10), opt(11), &r.noise);
  auto sigma = [&](std::size_t i, const char* name, double* out) {
    if (!a[i]) return;
    r.noise = true;
    *out = finite_scalar(a[i], name);
    if (*out < 0) throw py::value_error(std::string(name) + " must be >= 0, got " + num(*out));
  };
  sigma(12, "length_sigma", &m.length_sigma);
  sigma(13, "scale_sigma", &m.scale_sigma);
  if (a[14]) {
    r.noise = true;
    m.camera_cov = cov3_arg(a[14], "camera_cov");
  }
  if (a[15]) {
    const double p = finite_scalar(a[15], "min_p_value");
    if (!(p >= 0 && p < 1)) throw py::value_error("min_p_value must be in [0, 1), got " + num(p));
    if (p > 0 && !r.noise) throw py::value_error("min_p_value needs a noise model (pixel_sigma, ...): without one there is no test");
    r.options.min_p_value = p;
  }
  return r;
}

int points_arg(const DArray& px, const char* name, int axis) {
  const py::ssize_t n = px.shape(axis);
  if (n < 2 || n > kMaxShapePoints)
    throw py::value_error(std::string(name) + ": a known shape needs 2 to " + kMaxN + " points, got " + std::to_string(n));
  return static_cast<int>(n);
}

void clear_covariances(ShapeEstimate* e) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  e->altitude_sigma = nan;
  e->centroid_cov.setConstant(nan);
  e->output_cov.setConstant(nan);
}

/// Arrays over F frames (estimate_shape_batch).
struct ShapeBatch {
  py::array_t<std::uint8_t> status;
  py::array_t<double> altitude, altitude_sigma, points_ned, centroid_ned, centroid_cov, chi2, p_value;
  py::array_t<int> dof;
};

}  // namespace

void bind_shape(py::module_& m) {
  py::class_<ShapeEstimate>(m, "ShapeEstimate",
                            "Result of estimate_shape(): h, the target's points and centroid in NED, their "
                            "first-order covariance and the consistency (chi-square) of the known distances.")
      .def_readonly("status", &ShapeEstimate::status)
      .def_property_readonly("ok", [](const ShapeEstimate& e) { return e.status == Status::ok; })
      .def_readonly("altitude", &ShapeEstimate::altitude, "h [m] along the plane normal")
      .def_readonly("altitude_sigma", &ShapeEstimate::altitude_sigma, "σ of h [m] (NaN without noise arguments)")
      .def_property_readonly("points_ned", [](const ShapeEstimate& e) { return Eigen::MatrixX3d(e.points_ned); },
                             "(N, 3) target points, NED [m]")
      .def_property_readonly("centroid_ned", [](const ShapeEstimate& e) { return Vec3(e.centroid_ned); },
                             "(3,) mean of the points, NED [m]")
      .def_property_readonly("centroid_cov", [](const ShapeEstimate& e) { return Mat3(e.centroid_cov); },
                             "(3, 3) covariance of the centroid [m²]")
      .def_property_readonly("output_cov", [](const ShapeEstimate& e) { return Eigen::MatrixXd(e.output_cov); },
                             "(1 + 3N + 3) square joint covariance of (h, P_0 … P_{N−1}, centroid)")
      .def_property_readonly("point_covs", [](const ShapeEstimate& e) {
        const py::ssize_t n = e.points_ned.rows();
        py::array_t<double> out({n, py::ssize_t(3), py::ssize_t(3)});
        auto o = out.mutable_unchecked<3>();
        for (py::ssize_t p = 0; p < n; ++p)
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) o(p, i, j) = e.output_cov(1 + 3 * p + i, 1 + 3 * p + j);
        return out;
      }, "(N, 3, 3) covariance of each point [m²]")
      .def_property_readonly("residuals", [](const ShapeEstimate& e) { return Eigen::VectorXd(e.residuals); },
                             "(M,) h·q_k − l_k per known distance [m]")
      .def_readonly("rms_relative_residual", &ShapeEstimate::rms_relative_residual, "√mean((residual/l)²)")
      .def_readonly("chi2", &ShapeEstimate::chi2, "chi-square of the residuals under the noise model")
      .def_readonly("dof", &ShapeEstimate::dof, "its degrees of freedom (0: no test, e.g. two points or no noise)")
      .def_readonly("p_value", &ShapeEstimate::p_value, "P(chi2_dof >= chi2); 1 when dof = 0")
      .def_readonly("n_points", &ShapeEstimate::n_points)
      .def_readonly("n_pairs", &ShapeEstimate::n_pairs)
      .def("__repr__", [](const ShapeEstimate& e) {
        std::ostringstream os;
        os << "ShapeEstimate(status=" << to_string(e.status) << ", altitude=" << e.altitude
           << ", altitude_sigma=" << e.altitude_sigma << ", chi2=" << e.chi2 << ", dof=" << e.dof << ")";
        return os.str();
      });

  py::options no_generated_signature;
  no_generated_signature.disable_function_signatures();
  m.def("estimate_shape", [](py::args args, py::kwargs kwargs) {
    std::array<py::handle, kShapeArgs.size()> a{};
    parse_arguments("estimate_shape", kShapeArgs.data(), kShapeArgs.size(), kShapePositional, kShapeRequired,
                    args, kwargs, a.data());
    const DArray px = as_array(a[0], "pixels");
    if (px.ndim() != 2 || px.shape(1) != 2) shape_error(px, "pixels", ("(N, 2) with 2 <= N <= " + kMaxN).c_str());
    const int n = points_arg(px, "pixels", 0);
    check_finite(px, "pixels");
    const Intrinsics& K = intrinsics_arg(a[1], "intrinsics");
    const Mat3 C = rotation(a[2], "C_cv");
    const Vec3 p_c = a[5] ? vec3(a[5], "camera_ned") : Vec3::Zero();
    const ShapeArgs sa = parse_shape_args(a, n);
    std::array<Vec2, kMaxShapePoints> uv;
    for (int i = 0; i < n; ++i) uv[static_cast<std::size_t>(i)] = Vec2(px.data()[2 * i], px.data()[2 * i + 1]);
    ShapeEstimate e = estimate_shape(uv.data(), n, K, C, sa.shape, p_c, sa.normal, sa.options);
    if (e.status == Status::degenerate_shape)
      throw py::value_error("shape: the points are all collinear (a collinear target is a two-point target: "
                            "use estimate() on its end points)");
    if (e.status != Status::ok)
      raise_status(e.status, "estimate_shape", "the lengths, camera_ned, pixels and the intrinsics");
    if (!sa.noise) clear_covariances(&e);
    return e;
  },
  "estimate_shape(pixels: numpy.typing.ArrayLike, intrinsics: Intrinsics, C_cv: numpy.typing.ArrayLike, "
  "shape: numpy.typing.ArrayLike | None = None, *, "
  "distances: numpy.typing.ArrayLike | None = None, camera_ned: numpy.typing.ArrayLike = (0, 0, 0), "
  "plane_normal_ned: numpy.typing.ArrayLike = (0, 0, 1), "
  RELALT_SHAPE_NOISE_SIGNATURE " -> ShapeEstimate\n\n"
  "Relative altitude from N (2..8) pixels (N, 2) of a target of known shape: `shape` (N, 2), its points "
  "in its own plane [m] (rotation unknown: every pairwise distance is used), or `distances` (M, 3), "
  "rows (i, j, length [m]). h is the generalized least-squares fit over all known distances; chi2/dof/"
  "p_value test them against each other (a wrong length, swapped corners, a bad attitude).\n\n"
  "Noise (keyword-only, as estimate(); none given: covariances NaN and no test): pixel_sigma (scalar, (2,) "
  "or (N, 2)) or pixel_cov ((2, 2) or (N, 2, 2)); attitude_cov (3, 3) or angle_sigmas + angles; "
  "length_sigma [m] (each distance, independent); scale_sigma (relative, common to all); camera_cov (3, 3). "
  "min_p_value > 0 raises GeometryError (status inconsistent_shape) when p_value is below it.\n\n"
  "With two points it is estimate() (the same numbers).");

  no_generated_signature.enable_function_signatures();  // the result's attributes have pybind11's
  py::class_<ShapeBatch>(m, "ShapeBatch", "Result of estimate_shape_batch(): arrays over F frames.")
      .def_readonly("status", &ShapeBatch::status, "(F,) uint8 Status values; 0 = ok")
      .def_readonly("altitude", &ShapeBatch::altitude, "(F,) [m], NaN where status != ok")
      .def_readonly("altitude_sigma", &ShapeBatch::altitude_sigma, "(F,) [m] (NaN without noise arguments)")
      .def_readonly("points_ned", &ShapeBatch::points_ned, "(F, N, 3) [m]")
      .def_readonly("centroid_ned", &ShapeBatch::centroid_ned, "(F, 3) [m]")
      .def_readonly("centroid_cov", &ShapeBatch::centroid_cov, "(F, 3, 3) [m²]")
      .def_readonly("chi2", &ShapeBatch::chi2, "(F,)")
      .def_readonly("dof", &ShapeBatch::dof, "(F,)")
      .def_readonly("p_value", &ShapeBatch::p_value, "(F,)")
      .def_property_readonly("ok", [](const ShapeBatch& b) {
        py::array_t<bool> ok(b.status.size());
        auto s = b.status.unchecked<1>();
        auto o = ok.mutable_unchecked<1>();
        for (py::ssize_t i = 0; i < s.shape(0); ++i) o(i) = s(i) == 0;
        return ok;
      }, "(F,) bool, status == ok");
  no_generated_signature.disable_function_signatures();

  m.def("estimate_shape_batch", [](py::args args, py::kwargs kwargs) {
    std::array<py::handle, kShapeArgs.size()> a{};
    parse_arguments("estimate_shape_batch", kShapeArgs.data(), kShapeArgs.size(), kShapePositional, kShapeRequired,
                    args, kwargs, a.data());
    const DArray px = as_array(a[0], "pixels");
    if (px.ndim() != 3 || px.shape(2) != 2)
      shape_error(px, "pixels", ("(F, N, 2) with 2 <= N <= " + kMaxN).c_str());
    const int n = points_arg(px, "pixels", 1);
    const py::ssize_t f = px.shape(0);
    const std::string F = std::to_string(f);
    const Intrinsics& K = intrinsics_arg(a[1], "intrinsics");
    const DArray C = as_array(a[2], "C_cv");
    if (!(C.ndim() == 2 && C.shape(0) == 3 && C.shape(1) == 3) &&
        !(C.ndim() == 3 && C.shape(0) == f && C.shape(1) == 3 && C.shape(2) == 3))
      shape_error(C, "C_cv", ("(" + F + ", 3, 3) or (3, 3)").c_str());
    DArray P;
    if (a[5] && !a[5].is_none()) {
      P = as_array(a[5], "camera_ned");
      if (!(P.ndim() == 1 && P.shape(0) == 3) && !(P.ndim() == 2 && P.shape(0) == f && P.shape(1) == 3))
        shape_error(P, "camera_ned", ("(" + F + ", 3) or (3,) (or None)").c_str());
    }
    const ShapeArgs sa = parse_shape_args(a, n);
    if (sa.options.min_p_value > 0) throw py::value_error("min_p_value: the batch reports p_value per frame; filter on it");
    ShapeBatch out{py::array_t<std::uint8_t>(f), py::array_t<double>(f), py::array_t<double>(f),
                   py::array_t<double>({f, py::ssize_t(n), py::ssize_t(3)}), py::array_t<double>({f, py::ssize_t(3)}),
                   py::array_t<double>({f, py::ssize_t(3), py::ssize_t(3)}), py::array_t<double>(f),
                   py::array_t<double>(f), py::array_t<int>(f)};
    const double* pd = px.data();
    const double* cd = C.data();
    const double* Pd = P ? P.data() : nullptr;
    const bool per_frame_C = C.ndim() == 3, per_frame_P = P && P.ndim() == 2;
    std::uint8_t* st = out.status.mutable_data();
    double *h = out.altitude.mutable_data(), *hs = out.altitude_sigma.mutable_data(),
           *pts = out.points_ned.mutable_data(), *cen = out.centroid_ned.mutable_data(),
           *cc = out.centroid_cov.mutable_data(), *x2 = out.chi2.mutable_data(), *pv = out.p_value.mutable_data();
    int* dof = out.dof.mutable_data();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    {
      py::gil_scoped_release release;
      std::array<Vec2, kMaxShapePoints> uv;
      for (py::ssize_t k = 0; k < f; ++k) {
        for (int i = 0; i < n; ++i) uv[static_cast<std::size_t>(i)] = Vec2(pd[(k * n + i) * 2], pd[(k * n + i) * 2 + 1]);
        const double* c = cd + (per_frame_C ? 9 * k : 0);
        Mat3 Ck;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) Ck(i, j) = c[3 * i + j];
        const Vec3 pk = Pd ? Vec3(Pd + (per_frame_P ? 3 * k : 0)) : Vec3::Zero();
        const ShapeEstimate e = estimate_shape(uv.data(), n, K, Ck, sa.shape, pk, sa.normal, sa.options);
        st[k] = static_cast<std::uint8_t>(e.status);
        const bool ok = e.status == Status::ok;
        h[k] = ok ? e.altitude : nan;
        hs[k] = ok && sa.noise ? e.altitude_sigma : nan;
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < 3; ++j) pts[(k * n + i) * 3 + j] = ok ? e.points_ned(i, j) : nan;
        for (int j = 0; j < 3; ++j) cen[3 * k + j] = ok ? e.centroid_ned(j) : nan;
        for (int j = 0; j < 9; ++j) cc[9 * k + j] = ok && sa.noise ? e.centroid_cov(j / 3, j % 3) : nan;
        x2[k] = ok ? e.chi2 : nan;
        pv[k] = ok ? e.p_value : nan;
        dof[k] = ok ? e.dof : 0;
      }
    }
    return out;
  },
  "estimate_shape_batch(pixels: numpy.typing.ArrayLike, intrinsics: Intrinsics, C_cv: numpy.typing.ArrayLike, "
  "shape: numpy.typing.ArrayLike | None = None, "
  "*, distances: numpy.typing.ArrayLike | None = None, camera_ned: numpy.typing.ArrayLike | None = None, "
  "plane_normal_ned: numpy.typing.ArrayLike = (0, 0, 1), " RELALT_SHAPE_NOISE_SIGNATURE " -> ShapeBatch\n\n"
  "estimate_shape() over F frames in one C++ loop: pixels (F, N, 2), C_cv (F, 3, 3) or (3, 3), camera_ned "
  "(F, 3), (3,) or None; one shape and noise model for all. A frame that fails gets its status and NaN "
  "(no exception); the arguments themselves are checked as estimate_shape() checks them.");
}

}  // namespace relalt::bind
