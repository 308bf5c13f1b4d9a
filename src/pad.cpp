// The landing pad's corners and the planar fit of every visible corner (pad.hpp: the frame, the
// model and its covariance there).
#include "relalt/pad.hpp"

#include <Eigen/Cholesky>

#include <cmath>

#include "relalt/shape.hpp"
#include "relalt/uncertainty.hpp"

namespace relalt {

namespace {

using Mat4 = Eigen::Matrix4d;
using Vec4d = Eigen::Vector4d;
using Mat24 = Eigen::Matrix<double, 2, 4>;
using Mat23 = Eigen::Matrix<double, 2, 3>;
using Mat43 = Eigen::Matrix<double, 4, 3>;

PlanarFit failed(Status s, int n = 0) noexcept {
  PlanarFit f;
  f.status = s;
  f.n_points = n;
  return f;
}

}  // namespace

Vec2 MarkerPad::corner(int m, int k) const noexcept {
  if (m < 0 || m >= n_markers || m >= kMaxPadMarkers || k < 0 || k > 3) return Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
  const PadMarker& p = markers[static_cast<std::size_t>(m)];
  const double h = 0.5 * p.side;
  static constexpr double sx[4] = {1.0, 1.0, -1.0, -1.0}, sy[4] = {-1.0, 1.0, 1.0, -1.0};
  const double cx = sx[k] * h, cy = sy[k] * h, c = std::cos(p.yaw), s = std::sin(p.yaw);
  return Vec2(p.x + c * cx - s * cy, p.y + s * cx + c * cy);
}

int MarkerPad::index_of(int id) const noexcept {
  for (int m = 0; m < n_markers && m < kMaxPadMarkers; ++m)
    if (markers[static_cast<std::size_t>(m)].id == id) return m;
  return -1;
}

Status check_pad(const MarkerPad& pad) noexcept {
  if (!(pad.n_markers >= 1 && pad.n_markers <= kMaxPadMarkers)) return Status::too_few_points;
  for (int m = 0; m < pad.n_markers; ++m) {
    const PadMarker& p = pad.markers[static_cast<std::size_t>(m)];
    if (!(std::isfinite(p.side) && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw)))
      return Status::non_finite_input;
    if (!(p.side > 0.0)) return Status::bad_length;
    if (p.id < 0) return Status::bad_shape;
    for (int j = 0; j < m; ++j)
      if (pad.markers[static_cast<std::size_t>(j)].id == p.id) return Status::bad_shape;
  }
  return Status::ok;
}

PlanarFit estimate_planar(const Vec2* pixels, const Vec2* plane_xy, int n, const Intrinsics& K,
                          const Mat3& C_cv, const Vec3& p_c_ned, const Vec3& n_ned,
                          const PlanarFitOptions& options) noexcept {
  if (!(n >= 2 && n <= kMaxPadPoints) || pixels == nullptr || plane_xy == nullptr)
    return failed(Status::too_few_points);
  for (int i = 0; i < n; ++i)
    if (!(pixels[i].allFinite() && plane_xy[i].allFinite())) return failed(Status::non_finite_input, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < i; ++j)
      if (plane_xy[i] == plane_xy[j]) return failed(Status::degenerate_shape, n);
  const double sigma = options.pixel_sigma;
  if (!(std::isfinite(sigma) && sigma >= 0.0) || !is_covariance(options.attitude_cov) ||
      !(std::isfinite(options.min_p_value) && options.min_p_value >= 0.0 && options.min_p_value < 1.0))
    return failed(Status::bad_covariance, n);
  Vec3 d_c;
  const Status ps = detail::check_pose(K, C_cv, p_c_ned, n_ned, options.estimate.rotation_tolerance, &d_c);
  if (ps != Status::ok) return failed(ps, n);
  const Vec3 n_hat = n_ned.normalized();
  const Mat3 C_vc = C_cv.transpose();
  // The plane's basis: the north projected on it (the east for a plane facing north or south).
  Vec3 e1 = Vec3::UnitX() - n_hat.x() * n_hat;
  if (e1.norm() < 0.1) e1 = Vec3::UnitY() - n_hat.y() * n_hat;
  e1.normalize();
  const Vec3 e2 = n_hat.cross(e1);
  Mat23 B;
  B.row(0) = e1.transpose();
  B.row(1) = e2.transpose();
  const Mat3 J_d_th = C_cv * skew(n_hat);
  const double min_cos = options.estimate.altitude.min_cos;

  std::array<Vec2, kMaxPadPoints> g;
  std::array<Mat2, kMaxPadPoints> W;
  std::array<Mat23, kMaxPadPoints> J_g_th;
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    Vec2 xy;
    const Status s = undistort(K, pixels[i], &xy);
    if (s != Status::ok) return failed(s, n);
    const Vec3 si(xy.x(), xy.y(), 1.0);
    const double sd = si.dot(d_c);
    const double cos_i = sd / si.norm();
    if (!(cos_i > min_cos && cos_i > 0.0)) return failed(Status::ray_above_horizon, n);
    const Vec3 a = si / sd;
    if (!a.allFinite()) return failed(Status::ray_above_horizon, n);
    const Vec3 A = C_vc * a;
    g[ui] = B * A;
    const Eigen::Matrix<double, 3, 2> J_a_uv =
        ((Mat3::Identity() - a * d_c.transpose()).leftCols<2>() / sd) * detail::J_xy_uv(K, xy);
    const Mat3 J_a_th = -a * (a.transpose() * J_d_th);
    J_g_th[ui] = B * (C_vc * J_a_th - skew(A));
    if (sigma > 0.0) {
      const Mat2 J = B * (C_vc * J_a_uv);
      const Mat2 S = sigma * sigma * (J * J.transpose());
      const double det = S.determinant();
      if (!(det > 0.0) || !std::isfinite(det)) return failed(Status::singular, n);
      W[ui] = S.inverse();
    } else {
      W[ui] = Mat2::Identity();
    }
  }

  // Weighted least squares of g_i = G_i θ, θ = (α, β, τ1, τ2).
  Mat4 M = Mat4::Zero();
  Vec4d r = Vec4d::Zero();
  std::array<Mat24, kMaxPadPoints> G;
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const double X = plane_xy[i].x(), Y = plane_xy[i].y();
    G[ui] << X, -Y, 1.0, 0.0, Y, X, 0.0, 1.0;
    const Eigen::Matrix<double, 4, 2> GtW = G[ui].transpose() * W[ui];
    M.noalias() += GtW * G[ui];
    r.noalias() += GtW * g[ui];
  }
  const Eigen::LDLT<Mat4> ldlt(M);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-14 * ldlt.vectorD().maxCoeff()))
    return failed(Status::singular, n);
  const Vec4d th = ldlt.solve(r);
  // Column by column: a matrix right-hand side takes Eigen's blocked triangular solve, which
  // allocates its workspace on some targets (aarch64); a vector one does not.
  Mat4 Minv;
  for (int c = 0; c < 4; ++c) Minv.col(c) = ldlt.solve(Vec4d::Unit(c));
  const double s2 = th(0) * th(0) + th(1) * th(1);
  if (!(s2 > 0.0) || !th.allFinite()) return failed(Status::singular, n);
  const double h = 1.0 / std::sqrt(s2);

  double chi2 = 0.0, rss = 0.0;
  Mat43 T = Mat43::Zero();
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const Vec2 e = g[ui] - G[ui] * th;
    chi2 += e.dot(W[ui] * e);
    rss += e.squaredNorm();
    T.noalias() += G[ui].transpose() * W[ui] * J_g_th[ui];
  }
  const int dof = 2 * n - 4;
  Mat4 cov = Minv;
  if (sigma == 0.0) cov *= dof > 0 ? rss / dof : 0.0;
  cov.noalias() += Minv * T * options.attitude_cov * T.transpose() * Minv;
  const Vec4d grad(-th(0) * h * h * h, -th(1) * h * h * h, 0.0, 0.0);
  const double var_h = grad.dot(cov * grad);

  PlanarFit f;
  f.n_points = n;
  f.altitude = h;
  f.altitude_sigma = std::sqrt(std::max(0.0, var_h));
  f.yaw = std::atan2(th(1), th(0));
  const Vec3 offset = th(2) * e1 + th(3) * e2 + n_hat;
  f.origin_ned = p_c_ned + h * offset;
  Eigen::Matrix<double, 3, 4> J_o = offset * grad.transpose();
  J_o.col(2) += h * e1;
  J_o.col(3) += h * e2;
  f.origin_cov = J_o * cov * J_o.transpose();
  f.rms_residual = h * std::sqrt(rss / n);
  f.dof = sigma > 0.0 ? dof : 0;
  f.chi2 = sigma > 0.0 ? chi2 : 0.0;
  f.p_value = f.dof > 0 ? chi2_upper_tail(f.chi2, f.dof) : 1.0;
  if (!(std::isfinite(f.altitude_sigma) && f.origin_ned.allFinite() && f.origin_cov.allFinite() && std::isfinite(f.chi2)))
    return failed(Status::non_finite_input, n);
  if (options.min_p_value > 0.0 && f.p_value < options.min_p_value) f.status = Status::inconsistent_shape;
  return f;
}

PadEstimate estimate_pad(const MarkerPad& pad, const PadCorners& found, const Intrinsics& K,
                         const Mat3& C_cv, const Vec3& p_c_ned, const Vec3& n_ned,
                         const PlanarFitOptions& options) noexcept {
  PadEstimate e;
  const Status s = check_pad(pad);
  if (s != Status::ok) {
    e.fit = failed(s);
    return e;
  }
  std::array<Vec2, kMaxPadPoints> uv, xy;
  int n = 0;
  for (int m = 0; m < pad.n_markers; ++m) {
    const auto um = static_cast<std::size_t>(m);
    if (!found.found[um]) continue;
    for (int k = 0; k < 4; ++k) {
      uv[static_cast<std::size_t>(n)] = found.corners[um][static_cast<std::size_t>(k)];
      xy[static_cast<std::size_t>(n)] = pad.corner(m, k);
      ++n;
    }
    e.markers_used |= std::uint32_t{1} << m;
    ++e.n_markers_used;
  }
  if (n == 0) {
    e.fit = failed(Status::too_few_points);
    return e;
  }
  e.fit = estimate_planar(uv.data(), xy.data(), n, K, C_cv, p_c_ned, n_ned, options);
  return e;
}

}  // namespace relalt
