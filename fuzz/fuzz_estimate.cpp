// fuzz/fuzz_estimate.cpp — libFuzzer harness for the estimator: raw bytes → every input of
// estimate() (intrinsics with distortion, an arbitrary C_cv, the two pixels, the length, the
// camera position, the plane normal, the options), and the same frame through estimate_batch()
// and localize_flat().
//
// Properties (any failure aborts, so libFuzzer keeps the input):
//   * the status is a named Status;
//   * status == ok  ⇒ altitude finite and > 0, depths finite and >= altitude, points and centroid
//     finite; with an orthonormal C_cv the two points lie l apart, h beyond the camera along n;
//   * status != ok  ⇒ altitude, depths, points and centroid are all NaN;
//   * estimate_batch() over three copies of the frame, with per-frame and shared strides, equals
//     estimate() bit for bit;
//   * localize_flat() with the estimated altitude returns the first point (when it succeeds).
// Sanitizers (ASan, UBSan, LSan) report everything else: any report is a failure.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "fuzz_input.hpp"
#include "relalt/relalt.hpp"

using namespace relalt;
using relalt::fuzz::Input;
using relalt::fuzz::same;

namespace {

Vec3 vec3(Input& in, double lo, double hi, const Vec3& dflt) {
  const double x = in.scalar(lo, hi, dflt.x());
  const double y = in.scalar(lo, hi, dflt.y());
  const double z = in.scalar(lo, hi, dflt.z());
  return Vec3(x, y, z);
}

Vec2 pixel(Input& in, const Vec2& dflt) {
  const double u = in.scalar(-1000, 5000, dflt.x());
  const double v = in.scalar(-1000, 4000, dflt.y());
  return Vec2(u, v);
}

Intrinsics read_intrinsics(Input& in, bool distorted) {
  Intrinsics K;
  K.fx = in.scalar(50, 5000, 1000);
  K.fy = in.scalar(50, 5000, 1000);
  K.cx = in.scalar(0, 4000, 640);
  K.cy = in.scalar(0, 3000, 360);
  if (distorted) {
    K.distortion[0] = in.scalar(-0.6, 0.6, -0.1);  // k1
    K.distortion[1] = in.scalar(-0.3, 0.3, 0.02);  // k2
    K.distortion[2] = in.scalar(-0.01, 0.01, 0.0); // p1
    K.distortion[3] = in.scalar(-0.01, 0.01, 0.0); // p2
    K.distortion[4] = in.scalar(-0.3, 0.3, 0.0);   // k3
  }
  return K;
}

Mat3 read_rotation(Input& in, int mode) {
  switch (mode) {
    case 0: {  // Euler + gimbal angles (a proper rotation), either mount
      const double roll = in.scalar(-M_PI, M_PI, 0), pitch = in.scalar(-M_PI / 2, M_PI / 2, 0),
                   yaw = in.scalar(-M_PI, M_PI, 0), az = in.scalar(-M_PI, M_PI, 0),
                   el = in.scalar(-M_PI / 2, M_PI / 2, M_PI / 2);
      return camera_from_ned(roll, pitch, yaw, az, el, in.flag() ? Mount::paper : Mount::opencv);
    }
    case 1: {  // quaternion, then the default mount pointing down
      const double w = in.scalar(-1, 1, 1), x = in.scalar(-1, 1, 0), y = in.scalar(-1, 1, 0),
                   z = in.scalar(-1, 1, 0);
      return camera_from_gimbal() * gimbal_from_body(0, M_PI / 2) * body_from_ned_quaternion(w, x, y, z);
    }
    case 2: {  // a rotation perturbed entry-wise: around the 1e-6 tolerance and beyond
      const double roll = in.scalar(-1, 1, 0), pitch = in.scalar(-1, 1, 0), yaw = in.scalar(-M_PI, M_PI, 0),
                   el = in.scalar(0, M_PI / 2, M_PI / 2);
      Mat3 C = camera_from_ned(roll, pitch, yaw, 0, el);
      const double scale = in.scalar(0, 4e-6, 1e-6);
      for (int k = 0; k < 9; ++k) C(k / 3, k % 3) += scale * in.scalar(-1, 1, 0);
      return C;
    }
    default: {  // anything at all
      Mat3 C;
      for (int k = 0; k < 9; ++k) C(k / 3, k % 3) = in.scalar(-1, 1, k % 4 == 0 ? 1.0 : 0.0);
      return C;
    }
  }
}

// The decoded inputs of the current run, printed when a property fails.
struct Case {
  Intrinsics K;
  Mat3 C_cv;
  Vec2 uv1, uv2;
  double length;
  Vec3 p_c, n;
  EstimateOptions opt;
  Estimate e;
} g_case;

void dump() {
  const Case& c = g_case;
  ::relalt::fuzz::print_intrinsics(c.K);
  std::fprintf(stderr, "C_cv:");
  for (int k = 0; k < 9; ++k) std::fprintf(stderr, " %.17g", c.C_cv(k / 3, k % 3));
  std::fprintf(stderr, "\nuv1=(%.17g, %.17g) uv2=(%.17g, %.17g) length=%.17g\n", c.uv1.x(), c.uv1.y(), c.uv2.x(),
               c.uv2.y(), c.length);
  std::fprintf(stderr, "p_c=(%.17g, %.17g, %.17g) n=(%.17g, %.17g, %.17g)\n", c.p_c.x(), c.p_c.y(), c.p_c.z(),
               c.n.x(), c.n.y(), c.n.z());
  std::fprintf(stderr, "options: min_cos=%.17g min_separation=%.17g rotation_tolerance=%.17g\n",
               c.opt.altitude.min_cos, c.opt.altitude.min_separation, c.opt.rotation_tolerance);
  std::fprintf(stderr, "estimate: status=%s altitude=%.17g depths=(%.17g, %.17g)\n", to_string(c.e.status),
               c.e.altitude, c.e.depths.x(), c.e.depths.y());
  std::fprintf(stderr, "  P=(%.17g, %.17g, %.17g) Q=(%.17g, %.17g, %.17g)\n", c.e.points_ned(0, 0),
               c.e.points_ned(0, 1), c.e.points_ned(0, 2), c.e.points_ned(1, 0), c.e.points_ned(1, 1),
               c.e.points_ned(1, 2));
}

/// Relative tolerance of the geometric checks: 1e-9, plus a few times C_cv's departure from
/// orthonormality.
double geometry_tolerance(const Mat3& C_cv) {
  return 1e-9 + 4.0 * (C_cv * C_cv.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff();
}

/// The smaller cosine between a ray and the plane normal, h/λ: rounding errors grow as 1/cos
/// towards the horizon (cos ~ 1e-16 is reachable with min_cos = 0).
double grazing(const Estimate& e) { return std::min(1.0, e.altitude / e.depths.maxCoeff()); }

bool all_nan(const Estimate& e) {
  return std::isnan(e.altitude) && e.depths.array().isNaN().all() && e.points_ned.array().isNaN().all() &&
         e.centroid_ned.array().isNaN().all();
}

void check_estimate(const Estimate& e, double length, const Mat3& C_cv, const Vec3& p_c, const Vec3& n) {
  FUZZ_CHECK(std::strcmp(to_string(e.status), "unknown") != 0);
  if (e.status != Status::ok) {
    FUZZ_CHECK(all_nan(e));
    return;
  }
  FUZZ_CHECK(std::isfinite(e.altitude) && e.altitude > 0.0);
  FUZZ_CHECK(e.depths.allFinite() && e.points_ned.allFinite() && e.centroid_ned.allFinite());
  FUZZ_CHECK(e.depths.minCoeff() >= e.altitude * (1.0 - 1e-12));
  // Geometry, to working precision plus what a C_cv accepted within the rotation tolerance
  // allows (C_cvᵀ is then not exactly its inverse).
  const double tol = geometry_tolerance(C_cv) / grazing(e);
  if (geometry_tolerance(C_cv) < 1e-3) {
    const Vec3 P = e.points_ned.row(0).transpose(), Q = e.points_ned.row(1).transpose();
    const double m = n.cwiseAbs().maxCoeff();  // (the normal may be subnormal or huge)
    if (m > 0.0 && std::isfinite(m)) {
      const Vec3 nh = (n / m).normalized();
      const double scale = e.altitude + e.depths.maxCoeff() + p_c.cwiseAbs().maxCoeff();
      FUZZ_CHECK(std::abs((P - Q).stableNorm() - length) <= tol * (length + scale));
      FUZZ_CHECK(std::abs(nh.dot(P - p_c) - e.altitude) <= tol * scale);
      FUZZ_CHECK(std::abs(nh.dot(Q - p_c) - e.altitude) <= tol * scale);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  const std::uint8_t flags = in.byte(0);
  const bool distorted = flags & 1;
  const int rot_mode = (flags >> 1) & 3;
  const bool scene = flags & 8;         // pixels from projecting a target of known length
  const bool custom_normal = flags & 16;
  const bool custom_options = flags & 32;
  const bool camera_given = flags & 64;

  const Intrinsics K = read_intrinsics(in, distorted);
  const Mat3 C_cv = read_rotation(in, rot_mode);
  Vec3 n = Vec3::UnitZ();
  // (Each read its own statement: the order of evaluation of function arguments is unspecified,
  // and the byte layout must not depend on the compiler.)
  if (custom_normal) n = vec3(in, -1, 1, Vec3(0, 0, 1));
  Vec3 p_c = Vec3::Zero();
  if (camera_given) p_c = vec3(in, -1e4, 1e4, Vec3(0, 0, -50));
  EstimateOptions opt;
  if (custom_options) {
    opt.altitude.min_cos = in.scalar(0, 1e-3, 1e-6);
    opt.altitude.min_separation = in.scalar(0, 1e-6, 1e-10);
    opt.rotation_tolerance = in.scalar(0, 1e-3, 1e-6);
  }
  double length = in.scalar(0.01, 100, 1.0);
  Vec2 uv1 = pixel(in, Vec2(600, 300));
  Vec2 uv2 = pixel(in, Vec2(700, 400));
  if (scene) {
    // A target of length `length` on the plane at distance h along n: project its two ends.
    const double h = in.scalar(0.5, 2000, 50);
    const double a = in.scalar(-3000, 3000, 0), b = in.scalar(-3000, 3000, 0);
    const double theta = in.scalar(-M_PI, M_PI, 0.3);
    const double nn = n.norm();
    if (std::isfinite(nn) && nn > 0) {
      const Vec3 nh = n / nn;
      const Vec3 e1 = nh.unitOrthogonal(), e2 = nh.cross(e1);
      const Vec3 P = p_c + h * nh + a * e1 + b * e2;
      const Vec3 Q = P + length * (std::cos(theta) * e1 + std::sin(theta) * e2);
      Vec2 s1, s2;
      if (project(K, C_cv * (P - p_c), &s1) == Status::ok && project(K, C_cv * (Q - p_c), &s2) == Status::ok) {
        uv1 = s1;
        uv2 = s2;
      }
    }
  }

  const Estimate e = estimate(uv1, uv2, K, C_cv, length, p_c, n, opt);
  g_case = Case{K, C_cv, uv1, uv2, length, p_c, n, opt, e};
  relalt::fuzz::g_dump = dump;
  check_estimate(e, length, C_cv, p_c, n);

  // The same frame three times through the batch loop: per-frame arrays, then shared C_cv,
  // length and camera (stride 0), then no camera when it is the origin.
  {
    const std::size_t N = 3;
    std::vector<double> px(4 * N), C(9 * N), L(N), cam(3 * N);
    for (std::size_t i = 0; i < N; ++i) {
      px[4 * i] = uv1.x(); px[4 * i + 1] = uv1.y(); px[4 * i + 2] = uv2.x(); px[4 * i + 3] = uv2.y();
      for (int k = 0; k < 9; ++k) C[9 * i + k] = C_cv(k / 3, k % 3);
      L[i] = length;
      for (int k = 0; k < 3; ++k) cam[3 * i + k] = p_c[k];
    }
    for (int variant = 0; variant < 3; ++variant) {
      BatchInput bin;
      bin.n = N;
      bin.pixels = px.data();
      bin.C_cv = C.data();
      bin.length = L.data();
      bin.camera_ned = cam.data();
      bin.plane_normal_ned = n;
      if (variant >= 1) {
        bin.C_cv_stride = 0;
        bin.length_stride = 0;
        bin.camera_stride = 0;
      }
      if (variant == 2) {
        if (!(p_c.array() == 0.0).all() || std::signbit(p_c.x()) || std::signbit(p_c.y()) ||
            std::signbit(p_c.z()))
          continue;  // no camera means +0 (−0 + −0 = −0 would differ in the sign of a zero)
        bin.camera_ned = nullptr;
      }
      std::vector<Status> st(N, Status::singular);
      std::vector<double> alt(N, 7.0), dep(2 * N, 7.0), pts(6 * N, 7.0), cen(3 * N, 7.0);
      estimate_batch(K, bin, BatchOutput{st.data(), alt.data(), dep.data(), pts.data(), cen.data()}, opt);
      for (std::size_t i = 0; i < N; ++i) {
        FUZZ_CHECK(st[i] == e.status);
        FUZZ_CHECK(same(alt[i], e.altitude));
        for (int k = 0; k < 2; ++k) FUZZ_CHECK(same(dep[2 * i + k], e.depths[k]));
        for (int k = 0; k < 6; ++k) FUZZ_CHECK(same(pts[6 * i + k], e.points_ned(k / 3, k % 3)));
        for (int k = 0; k < 3; ++k) FUZZ_CHECK(same(cen[3 * i + k], e.centroid_ned[k]));
      }
    }
  }

  // Flat-earth localization of the first pixel with the estimated altitude gives the first point
  // (when C_cv is close enough to a rotation for the two to agree: see geometry_tolerance).
  if (e.status == Status::ok && geometry_tolerance(C_cv) < 1e-3) {
    const Fix f = localize_flat(uv1, K, C_cv, e.altitude, p_c, n, opt);
    if (f.status == Status::ok) {
      FUZZ_CHECK(f.p_ned.allFinite());
      const double scale = e.depths.maxCoeff() + p_c.cwiseAbs().maxCoeff();
      FUZZ_CHECK((f.p_ned - e.points_ned.row(0).transpose()).cwiseAbs().maxCoeff() <=
                 geometry_tolerance(C_cv) / grazing(e) * scale);
    } else {
      FUZZ_CHECK(f.p_ned.array().isNaN().all());
    }
  }
  // RELALT_FUZZ_PRINT=1: print the decoded inputs of every run (to inspect a seed or a crash).
  static const bool print = std::getenv("RELALT_FUZZ_PRINT") != nullptr;
  if (print) dump();
  return 0;
}
