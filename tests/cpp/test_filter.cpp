// filter.hpp: the constant-velocity Kalman filter against frame-to-frame differencing on a
// simulated 1 m/s target with fixes noised per the uncertainty model; gating, reset, timeout;
// the ground-elevation filter.
#include <Eigen/Cholesky>
#include <cstdio>

#include "eigen_gtest.hpp"
#include "relalt/estimator.hpp"

using namespace relalt;
using relalt::test::deg;

namespace {

const Intrinsics kK{1000, 1000, 960, 540, {}};

Mat3 expm(const Vec3& w) {
  const double a = w.norm();
  return a == 0.0 ? Mat3::Identity() : Mat3(Eigen::AngleAxisd(a, w / a).toRotationMatrix());
}

/// One simulated flight: a 4 m target moving north-east at 1 m/s until t_stop, then parked; a
/// camera 50 m up orbiting it at 30 m radius, looking at it through a gimbal.
struct Flight {
  double dt = 0.1, t_stop = 60.0, t_end = 150.0;
  Vec3 v_target = Vec3(std::cos(0.5), std::sin(0.5), 0.0);  // 1 m/s
  double length = 4.0;
  Eigen::Matrix<double, 5, 1> angle_sigmas =
      (Eigen::Matrix<double, 5, 1>() << deg(0.2), deg(0.2), deg(0.5), deg(0.1), deg(0.1)).finished();
  double pixel_sigma = 1.0, length_sigma = 0.04;
  Mat3 camera_cov = Vec3(0.09, 0.09, 0.25).asDiagonal();

  Vec3 target(double t) const { return Vec3(5, -3, 0) + v_target * std::min(t, t_stop); }
  Vec3 target_velocity(double t) const { return t < t_stop ? v_target : Vec3::Zero(); }

  /// A noisy fix at time t with its predicted covariance.
  EstimateWithCovariance fix(double t, std::mt19937_64& rng) const {
    std::normal_distribution<double> g;
    const Vec3 c = target(t);
    const double orbit = 0.05 * t;
    const Vec3 p_c = c + Vec3(30 * std::cos(orbit), 30 * std::sin(orbit), -50);
    const double roll = deg(3) * std::sin(0.7 * t), pitch = deg(-4) + deg(2) * std::cos(0.3 * t);
    const Vec3 r = c - p_c;
    const double yaw = std::atan2(r.y(), r.x()) + 0.2;
    // Gimbal azimuth/elevation that put the optical axis on the target: solve in body axes.
    const Vec3 r_b = body_from_ned(roll, pitch, yaw) * r;
    const double az = std::atan2(r_b.y(), r_b.x()), el = std::atan2(r_b.z(), std::hypot(r_b.x(), r_b.y()));
    const Mat3 C_true = camera_from_ned(roll, pitch, yaw, az, el);
    const Vec3 dir(std::cos(1.0 + 0.01 * t), std::sin(1.0 + 0.01 * t), 0);
    Vec2 uv1, uv2;
    EXPECT_EQ(project(kK, C_true * (c + 0.5 * length * dir - p_c), &uv1), Status::ok);
    EXPECT_EQ(project(kK, C_true * (c - 0.5 * length * dir - p_c), &uv2), Status::ok);
    NoiseModel m = NoiseModel::pixels(pixel_sigma);
    m.attitude_cov = attitude_cov_from_angles(roll, pitch, yaw, az, el, angle_sigmas);
    m.length_sigma = length_sigma;
    m.camera_cov = camera_cov;
    const Eigen::LLT<Mat3> La(m.attitude_cov), Lc(m.camera_cov);
    const Vec2 n1(pixel_sigma * g(rng), pixel_sigma * g(rng)), n2(pixel_sigma * g(rng), pixel_sigma * g(rng));
    const Mat3 C_meas = C_true * expm(La.matrixL() * Vec3(g(rng), g(rng), g(rng)));
    const Vec3 p_meas = p_c + Lc.matrixL() * Vec3(g(rng), g(rng), g(rng));
    const EstimateWithCovariance e =
        estimate_with_uncertainty(uv1 + n1, uv2 + n2, kK, C_meas, length + length_sigma * g(rng), m, p_meas);
    EXPECT_EQ(e.status, Status::ok);
    return e;
  }
};

}  // namespace

TEST(Filter, BeatsDifferencingRejectsAJumpAndStops) {
  const Flight f;
  std::mt19937_64 rng(6001);
  TargetFilter kf;
  double se_kf = 0, se_diff = 0, nis_sum = 0;
  int n_moving = 0, n_nis = 0, rejected = 0;
  Vec3 prev = Vec3::Constant(NAN);
  bool jump_checked = false;
  const int steps = static_cast<int>(f.t_end / f.dt + 0.5);
  for (int k = 0; k <= steps; ++k) {
    const double t = k * f.dt;
    EstimateWithCovariance e = f.fix(t, rng);
    if (k == 300) {
      // A single 20σ jump along R's major axis: rejected, and the state is exactly the prediction.
      Mat3 D = e.centroid_cov, V;
      ASSERT_TRUE(symmetric_eigen(D, &V));
      Eigen::Index major = 0;
      D.diagonal().maxCoeff(&major);
      const Vec3 jump = 20.0 * std::sqrt(D(major, major)) * V.col(major);
      TargetFilter twin = kf;
      ASSERT_EQ(twin.predict(t), Status::ok);
      const FilterUpdate u = kf.update(t, e.centroid_ned + jump, e.centroid_cov);
      std::printf("[filter] injected 20-sigma jump: NIS = %.1f, status %s\n", u.nis, to_string(u.status));
      EXPECT_EQ(u.status, Status::rejected_outlier);
      EXPECT_FALSE(u.accepted);
      EXPECT_EQ(u.rejections, 1);
      EXPECT_GT(u.nis, 11.345);
      EXPECT_EIGEN_NEAR(kf.state(), twin.state(), 0.0);
      EXPECT_EIGEN_NEAR(kf.covariance(), twin.covariance(), 0.0);
      jump_checked = true;
      prev = Vec3::Constant(NAN);  // the differencing baseline skips this frame too
      continue;
    }
    const FilterUpdate u = kf.update(t, e);
    ASSERT_TRUE(u.status == Status::ok || u.status == Status::rejected_outlier) << to_string(u.status);
    rejected += u.status == Status::rejected_outlier;
    if (!std::isnan(u.nis)) {
      nis_sum += u.nis;
      ++n_nis;
    }
    if (t >= 5.0 && t < f.t_stop && !std::isnan(prev.x())) {
      se_kf += (kf.velocity() - f.target_velocity(t)).squaredNorm();
      se_diff += ((e.centroid_ned - prev) / f.dt - f.target_velocity(t)).squaredNorm();
      ++n_moving;
    }
    prev = e.centroid_ned;
  }
  ASSERT_TRUE(jump_checked);
  const double rms_kf = std::sqrt(se_kf / n_moving), rms_diff = std::sqrt(se_diff / n_moving);
  std::printf("[filter] velocity RMS error while moving (1 m/s): filter %.3f m/s, differencing %.3f m/s, "
              "improvement x%.1f; mean NIS %.3f over %d fixes (%d rejected)\n",
              rms_kf, rms_diff, rms_diff / rms_kf, nis_sum / n_nis, n_nis, rejected);
  EXPECT_GT(rms_diff / rms_kf, 5.0);
  EXPECT_LT(rms_kf, 0.5);
  // Consistent: the mean NIS of ~1500 fixes near its expectation of 3.
  EXPECT_NEAR(nis_sum / n_nis, 3.0, 0.3);
  // 90 s after the target stopped for good, the velocity estimate has settled at zero.
  const double v_sigma = std::sqrt(kf.velocity_cov().trace());
  std::printf("[filter] 90 s after the stop: |v| = %.4f m/s, filter sigma_v = %.4f m/s\n",
              kf.velocity().norm(), v_sigma);
  EXPECT_LT(kf.velocity().norm(), 3.0 * v_sigma);
  EXPECT_LT(kf.velocity().norm(), 0.3);
  EXPECT_TRUE(kf.valid());
}

TEST(Filter, VelocityAfterTheStopConvergesToZero) {
  // After the stop the velocity estimate loses its 1 m/s and then only wanders about zero as
  // much as its own covariance says: mean over the last 30 s ~ 0, velocity NEES ~ 3.
  const Flight f;
  std::mt19937_64 rng(6002);
  TargetFilter kf;
  Vec3 mean_late = Vec3::Zero();
  double ms_early = 0, ms_late = 0, nees_late = 0;
  int n_early = 0, n_late = 0;
  for (int k = 0; k <= 1500; ++k) {
    const double t = k * f.dt;
    kf.update(t, f.fix(t, rng));
    const Vec3 v = kf.velocity();
    if (t >= 40 && t < f.t_stop) {
      ms_early += (v - f.v_target).squaredNorm();
      ++n_early;
    }
    if (t >= 120) {
      mean_late += v;
      ms_late += v.squaredNorm();
      nees_late += v.dot(kf.velocity_cov().ldlt().solve(v));
      ++n_late;
    }
  }
  mean_late /= n_late;
  const double rms_late = std::sqrt(ms_late / n_late);
  std::printf("[filter] last 30 s parked: |mean v| = %.3f m/s, RMS |v| = %.3f m/s (moving: RMS error %.3f m/s), "
              "velocity NEES %.2f\n", mean_late.norm(), rms_late, std::sqrt(ms_early / n_early), nees_late / n_late);
  EXPECT_LT(mean_late.norm(), 0.1);
  EXPECT_LT(rms_late, 0.3);
  EXPECT_LT(nees_late / n_late, 6.0);
}

TEST(Filter, TwoFixesAtOneInstantAverage) {
  TargetFilter kf;
  const Mat3 R = Vec3(1, 4, 9).asDiagonal();
  FilterUpdate u = kf.update(10.0, Vec3(1, 2, 3), R);
  EXPECT_EQ(u.status, Status::ok);
  EXPECT_TRUE(u.initialized && u.accepted);
  EXPECT_TRUE(std::isnan(u.nis));
  EXPECT_EIGEN_NEAR(kf.velocity(), Vec3::Zero(), 0.0);
  EXPECT_EIGEN_NEAR(kf.velocity_cov(), Mat3(Mat3::Identity() * 9.0), 0.0);
  u = kf.update(10.0, Vec3(3, 2, 0), R);
  EXPECT_EQ(u.status, Status::ok);
  EXPECT_FALSE(u.initialized);
  // Innovation (2, 0, −3), S = 2R: NIS = 4/2 + 0 + 9/18 = 2.5.
  EXPECT_NEAR(u.nis, 2.5, 1e-12);
  EXPECT_NEAR(kf.last_nis(), 2.5, 1e-12);
  EXPECT_EIGEN_NEAR(kf.position(), Vec3(2, 2, 1.5), 1e-12);
  EXPECT_EIGEN_NEAR(kf.position_cov(), Mat3(R / 2), 1e-12);
  EXPECT_EQ(kf.time(), 10.0);
}

TEST(Filter, PredictFollowsTheConstantVelocityModel) {
  FilterOptions o;
  o.accel_psd = 0.5;
  o.initial_velocity_sigma = 2.0;
  TargetFilter kf(o);
  ASSERT_EQ(kf.predict(1.0), Status::not_initialized);
  kf.update(0.0, Vec3(0, 0, 0), Mat3::Identity());
  ASSERT_EQ(kf.predict(1.5), Status::ok);
  // P_pp = R + Δ²σ_v² + qΔ³/3,  P_pv = Δσ_v² + qΔ²/2,  P_vv = σ_v² + qΔ.
  const double d = 1.5;
  EXPECT_NEAR(kf.position_cov()(0, 0), 1 + d * d * 4 + 0.5 * d * d * d / 3, 1e-12);
  EXPECT_NEAR(kf.covariance()(0, 3), d * 4 + 0.5 * d * d / 2, 1e-12);
  EXPECT_NEAR(kf.velocity_cov()(2, 2), 4 + 0.5 * d, 1e-12);
  EXPECT_EQ(kf.covariance()(0, 1), 0.0);
  EXPECT_EQ(kf.predict(1.0), Status::bad_time);  // back in time
  EXPECT_EQ(kf.predict(NAN), Status::non_finite_input);
}

TEST(Filter, TimeoutInvalidatesAndTheNextFixReinitializes) {
  FilterOptions o;
  o.timeout = 1.0;
  TargetFilter kf(o);
  kf.update(0.0, Vec3(0, 0, 0), Mat3::Identity());
  EXPECT_EQ(kf.predict(0.9), Status::ok);
  EXPECT_EQ(kf.predict(1.2), Status::not_initialized);
  EXPECT_FALSE(kf.valid());
  const FilterUpdate u = kf.update(1.3, Vec3(100, 0, 0), Mat3::Identity());
  EXPECT_EQ(u.status, Status::ok);
  EXPECT_TRUE(u.initialized);
  EXPECT_EIGEN_NEAR(kf.position(), Vec3(100, 0, 0), 0.0);
  // Without predict() in between, an update after the timeout re-initializes too.
  const FilterUpdate w = kf.update(2.5, Vec3(-100, 0, 0), Mat3::Identity());
  EXPECT_TRUE(w.initialized);
  EXPECT_EIGEN_NEAR(kf.position(), Vec3(-100, 0, 0), 0.0);
}

TEST(Filter, RunOfRejectionsResetsOnTheLastOne) {
  TargetFilter kf;  // max_rejections = 5
  const Mat3 R = Mat3::Identity() * 0.01;
  for (int k = 0; k < 20; ++k) kf.update(0.1 * k, Vec3(0.1 * 0.1 * k, 0, 0), R);
  // The target "teleports" 50 m east (a track switch): 4 rejections, then a reset on the 5th.
  for (int k = 20; k < 24; ++k) {
    const FilterUpdate u = kf.update(0.1 * k, Vec3(0, 50, 0), R);
    EXPECT_EQ(u.status, Status::rejected_outlier);
    EXPECT_EQ(u.rejections, k - 19);
    EXPECT_LT(std::abs(kf.position().y()), 1.0);
  }
  const FilterUpdate u = kf.update(2.4, Vec3(0, 50, 0), R);
  EXPECT_EQ(u.status, Status::ok);
  EXPECT_TRUE(u.initialized);
  EXPECT_GT(u.nis, 11.345);
  EXPECT_EQ(kf.rejections(), 0);
  EXPECT_EIGEN_NEAR(kf.position(), Vec3(0, 50, 0), 0.0);
  // One outlier followed by a good fix resets the count.
  EXPECT_EQ(kf.update(2.5, Vec3(0, 80, 0), R).status, Status::rejected_outlier);
  EXPECT_EQ(kf.update(2.6, Vec3(0, 50, 0), R).rejections, 0);
}

TEST(Filter, BadInputsLeaveTheStateAlone) {
  TargetFilter kf;
  kf.update(1.0, Vec3(1, 1, 1), Mat3::Identity());
  const Vec6 x = kf.state();
  EXPECT_EQ(kf.update(0.5, Vec3(1, 1, 1), Mat3::Identity()).status, Status::bad_time);
  EXPECT_EQ(kf.update(NAN, Vec3(1, 1, 1), Mat3::Identity()).status, Status::non_finite_input);
  EXPECT_EQ(kf.update(2.0, Vec3(1, NAN, 1), Mat3::Identity()).status, Status::non_finite_input);
  Mat3 indefinite = Mat3::Identity();
  indefinite(0, 0) = -1;
  EXPECT_EQ(kf.update(2.0, Vec3(1, 1, 1), indefinite).status, Status::bad_covariance);
  EXPECT_EQ(kf.update(2.0, Vec3(1, 1, 1), Mat3::Zero()).status, Status::bad_covariance);
  Mat3 asym = Mat3::Identity();
  asym(0, 1) = 0.5;
  EXPECT_EQ(kf.update(2.0, Vec3(1, 1, 1), asym).status, Status::bad_covariance);
  EstimateWithCovariance failed;
  failed.status = Status::coincident_points;
  EXPECT_EQ(kf.update(2.0, failed).status, Status::coincident_points);
  EXPECT_EIGEN_NEAR(kf.state(), x, 0.0);
  EXPECT_EQ(kf.time(), 1.0);
  kf.reset();
  EXPECT_FALSE(kf.valid());
  EXPECT_TRUE(std::isnan(kf.position().x()));
}

TEST(Filter, GroundElevationIsSmoothedAndGated) {
  std::mt19937_64 rng(6003);
  std::normal_distribution<double> g;
  TargetFilter kf;
  const double truth = 123.4, sigma = 2.0;
  double se_raw = 0, se_kf = 0;
  int n = 0;
  for (int k = 0; k < 600; ++k) {
    const double z = truth + sigma * g(rng);
    const FilterUpdate u = kf.update_ground(0.1 * k, z, sigma * sigma);
    EXPECT_TRUE(u.status == Status::ok || u.status == Status::rejected_outlier);
    if (k >= 100) {
      se_raw += (z - truth) * (z - truth);
      se_kf += (kf.ground_elevation() - truth) * (kf.ground_elevation() - truth);
      ++n;
    }
  }
  std::printf("[filter] ground elevation RMS error: raw %.3f m, filtered %.3f m\n", std::sqrt(se_raw / n),
              std::sqrt(se_kf / n));
  EXPECT_LT(std::sqrt(se_kf / n), std::sqrt(se_raw / n) / 3.0);
  // A 20σ spike is rejected and leaves the elevation alone.
  const double before = kf.ground_elevation();
  const FilterUpdate spike = kf.update_ground(60.0, truth + 20 * sigma, sigma * sigma);
  EXPECT_EQ(spike.status, Status::rejected_outlier);
  EXPECT_EQ(kf.ground_elevation(), before);
  // From an estimate: A_c − h, variance σ_A² + σ_h².
  EstimateWithCovariance e;
  e.altitude = 50.0;
  e.altitude_sigma = 1.0;
  TargetFilter fresh;
  const FilterUpdate u = fresh.update_ground(0.0, 173.4, 2.0, e);
  EXPECT_TRUE(u.initialized);
  EXPECT_NEAR(fresh.ground_elevation(), 123.4, 1e-12);
  EXPECT_NEAR(fresh.ground_variance(), 5.0, 1e-12);
  EXPECT_EQ(fresh.update_ground(0.1, 173.4, -1.0, e).status, Status::bad_covariance);
  EXPECT_EQ(fresh.update_ground(0.1, 173.4, 0.0).status, Status::bad_covariance);
  EXPECT_EQ(fresh.update_ground(-1.0, 173.4, 1.0).status, Status::bad_time);
  EXPECT_FALSE(fresh.valid());  // the target state is independent
}

TEST(Filter, OptionsValidity) {
  EXPECT_TRUE(FilterOptions{}.valid());
  FilterOptions o;
  o.max_rejections = 0;
  EXPECT_FALSE(o.valid());
  o = FilterOptions{};
  o.accel_psd = -1;
  EXPECT_FALSE(o.valid());
  o = FilterOptions{};
  o.timeout = NAN;
  EXPECT_FALSE(o.valid());
}
