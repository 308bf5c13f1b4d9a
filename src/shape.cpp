// estimate_shape(): the known-shape fit of shape.hpp (model, weights, χ² and covariance there).
#include "relalt/shape.hpp"
#include "relalt/uncertainty.hpp"

#include <cmath>

namespace relalt {

namespace {

constexpr int kMaxPa = 2 * kMaxShapePoints + 3;  // pixel and attitude columns of J_q
using MatMM = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxShapePairs, kMaxShapePairs>;
using MatMP = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, kMaxShapePairs, kMaxPa>;
using VecM = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxShapePairs, 1>;
constexpr int kMaxExt = kMaxPa + 1 + 3;  // + the length column (through h) + camera
using MatYZ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, kMaxShapeOutputs, kMaxExt>;
using Mat32 = Eigen::Matrix<double, 3, 2>;

/// A failed fit: the status, and NaN of the result's sizes where n is valid.
ShapeEstimate failed(Status s, int n = 0, int m = 0) noexcept {
  ShapeEstimate e;
  e.status = s;
  if (n >= 2 && n <= kMaxShapePoints) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    e.n_points = n;
    e.points_ned.setConstant(n, 3, nan);
    e.output_cov.setConstant(1 + 3 * n + 3, 1 + 3 * n + 3, nan);
    if (m >= 1 && m <= kMaxShapePairs) {
      e.n_pairs = m;
      e.residuals.setConstant(m, nan);
    }
  }
  return e;
}

/// Status::ok or why the shape cannot be used with n pixels.
Status check_shape(const KnownShape& shape, int n) noexcept {
  if (shape.n_points != n) return Status::bad_shape;
  if (shape.has_points) {
    for (int i = 0; i < n; ++i)
      if (!shape.points_2d[static_cast<std::size_t>(i)].allFinite()) return Status::non_finite_input;
    // Coincident points, then collinearity against the point farthest from the first.
    const Vec2& p0 = shape.points_2d[0];
    int far = 0;
    double far2 = 0.0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < i; ++j)
        if (shape.points_2d[static_cast<std::size_t>(i)] == shape.points_2d[static_cast<std::size_t>(j)])
          return Status::degenerate_shape;
      const double d2 = (shape.points_2d[static_cast<std::size_t>(i)] - p0).squaredNorm();
      if (d2 > far2) far2 = d2, far = i;
    }
    if (n >= 3) {
      // All collinear: the extra pairs repeat one measurement along a line and cannot check
      // the attitude across it; such a target is a two-point target.
      const Vec2 dir = shape.points_2d[static_cast<std::size_t>(far)] - p0;
      bool collinear = true;
      for (int i = 1; i < n && collinear; ++i) {
        const Vec2 v = shape.points_2d[static_cast<std::size_t>(i)] - p0;
        collinear = std::abs(dir.x() * v.y() - dir.y() * v.x()) <= 1e-9 * far2;
      }
      if (collinear) return Status::degenerate_shape;
    }
  }
  if (!(shape.n_pairs >= 1 && shape.n_pairs <= kMaxShapePairs)) return Status::bad_shape;
  std::array<bool, kMaxShapePoints> used{};
  std::array<std::array<bool, kMaxShapePoints>, kMaxShapePoints> seen{};
  for (int k = 0; k < shape.n_pairs; ++k) {
    const ShapePair& p = shape.pairs[static_cast<std::size_t>(k)];
    if (!(p.i >= 0 && p.i < n && p.j >= 0 && p.j < n && p.i != p.j)) return Status::bad_shape;
    const auto lo = static_cast<std::size_t>(std::min(p.i, p.j)), hi = static_cast<std::size_t>(std::max(p.i, p.j));
    if (seen[lo][hi]) return Status::bad_shape;
    seen[lo][hi] = true;
    used[lo] = used[hi] = true;
    if (!std::isfinite(p.length)) return Status::non_finite_input;
    if (!(p.length > 0.0)) return Status::bad_length;
  }
  for (int i = 0; i < n; ++i)
    if (!used[static_cast<std::size_t>(i)]) return Status::bad_shape;
  return Status::ok;
}

Status check_shape_noise(const ShapeNoise& m, int n) noexcept {
  if (!(std::isfinite(m.length_sigma) && m.length_sigma >= 0.0 && std::isfinite(m.scale_sigma) &&
        m.scale_sigma >= 0.0))
    return Status::bad_covariance;
  for (int i = 0; i < n; ++i)
    if (!is_covariance(m.pixel_cov[static_cast<std::size_t>(i)])) return Status::bad_covariance;
  if (!(is_covariance(m.attitude_cov) && is_covariance(m.camera_cov))) return Status::bad_covariance;
  return Status::ok;
}

// GCC 12 at -O2+ warns that the dynamic-size (fixed-capacity) matrices below "may be used
// uninitialized" (D in pseudo_inverse on x86-64, v in column_space on armhf): it cannot see that
// an m×m (or rows×1) assignment covers the coefficients read after it. False positives; PX4's
// -Werror.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

/// W = Σ⁺ from the eigen-decomposition (eigenvalues below 1e-10 of the largest are dropped);
/// returns the rank (0 when Σ = 0, then W = I: equal weights).
int pseudo_inverse(const MatMM& S, MatMM* W) noexcept {
  const Eigen::Index m = S.rows();
  if (m == 0) {  // no pairs: nothing to weight (and maxCoeff() below needs a coefficient)
    W->resize(0, 0);
    return 0;
  }
  MatMM D = 0.5 * (S + S.transpose()), V(m, m);
  if (!symmetric_eigen(D, &V)) {
    W->setIdentity(m, m);
    return 0;
  }
  const auto lam = D.diagonal();
  const double top = lam.maxCoeff();
  if (!(top > 0.0) || !std::isfinite(top)) {
    W->setIdentity(m, m);
    return 0;
  }
  int rank = 0;
  W->setZero(m, m);
  for (Eigen::Index k = 0; k < m; ++k) {
    if (lam(k) > 1e-10 * top) {
      ++rank;
      const auto v = V.col(k);
      W->noalias() += (v / lam(k)) * v.transpose();
    }
  }
  return rank;
}

/// An orthonormal basis of the span of J's first c columns into U's first columns; returns its
/// rank. Modified Gram–Schmidt with column pivoting (the largest remaining column first) and a
/// second orthogonalization pass; a column whose remainder is below 1e-6 of the largest column's
/// norm is dependent (singular values below 1e-6·σ_max: what an eigen-decomposition of J·Jᵀ
/// with a 1e-12 cut keeps). Works on J itself, not J·Jᵀ, so the condition number is not squared.
int column_space(const MatMP& J, int c, MatMM* U) noexcept {
  using Cols = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxShapePairs, 2 * kMaxShapePoints>;
  const Eigen::Index m = J.rows();
  Cols R = J.leftCols(c);
  double top = 0.0;
  for (int j = 0; j < c; ++j) top = std::max(top, R.col(j).norm());
  if (!(top > 0.0 && std::isfinite(top))) return 0;
  std::array<bool, 2 * kMaxShapePoints> used{};
  int r = 0;
  while (r < m && r < c) {
    int best = -1;
    double best_norm = 1e-6 * top;
    for (int j = 0; j < c; ++j) {
      if (used[static_cast<std::size_t>(j)]) continue;
      const double nj = R.col(j).norm();
      if (nj > best_norm) {
        best = j;
        best_norm = nj;
      }
    }
    if (best < 0) break;
    used[static_cast<std::size_t>(best)] = true;
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxShapePairs, 1> v = R.col(best) / best_norm;
    for (int k = 0; k < r; ++k) v -= U->col(k).dot(v) * U->col(k);  // the second pass
    v.normalize();
    U->col(r++) = v;
    for (int j = 0; j < c; ++j)
      if (!used[static_cast<std::size_t>(j)]) R.col(j) -= v.dot(R.col(j)) * v;
  }
  return r;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace

KnownShape KnownShape::from_points(const Vec2* xy, int n) noexcept {
  KnownShape s;
  s.n_points = n;
  s.has_points = true;
  if (n < 2 || n > kMaxShapePoints || xy == nullptr) return s;  // n_pairs 0: rejected later
  for (int i = 0; i < n; ++i) s.points_2d[static_cast<std::size_t>(i)] = xy[i];
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      s.pairs[static_cast<std::size_t>(s.n_pairs++)] = ShapePair{i, j, (xy[i] - xy[j]).norm()};
  return s;
}

KnownShape KnownShape::from_pairs(const ShapePair* pairs, int n_pairs, int n) noexcept {
  KnownShape s;
  s.n_points = n;
  s.n_pairs = n_pairs;
  if (n_pairs < 0 || n_pairs > kMaxShapePairs || pairs == nullptr) {
    s.n_pairs = -1;  // rejected as bad_shape
    return s;
  }
  for (int k = 0; k < n_pairs; ++k) s.pairs[static_cast<std::size_t>(k)] = pairs[k];
  return s;
}

KnownShape KnownShape::square(double side) noexcept { return rectangle(side, side); }

KnownShape KnownShape::rectangle(double length, double width) noexcept {
  const Vec2 xy[4] = {Vec2(0, 0), Vec2(length, 0), Vec2(length, width), Vec2(0, width)};
  return from_points(xy, 4);
}

double chi2_upper_tail(double x, int k) noexcept {
  if (k <= 0 || x <= 0.0) return 1.0;  // also no test for x = 0
  if (std::isnan(x)) return x;
  if (std::isinf(x)) return 0.0;
  // Terms in logs: no overflow of (x/2)^i, no underflow of e^(−x/2) before the product.
  const double hx = 0.5 * x, lhx = std::log(hx);
  double q = 0.0;
  if (k % 2 == 0) {
    double lf = 0.0;  // log i!
    for (int i = 0; i < k / 2; ++i) {
      if (i > 0) lf += std::log(static_cast<double>(i));
      q += std::exp(-hx + i * lhx - lf);
    }
  } else {
    q = std::erfc(std::sqrt(hx));
    double lg = std::log(0.5 * std::sqrt(3.14159265358979323846));  // log Γ(3/2)
    for (int i = 1; i <= (k - 1) / 2; ++i) {
      if (i > 1) lg += std::log(i - 0.5);
      q += std::exp(-hx + (i - 0.5) * lhx - lg);
    }
  }
  return std::min(q, 1.0);
}

ShapeEstimate estimate_shape(const Vec2* pixels, int n, const Intrinsics& K, const Mat3& C_cv,
                             const KnownShape& shape, const Vec3& p_c_ned, const Vec3& n_ned,
                             const ShapeOptions& options) noexcept {
  if (!(n >= 2 && n <= kMaxShapePoints) || pixels == nullptr) return failed(Status::too_few_points);
  const int m = shape.n_pairs;
  // Two points and one distance: estimate() itself (its statuses and its numbers, bit for bit).
  const bool two_point = n == 2 && m == 1 && shape.n_points == 2;
  Estimate e2;
  if (two_point) {
    e2 = estimate(pixels[0], pixels[1], K, C_cv, shape.pairs[0].length, p_c_ned, n_ned, options.estimate);
    if (e2.status != Status::ok) return failed(e2.status, n, m);
  }
  for (int i = 0; i < n; ++i)
    if (!pixels[i].allFinite()) return failed(Status::non_finite_input, n, m);
  Vec3 d_c;
  Status s = detail::check_pose(K, C_cv, p_c_ned, n_ned, options.estimate.rotation_tolerance, &d_c);
  if (s == Status::ok) s = check_shape(shape, n);
  if (s == Status::ok) s = check_shape_noise(options.noise, n);
  if (s != Status::ok) return failed(s, n, m);
  const ShapeNoise& noise = options.noise;
  const Vec3 n_hat = n_ned.normalized();
  const Mat3 C_vc = C_cv.transpose();

  // Unit-depth rays and their Jacobians, point by point.
  std::array<Vec3, kMaxShapePoints> a;
  std::array<Mat32, kMaxShapePoints> J_a_uv;
  std::array<Mat3, kMaxShapePoints> J_a_th;
  const Mat3 J_d_th = C_cv * skew(n_hat);
  const double min_cos = options.estimate.altitude.min_cos;
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    Vec2 xy;
    s = undistort(K, pixels[i], &xy);
    if (s != Status::ok) return failed(s, n, m);
    const Vec3 si(xy.x(), xy.y(), 1.0);
    const double sd = si.dot(d_c);
    const double cos_i = sd / si.norm();
    if (!(cos_i > min_cos && cos_i > 0.0)) return failed(Status::ray_above_horizon, n, m);
    a[ui] = si / sd;
    if (!a[ui].allFinite()) return failed(Status::ray_above_horizon, n, m);
    J_a_uv[ui] = ((Mat3::Identity() - a[ui] * d_c.transpose()).leftCols<2>() / sd) * detail::J_xy_uv(K, xy);
    J_a_th[ui] = -a[ui] * (a[ui].transpose() * J_d_th);
  }

  // Pairs: q_k = ‖a_i − a_j‖ and its row of J_q over (pixels, δθ).
  const int npa = 2 * n + 3, th = 2 * n;
  VecM q(m), l(m);
  MatMP J_q = MatMP::Zero(m, npa);
  for (int k = 0; k < m; ++k) {
    const ShapePair& p = shape.pairs[static_cast<std::size_t>(k)];
    const auto ui = static_cast<std::size_t>(p.i), uj = static_cast<std::size_t>(p.j);
    const Vec3 w = a[ui] - a[uj];
    q(k) = w.norm();
    l(k) = p.length;
    if (!(q(k) > options.estimate.altitude.min_separation && q(k) > 0.0))
      return failed(Status::coincident_points, n, m);
    const Eigen::RowVector3d u = w.transpose() / q(k);
    J_q.block<1, 2>(k, 2 * p.i) = u * J_a_uv[ui];
    J_q.block<1, 2>(k, 2 * p.j) = -u * J_a_uv[uj];
    J_q.block<1, 3>(k, th) = u * (J_a_th[ui] - J_a_th[uj]);
  }

  // A = J_q Σ_px,θ J_qᵀ (Σ block-diagonal), Σ_l = σ_l² I + σ_s² l lᵀ.
  MatMP JS(m, npa);
  for (int i = 0; i < n; ++i)
    JS.middleCols<2>(2 * i).noalias() = J_q.middleCols<2>(2 * i) * noise.pixel_cov[static_cast<std::size_t>(i)];
  JS.middleCols<3>(th).noalias() = J_q.middleCols<3>(th) * noise.attitude_cov;
  MatMM A(m, m);
  A.noalias() = JS.lazyProduct(J_q.transpose());
  MatMM S_l = l * l.transpose() * (noise.scale_sigma * noise.scale_sigma);
  S_l.diagonal().array() += noise.length_sigma * noise.length_sigma;

  // A shape given by its points is planar, and so is what the pixels say of it: both sets of
  // distances obey the plane's Cayley–Menger relations (4 points: 6 distances, 5 degrees of
  // freedom), so the residuals live in the span U of J_q's pixel columns (rank min(M, 2N − 3));
  // the rest is second order and is left out of the fit and the test. Explicit distances are
  // independent measurements: U = I.
  const bool planar = shape.has_points && m > 2 * n - 3;
  MatMM U(m, m);
  int r_u = m;
  if (planar) {
    r_u = column_space(J_q, 2 * n, &U);
    if (r_u == 0) {
      U.setIdentity();
      r_u = m;
    }
  } else {
    U.setIdentity();
  }
  const auto Ur = U.leftCols(r_u);

  // The fit: equal weights first, then twice with W = U (Uᵀ Σ_e(h) U)⁺ Uᵀ.
  const double qq = q.squaredNorm();
  double h = q.dot(l) / qq;
  if (!(std::isnormal(h) && h > 0.0)) return failed(Status::non_finite_input, n, m);
  MatMM W(m, m), S_e(m, m), T(m, r_u);
  int rank = 0;
  VecM Wq(m);
  double qWq = qq;
  for (int pass = 0; pass < 2; ++pass) {
    S_e = (h * h) * A + S_l;
    MatMM S_u(r_u, r_u), W_u(r_u, r_u);
    T.noalias() = S_e.lazyProduct(Ur);
    S_u.noalias() = Ur.transpose().lazyProduct(T);
    rank = pseudo_inverse(S_u, &W_u);
    if (rank == 0) W_u.setIdentity(r_u, r_u);
    T.noalias() = Ur.lazyProduct(W_u);
    W.noalias() = T.lazyProduct(Ur.transpose());
    Wq.noalias() = W * q;
    const double den = q.dot(Wq);
    const double h_new = Wq.dot(l) / den;
    // q outside the span of the noise (degenerate noise models): keep the equal-weight fit.
    if (!(den > 0.0 && std::isnormal(h_new) && h_new > 0.0)) {
      W.setIdentity(m, m);
      Wq = q;
      qWq = qq;
      h = q.dot(l) / qq;
      break;
    }
    qWq = den;
    h = h_new;
  }

  ShapeEstimate r;
  r.n_points = n;
  r.n_pairs = m;
  r.residuals = h * q - l;
  r.rms_relative_residual = std::sqrt((r.residuals.array() / l.array()).square().mean());
  r.dof = rank >= 1 ? rank - 1 : 0;
  r.chi2 = r.dof > 0 ? r.residuals.dot(W * r.residuals) : 0.0;
  r.p_value = chi2_upper_tail(r.chi2, r.dof);

  // Outputs and J over z' = (pixels, δθ | one length column through h | p_c).
  const int rows = 1 + 3 * n + 3, cent = 1 + 3 * n, lc = npa, cc = npa + 1, cols = npa + 4;
  MatYZ J = MatYZ::Zero(rows, cols);
  Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kMaxPa> J_h = (-h / qWq) * (Wq.transpose() * J_q);
  const double var_h_l = Wq.dot(S_l * Wq) / (qWq * qWq);  // J_h_l Σ_l J_h_lᵀ, J_h_l = (Wq)ᵀ/qWq
  J.block(0, 0, 1, npa) = J_h;
  J(0, lc) = 1.0;
  r.points_ned.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const Vec3 Ca = C_vc * a[ui];
    const int row = 1 + 3 * i;
    J.block(row, 0, 3, npa).noalias() = Ca * J_h;
    J.block<3, 2>(row, 2 * i) += h * C_vc * J_a_uv[ui];
    J.block<3, 3>(row, th) += h * C_vc * J_a_th[ui] - h * skew(Ca);
    J.block<3, 1>(row, lc) = Ca;
    J.block<3, 3>(row, cc) = Mat3::Identity();
    r.points_ned.row(i) = (p_c_ned + h * Ca).transpose();
  }
  for (int i = 0; i < n; ++i) J.middleRows<3>(cent) += J.middleRows<3>(1 + 3 * i) / n;
  Vec3 centroid = Vec3::Zero();
  for (int i = 0; i < n; ++i) centroid += r.points_ned.row(i).transpose() / n;

  // Σ_y = J Σ_z' Jᵀ, Σ_z' block-diagonal: per-point pixels, attitude, var_h_l, camera.
  MatYZ JSz(rows, cols);
  for (int i = 0; i < n; ++i)
    JSz.middleCols<2>(2 * i).noalias() = J.middleCols<2>(2 * i) * noise.pixel_cov[static_cast<std::size_t>(i)];
  JSz.middleCols<3>(th).noalias() = J.middleCols<3>(th) * noise.attitude_cov;
  JSz.col(lc) = J.col(lc) * var_h_l;
  JSz.middleCols<3>(cc).noalias() = J.middleCols<3>(cc) * noise.camera_cov;
  r.output_cov.resize(rows, rows);
  r.output_cov.noalias() = JSz.lazyProduct(J.transpose());
  r.output_cov = 0.5 * (r.output_cov + r.output_cov.transpose()).eval();

  if (two_point) {  // estimate()'s numbers
    h = e2.altitude;
    r.points_ned = e2.points_ned;
    centroid = e2.centroid_ned;
  }
  r.altitude = h;
  r.centroid_ned = centroid;
  r.altitude_sigma = std::sqrt(r.output_cov(0, 0));
  r.centroid_cov = r.output_cov.block<3, 3>(cent, cent);
  if (!(std::isnormal(h) && r.points_ned.allFinite() && r.centroid_ned.allFinite() &&
        r.output_cov.allFinite() && std::isfinite(r.chi2)))
    return failed(Status::non_finite_input, n, m);
  if (options.min_p_value > 0.0 && r.p_value < options.min_p_value) {
    ShapeEstimate bad = failed(Status::inconsistent_shape, n, m);
    bad.residuals = r.residuals;
    bad.rms_relative_residual = r.rms_relative_residual;
    bad.chi2 = r.chi2;
    bad.dof = r.dof;
    bad.p_value = r.p_value;
    return bad;
  }
  return r;
}

}  // namespace relalt
