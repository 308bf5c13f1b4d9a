// fuzz/fuzz_camera.cpp — libFuzzer harness for pixel ↔ bearing with OpenCV distortion
// (camera.hpp: project, undistort, unproject).
//
// Properties (any failure aborts, so libFuzzer keeps the input):
//   * unproject ok ⇒ the bearing is finite, unit length, in front of the camera (z > 0), and
//     projecting it gives the pixel back: |Δuv| <= 1e-9·(f·(1 + |x_d|) + |u − c|) — for pixels
//     within 1e150 focal lengths of the centre (beyond that the bearing's z is subnormal);
//   * project ok ⇒ the pixel is finite; for a radial-only model with the point inside the
//     monotone region (the physical one), unproject gives the point's bearing back;
//   * a status that is not ok is a named one; outputs are written only on success (unproject).
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <limits>

#include "fuzz_input.hpp"
#include <Eigen/SVD>

#include "relalt/camera.hpp"

using namespace relalt;
using relalt::fuzz::Input;

namespace {
// The decoded inputs of the current run, printed when a property fails.
struct Case {
  Intrinsics K;
  Vec2 uv;
  Vec3 X;
} g_case;

void dump() {
  const Case& c = g_case;
  ::relalt::fuzz::print_intrinsics(c.K);
  std::fprintf(stderr, "uv=(%.17g, %.17g) X=(%.17g, %.17g, %.17g)\n", c.uv.x(), c.uv.y(), c.X.x(), c.X.y(), c.X.z());
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  const std::uint8_t flags = in.byte(1);
  Intrinsics K;
  K.fx = in.scalar(50, 5000, 800);
  K.fy = in.scalar(50, 5000, 800);
  K.cx = in.scalar(0, 4000, 320);
  K.cy = in.scalar(0, 3000, 240);
  if (flags & 1) {
    K.distortion[0] = in.scalar(-0.6, 0.6, -0.25);
    K.distortion[1] = in.scalar(-0.3, 0.3, 0.05);
    if (flags & 2) {
      K.distortion[2] = in.scalar(-0.02, 0.02, 0.001);
      K.distortion[3] = in.scalar(-0.02, 0.02, -0.001);
    }
    K.distortion[4] = in.scalar(-0.3, 0.3, 0.0);
  }

  // Pixel → bearing → pixel.
  // (Each read its own statement: the order of evaluation of function arguments is unspecified,
  // and the byte layout must not depend on the compiler.)
  const double u = in.scalar(-2000, 6000, 100);
  const double v = in.scalar(-2000, 5000, 50);
  const Vec2 uv(u, v);
  g_case = Case{K, uv, Vec3::Constant(std::numeric_limits<double>::quiet_NaN())};
  relalt::fuzz::g_dump = dump;
  const Vec3 sentinel(7, 7, 7);
  Vec3 b = sentinel;
  const Status su = unproject(K, uv, &b);
  FUZZ_CHECK(std::strcmp(to_string(su), "unknown") != 0);
  if (su != Status::ok) {
    FUZZ_CHECK(b == sentinel);
  } else {
    FUZZ_CHECK(b.allFinite());
    FUZZ_CHECK(std::abs(b.norm() - 1.0) <= 1e-12);
    FUZZ_CHECK(b.z() > 0.0);
    const Vec2 xd((uv.x() - K.cx) / K.fx, (uv.y() - K.cy) / K.fy);
    if (xd.norm() < 1e150) {
      Vec2 xy;
      FUZZ_CHECK(undistort(K, uv, &xy) == Status::ok);
      Eigen::Matrix2d J = Eigen::Matrix2d::Identity();
      if (K.has_distortion()) detail::distort(K.distortion, xy, &J);
      Vec2 back;
      const Status sb = project(K, b, &back);
      const double f = std::max(K.fx, K.fy);
      if (sb != Status::ok) {
        // Projecting back may overflow only for intrinsics near DBL_MAX.
        FUZZ_CHECK(sb == Status::non_finite_input &&
                   f * (1.0 + xd.norm()) + std::abs(K.cx) + std::abs(K.cy) > 1e300);
      } else {
        // The undistortion residual, the rounding of u and c, and the rounding of x in the bearing
        // carried through the model's Jacobian (large for extreme coefficients, k ~ 1e12).
        const double tol = 1e-9 * (f * (1.0 + xd.norm()) + (uv - Vec2(K.cx, K.cy)).norm() + std::abs(K.cx) +
                                   std::abs(K.cy)) +
                           4e-15 * f * J.cwiseAbs().maxCoeff() * (1.0 + xy.norm());
        FUZZ_CHECK((back - uv).cwiseAbs().maxCoeff() <= tol);
      }
    }
  }

  // The monotonicity test of the radial map agrees with brute force wherever brute force finds
  // a fold: g(s) = d(rρ)/dr <= 0 at a sampled s in [0, r²] ⇒ radial_monotone(r²) is false.
  {
    const double r2 = in.scalar(0, 4, 1.0);
    const auto& k = K.distortion;
    const double kmax = std::max({std::abs(k[0]), std::abs(k[1]), std::abs(k[4])});
    if (std::isfinite(r2) && r2 >= 0.0 && r2 < 1e6 && kmax < 1e100) {  // (g(0) = 1 by definition)
      bool fold = false;
      for (int i = 1; i <= 256 && !fold; ++i) {
        const double s = r2 * i / 256.0;
        fold = !(1.0 + 3.0 * k[0] * s + 5.0 * k[1] * s * s + 7.0 * k[4] * s * s * s > 0.0);
      }
      if (fold) FUZZ_CHECK(!detail::radial_monotone(k, r2));
    }
  }

  // Bearing → pixel → bearing.
  const double Xx = in.scalar(-2, 2, 0.3);
  const double Xy = in.scalar(-2, 2, -0.2);
  const double Xz = in.scalar(-0.5, 3, 1.0);
  const Vec3 X(Xx, Xy, Xz);
  g_case.X = X;
  Vec2 px;
  const Status sp = project(K, X, &px);
  FUZZ_CHECK(std::strcmp(to_string(sp), "unknown") != 0);
  if (sp == Status::ok) {
    FUZZ_CHECK(px.allFinite());
    FUZZ_CHECK(X.z() > 0.0);
    const bool radial_only = K.distortion[2] == 0.0 && K.distortion[3] == 0.0;
    const Vec2 x(X.x() / X.z(), X.y() / X.z());
    Eigen::Matrix2d J = Eigen::Matrix2d::Identity();
    if (K.has_distortion()) detail::distort(K.distortion, x, &J);
    // Only where the inverse is well conditioned: inside the monotone region with margin.
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(J);
    const double smin = svd.singularValues().minCoeff();
    Vec3 back = sentinel;
    if (radial_only && x.norm() < 1e6 && smin > 1e-3 && detail::radial_monotone(K.distortion, x.squaredNorm()) &&
        unproject(K, px, &back) == Status::ok) {
      const Vec3 want = (X / X.cwiseAbs().maxCoeff()).normalized();  // X may be tiny or huge
      // Rounding of the pixel itself (ulp of |u| and |cx|) is worth ulp/f in x: a tiny focal
      // length next to a large principal point keeps no information (u = cx + fx·x_d = cx).
      const double f_min = std::min(K.fx, K.fy);
      const double pixel_ulp = 1e-15 * (px.cwiseAbs().maxCoeff() + std::max(std::abs(K.cx), std::abs(K.cy))) +
                               4 * std::numeric_limits<double>::denorm_min();  // subnormal fx
      // undistort() accepts a residual up to 1e-12·(1 + |x_d|) in distorted coordinates: worth
      // that / σ_min(J) in x (x_d is huge for huge coefficients, e.g. k1 = 1.6e7).
      const Vec2 xd = K.has_distortion() ? detail::distort(K.distortion, x) : x;
      FUZZ_CHECK((back - want).norm() <= (1e-9 * (1.0 + x.norm() + xd.norm()) + pixel_ulp / f_min) / smin);
    }
  }
  // RELALT_FUZZ_PRINT=1: print the decoded inputs of every run (to inspect a seed or a crash).
  static const bool print = std::getenv("RELALT_FUZZ_PRINT") != nullptr;
  if (print) dump();
  return 0;
}
