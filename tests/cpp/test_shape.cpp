// estimate_shape() (shape.hpp): N ≥ 2 points of a known shape. Oracles: target points in NED
// projected by OpenCV's camera model (pinhole_oracle.hpp, itself checked against cv::projectPoints
// in test_oracle.cpp; this suite builds without OpenCV) at seeded random poses; estimate() and
// estimate_with_uncertainty() for two points; Monte Carlo for the covariance and the χ²
// calibration; published χ² quantiles for chi2_upper_tail().
#include <Eigen/Cholesky>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "pinhole_oracle.hpp"
#include "eigen_gtest.hpp"
#include "relalt/estimator.hpp"

using namespace relalt;
using relalt::test::project;

// Every heap allocation of this program is counted while g_count is set: malloc itself is
// replaced (Eigen allocates with malloc, not operator new). Not under ASan, which owns malloc
// (RELALT_TEST_SANITIZED: tests/cpp/CMakeLists.txt).
#ifndef RELALT_TEST_SANITIZED
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
namespace {
thread_local bool g_count = false;
thread_local long g_mallocs = 0;
}  // namespace
extern "C" void* malloc(std::size_t n) {
  if (g_count) ++g_mallocs;
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) {
  if (g_count) ++g_mallocs;
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) {
  if (g_count) ++g_mallocs;
  return __libc_realloc(p, n);
}
#endif

namespace {

const Intrinsics kK{1000, 1002, 639.5, 479.5, {}};
const Intrinsics kBarrel{1000, 1002, 639.5, 479.5, {-0.05, 0.01, 1e-4, -2e-4, 0.0}};

/// A seeded scene: camera, plane and N shape points (plane coordinates and NED), pixels by the oracle.
struct Scene {
  Mat3 C_cv;
  Vec3 p_c, n_ned;
  double h;
  std::vector<Vec2> shape2d;
  std::vector<Vec3> X_ned;
  std::vector<Vec2> px;
};

Mat3 random_rotation_looking_at(std::mt19937_64& rng, const Vec3& axis_ned) {
  // Camera axes in NED by a second construction (not frames.hpp): z along the axis, x random ⊥.
  std::normal_distribution<double> g(0.0, 1.0);
  const Vec3 z = axis_ned.normalized();
  Vec3 x(g(rng), g(rng), g(rng));
  x = (x - x.dot(z) * z).normalized();
  const Vec3 y = z.cross(x);
  Mat3 C_vc;
  C_vc.col(0) = x;
  C_vc.col(1) = y;
  C_vc.col(2) = z;
  return C_vc.transpose();
}

Scene make_scene(std::mt19937_64& rng, int n, const Intrinsics& K, bool tilted_plane = true,
                 double max_tilt = 1.0) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  for (;;) {
    Scene s;
    s.h = std::exp(std::log(2.0) + u(rng) * std::log(300.0 / 2.0));
    s.p_c = Vec3(200 * (u(rng) - 0.5), 200 * (u(rng) - 0.5), -s.h - 50 * u(rng));
    s.n_ned = Vec3::UnitZ();
    if (tilted_plane && u(rng) < 0.5) s.n_ned = (Vec3::UnitZ() + 0.35 * Vec3(g(rng), g(rng), 0)).normalized();
    // The optical axis within max_tilt of the normal, aimed at a ground point G.
    const Vec3 off = max_tilt * Vec3(g(rng), g(rng), g(rng)) / 2.0;
    const Vec3 axis = (s.n_ned + off - off.dot(s.n_ned) * s.n_ned).normalized();
    if (!(axis.dot(s.n_ned) > 0.3)) continue;
    s.C_cv = random_rotation_looking_at(rng, axis);
    const Vec3 G = s.p_c + axis * (s.h / axis.dot(s.n_ned));
    const Vec3 e1 = (Vec3::UnitX() - Vec3::UnitX().dot(s.n_ned) * s.n_ned).normalized();
    const Vec3 e2 = s.n_ned.cross(e1);
    const double R = s.h * 0.3 * (0.05 + u(rng));
    bool ok = true;
    for (int i = 0; i < n && ok; ++i) {
      const Vec2 q(R * (u(rng) - 0.5), R * (u(rng) - 0.5));
      const Vec3 X = G + q.x() * e1 + q.y() * e2;
      const Vec3 Xc = s.C_cv * (X - s.p_c);
      ok = Xc.z() > 0.2 * s.h && (s.n_ned.dot(X - s.p_c) - s.h) < 1e-9 * s.h;
      s.shape2d.push_back(q);
      s.X_ned.push_back(X);
      s.px.push_back(project(K, s.C_cv, s.p_c, X));
      if (K.has_distortion()) ok = ok && std::abs(s.px.back().x() - K.cx) < 700 && std::abs(s.px.back().y() - K.cy) < 600;
    }
    if (ok) return s;
  }
}

double max_point_error(const ShapeEstimate& e, const Scene& s) {
  double m = 0.0;
  for (std::size_t i = 0; i < s.X_ned.size(); ++i)
    m = std::max(m, (e.points_ned.row(static_cast<Eigen::Index>(i)).transpose() - s.X_ned[i]).norm());
  return m;
}

TEST(Shape, MatchesTheProjectionOracleAtRandomPosesForNFrom2To8) {
  std::mt19937_64 rng(20261216);
  double worst_h = 0.0, worst_p = 0.0, worst_rms = 0.0;
  int count = 0;
  for (int trial = 0; trial < 10500; ++trial) {
    const int n = 2 + trial % 7;
    const Intrinsics& K = trial % 5 == 4 ? kBarrel : kK;
    const Scene s = make_scene(rng, n, K);
    const KnownShape shape = KnownShape::from_points(s.shape2d.data(), n);
    ShapeOptions opt;
    opt.noise = ShapeNoise::pixels(0.5);
    const ShapeEstimate e = estimate_shape(s.px.data(), n, K, s.C_cv, shape, s.p_c, s.n_ned, opt);
    ASSERT_EQ(e.status, Status::ok) << "trial " << trial;
    ASSERT_EQ(e.n_pairs, n * (n - 1) / 2);
    worst_h = std::max(worst_h, std::abs(e.altitude - s.h) / s.h);
    worst_p = std::max(worst_p, max_point_error(e, s) / s.h);
    worst_rms = std::max(worst_rms, e.rms_relative_residual);
    Vec3 c = Vec3::Zero();
    for (const Vec3& X : s.X_ned) c += X / n;
    EXPECT_LE((e.centroid_ned - c).norm(), 1e-9 * s.h);
    EXPECT_LE(e.chi2, 1e-6) << "exact pixels are consistent";
    ++count;
  }
  std::printf("[shape] %d poses, N = 2..8: max |dh|/h %.2e, max |dP|/h %.2e, max rms residual %.2e\n",
              count, worst_h, worst_p, worst_rms);
  EXPECT_LE(worst_h, 1e-9);
  EXPECT_LE(worst_p, 1e-9);
}

TEST(Shape, TwoPointsAreEstimateBitForBit) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    const Intrinsics& K = trial % 2 ? kBarrel : kK;
    const Scene s = make_scene(rng, 2, K);
    const double l = (s.shape2d[0] - s.shape2d[1]).norm();
    const Estimate ref = estimate(s.px[0], s.px[1], K, s.C_cv, l, s.p_c, s.n_ned);
    const ShapeEstimate e = estimate_shape(s.px.data(), 2, K, s.C_cv, KnownShape::from_points(s.shape2d.data(), 2),
                                           s.p_c, s.n_ned);
    ASSERT_EQ(e.status, Status::ok);
    EXPECT_EQ(e.altitude, ref.altitude);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_EQ(e.points_ned(i, j), ref.points_ned(i, j));
    for (int j = 0; j < 3; ++j) EXPECT_EQ(e.centroid_ned(j), ref.centroid_ned(j));
    EXPECT_EQ(e.dof, 0);
    EXPECT_EQ(e.p_value, 1.0);
  }
}

TEST(Shape, TwoPointCovarianceIsEstimateWithUncertainty) {
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 500; ++trial) {
    const Intrinsics& K = trial % 2 ? kBarrel : kK;
    const Scene s = make_scene(rng, 2, K);
    const double l = (s.shape2d[0] - s.shape2d[1]).norm();
    NoiseModel nm;
    nm.pixel1_cov << 0.3, 0.05, 0.05, 0.2;
    nm.pixel2_cov << 0.5, -0.1, -0.1, 0.4;
    nm.attitude_cov = Vec3(1e-5, 2e-5, 4e-5).asDiagonal();
    nm.length_sigma = 0.01 * l;
    nm.camera_cov = Vec3(0.1, 0.2, 0.3).asDiagonal();
    const EstimateWithCovariance ref = estimate_with_uncertainty(s.px[0], s.px[1], K, s.C_cv, l, nm, s.p_c, s.n_ned);
    ShapeOptions opt;
    opt.noise.pixel_cov[0] = nm.pixel1_cov;
    opt.noise.pixel_cov[1] = nm.pixel2_cov;
    opt.noise.attitude_cov = nm.attitude_cov;
    opt.noise.length_sigma = nm.length_sigma;
    opt.noise.camera_cov = nm.camera_cov;
    const ShapeEstimate e = estimate_shape(s.px.data(), 2, K, s.C_cv, KnownShape::from_points(s.shape2d.data(), 2),
                                           s.p_c, s.n_ned, opt);
    ASSERT_EQ(e.status, Status::ok);
    // Layouts: shape [h | P | Q | c] (10), uncertainty [h | λ1 λ2 | P | Q | c] (12).
    const int map[10] = {0, 3, 4, 5, 6, 7, 8, 9, 10, 11};
    const double scale = ref.output_cov.cwiseAbs().maxCoeff();
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 10; ++j) EXPECT_NEAR(e.output_cov(i, j), ref.output_cov(map[i], map[j]), 1e-9 * scale);
    EXPECT_NEAR(e.altitude_sigma, ref.altitude_sigma, 1e-9 * ref.altitude_sigma);
  }
}

/// C_cv of an attitude estimate whose error is δθ (uncertainty.hpp: C_vc_true = Exp([δθ]×) C_vc).
Mat3 perturbed(const Mat3& C_cv_true, const Vec3& dth) {
  const double a = dth.norm();
  const Mat3 E = a > 0 ? Mat3(Eigen::AngleAxisd(a, dth / a).toRotationMatrix()) : Mat3::Identity();
  return C_cv_true * E;  // C_vc = Eᵀ C_vc_true
}

struct MonteCarlo {
  double sigma_ratio, mean_chi2, frac_p05, centroid_ratio[3];
  int dof;
};

/// Noisy pixels, attitude, lengths and camera position drawn from exactly the model of `noise`.
/// as_points: the shape keeps its points (planar: the test runs on the 2N − 3 planar directions);
/// else its distances are independent measurements, each with its own noise.
MonteCarlo monte_carlo(const Scene& s, const KnownShape& shape, const ShapeNoise& noise, int trials, unsigned seed,
                       bool as_points = false) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = static_cast<int>(s.px.size());
  ShapeOptions opt;
  opt.noise = noise;
  const ShapeEstimate at_truth = estimate_shape(s.px.data(), n, kK, s.C_cv, shape, s.p_c, s.n_ned, opt);
  EXPECT_EQ(at_truth.status, Status::ok);
  const Eigen::LLT<Mat3> La(noise.attitude_cov + 1e-30 * Mat3::Identity());
  const Eigen::LLT<Mat3> Lc(noise.camera_cov + 1e-30 * Mat3::Identity());
  std::vector<double> hs;
  std::vector<Vec3> cs;
  double chi2_sum = 0.0;
  int p05 = 0, dof = -1;
  for (int t = 0; t < trials; ++t) {
    std::vector<Vec2> px = s.px;
    for (int i = 0; i < n; ++i) {
      const Eigen::LLT<Mat2> L(noise.pixel_cov[static_cast<std::size_t>(i)]);
      px[static_cast<std::size_t>(i)] += Mat2(L.matrixL()) * Vec2(g(rng), g(rng));
    }
    const Vec3 dth = Mat3(La.matrixL()) * Vec3(g(rng), g(rng), g(rng));
    const Vec3 dpc = Mat3(Lc.matrixL()) * Vec3(g(rng), g(rng), g(rng));
    KnownShape noisy = shape;
    const double scale = 1.0 + noise.scale_sigma * g(rng);
    for (int k = 0; k < shape.n_pairs; ++k)
      noisy.pairs[static_cast<std::size_t>(k)].length = shape.pairs[static_cast<std::size_t>(k)].length * scale +
                                                        noise.length_sigma * g(rng);
    noisy.has_points = as_points;
    const ShapeEstimate e = estimate_shape(px.data(), n, kK, perturbed(s.C_cv, dth), noisy, s.p_c + dpc, s.n_ned, opt);
    EXPECT_EQ(e.status, Status::ok);
    hs.push_back(e.altitude);
    cs.push_back(e.centroid_ned);
    chi2_sum += e.chi2;
    p05 += e.p_value < 0.05;
    dof = e.dof;
  }
  double mh = 0, vh = 0;
  Vec3 mc = Vec3::Zero(), vc = Vec3::Zero();
  for (double h : hs) mh += h / trials;
  for (const Vec3& c : cs) mc += c / trials;
  for (double h : hs) vh += (h - mh) * (h - mh) / (trials - 1);
  for (const Vec3& c : cs) vc += (c - mc).cwiseAbs2() / (trials - 1);
  MonteCarlo r{};
  r.sigma_ratio = std::sqrt(vh) / at_truth.altitude_sigma;
  for (int j = 0; j < 3; ++j) r.centroid_ratio[j] = std::sqrt(vc(j) / at_truth.centroid_cov(j, j));
  r.mean_chi2 = chi2_sum / trials;
  r.frac_p05 = static_cast<double>(p05) / trials;
  r.dof = dof;
  return r;
}

ShapeNoise full_noise(double pixel_sigma) {
  ShapeNoise m = ShapeNoise::pixels(pixel_sigma);
  const double deg = 3.14159265358979323846 / 180.0;
  m.attitude_cov = Vec3(0.3 * deg, 0.3 * deg, 1.0 * deg).cwiseAbs2().asDiagonal();
  m.length_sigma = 0.002;
  m.scale_sigma = 0.003;
  m.camera_cov = Vec3(0.5, 0.5, 0.2).cwiseAbs2().asDiagonal();
  return m;
}

/// N points around a circle of radius 0.15 h (~150 px), jittered: every pair ≳ 60 px apart, so the
/// first-order model holds (the χ² is first order: on points only a few σ apart the bias of
/// ‖Δ‖ under noise, σ²/(2‖Δ‖), would inflate it).
Scene polygon_scene(std::mt19937_64& rng, int n) {
  Scene s = make_scene(rng, 0, kK, true, 0.6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3 axis = s.C_cv.transpose().col(2);
  const Vec3 G = s.p_c + axis * (s.h / axis.dot(s.n_ned));
  const Vec3 e1 = (Vec3::UnitX() - Vec3::UnitX().dot(s.n_ned) * s.n_ned).normalized();
  const Vec3 e2 = s.n_ned.cross(e1);
  for (int i = 0; i < n; ++i) {
    const double t = 2 * 3.14159265358979323846 * (i + 0.2 * u(rng)) / n, r = 0.15 * s.h * (1 + 0.2 * u(rng));
    const Vec2 q(r * std::cos(t), r * std::sin(t));
    const Vec3 X = G + q.x() * e1 + q.y() * e2;
    s.shape2d.push_back(q);
    s.X_ned.push_back(X);
    s.px.push_back(project(kK, s.C_cv, s.p_c, X));
  }
  return s;
}

TEST(Shape, CovarianceAndChiSquareMatchMonteCarlo) {
  std::mt19937_64 rng(11);
  for (const bool as_points : {false, true}) {
    for (int n : {3, 4, 6, 8}) {
      const Scene s = polygon_scene(rng, n);
      const KnownShape shape = KnownShape::from_points(s.shape2d.data(), n);
      ShapeNoise noise = full_noise(0.7);
      if (as_points) noise.length_sigma = 0.0;  // a planar shape: only a common scale error
      const MonteCarlo mc = monte_carlo(s, shape, noise, test::mc_trials(4000), 100 + n, as_points);
      std::printf("[shape] N = %d %s, h = %.1f m: sigma_h MC/predicted %.3f, centroid %.3f %.3f %.3f, "
                  "mean chi2 %.3f (dof %d), P(p < 0.05) %.3f\n", n, as_points ? "points   " : "distances", s.h,
                  mc.sigma_ratio, mc.centroid_ratio[0], mc.centroid_ratio[1], mc.centroid_ratio[2], mc.mean_chi2,
                  mc.dof, mc.frac_p05);
      EXPECT_EQ(mc.dof, as_points ? 2 * n - 4 : n * (n - 1) / 2 - 1);
      EXPECT_NEAR(mc.sigma_ratio, 1.0, test::mc_band(0.1));
      for (double c : mc.centroid_ratio) EXPECT_NEAR(c, 1.0, test::mc_band(0.1));
      EXPECT_NEAR(mc.mean_chi2 / mc.dof, 1.0, test::mc_band(0.08));
      EXPECT_NEAR(mc.frac_p05, 0.05, test::mc_band(0.015));
    }
  }
}

/// A 4.5 × 1.8 m car ~180 × 70 px (a 5 % error of its width is ~3.5 px), within 45° of nadir, σ 0.3 px, attitude σ 0.2°.
struct Detect {
  Scene s;
  KnownShape shape;
  ShapeOptions opt;
};
Detect car_scene(unsigned seed) {
  std::mt19937_64 rng(seed);
  Detect d;
  // Within 45° of nadir (at grazing views the car's width shrinks to a few pixels).
  do d.s = make_scene(rng, 0, kK, false, 0.6);
  while (d.s.C_cv.transpose().col(2).z() < std::cos(3.14159265358979323846 / 4));
  // Car corners around the aim point in the plane, recomputed with fixed dimensions.
  const Mat3 C_vc = d.s.C_cv.transpose();
  const Vec3 axis = C_vc.col(2);
  const Vec3 G = d.s.p_c + axis * (d.s.h / axis.dot(d.s.n_ned));
  const double sc = d.s.h / 25.0;  // the car ~180 px long, ~70 px wide at any height
  const Vec2 corners[4] = {Vec2(0, 0), Vec2(4.5 * sc, 0), Vec2(4.5 * sc, 1.8 * sc), Vec2(0, 1.8 * sc)};
  for (const Vec2& q : corners) {
    const Vec3 X = G + Vec3(q.x(), q.y(), 0);
    d.s.shape2d.push_back(q);
    d.s.X_ned.push_back(X);
    d.s.px.push_back(project(kK, d.s.C_cv, d.s.p_c, X));
  }
  d.shape = KnownShape::from_points(d.s.shape2d.data(), 4);
  d.opt.noise = ShapeNoise::pixels(0.3);
  d.opt.noise.attitude_cov = Mat3::Identity() * std::pow(0.2 * 3.14159265358979323846 / 180.0, 2);
  return d;
}

TEST(Shape, ChiSquareFlagsAWrongLengthAndASwappedCorner) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    Detect d = car_scene(seed);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 0.3);
    std::vector<Vec2> px = d.s.px;
    for (Vec2& p : px) p += Vec2(g(rng), g(rng));
    const ShapeEstimate good = estimate_shape(px.data(), 4, kK, d.s.C_cv, d.shape, d.s.p_c, d.s.n_ned, d.opt);
    ASSERT_EQ(good.status, Status::ok);
    EXPECT_GT(good.p_value, 1e-4) << "seed " << seed;
    // The width 5 % wrong.
    std::vector<Vec2> wrong = d.s.shape2d;
    wrong[2].y() *= 1.05;
    wrong[3].y() *= 1.05;
    const ShapeEstimate bad_l = estimate_shape(px.data(), 4, kK, d.s.C_cv, KnownShape::from_points(wrong.data(), 4),
                                               d.s.p_c, d.s.n_ned, d.opt);
    EXPECT_LT(bad_l.p_value, 1e-4) << "seed " << seed << " chi2 " << bad_l.chi2;
    // Two corners swapped.
    std::vector<Vec2> sw = px;
    std::swap(sw[1], sw[2]);
    const ShapeEstimate bad_c = estimate_shape(sw.data(), 4, kK, d.s.C_cv, d.shape, d.s.p_c, d.s.n_ned, d.opt);
    EXPECT_LT(bad_c.p_value, 1e-6) << "seed " << seed;
    // The gate.
    ShapeOptions gated = d.opt;
    gated.min_p_value = 1e-3;
    const ShapeEstimate rejected = estimate_shape(sw.data(), 4, kK, d.s.C_cv, d.shape, d.s.p_c, d.s.n_ned, gated);
    EXPECT_EQ(rejected.status, Status::inconsistent_shape);
    EXPECT_TRUE(std::isnan(rejected.altitude));
    EXPECT_TRUE(rejected.points_ned.array().isNaN().all());
    EXPECT_EQ(rejected.chi2, bad_c.chi2);
    EXPECT_EQ(estimate_shape(px.data(), 4, kK, d.s.C_cv, d.shape, d.s.p_c, d.s.n_ned, gated).status, Status::ok);
  }
}

TEST(Shape, ChiSquareFlagsABadAttitudeOnAnObliqueView) {
  // A car 4.5 × 1.8 m, 40 m below, seen 50° off nadir looking north (perspective foreshortens
  // its length against its width by ~tan(50°) per radian of pitch error), σ 0.3 px, 0.2° declared.
  const double deg = 3.14159265358979323846 / 180.0;
  const Mat3 C_cv = camera_from_ned(0.0, -40 * deg, 0.0, 0.0, 10 * deg);  // depression 50° (pitch + mount)
  const Vec3 axis = C_cv.transpose().col(2);
  ASSERT_NEAR(std::acos(axis.z()), 40 * deg, 1e-9);  // 40° off nadir
  const Vec3 p_c(0, 0, -40), G = p_c + axis * (40 / axis.z());
  const Vec2 corners[4] = {Vec2(-2.25, -0.9), Vec2(2.25, -0.9), Vec2(2.25, 0.9), Vec2(-2.25, 0.9)};
  std::vector<Vec2> px;
  for (const Vec2& q : corners) px.push_back(project(kK, C_cv, p_c, G + Vec3(q.x(), q.y(), 0)));
  ShapeOptions opt;
  opt.noise = ShapeNoise::pixels(0.3);
  opt.noise.attitude_cov = Mat3::Identity() * std::pow(0.2 * deg, 2);
  const KnownShape car = KnownShape::from_points(corners, 4);
  std::printf("[shape] car 40 m below, 40 deg off nadir: p-value against a pitch error of");
  double p_prev = 1.0;
  for (double err : {0.0, 1.0, 2.0, 4.0, 8.0}) {
    const Mat3 C_est = perturbed(C_cv, C_cv.transpose().col(0) * (err * deg));  // about the camera's x axis
    const ShapeEstimate e = estimate_shape(px.data(), 4, kK, C_est, car, p_c, Vec3::UnitZ(), opt);
    ASSERT_EQ(e.status, Status::ok);
    std::printf(" %.0f deg: %.2g (h %+.2f %%)%s", err, e.p_value, 100 * (e.altitude / 40 - 1), err < 8 ? "," : "\n");
    EXPECT_LE(e.p_value, p_prev + 1e-12);  // more error, less consistent
    p_prev = e.p_value;
    if (err == 0.0) {
      EXPECT_GT(e.p_value, 0.99);
    }
    if (err >= 4.0) {
      EXPECT_LT(e.p_value, 1e-3);
    }
  }
}

TEST(Shape, ChiSquareUpperTailAtPublishedQuantiles) {
  // 95 % and 99.9 % quantiles of χ²_k (Abramowitz & Stegun table 26.8; NIST handbook).
  struct Q { int k; double x, p; };
  const Q table[] = {{1, 3.841458820694124, 0.05},  {2, 5.991464547107979, 0.05},  {3, 7.814727903251178, 0.05},
                     {5, 11.070497693516351, 0.05}, {10, 18.307038053275146, 0.05}, {27, 40.11327206941, 0.05},
                     {1, 10.827566170662733, 1e-3}, {4, 18.46682695290317, 1e-3},  {9, 27.877164871763665, 1e-3}};
  for (const Q& q : table) EXPECT_NEAR(chi2_upper_tail(q.x, q.k), q.p, 1e-9 * (1 + 1 / q.p) * q.p) << q.k;
  EXPECT_EQ(chi2_upper_tail(0.0, 3), 1.0);
  EXPECT_EQ(chi2_upper_tail(5.0, 0), 1.0);
  EXPECT_EQ(chi2_upper_tail(1e6, 27), 0.0);
  EXPECT_EQ(chi2_upper_tail(INFINITY, 3), 0.0);
}

TEST(Shape, BadInputGivesItsStatus) {
  std::mt19937_64 rng(3);
  const Scene s = make_scene(rng, 4, kK);
  const KnownShape sq = KnownShape::from_points(s.shape2d.data(), 4);
  auto run = [&](const std::vector<Vec2>& px, const KnownShape& shape, const ShapeOptions& o = {}) {
    const ShapeEstimate e = estimate_shape(px.data(), static_cast<int>(px.size()), kK, s.C_cv, shape, s.p_c, s.n_ned, o);
    if (e.status != Status::ok) {
      EXPECT_TRUE(std::isnan(e.altitude) && std::isnan(e.altitude_sigma) && e.centroid_ned.array().isNaN().all());
      EXPECT_TRUE(e.points_ned.array().isNaN().all());
    }
    return e.status;
  };
  EXPECT_EQ(run(s.px, sq), Status::ok);
  EXPECT_EQ(run({s.px[0]}, KnownShape::from_points(s.shape2d.data(), 1)), Status::too_few_points);
  EXPECT_EQ(run({}, sq), Status::too_few_points);
  std::vector<Vec2> nine(9, s.px[0]);
  EXPECT_EQ(run(nine, sq), Status::too_few_points);
  EXPECT_EQ(run({s.px[0], s.px[1], s.px[2]}, sq), Status::bad_shape);  // 3 pixels, 4 shape points
  std::vector<Vec2> dup = s.px;
  dup[2] = dup[0];
  EXPECT_EQ(run(dup, sq), Status::coincident_points);
  const Vec2 line[4] = {Vec2(0, 0), Vec2(1, 1), Vec2(2, 2), Vec2(3.5, 3.5)};
  EXPECT_EQ(run(s.px, KnownShape::from_points(line, 4)), Status::degenerate_shape);
  const Vec2 same[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 0), Vec2(0, 1)};
  EXPECT_EQ(run(s.px, KnownShape::from_points(same, 4)), Status::degenerate_shape);
  const ShapePair self[2] = {{0, 0, 1.0}, {1, 2, 1.0}};
  EXPECT_EQ(run({s.px[0], s.px[1], s.px[2]}, KnownShape::from_pairs(self, 2, 3)), Status::bad_shape);
  const ShapePair out_of_range[2] = {{0, 1, 1.0}, {1, 3, 1.0}};
  EXPECT_EQ(run({s.px[0], s.px[1], s.px[2]}, KnownShape::from_pairs(out_of_range, 2, 3)), Status::bad_shape);
  const ShapePair repeated[3] = {{0, 1, 1.0}, {1, 2, 1.0}, {1, 0, 1.0}};
  EXPECT_EQ(run({s.px[0], s.px[1], s.px[2]}, KnownShape::from_pairs(repeated, 3, 3)), Status::bad_shape);
  const ShapePair unused[1] = {{0, 1, 1.0}};
  EXPECT_EQ(run({s.px[0], s.px[1], s.px[2]}, KnownShape::from_pairs(unused, 1, 3)), Status::bad_shape);
  EXPECT_EQ(run({s.px[0], s.px[1], s.px[2]}, KnownShape::from_pairs(unused, 0, 3)), Status::bad_shape);
  const ShapePair neg[2] = {{0, 1, -1.0}, {1, 2, 1.0}};
  EXPECT_EQ(run({s.px[0], s.px[1], s.px[2]}, KnownShape::from_pairs(neg, 2, 3)), Status::bad_length);
  const ShapePair inf[2] = {{0, 1, INFINITY}, {1, 2, 1.0}};
  EXPECT_EQ(run({s.px[0], s.px[1], s.px[2]}, KnownShape::from_pairs(inf, 2, 3)), Status::non_finite_input);
  std::vector<Vec2> nan = s.px;
  nan[3].x() = NAN;
  EXPECT_EQ(run(nan, sq), Status::non_finite_input);
  ShapeOptions bad_cov;
  bad_cov.noise.pixel_cov[1] << 1, 2, 2, 1;  // indefinite
  EXPECT_EQ(run(s.px, sq, bad_cov), Status::bad_covariance);
  ShapeOptions bad_sigma;
  bad_sigma.noise.scale_sigma = -0.1;
  EXPECT_EQ(run(s.px, sq, bad_sigma), Status::bad_covariance);
  // A ray above the horizon: a point far above the image.
  std::vector<Vec2> sky = s.px;
  sky[1] = Vec2(639.5, -1e7);
  const Status st = run(sky, sq);
  EXPECT_TRUE(st == Status::ray_above_horizon) << to_string(st);
  EXPECT_EQ(estimate_shape(nullptr, 4, kK, s.C_cv, sq).status, Status::too_few_points);
  // Pose checks come from estimate()'s.
  EXPECT_EQ(estimate_shape(s.px.data(), 4, kK, 2.0 * s.C_cv, sq, s.p_c, s.n_ned).status, Status::bad_rotation);
  EXPECT_EQ(estimate_shape(s.px.data(), 4, Intrinsics{}, s.C_cv, sq, s.p_c, s.n_ned).status, Status::bad_intrinsics);
  EXPECT_EQ(estimate_shape(s.px.data(), 4, kK, s.C_cv, sq, s.p_c, Vec3::Zero()).status, Status::bad_plane_normal);
}

#ifndef RELALT_TEST_SANITIZED  // ASan owns malloc: this test exists in the other builds only
TEST(Shape, NoHeapAllocation) {
  std::mt19937_64 rng(5);
  const Scene s = make_scene(rng, 8, kBarrel);
  const KnownShape shape = KnownShape::from_points(s.shape2d.data(), 8);
  ShapeOptions opt;
  opt.noise = full_noise(0.5);
  g_mallocs = 0;
  g_count = true;
  const ShapeEstimate e = estimate_shape(s.px.data(), 8, kBarrel, s.C_cv, shape, s.p_c, s.n_ned, opt);
  const ShapeEstimate f = estimate_shape(s.px.data(), 3, kBarrel, s.C_cv, shape, s.p_c, s.n_ned, opt);
  g_count = false;
  EXPECT_EQ(e.status, Status::ok);
  EXPECT_EQ(f.status, Status::bad_shape);
  EXPECT_EQ(g_mallocs, 0);
  // The counter works: a vector allocates.
  g_count = true;
  std::vector<double> v(100);
  g_count = false;
  EXPECT_GE(g_mallocs, 1);
}
#endif

}  // namespace
