// uncertainty.hpp: analytic Jacobians vs central differences, the attitude convention, and a
// Monte Carlo check of the predicted covariance (σ_h ratio, centroid NEES) from nadir to 60°.
#include <cstdio>
#include <set>
#include <string>

#include "eigen_gtest.hpp"
#include "relalt/estimator.hpp"


using namespace relalt;
using relalt::test::deg;

namespace {

const Intrinsics kK{1000, 1010, 960.5, 539.5, {}};
const Intrinsics kKd{900, 910, 640.3, 359.6, {-0.1, 0.02, 1e-4, -2e-4, 0.0}};

/// Exp([w]×).
Mat3 expm(const Vec3& w) {
  const double a = w.norm();
  if (a == 0.0) return Mat3::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

/// Log of a rotation: the rotation vector.
Vec3 logm(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

/// The outputs y (OutputIndex layout) at inputs perturbed by dz (InputIndex layout), with the
/// header's attitude convention C_cv_true = C_cv · Exp(−[δθ]×).
Eigen::Matrix<double, 12, 1> outputs(const Intrinsics& K, const Vec2& uv1, const Vec2& uv2,
                                     const Mat3& C_cv, double l, const Vec3& p_c, const Vec3& n,
                                     const Eigen::Matrix<double, 11, 1>& dz) {
  const Mat3 C = C_cv * expm(-dz.segment<3>(InputIndex::attitude));
  const Estimate e = estimate(uv1 + dz.segment<2>(0), uv2 + dz.segment<2>(2), K, C,
                              l + dz(InputIndex::length), p_c + dz.segment<3>(InputIndex::camera), n);
  EXPECT_EQ(e.status, Status::ok);
  Eigen::Matrix<double, 12, 1> y;
  y << e.altitude, e.depths, e.points_ned.row(0).transpose(), e.points_ned.row(1).transpose(),
      e.centroid_ned;
  return y;
}

/// Central differences of outputs() with per-input steps.
JacobianYZ numeric_jacobian(const Intrinsics& K, const Vec2& uv1, const Vec2& uv2, const Mat3& C,
                            double l, const Vec3& p_c, const Vec3& n) {
  JacobianYZ J;
  for (int i = 0; i < 11; ++i) {
    double step = 1e-3;                                        // pixels
    if (i >= InputIndex::attitude && i < InputIndex::length) step = 1e-6;  // rad
    if (i == InputIndex::length) step = 1e-6 * l;
    if (i >= InputIndex::camera) step = 1e-3;
    Eigen::Matrix<double, 11, 1> dz = Eigen::Matrix<double, 11, 1>::Zero();
    dz(i) = step;
    const auto yp = outputs(K, uv1, uv2, C, l, p_c, n, dz);
    dz(i) = -step;
    const auto ym = outputs(K, uv1, uv2, C, l, p_c, n, dz);
    J.col(i) = (yp - ym) / (2 * step);
  }
  return J;
}

/// A looking-at camera: level body with yaw `yaw`, gimbal azimuth 0 and elevation chosen so the
/// optical axis passes through `target` from `p_c`.
Mat3 look_at(const Vec3& p_c, const Vec3& target, double roll = 0.0, double pitch = 0.0) {
  const Vec3 r = target - p_c;
  const double horiz = std::hypot(r.x(), r.y());
  const double yaw = horiz > 1e-9 ? std::atan2(r.y(), r.x()) : 0.3;
  const double el = std::atan2(r.z(), horiz);
  return camera_from_ned(roll, pitch, yaw, 0.0, el);
}

struct Scene {
  Intrinsics K;
  Mat3 C_cv;
  Vec3 p_c, P, Q, n;
  Vec2 uv1, uv2;
};

/// Random scene with both points in view (and before the fold of the distortion).
Scene random_scene(std::mt19937_64& rng, const Intrinsics& K, bool tilted_plane) {
  for (;;) {
    Scene s;
    s.K = K;
    s.C_cv = camera_from_ned(test::uniform(rng, -0.5, 0.5), test::uniform(rng, -0.5, 0.5),
                             test::uniform(rng, -M_PI, M_PI), test::uniform(rng, -M_PI, M_PI),
                             test::uniform(rng, deg(20), deg(90)));
    s.p_c = Vec3(test::uniform(rng, -100, 100), test::uniform(rng, -100, 100), -test::log_uniform(rng, 5, 500));
    s.n = Vec3::UnitZ();
    if (tilted_plane) s.n = Vec3(test::uniform(rng, -0.3, 0.3), test::uniform(rng, -0.3, 0.3), 1).normalized();
    const Vec3 axis = s.C_cv.transpose() * Vec3::UnitZ();
    if (axis.dot(s.n) < 0.2) continue;
    // Target centre on the plane n·X = 0 along the optical axis, then two points ±l/2 in the plane.
    const double lam = -s.n.dot(s.p_c) / s.n.dot(axis);
    if (!(lam > 0)) continue;
    const Vec3 c = s.p_c + lam * axis;
    Vec3 dir = Vec3(test::uniform(rng, -1, 1), test::uniform(rng, -1, 1), test::uniform(rng, -1, 1));
    dir -= dir.dot(s.n) * s.n;
    dir.normalize();
    const double l = test::log_uniform(rng, 0.02, 0.3) * lam;
    s.P = c + 0.5 * l * dir + 0.1 * l * Vec3(test::uniform(rng, -1, 1), test::uniform(rng, -1, 1), 0).cross(s.n);
    s.Q = s.P - l * dir;
    if (project(K, s.C_cv * (s.P - s.p_c), &s.uv1) != Status::ok) continue;
    if (project(K, s.C_cv * (s.Q - s.p_c), &s.uv2) != Status::ok) continue;
    Vec2 xy;
    if (undistort(K, s.uv1, &xy) != Status::ok || undistort(K, s.uv2, &xy) != Status::ok) continue;
    const EstimateJacobian e = estimate_jacobian(s.uv1, s.uv2, K, s.C_cv, (s.P - s.Q).norm(), s.p_c, s.n);
    if (e.status != Status::ok || !(e.points_ned.row(0).transpose() - s.P).isZero(1e-6 * lam)) continue;
    return s;
  }
}

/// Worst |analytic − numeric| over each (output row, input block), relative to the block's
/// largest analytic entry.
double worst_relative_error(const JacobianYZ& Ja, const JacobianYZ& Jn) {
  const int starts[] = {0, 2, 4, 7, 8, 11};
  double worst = 0.0;
  for (int r = 0; r < 12; ++r)
    for (int b = 0; b < 5; ++b) {
      const int c0 = starts[b], nc = starts[b + 1] - starts[b];
      const double scale = Ja.block(r, c0, 1, nc).cwiseAbs().maxCoeff();
      const double err = (Ja.block(r, c0, 1, nc) - Jn.block(r, c0, 1, nc)).cwiseAbs().maxCoeff();
      if (scale == 0.0) {
        worst = std::max(worst, err > 1e-9 ? 1.0 : 0.0);
      } else {
        worst = std::max(worst, err / scale);
      }
    }
  return worst;
}

/// Wilson–Hilferty quantile of χ²_k.
double chi2_quantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + z * std::sqrt(c), 3.0);
}

}  // namespace

TEST(Uncertainty, AnalyticJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(4001);
  double worst = 0.0;
  for (int i = 0; i < 300; ++i) {
    const bool distorted = i % 3 == 1, tilted = i % 3 == 2;
    const Scene s = random_scene(rng, distorted ? kKd : kK, tilted);
    const double l = (s.P - s.Q).norm();
    const EstimateJacobian e = estimate_jacobian(s.uv1, s.uv2, s.K, s.C_cv, l, s.p_c, s.n);
    ASSERT_EQ(e.status, Status::ok);
    const JacobianYZ Jn = numeric_jacobian(s.K, s.uv1, s.uv2, s.C_cv, l, s.p_c, s.n);
    const double err = worst_relative_error(e.J_y_z, Jn);
    worst = std::max(worst, err);
    ASSERT_LT(err, 1e-6) << "scene " << i << "\nanalytic\n" << e.J_y_z << "\nnumeric\n" << Jn;
  }
  std::printf("[uncertainty] worst relative Jacobian error over 300 poses: %.2e\n", worst);
}

TEST(Uncertainty, JacobianOfEstimateMatchesEstimate) {
  // estimate_jacobian's outputs are estimate()'s, bit for bit.
  std::mt19937_64 rng(4002);
  for (int i = 0; i < 50; ++i) {
    const Scene s = random_scene(rng, kKd, i % 2 == 0);
    const double l = (s.P - s.Q).norm();
    const Estimate a = estimate(s.uv1, s.uv2, s.K, s.C_cv, l, s.p_c, s.n);
    const EstimateJacobian b = estimate_jacobian(s.uv1, s.uv2, s.K, s.C_cv, l, s.p_c, s.n);
    ASSERT_EQ(b.status, Status::ok);
    EXPECT_EQ(a.altitude, b.altitude);
    EXPECT_EQ(a.depths, b.depths);
    EXPECT_EQ(a.points_ned, b.points_ned);
    EXPECT_EQ(a.centroid_ned, b.centroid_ned);
  }
}

TEST(Uncertainty, PropagateEqualsTheDenseProduct) {
  // propagate() exploits the structure of J_y_z and Σ_z; the oracle is the plain dense
  // J_y_z · Σ_z · J_y_zᵀ with Σ_z from NoiseModel::input_cov().
  std::mt19937_64 rng(4010);
  for (int i = 0; i < 300; ++i) {
    const Scene s = random_scene(rng, i % 2 ? kKd : kK, i % 3 == 0);
    NoiseModel m;
    m.pixel1_cov = test::random_cov<2>(rng, 1 + i % 2, test::log_uniform(rng, 1e-4, 10));
    m.pixel2_cov = test::random_cov<2>(rng, 2, test::log_uniform(rng, 1e-4, 10));
    m.attitude_cov = test::random_cov<3>(rng, 1 + i % 3, test::log_uniform(rng, 1e-10, 1e-2));
    m.length_sigma = i % 4 ? test::log_uniform(rng, 1e-4, 1e-1) : 0.0;
    m.camera_cov = test::random_cov<3>(rng, 3 - i % 3, test::log_uniform(rng, 1e-4, 10));
    const double l = (s.P - s.Q).norm();
    const EstimateWithCovariance e = estimate_with_uncertainty(s.uv1, s.uv2, s.K, s.C_cv, l, m, s.p_c, s.n);
    ASSERT_EQ(e.status, Status::ok);
    const OutputCov dense = e.J_y_z * m.input_cov() * e.J_y_z.transpose();
    const double scale = dense.cwiseAbs().maxCoeff();
    ASSERT_LT((e.output_cov - dense).cwiseAbs().maxCoeff(), 1e-12 * scale) << "scene " << i;
    EXPECT_EQ(e.output_cov, e.output_cov.transpose());
    EXPECT_EQ(e.centroid_cov, (e.output_cov.block<3, 3>(OutputIndex::centroid, OutputIndex::centroid)));
    EXPECT_EQ(e.points_cov, (e.output_cov.block<6, 6>(OutputIndex::point1, OutputIndex::point1)));
    EXPECT_EQ(e.altitude_sigma, std::sqrt(e.output_cov(0, 0)));
  }
}

TEST(Uncertainty, AttitudeConventionIsCameraRotatedByDeltaThetaInNed) {
  // C_vc_true = Exp([δθ]×)·C_vc: a yaw error δ of a nadir camera (δθ = δ·e3) swings the target
  // about the camera's nadir point by δ, clockwise seen from above (north → east).
  const Vec3 p_c(0, 0, -50);
  const Mat3 C = camera_from_ned(0, 0, 0, 0, deg(90));
  const Vec3 P(10, 0, 0), Q(10, 2, 0);
  Vec2 uv1, uv2;
  ASSERT_EQ(project(kK, C * (P - p_c), &uv1), Status::ok);
  ASSERT_EQ(project(kK, C * (Q - p_c), &uv2), Status::ok);
  const EstimateJacobian e = estimate_jacobian(uv1, uv2, kK, C, 2.0, p_c);
  ASSERT_EQ(e.status, Status::ok);
  const Vec3 c = 0.5 * (P + Q);
  // ∂c/∂δθ_D = e3 × (c − p_c) = (−c_E, c_N, 0).
  const Vec3 J_c_yaw = e.J_y_z.block<3, 1>(OutputIndex::centroid, InputIndex::attitude + 2);
  EXPECT_EIGEN_NEAR(J_c_yaw, Vec3(-c.y(), c.x(), 0.0), 1e-9);
  // The finite version: estimating the same pixels with the camera truly rotated by δθ = δ·e3,
  // C_cv_true = C_cv·Exp(−[δθ]×) (so C_vc_true = Exp([δθ]×)·C_vc), moves the fix by δ·e3 × (c − p_c).
  const double delta = 1e-4;
  const Mat3 C_true = C * expm(Vec3(0, 0, -delta));
  ASSERT_EIGEN_NEAR(Mat3(C_true.transpose()), Mat3(expm(Vec3(0, 0, delta)) * C.transpose()), 1e-15);
  const Estimate moved = estimate(uv1, uv2, kK, C_true, 2.0, p_c);
  EXPECT_EIGEN_NEAR(Vec3(moved.centroid_ned - e.centroid_ned), Vec3(Vec3(-c.y(), c.x(), 0) * delta), 1e-7);
}

TEST(Uncertainty, AngleJacobianMatchesTheRotationBuilders) {
  // δθ = Log(C_vc(angles + ε·e_i) · C_cv(angles)) / ε, column i of attitude_jacobian_angles.
  std::mt19937_64 rng(4003);
  for (int k = 0; k < 200; ++k) {
    double a[5] = {test::uniform(rng, -1.2, 1.2), test::uniform(rng, -1.4, 1.4), test::uniform(rng, -3, 3),
                   test::uniform(rng, -3, 3), test::uniform(rng, -0.5, 1.6)};
    const Eigen::Matrix<double, 3, 5> J = attitude_jacobian_angles(a[0], a[1], a[2], a[3], a[4]);
    const Mat3 C0 = camera_from_ned(a[0], a[1], a[2], a[3], a[4], k % 2 ? Mount::paper : Mount::opencv);
    for (int i = 0; i < 5; ++i) {
      const double eps = 1e-6;
      double ap[5], am[5];
      for (int j = 0; j < 5; ++j) ap[j] = am[j] = a[j];
      ap[i] += eps;
      am[i] -= eps;
      const Mat3 Cp = camera_from_ned(ap[0], ap[1], ap[2], ap[3], ap[4], k % 2 ? Mount::paper : Mount::opencv);
      const Mat3 Cm = camera_from_ned(am[0], am[1], am[2], am[3], am[4], k % 2 ? Mount::paper : Mount::opencv);
      const Vec3 num = (logm(Cp.transpose() * C0) - logm(Cm.transpose() * C0)) / (2 * eps);
      ASSERT_EIGEN_NEAR(Vec3(J.col(i)), num, 1e-8) << "angle " << i;
    }
  }
  // A pure yaw error is δθ = (0, 0, δψ).
  EXPECT_EIGEN_NEAR(Vec3(attitude_jacobian_angles(0.1, 0.2, 0.3, 0.4, 0.5).col(2)), Vec3::UnitZ(), 0.0);
  // Positive elevation with a level body, yaw 0: rotation about −east (the axis tilts down).
  EXPECT_EIGEN_NEAR(Vec3(attitude_jacobian_angles(0, 0, 0, 0, 0.3).col(4)), Vec3(0, -1, 0), 1e-15);
}

TEST(Uncertainty, NoNoiseGivesZeroAndBadNoiseIsRejected) {
  const Vec3 p_c(0, 0, -50);
  const Mat3 C = look_at(p_c, Vec3(20, 0, 0));
  const Vec2 uv1(900, 500), uv2(1000, 560);
  const EstimateWithCovariance z = estimate_with_uncertainty(uv1, uv2, kK, C, 3.0, NoiseModel{}, p_c);
  ASSERT_EQ(z.status, Status::ok);
  EXPECT_EQ(z.altitude_sigma, 0.0);
  EXPECT_TRUE(z.centroid_cov.isZero(0.0));
  EXPECT_TRUE(z.points_cov.isZero(0.0));

  NoiseModel bad;
  bad.length_sigma = -1;
  EXPECT_EQ(estimate_with_uncertainty(uv1, uv2, kK, C, 3.0, bad, p_c).status, Status::bad_covariance);
  bad = NoiseModel{};
  bad.attitude_cov(0, 1) = 1e-3;  // asymmetric
  EXPECT_EQ(estimate_with_uncertainty(uv1, uv2, kK, C, 3.0, bad, p_c).status, Status::bad_covariance);
  bad = NoiseModel{};
  bad.pixel1_cov << 1, 2, 2, 1;  // indefinite
  EXPECT_EQ(estimate_with_uncertainty(uv1, uv2, kK, C, 3.0, bad, p_c).status, Status::bad_covariance);
  bad = NoiseModel{};
  bad.camera_cov(2, 2) = NAN;
  const EstimateWithCovariance b = estimate_with_uncertainty(uv1, uv2, kK, C, 3.0, bad, p_c);
  EXPECT_EQ(b.status, Status::bad_covariance);
  EXPECT_TRUE(std::isnan(b.altitude) && std::isnan(b.altitude_sigma) && std::isnan(b.centroid_cov(0, 0)));

  // A failed estimate: its status, NaN covariances.
  const EstimateWithCovariance f =
      estimate_with_uncertainty(uv1, uv1, kK, C, 3.0, NoiseModel::pixels(1.0), p_c);
  EXPECT_EQ(f.status, Status::coincident_points);
  EXPECT_TRUE(std::isnan(f.altitude_sigma) && std::isnan(f.centroid_cov(1, 1)) && std::isnan(f.J_y_z(0, 0)));
}

TEST(Uncertainty, NadirPixelNoiseMatchesTheRuleOfThumb) {
  // docs/design.md, The math: near nadir σ_h/h ≈ √2·σ/ℓ_px with ℓ_px = f·l/h (points symmetric about the centre).
  const Intrinsics K{1000, 1000, 960, 540, {}};
  const Vec3 p_c(0, 0, -50);
  const Mat3 C = camera_from_ned(0, 0, 0, 0, deg(90));
  const double l = 4.0, sigma = 0.7;
  Vec2 uv1, uv2;
  ASSERT_EQ(project(K, C * (Vec3(0, -2, 0) - p_c), &uv1), Status::ok);
  ASSERT_EQ(project(K, C * (Vec3(0, 2, 0) - p_c), &uv2), Status::ok);
  const EstimateWithCovariance e = estimate_with_uncertainty(uv1, uv2, K, C, l, NoiseModel::pixels(sigma), p_c);
  ASSERT_EQ(e.status, Status::ok);
  const double lpx = 1000 * l / 50;
  EXPECT_NEAR(e.altitude_sigma / 50.0, std::sqrt(2.0) * sigma / lpx, 1e-3 * std::sqrt(2.0) * sigma / lpx);
  // Length noise alone: σ_h/h = σ_l/l exactly (h ∝ l).
  NoiseModel m;
  m.length_sigma = 0.04;
  EXPECT_NEAR(estimate_with_uncertainty(uv1, uv2, K, C, l, m, p_c).altitude_sigma, 50.0 * 0.04 / l, 1e-12);
  // Camera position noise moves the target rigidly and leaves h alone.
  m = NoiseModel{};
  m.camera_cov = Vec3(1, 4, 9).asDiagonal();
  const EstimateWithCovariance c = estimate_with_uncertainty(uv1, uv2, K, C, l, m, p_c);
  EXPECT_EQ(c.altitude_sigma, 0.0);
  EXPECT_EIGEN_NEAR(c.centroid_cov, m.camera_cov, 1e-15);
}

namespace {

struct MonteCarloResult {
  double sigma_ratio;  ///< predicted σ_h / sample σ_h
  double mean_nees;    ///< of the centroid
  double band_lo, band_hi;  ///< the mean NEES's 99.9 % band (two-sided) for a right model
  double frac_in_95;   ///< fraction of draws with NEES below χ²₃(0.95) = 7.815
};

/// N draws of the full noise model at a camera `off_nadir` from the vertical, 50 m up, looking at
/// a 4 m target. `predict` may differ from the simulated `noise` (to check the test can fail).
MonteCarloResult monte_carlo(double off_nadir, const Intrinsics& K, int N, std::uint64_t seed,
                             const NoiseModel& noise, const NoiseModel& predict) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  const Vec3 p_c(0, 0, -50);
  const double yaw = 0.7;
  const Vec3 c_true = p_c + Vec3(std::cos(yaw), std::sin(yaw), 0) * 50 * std::tan(off_nadir) + Vec3(0, 0, 50);
  const Mat3 C_true = look_at(p_c, c_true, deg(2), deg(-3));
  const double l = 4.0;
  const Vec3 dir(std::cos(1.1), std::sin(1.1), 0);
  const Vec3 P = c_true + 0.5 * l * dir, Q = c_true - 0.5 * l * dir;
  Vec2 uv1, uv2;
  EXPECT_EQ(project(K, C_true * (P - p_c), &uv1), Status::ok);
  EXPECT_EQ(project(K, C_true * (Q - p_c), &uv2), Status::ok);
  const EstimateWithCovariance nominal = estimate_with_uncertainty(uv1, uv2, K, C_true, l, predict, p_c);
  EXPECT_EQ(nominal.status, Status::ok);
  const Eigen::LLT<Mat2> L1(noise.pixel1_cov), L2(noise.pixel2_cov);
  const Eigen::LLT<Mat3> La(noise.attitude_cov), Lc(noise.camera_cov);
  double sum = 0, sum2 = 0, nees = 0;
  int in95 = 0;
  for (int i = 0; i < N; ++i) {
    const Vec2 n1 = L1.matrixL() * Vec2(g(rng), g(rng));
    const Vec2 n2 = L2.matrixL() * Vec2(g(rng), g(rng));
    const Vec3 dth = La.matrixL() * Vec3(g(rng), g(rng), g(rng));
    const Vec3 dpc = Lc.matrixL() * Vec3(g(rng), g(rng), g(rng));
    const double dl = noise.length_sigma * g(rng);
    // Measured attitude: C_vc_true = Exp([δθ]×)·C_vc_meas.
    const Mat3 C_meas = C_true * expm(dth);
    const EstimateWithCovariance e =
        estimate_with_uncertainty(uv1 + n1, uv2 + n2, K, C_meas, l + dl, predict, p_c + dpc);
    EXPECT_EQ(e.status, Status::ok);
    sum += e.altitude;
    sum2 += e.altitude * e.altitude;
    const Vec3 err = e.centroid_ned - c_true;
    const double q = err.dot(e.centroid_cov.ldlt().solve(err));
    nees += q;
    in95 += q <= 7.815;
  }
  const double mean = sum / N;
  const double sd = std::sqrt((sum2 - N * mean * mean) / (N - 1));
  MonteCarloResult r;
  r.sigma_ratio = nominal.altitude_sigma / sd;
  r.mean_nees = nees / N;
  // 99.9 %, not 95 %: MonteCarloSigmaAndNees tests 8 configurations, and a 95 % band fails one of
  // them a third of the time for a right model (it did, once the sampling order changed with the
  // compiler: argument evaluation order). A missing noise source is over 100σ out (the test below).
  r.band_lo = chi2_quantile(3.0 * N, -3.290527) / N;
  r.band_hi = chi2_quantile(3.0 * N, 3.290527) / N;
  r.frac_in_95 = double(in95) / N;
  return r;
}

NoiseModel realistic_noise() {
  NoiseModel m;
  m.pixel1_cov << 0.8, 0.2, 0.2, 0.5;  // px², correlated
  m.pixel2_cov = NoiseModel::pixels(1.0).pixel2_cov;
  m.attitude_cov = attitude_cov_from_angles(deg(2), deg(-3), 0.7, 0.0, deg(45),
                                            (Eigen::Matrix<double, 5, 1>() << deg(0.2), deg(0.2), deg(0.5),
                                             deg(0.1), deg(0.1)).finished());
  m.length_sigma = 0.04;
  m.camera_cov = Vec3(0.3 * 0.3, 0.3 * 0.3, 0.5 * 0.5).asDiagonal();
  return m;
}

}  // namespace

TEST(Uncertainty, MonteCarloSigmaAndNeesFromNadirTo60Degrees) {
  const NoiseModel m = realistic_noise();
  const int N = 20000;
  std::uint64_t seed = 5000;
  for (const Intrinsics& K : {kK, kKd}) {
    for (double off : {0.0, 20.0, 40.0, 60.0}) {
      const MonteCarloResult r = monte_carlo(deg(off), K, N, ++seed, m, m);
      std::printf("[uncertainty] %s off-nadir %4.0f deg: sigma_h predicted/sample = %.4f, "
                  "centroid NEES = %.4f (99.9%% band [%.4f, %.4f]), P(NEES <= chi2_3(95%%)) = %.4f\n",
                  K.has_distortion() ? "distorted  " : "undistorted", off, r.sigma_ratio, r.mean_nees,
                  r.band_lo, r.band_hi, r.frac_in_95);
      EXPECT_GT(r.sigma_ratio, 0.9) << off;
      EXPECT_LT(r.sigma_ratio, 1.1) << off;
      EXPECT_GT(r.mean_nees, r.band_lo) << off;
      EXPECT_LT(r.mean_nees, r.band_hi) << off;
    }
  }
}

TEST(Uncertainty, MonteCarloDetectsAMissingNoiseSource) {
  // The same check with the attitude noise left out of the prediction must fail: the test can.
  const NoiseModel m = realistic_noise();
  NoiseModel blind = m;
  blind.attitude_cov.setZero();
  const MonteCarloResult r = monte_carlo(deg(40), kK, 20000, 77, m, blind);
  std::printf("[uncertainty] attitude noise omitted from the prediction at 40 deg: sigma ratio %.4f, "
              "NEES %.3f (band [%.4f, %.4f])\n", r.sigma_ratio, r.mean_nees, r.band_lo, r.band_hi);
  EXPECT_GT(r.mean_nees, r.band_hi);
}

TEST(Uncertainty, StatusNamesIncludeTheNewOnes) {
  std::set<std::string> names;
  for (int i = 0; i <= static_cast<int>(Status::marker_not_found); ++i) {
    names.insert(to_string(static_cast<Status>(i)));
    EXPECT_STRNE(describe(static_cast<Status>(i)), "unknown status");
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(Status::marker_not_found) + 1);
  EXPECT_STREQ(to_string(Status::bad_covariance), "bad_covariance");
  EXPECT_STREQ(to_string(Status::telemetry_gap), "telemetry_gap");
  EXPECT_STREQ(to_string(Status::marker_not_found), "marker_not_found");
  EXPECT_STREQ(to_string(static_cast<Status>(static_cast<int>(Status::marker_not_found) + 1)), "unknown");
}
