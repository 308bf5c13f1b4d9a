// relalt/uncertainty.hpp — first-order covariance of h, the depths, the target points and the
// centroid (the paper's future work: "how sure is each estimate").
//
// Frames (docs/design.md, Conventions): NED local (x north, y east, z down); camera OpenCV axes (x right = u,
// y down = v, z optical axis); C_cv maps NED components to camera components.
//
// Model (docs/design.md, The math; paper Eqs. 2–8, 15): with x_i the undistorted normalized coordinates of
// pixel i, s = (x1, y1, 1), t = (x2, y2, 1) (scale is irrelevant), d = C_cv·n̂,
//   a = s/(s·d),  b = t/(t·d),  h = l/‖a − b‖,  λ1 = h‖a‖,  λ2 = h‖b‖,
//   P = p_c + h·C_vc·a,  Q = p_c + h·C_vc·b,  centroid = (P + Q)/2.
//
// Inputs z (11), in this order (InputIndex):
//   [u1 v1 | u2 v2 | δθ_N δθ_E δθ_D | l | p_c,N p_c,E p_c,D]
// Outputs y (12), in this order (OutputIndex):
//   [h | λ1 λ2 | P_N P_E P_D | Q_N Q_E Q_D | c_N c_E c_D]
// and the output covariance is, to first order,  Σ_y = J_y_z · Σ_z · J_y_zᵀ, Σ_z block-diagonal
// from NoiseModel (the two pixels, attitude, length and camera position independent).
//
// Small-angle attitude convention (tested in test_uncertainty.cpp):
//   C_vc_true = Exp([δθ]×) · C_vc,   equivalently   C_cv_true = C_cv · Exp(−[δθ]×),
// δθ in NED axes: the true camera is the estimated one rotated by the rotation vector δθ
// (about north, east, down). A yaw error δψ is δθ = (0, 0, δψ). An attitude covariance given in
// camera axes converts as Σ_ned = C_vc · Σ_c · C_cv. attitude_jacobian_angles() maps errors of the
// 3-2-1 Euler angles and the gimbal azimuth/elevation into δθ.
//
// Jacobian pieces (analytic; test_uncertainty.cpp checks them against central differences):
//   J_xy_uv = J_xd_x⁻¹ · diag(1/fx, 1/fy)       (undistortion: inverse of distortion's Jacobian)
//   J_a_s   = (I − a·dᵀ)/(s·d),    J_a_d = −a·aᵀ,    J_d_θ = C_cv·[n̂]×
//   J_h_a   = −h·(a − b)ᵀ/‖a − b‖²  = −J_h_b,         J_h_l = 1/‖a − b‖ = h/l
//   J_P_θ   = C_vc·a·J_h_θ + h·C_vc·J_a_θ − h·[C_vc·a]×,   J_P_pc = I
//
// Header-only, noexcept, no allocation (fixed-size Eigen only). The layouts, NoiseModel and the
// result structs are in uncertainty_types.hpp (what a header that only passes them around includes).
#pragma once

#include <Eigen/Core>

#include "relalt/localization.hpp"
#include "relalt/symmetric_eigen.hpp"
#include "relalt/uncertainty_types.hpp"

namespace relalt {

namespace detail {

/// True when C is finite and symmetric to 1e-9 relative to max |C_ij|.
template <int N>
inline bool is_symmetric(const Eigen::Matrix<double, N, N>& C) noexcept {
  if (!C.allFinite()) return false;
  return (C - C.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * C.cwiseAbs().maxCoeff();
}

}  // namespace detail

/// True when C is finite, symmetric (to 1e-9 relative) and positive semi-definite (eigenvalues
/// >= −1e-12 · max |C_ij|).
template <int N>
inline bool is_covariance(const Eigen::Matrix<double, N, N>& C) noexcept {
  if (!detail::is_symmetric(C)) return false;
  const double scale = C.cwiseAbs().maxCoeff();
  if (scale == 0.0) return true;
  const double tol = -1e-12 * scale;
  // Cheaper answers first (per-frame calls). A diagonal matrix is its eigenvalues. A clearly
  // positive definite one: every pivot of the unpivoted LDLᵀ above 1e-6·scale (multipliers are
  // then ≤ 1e6, so rounding moves a pivot by ≲ 1e-9·scale: the sign is certain). The rest —
  // singular (rank-deficient attitude noise is common), nearly so, or indefinite — is decided by
  // Jacobi, whose eigenvalues of a semi-definite matrix are accurate to ~eps·scale.
  if ((C - Eigen::Matrix<double, N, N>(C.diagonal().asDiagonal())).isZero(0.0))
    return C.diagonal().minCoeff() >= tol;
  Eigen::Matrix<double, N, N> D = 0.5 * (C + C.transpose());
  bool clear = true;
  for (int k = 0; k < N && clear; ++k) {
    const double d = D(k, k);
    clear = d > 1e-6 * scale;
    for (int i = k + 1; i < N && clear; ++i)
      for (int j = k + 1; j <= i; ++j) D(i, j) -= D(i, k) * D(j, k) / d;  // lower triangle
  }
  if (clear) return true;
  D = 0.5 * (C + C.transpose());
  return symmetric_eigen(D) && D.diagonal().minCoeff() >= tol;
}

/// Status::ok, or Status::bad_covariance for a non-finite, asymmetric or indefinite block or a
/// negative / non-finite length σ.
inline Status check_noise(const NoiseModel& m) noexcept {
  if (!(std::isfinite(m.length_sigma) && m.length_sigma >= 0.0)) return Status::bad_covariance;
  if (!(is_covariance(m.pixel1_cov) && is_covariance(m.pixel2_cov) &&
        is_covariance(m.attitude_cov) && is_covariance(m.camera_cov)))
    return Status::bad_covariance;
  return Status::ok;
}

/// [v]×, the cross-product matrix: [v]× w = v × w.
inline Mat3 skew(const Vec3& v) noexcept {
  Mat3 S;
  S << 0.0, -v.z(), v.y(),
       v.z(), 0.0, -v.x(),
       -v.y(), v.x(), 0.0;
  return S;
}

/// J_theta_angles (3×5): δθ (NED axes, header convention) per unit error of
/// (roll, pitch, yaw, azimuth, elevation) for C_cv = C_cg·C_gb(az, el)·C_bv(roll, pitch, yaw)
/// (frames.hpp). Independent of the mount. Columns:
///   yaw: e3,  pitch: R3(ψ)ᵀe2,  roll: (R2(θ)R3(ψ))ᵀe1,  azimuth: C_vb·e3,
///   elevation: −(R3(az)·C_bv)ᵀe2   (Rk = the frame rotations of Eqs. 12–13).
/// For a fixed mount use the first three columns.
inline Eigen::Matrix<double, 3, 5> attitude_jacobian_angles(double roll, double pitch, double yaw,
                                                            double azimuth,
                                                            double elevation) noexcept {
  (void)elevation;
  const Mat3 C_bv = body_from_ned(roll, pitch, yaw);
  const double cp = std::cos(yaw), sp = std::sin(yaw);
  const double ct = std::cos(pitch), st = std::sin(pitch);
  const double ca = std::cos(azimuth), sa = std::sin(azimuth);
  Mat3 R3psi, R2th, R3az;
  R3psi << cp, sp, 0, -sp, cp, 0, 0, 0, 1;
  R2th << ct, 0, -st, 0, 1, 0, st, 0, ct;
  R3az << ca, sa, 0, -sa, ca, 0, 0, 0, 1;
  Eigen::Matrix<double, 3, 5> J;
  J.col(0) = (R2th * R3psi).transpose().col(0);
  J.col(1) = R3psi.transpose().col(1);
  J.col(2) = Vec3::UnitZ();
  J.col(3) = C_bv.transpose().col(2);
  J.col(4) = -(R3az * C_bv).transpose().col(1);
  return J;
}

/// Attitude covariance of δθ (NED) from independent σ of (roll, pitch, yaw, azimuth, elevation)
/// [rad] at those angles [rad]:  Σ_θ = J_theta_angles · diag(σ²) · J_theta_anglesᵀ.
inline Mat3 attitude_cov_from_angles(double roll, double pitch, double yaw, double azimuth,
                                     double elevation,
                                     const Eigen::Matrix<double, 5, 1>& sigmas) noexcept {
  const Eigen::Matrix<double, 3, 5> J = attitude_jacobian_angles(roll, pitch, yaw, azimuth, elevation);
  return J * sigmas.cwiseAbs2().asDiagonal() * J.transpose();
}

namespace detail {

/// J_xy_uv: normalized undistorted coordinates with respect to the pixel, at the solution xy.
inline Mat2 J_xy_uv(const Intrinsics& K, const Vec2& xy) noexcept {
  Mat2 J_xd_x = Mat2::Identity();
  if (K.has_distortion()) detail::distort(K.distortion, xy, &J_xd_x);
  const Mat2 J_xd_uv = Eigen::Vector2d(1.0 / K.fx, 1.0 / K.fy).asDiagonal();
  return J_xd_x.inverse() * J_xd_uv;  // 2×2 closed-form inverse; det > 0 checked by undistort
}

/// J_y_z at the solution of estimate() (altitude h, status ok) from the normalized coordinates
/// xy1, xy2 with their Jacobians J_xy1_uv, J_xy2_uv; d_c is the unit normal in camera axes, n_ned
/// the unit normal in NED.
inline void linearize(const Vec2& xy1, const Mat2& J_xy1_uv, const Vec2& xy2, const Mat2& J_xy2_uv,
                      const Vec3& d_c, const Vec3& n_ned, const Mat3& C_cv, double length,
                      double h, JacobianYZ* J_y_z) noexcept {
  const Vec3 s(xy1.x(), xy1.y(), 1.0), t(xy2.x(), xy2.y(), 1.0);
  const Mat3 C_vc = C_cv.transpose();
  const double sd = s.dot(d_c), td = t.dot(d_c);
  const Vec3 a = s / sd, b = t / td;
  const Vec3 w = a - b;
  const double wn2 = w.squaredNorm();

  // Block by block: a depends on pixel 1 and the attitude only, b on pixel 2 and the attitude,
  // so no product runs over the zero columns. J_s_xy (s = (x, y, 1)) selects the first two
  // columns of (I − a·dᵀ)/(s·d).
  using I = InputIndex;
  using O = OutputIndex;
  using Mat32 = Eigen::Matrix<double, 3, 2>;
  const Mat3 J_d_th = C_cv * skew(n_ned);
  const Mat32 J_a_uv = ((Mat3::Identity() - a * d_c.transpose()).leftCols<2>() / sd) * J_xy1_uv;
  const Mat32 J_b_uv = ((Mat3::Identity() - b * d_c.transpose()).leftCols<2>() / td) * J_xy2_uv;
  const Mat3 J_a_th = -a * (a.transpose() * J_d_th);
  const Mat3 J_b_th = -b * (b.transpose() * J_d_th);
  const Eigen::RowVector3d J_h_a = -h * w.transpose() / wn2;  // J_h_b = −J_h_a

  JacobianYZ& J = *J_y_z;
  J.setZero();
  auto J_h = J.row(O::altitude);
  J_h.segment<2>(I::pixel1) = J_h_a * J_a_uv;
  J_h.segment<2>(I::pixel2) = -J_h_a * J_b_uv;
  J_h.segment<3>(I::attitude) = J_h_a * (J_a_th - J_b_th);
  J_h(I::length) = h / length;

  // λ1 = h‖a‖, λ2 = h‖b‖.
  const double an = a.norm(), bn = b.norm();
  const Eigen::RowVector3d ha_n = h * a.transpose() / an, hb_n = h * b.transpose() / bn;
  J.row(O::depths) = an * J_h;
  J.row(O::depths + 1) = bn * J_h;
  J.block<1, 2>(O::depths, I::pixel1) += ha_n * J_a_uv;
  J.block<1, 3>(O::depths, I::attitude) += ha_n * J_a_th;
  J.block<1, 2>(O::depths + 1, I::pixel2) += hb_n * J_b_uv;
  J.block<1, 3>(O::depths + 1, I::attitude) += hb_n * J_b_th;

  // P = p_c + h·C_vc·a, Q = p_c + h·C_vc·b; the attitude also turns C_vc: −h·[C_vc·a]×.
  const Vec3 Ca = C_vc * a, Cb = C_vc * b;
  const Mat3 hC_vc = h * C_vc;
  auto J_P = J.block<3, I::size>(O::point1, 0);
  auto J_Q = J.block<3, I::size>(O::point2, 0);
  J_P.noalias() = Ca * J_h;
  J_Q.noalias() = Cb * J_h;
  J_P.block<3, 2>(0, I::pixel1) += hC_vc * J_a_uv;
  J_Q.block<3, 2>(0, I::pixel2) += hC_vc * J_b_uv;
  J_P.block<3, 3>(0, I::attitude) += hC_vc * J_a_th - h * skew(Ca);
  J_Q.block<3, 3>(0, I::attitude) += hC_vc * J_b_th - h * skew(Cb);
  J_P.block<3, 3>(0, I::camera) = Mat3::Identity();
  J_Q.block<3, 3>(0, I::camera) = Mat3::Identity();
  J.block<3, I::size>(O::centroid, 0) = 0.5 * (J_P + J_Q);
}

}  // namespace detail

namespace detail {

/// estimate_jacobian() into *out, in place (no result temporary: the result structs are 1–3 KB,
/// which counts on a flight controller's 4 KB-per-call stack budget, docs/onboard-mcu.md). Every
/// field of the EstimateJacobian part of *out is written, whatever it held before.
inline void estimate_jacobian_into(const Vec2& uv1, const Vec2& uv2, const Intrinsics& K,
                                   const Mat3& C_cv, double length, const Vec3& p_c_ned,
                                   const Vec3& n_ned, const EstimateOptions& opt,
                                   EstimateJacobian* out) noexcept {
  static_cast<Estimate&>(*out) = estimate(uv1, uv2, K, C_cv, length, p_c_ned, n_ned, opt);
  if (out->status != Status::ok) {
    out->J_y_z.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  // estimate() succeeded, so the pose, the intrinsics and both pixels are valid: the same d_c and
  // normalized coordinates again (cheap next to the Jacobian), and the linearization at its h.
  Vec3 d_c;
  Vec2 xy1, xy2;
  detail::check_pose(K, C_cv, p_c_ned, n_ned, opt.rotation_tolerance, &d_c);
  undistort(K, uv1, &xy1);
  undistort(K, uv2, &xy2);
  detail::linearize(xy1, detail::J_xy_uv(K, xy1), xy2, detail::J_xy_uv(K, xy2), d_c,
                    n_ned.normalized(), C_cv, length, out->altitude, &out->J_y_z);
}

}  // namespace detail

/// estimate() and its analytic Jacobian J_y_z (see the header for the layouts and the attitude
/// convention). Same statuses as estimate().
inline EstimateJacobian estimate_jacobian(const Vec2& uv1, const Vec2& uv2, const Intrinsics& K,
                                          const Mat3& C_cv, double length,
                                          const Vec3& p_c_ned = Vec3::Zero(),
                                          const Vec3& n_ned = Vec3::UnitZ(),
                                          const EstimateOptions& opt = {}) noexcept {
  EstimateJacobian r;  // one named result, one return: built in the caller's slot (NRVO)
  detail::estimate_jacobian_into(uv1, uv2, K, C_cv, length, p_c_ned, n_ned, opt, &r);
  return r;
}

/// Σ_y = J_y_z Σ_z J_y_zᵀ, and its blocks, into `out` (whose J_y_z must be set, as
/// estimate_jacobian() sets it). Uses the structure of J_y_z and Σ_z rather than two dense 12×11
/// products (~4× fewer operations; test_uncertainty checks it against the dense product):
/// Σ_z is block-diagonal; the camera position enters h and the depths not at all and P and Q
/// through the identity; the centroid's rows are the mean of P's and Q's.
inline void propagate(const NoiseModel& noise, EstimateWithCovariance* out) noexcept {
  using I = InputIndex;
  using O = OutputIndex;
  constexpr int kRows = O::centroid;   // h, λ1, λ2, P, Q
  constexpr int kCols = I::camera;     // pixels, attitude, length
  // Row-major copies, so that every entry of the symmetric S = (J·Σ)·Jᵀ is one contiguous dot
  // product of length 8 and only the upper triangle is computed (Eigen's operator* would take
  // its blocked GEMM path at this size, ~2× the instructions).
  using Rows = Eigen::Matrix<double, kRows, kCols, Eigen::RowMajor>;
  const Rows J = out->J_y_z.topLeftCorner<kRows, kCols>();
  Rows JS;  // J · Σ, block by block
  JS.middleCols<2>(I::pixel1).noalias() = J.middleCols<2>(I::pixel1) * noise.pixel1_cov;
  JS.middleCols<2>(I::pixel2).noalias() = J.middleCols<2>(I::pixel2) * noise.pixel2_cov;
  JS.middleCols<3>(I::attitude).noalias() = J.middleCols<3>(I::attitude) * noise.attitude_cov;
  JS.col(I::length) = J.col(I::length) * (noise.length_sigma * noise.length_sigma);
  // S is built where it ends up, in out->output_cov (no 9×9 local: stack, docs/onboard-mcu.md).
  // J and JS stay local row-major copies: the dot products' summation order (Eigen vectorizes
  // the contiguous ones) is part of the result, bit for bit.
  OutputCov& M = out->output_cov;
  auto S = M.topLeftCorner<kRows, kRows>();
  for (int i = 0; i < kRows; ++i)
    for (int j = i; j < kRows; ++j) S(j, i) = S(i, j) = JS.row(i).dot(J.row(j));
  const Mat3 Sc = 0.5 * (noise.camera_cov + noise.camera_cov.transpose());
  S.block<3, 3>(O::point1, O::point1) += Sc;
  S.block<3, 3>(O::point1, O::point2) += Sc;
  S.block<3, 3>(O::point2, O::point1) += Sc;
  S.block<3, 3>(O::point2, O::point2) += Sc;

  const Eigen::Matrix<double, kRows, 3> S_y_c =
      0.5 * (S.middleCols<3>(O::point1) + S.middleCols<3>(O::point2));
  M.block<kRows, 3>(0, O::centroid) = S_y_c;
  M.block<3, kRows>(O::centroid, 0) = S_y_c.transpose();
  const Mat3 S_cc = 0.5 * (S_y_c.middleRows<3>(O::point1) + S_y_c.middleRows<3>(O::point2));
  M.block<3, 3>(O::centroid, O::centroid) = 0.5 * (S_cc + S_cc.transpose());

  out->altitude_sigma = std::sqrt(M(O::altitude, O::altitude));
  out->depths_cov = M.block<2, 2>(O::depths, O::depths);
  out->points_cov = M.block<6, 6>(O::point1, O::point1);
  out->centroid_cov = M.block<3, 3>(O::centroid, O::centroid);
}

namespace detail {

/// estimate_with_uncertainty() into *out, in place: *out is the only result object (the Jacobian
/// is linearized into out->J_y_z, propagate() reads it there), so the call needs no second
/// 2.7 KB result on the stack. Every field of *out is written, whatever it held before.
inline void estimate_with_uncertainty_into(const Vec2& uv1, const Vec2& uv2, const Intrinsics& K,
                                           const Mat3& C_cv, double length,
                                           const NoiseModel& noise, const Vec3& p_c_ned,
                                           const Vec3& n_ned, const EstimateOptions& opt,
                                           EstimateWithCovariance* out) noexcept {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  estimate_jacobian_into(uv1, uv2, K, C_cv, length, p_c_ned, n_ned, opt, out);
  Status s = out->status;
  if (s == Status::ok) {
    s = check_noise(noise);
    if (s == Status::ok) {
      propagate(noise, out);  // writes every covariance field
      return;
    }
    // A bad NoiseModel: a failed result (NaN everywhere), as for any other failure.
    static_cast<Estimate&>(*out) = failed(s);
    out->J_y_z.setConstant(nan);
  }
  out->altitude_sigma = nan;
  out->depths_cov.setConstant(nan);
  out->points_cov.setConstant(nan);
  out->centroid_cov.setConstant(nan);
  out->output_cov.setConstant(nan);
}

}  // namespace detail

/// estimate() with the first-order covariance of every output under `noise`.
/// Status::bad_covariance for an invalid NoiseModel (check_noise), else estimate()'s statuses.
inline EstimateWithCovariance estimate_with_uncertainty(
    const Vec2& uv1, const Vec2& uv2, const Intrinsics& K, const Mat3& C_cv, double length,
    const NoiseModel& noise, const Vec3& p_c_ned = Vec3::Zero(), const Vec3& n_ned = Vec3::UnitZ(),
    const EstimateOptions& opt = {}) noexcept {
  EstimateWithCovariance r;  // one named result, one return: built in the caller's slot (NRVO)
  detail::estimate_with_uncertainty_into(uv1, uv2, K, C_cv, length, noise, p_c_ned, n_ned, opt, &r);
  return r;
}

}  // namespace relalt
