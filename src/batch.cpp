// estimate_batch(): estimate() over N frames, in blocks that the compiler vectorizes.
//
// Each block of kBlock frames goes through:
//   1. the normalized coordinates of both pixels: with distortion, undistort() of each (the one
//      scalar step, as estimate() does it); without, normalize_loop (as
//      detail::normalized_pinhole());
//   2. scale_loop: detail::kernel_scale() (h, ranges, scale factors, the checks) and
//      detail::rotation_ok() straight from the caller's row-major arrays;
//   3. points_loop: detail::kernel_points() (the two points, the centroid);
//      the loops are branch-free over __restrict pointers, so GCC vectorizes them (SSE2: 2 frames
//      per instruction; 4 or 8 with RELALT_NATIVE);
//   4. finish: the statuses; a frame the kernel cannot vouch for (failing, or near a
//      threshold) is redone by estimate() itself, which gives its exact status and NaNs.
// The kernel being estimate()'s, every number equals what estimate() returns for that frame,
// bit for bit, and so does every status (tests/cpp/test_fast_path.cpp).
#include "relalt/batch.hpp"

#include <cmath>

// The two vector loops are compiled twice on x86-64 with GCC or Clang: for AVX2 (4 frames per
// instruction, three-operand encoding) and for the baseline (SSE2, 2 frames), and the loader
// picks one for the CPU at hand (function multi-versioning; no -march needed, the binary stays
// portable). Both give the same bits: IEEE operations, no FMA (contraction is off for this file).
#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(RELALT_NO_MULTIVERSION) && !defined(__AVX2__)
#define RELALT_BATCH_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define RELALT_BATCH_CLONES
#endif

namespace relalt {

namespace {

using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

constexpr std::size_t kBlock = 64;

/// Per block: the normalized coordinates of a distorted lens (undistorted by the scalar pass),
/// the kernel's verdicts, and stand-ins for the outputs the caller did not ask for.
struct Block {
  alignas(64) double x1[kBlock], y1[kBlock], x2[kBlock], y2[kBlock];
  alignas(64) double ok[kBlock];  // in: 1 where undistortion succeeded; out: 1 where the kernel vouches
  alignas(64) double ks[kBlock], kt[kBlock];  // kernel_scale()'s scale factors
  alignas(64) double P[3][kBlock], Q[3][kBlock];  // the two points, by component
  alignas(64) double altitude[kBlock], depths[2 * kBlock], centroid[3 * kBlock];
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

/// The scalar pass of a distorted lens: undistort() both pixels of every frame of the block.
void undistort_block(const Intrinsics& K, const BatchInput& in, std::size_t i0, std::size_t m,
                     Block& b) noexcept {
  for (std::size_t j = 0; j < m; ++j) {
    const double* px = in.pixels + 4 * (i0 + j);
    Vec2 xy1, xy2;
    const bool ok = undistort(K, Vec2(px[0], px[1]), &xy1) == Status::ok &&
                    undistort(K, Vec2(px[2], px[3]), &xy2) == Status::ok;
    if (!ok) xy1 = xy2 = Vec2::Zero();
    b.x1[j] = xy1.x(); b.y1[j] = xy1.y(); b.x2[j] = xy2.x(); b.y2[j] = xy2.y();
    b.ok[j] = ok ? 1.0 : 0.0;
  }
}

struct Shared {
  double cx, cy, ifx, ify, n0, n1, n2, tol, min_cos, min_sep;
};

/// The vector passes over m frames, reading and writing row-major arrays directly (the
/// caller's, or the block's stand-ins). Every pointer is __restrict (the outputs never overlap
/// the inputs), so the compiler needs no alias checks. Pass 0 (pinhole lens only): the
/// normalized coordinates; pass A: kernel_scale() and the rotation check; pass B:
/// kernel_points(). (Plain functions, not templates: Clang cannot multiversion templates.)
RELALT_BATCH_CLONES void normalize_loop(std::size_t m, const Shared& c, const double* __restrict px,
                                        double* __restrict x1s, double* __restrict y1s,
                                        double* __restrict x2s, double* __restrict y2s,
                                        double* __restrict ok_out) noexcept {
  const double cx = c.cx, cy = c.cy, ifx = c.ifx, ify = c.ify;
  for (std::size_t j = 0; j < m; ++j) {  // as detail::normalized_pinhole()
    x1s[j] = (px[4 * j] - cx) * ifx; y1s[j] = (px[4 * j + 1] - cy) * ify;
    x2s[j] = (px[4 * j + 2] - cx) * ifx; y2s[j] = (px[4 * j + 3] - cy) * ify;
    ok_out[j] = 1.0;
  }
}

RELALT_BATCH_CLONES void scale_loop(std::size_t m, const Shared& c,
                const double* __restrict C, std::size_t cs, const double* __restrict L,
                std::size_t ls, double* __restrict x1s, double* __restrict y1s,
                double* __restrict x2s, double* __restrict y2s, double* __restrict ok_io,
                double* __restrict kss, double* __restrict kts, double* __restrict alt,
                double* __restrict dep) noexcept {
  const double n0 = c.n0, n1 = c.n1, n2 = c.n2, tol = c.tol, min_cos = c.min_cos, min_sep = c.min_sep;
  for (std::size_t j = 0; j < m; ++j) {
    const double x1 = x1s[j], y1 = y1s[j], x2 = x2s[j], y2 = y2s[j], pre = ok_io[j];
    const double* Cj = C + cs * j;
    detail::KernelScale k;
    const bool ok = detail::kernel_scale(x1, y1, x2, y2, Cj[0], Cj[1], Cj[2], Cj[3], Cj[4], Cj[5],
                                         Cj[6], Cj[7], Cj[8], n0, n1, n2, L[ls * j], min_cos,
                                         min_sep, k);
    const bool rot = detail::rotation_ok(Cj[0], Cj[1], Cj[2], Cj[3], Cj[4], Cj[5], Cj[6], Cj[7], Cj[8], tol);
    ok_io[j] = ((pre == 1.0) & ok & rot) ? 1.0 : 0.0;
    kss[j] = k.ks;
    kts[j] = k.kt;
    alt[j] = k.h;
    dep[2 * j] = k.dep1;
    dep[2 * j + 1] = k.dep2;
  }
}

RELALT_BATCH_CLONES void points_loop(std::size_t m, const double* __restrict C, std::size_t cs,
                 const double* __restrict p, std::size_t ps, const double* __restrict x1s,
                 const double* __restrict y1s, const double* __restrict x2s,
                 const double* __restrict y2s, const double* __restrict kss,
                 const double* __restrict kts, double* __restrict ok_io, double* __restrict P0,
                 double* __restrict P1, double* __restrict P2, double* __restrict Q0,
                 double* __restrict Q1, double* __restrict Q2, std::size_t qs,
                 double* __restrict cen) noexcept {
  for (std::size_t j = 0; j < m; ++j) {
    const double* Cj = C + cs * j;
    const double* pj = p + ps * j;
    detail::KernelOut k;
    const bool ok = detail::kernel_points(x1s[j], y1s[j], x2s[j], y2s[j], Cj[0], Cj[1], Cj[2], Cj[3],
                                          Cj[4], Cj[5], Cj[6], Cj[7], Cj[8], kss[j], kts[j], pj[0],
                                          pj[1], pj[2], k);
    ok_io[j] = ((ok_io[j] == 1.0) & ok) ? 1.0 : 0.0;
    P0[qs * j] = k.P0; P1[qs * j] = k.P1; P2[qs * j] = k.P2;
    Q0[qs * j] = k.Q0; Q1[qs * j] = k.Q1; Q2[qs * j] = k.Q2;
    cen[3 * j] = k.M0; cen[3 * j + 1] = k.M1; cen[3 * j + 2] = k.M2;
  }
}

/// The vector passes over frames i0 … i0 + m − 1.
void compute(const Shared& c, const BatchInput& in, const BatchOutput& out, std::size_t i0,
             std::size_t m, Block& b) noexcept {
  static const double kZero3[3] = {0.0, 0.0, 0.0};
  const std::size_t ps = in.camera_ned ? in.camera_stride : 0;
  const double* C = in.C_cv + in.C_cv_stride * i0;
  scale_loop(m, c, C, in.C_cv_stride,
                         in.length + in.length_stride * i0, in.length_stride, b.x1, b.y1, b.x2,
                         b.y2, b.ok, b.ks, b.kt, out.altitude ? out.altitude + i0 : b.altitude,
                         out.depths ? out.depths + 2 * i0 : b.depths);
  // The (N, 2, 3) points: six component pointers with a run-time stride (6), so that GCC
  // stores them lane by lane (it does not vectorize a group of 6 stores with a constant stride);
  // without that output, the block's columns stand in (stride 1).
  double* q = out.points_ned ? out.points_ned + 6 * i0 : nullptr;
  const std::size_t qs = q ? 6 : 1;
  points_loop(m, C, in.C_cv_stride, in.camera_ned ? in.camera_ned + ps * i0 : kZero3, ps, b.x1,
              b.y1, b.x2, b.y2, b.ks, b.kt, b.ok, q ? q : b.P[0], q ? q + 1 : b.P[1],
              q ? q + 2 : b.P[2], q ? q + 3 : b.Q[0], q ? q + 4 : b.Q[1], q ? q + 5 : b.Q[2], qs,
              out.centroid_ned ? out.centroid_ned + 3 * i0 : b.centroid);
}

/// The statuses; a frame the kernel did not vouch for is redone (status, numbers, NaN) by estimate().
void finish(const Intrinsics& K, const BatchInput& in, const BatchOutput& out, const EstimateOptions& opt,
            std::size_t i0, std::size_t m, const Block& b) noexcept {
  for (std::size_t j = 0; j < m; ++j) {
    if (b.ok[j] == 1.0) {
      if (out.status) out.status[i0 + j] = Status::ok;
    } else {
      write(out, i0 + j, single(K, in, i0 + j, opt));
    }
  }
}

}  // namespace

void estimate_batch(const Intrinsics& K, const BatchInput& in, const BatchOutput& out,
                    const EstimateOptions& opt) noexcept {
  // A missing input array fails every frame rather than being read through.
  if (!(in.pixels && in.C_cv && in.length)) {
    for (std::size_t i = 0; i < in.n; ++i) write(out, i, detail::failed(Status::non_finite_input));
    return;
  }
  // The conditions estimate()'s fast path checks once per call hold for the whole batch here.
  const Vec3& n_ned = in.plane_normal_ned;
  const double nn = n_ned.allFinite() ? n_ned.norm() : 0.0;
  if (!(K.valid() && nn > 0.0 && opt.rotation_tolerance <= detail::kMaxFastTolerance)) {
    for (std::size_t i = 0; i < in.n; ++i) write(out, i, single(K, in, i, opt));
    return;
  }
  const Vec3 n = n_ned / nn;  // as estimate() computes it
  const Shared c{K.cx, K.cy, 1.0 / K.fx, 1.0 / K.fy, n.x(), n.y(), n.z(), opt.rotation_tolerance,
                 opt.altitude.min_cos, opt.altitude.min_separation};
  const bool distorted = K.has_distortion();
  Block b;
  for (std::size_t i0 = 0; i0 < in.n; i0 += kBlock) {
    const std::size_t m = in.n - i0 < kBlock ? in.n - i0 : kBlock;
    if (distorted)
      undistort_block(K, in, i0, m, b);
    else
      normalize_loop(m, c, in.pixels + 4 * i0, b.x1, b.y1, b.x2, b.y2, b.ok);
    compute(c, in, out, i0, m, b);
    finish(K, in, out, opt, i0, m, b);
  }
}

}  // namespace relalt
