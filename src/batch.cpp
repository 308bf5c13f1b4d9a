// estimate_batch(): estimate() over N frames, in blocks that the compiler vectorizes.
//
// Each block of kBlock frames goes through three passes:
//   1. gather: the frames' row-major arrays into structure-of-arrays columns, the pixels turned
//      into normalized coordinates (x, y) (a product with 1/fx, 1/fy; or undistort() when the
//      lens has distortion, the one scalar step);
//   2. the math: detail::locate_kernel(), estimate()'s own branch-free fast path, over the
//      columns in one loop without branches (SIMD lanes: 2 with SSE2, 4/8 with RELALT_NATIVE),
//      with a rotation check in the same loop;
//   3. scatter: the results into the outputs; a frame the kernel cannot vouch for (failing, or
//      near a threshold) is redone by estimate() itself, which gives its exact status.
// The kernel being estimate()'s, every number equals what estimate() returns for that frame,
// bit for bit, and so does every status.
#include "relalt/batch.hpp"

#include <cmath>

namespace relalt {

namespace {

using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

constexpr std::size_t kBlock = 64;

/// C_cv orthonormal within tol (with a margin), det > 0.5, all finite: implies
/// is_rotation(C_cv, tol) for tol <= kMaxFastTolerance, where the rounding of ‖C Cᵀ − I‖ is
/// below 1e-14, far under the 1e-13 margin.
constexpr double kMaxFastTolerance = 1.0;
constexpr double kRotationMargin = 1e-13;

inline bool rotation_ok(double c00, double c01, double c02, double c10, double c11, double c12,
                        double c20, double c21, double c22, double tol) noexcept {
  const double e00 = c00 * c00 + c01 * c01 + c02 * c02 - 1.0;
  const double e11 = c10 * c10 + c11 * c11 + c12 * c12 - 1.0;
  const double e22 = c20 * c20 + c21 * c21 + c22 * c22 - 1.0;
  const double e01 = c00 * c10 + c01 * c11 + c02 * c12;
  const double e02 = c00 * c20 + c01 * c21 + c02 * c22;
  const double e12 = c10 * c20 + c11 * c21 + c12 * c22;
  const double det = c00 * (c11 * c22 - c12 * c21) - c01 * (c10 * c22 - c12 * c20) +
                     c02 * (c10 * c21 - c11 * c20);
  const double t = tol - kRotationMargin;
  return (std::abs(e00) <= t) & (std::abs(e11) <= t) & (std::abs(e22) <= t) &
         (std::abs(e01) <= t) & (std::abs(e02) <= t) & (std::abs(e12) <= t) & (det > 0.5);
}

/// One block's columns.
struct Block {
  alignas(64) double x1[kBlock], y1[kBlock], x2[kBlock], y2[kBlock];
  alignas(64) double c[9][kBlock];
  alignas(64) double l[kBlock];
  alignas(64) double p[3][kBlock];
  alignas(64) double h[kBlock], dep1[kBlock], dep2[kBlock];
  alignas(64) double P[3][kBlock], Q[3][kBlock], M[3][kBlock];
  alignas(64) double ok[kBlock];  // in: 1 where undistortion succeeded; out: 1 where the kernel vouches
};

Estimate single(const Intrinsics& K, const BatchInput& in, std::size_t i, const EstimateOptions& opt) noexcept {
  const double* px = in.pixels + 4 * i;
  const Mat3 C_cv = Eigen::Map<const RowMat3>(in.C_cv + in.C_cv_stride * i);
  const double l = in.length[in.length_stride * i];
  const Vec3 p_c =
      in.camera_ned ? Vec3(Eigen::Map<const Vec3>(in.camera_ned + in.camera_stride * i)) : Vec3::Zero();
  return estimate(Vec2(px[0], px[1]), Vec2(px[2], px[3]), K, C_cv, l, p_c, in.plane_normal_ned, opt);
}

void write(const BatchOutput& out, std::size_t i, const Estimate& e) noexcept {
  if (out.status) out.status[i] = e.status;
  if (out.altitude) out.altitude[i] = e.altitude;
  if (out.depths) Eigen::Map<Vec2>(out.depths + 2 * i) = e.depths;
  if (out.points_ned)
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>(out.points_ned + 6 * i) = e.points_ned;
  if (out.centroid_ned) Eigen::Map<Vec3>(out.centroid_ned + 3 * i) = e.centroid_ned;
}

void gather(const Intrinsics& K, bool distorted, double ifx, double ify, const BatchInput& in,
            std::size_t i0, std::size_t m, Block& b) noexcept {
  for (std::size_t j = 0; j < m; ++j) {
    const std::size_t i = i0 + j;
    const double* px = in.pixels + 4 * i;
    if (!distorted) {
      const Vec2 xy1 = detail::normalized_pinhole(Vec2(px[0], px[1]), K, ifx, ify);
      const Vec2 xy2 = detail::normalized_pinhole(Vec2(px[2], px[3]), K, ifx, ify);
      b.x1[j] = xy1.x(); b.y1[j] = xy1.y(); b.x2[j] = xy2.x(); b.y2[j] = xy2.y();
      b.ok[j] = 1.0;
    } else {
      Vec2 xy1 = Vec2::Zero(), xy2 = Vec2::Zero();
      const bool ok = undistort(K, Vec2(px[0], px[1]), &xy1) == Status::ok &&
                      undistort(K, Vec2(px[2], px[3]), &xy2) == Status::ok;
      if (!ok) xy1 = xy2 = Vec2::Zero();
      b.x1[j] = xy1.x(); b.y1[j] = xy1.y(); b.x2[j] = xy2.x(); b.y2[j] = xy2.y();
      b.ok[j] = ok ? 1.0 : 0.0;
    }
    const double* C = in.C_cv + in.C_cv_stride * i;
    for (int k = 0; k < 9; ++k) b.c[k][j] = C[k];
    b.l[j] = in.length[in.length_stride * i];
    for (int k = 0; k < 3; ++k) b.p[k][j] = in.camera_ned ? in.camera_ned[in.camera_stride * i + k] : 0.0;
  }
}

void compute(std::size_t m, const Vec3& n, double tol, const AltitudeOptions& a, Block& b) noexcept {
  const double n0 = n.x(), n1 = n.y(), n2 = n.z();
  const double min_cos = a.min_cos, min_sep = a.min_separation;
  for (std::size_t j = 0; j < m; ++j) {
    detail::KernelOut k;
    const bool ok = detail::locate_kernel(
        b.x1[j], b.y1[j], b.x2[j], b.y2[j], b.c[0][j], b.c[1][j], b.c[2][j], b.c[3][j], b.c[4][j],
        b.c[5][j], b.c[6][j], b.c[7][j], b.c[8][j], n0, n1, n2, b.l[j], b.p[0][j], b.p[1][j],
        b.p[2][j], min_cos, min_sep, k);
    const bool rot = rotation_ok(b.c[0][j], b.c[1][j], b.c[2][j], b.c[3][j], b.c[4][j], b.c[5][j],
                                 b.c[6][j], b.c[7][j], b.c[8][j], tol);
    b.ok[j] = ((b.ok[j] == 1.0) & ok & rot) ? 1.0 : 0.0;
    b.h[j] = k.h;
    b.dep1[j] = k.dep1;
    b.dep2[j] = k.dep2;
    b.P[0][j] = k.P0; b.P[1][j] = k.P1; b.P[2][j] = k.P2;
    b.Q[0][j] = k.Q0; b.Q[1][j] = k.Q1; b.Q[2][j] = k.Q2;
    b.M[0][j] = k.M0; b.M[1][j] = k.M1; b.M[2][j] = k.M2;
  }
}

void scatter(const Intrinsics& K, const BatchInput& in, const BatchOutput& out, const EstimateOptions& opt,
             std::size_t i0, std::size_t m, const Block& b) noexcept {
  for (std::size_t j = 0; j < m; ++j) {
    const std::size_t i = i0 + j;
    if (b.ok[j] != 1.0) {
      write(out, i, single(K, in, i, opt));
      continue;
    }
    if (out.status) out.status[i] = Status::ok;
    if (out.altitude) out.altitude[i] = b.h[j];
    if (out.depths) {
      out.depths[2 * i] = b.dep1[j];
      out.depths[2 * i + 1] = b.dep2[j];
    }
    if (out.points_ned) {
      double* q = out.points_ned + 6 * i;
      q[0] = b.P[0][j]; q[1] = b.P[1][j]; q[2] = b.P[2][j];
      q[3] = b.Q[0][j]; q[4] = b.Q[1][j]; q[5] = b.Q[2][j];
    }
    if (out.centroid_ned) {
      double* q = out.centroid_ned + 3 * i;
      q[0] = b.M[0][j]; q[1] = b.M[1][j]; q[2] = b.M[2][j];
    }
  }
}

}  // namespace

void estimate_batch(const Intrinsics& K, const BatchInput& in, const BatchOutput& out,
                    const EstimateOptions& opt) noexcept {
  // The conditions estimate()'s fast path checks once per call hold for the whole batch here.
  const Vec3& n_ned = in.plane_normal_ned;
  const double nn = n_ned.allFinite() ? n_ned.norm() : 0.0;
  if (!(K.valid() && nn > 0.0 && opt.rotation_tolerance <= kMaxFastTolerance)) {
    for (std::size_t i = 0; i < in.n; ++i) write(out, i, single(K, in, i, opt));
    return;
  }
  const Vec3 n = n_ned / nn;  // as estimate() computes it
  const bool distorted = K.has_distortion();
  const double ifx = 1.0 / K.fx, ify = 1.0 / K.fy;
  Block b;
  for (std::size_t i0 = 0; i0 < in.n; i0 += kBlock) {
    const std::size_t m = in.n - i0 < kBlock ? in.n - i0 : kBlock;
    gather(K, distorted, ifx, ify, in, i0, m, b);
    compute(m, n, opt.rotation_tolerance, opt.altitude, b);
    scatter(K, in, out, opt, i0, m, b);
  }
}

}  // namespace relalt
