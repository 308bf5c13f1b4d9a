// localization.hpp and batch.hpp: flat-earth fixes, ground elevation, velocity, every status of
// estimate(), batch == single.
#include "eigen_gtest.hpp"
#include "relalt/batch.hpp"
#include "relalt/localization.hpp"
#include "relalt/paper.hpp"

using namespace relalt;
using relalt::test::deg;

namespace {

const Intrinsics kK{900, 910, 640.3, 359.6, {-0.1, 0.02, 1e-4, -2e-4, 0.0}};

Vec2 pixel(const Mat3& C_cv, const Vec3& p_c, const Vec3& X) {
  Vec2 uv;
  EXPECT_EQ(project(kK, C_cv * (X - p_c), &uv), Status::ok);
  return uv;
}

}  // namespace

TEST(Localization, FlatEarthRecoversTheGroundPoint) {
  std::mt19937_64 rng(21);
  for (int i = 0; i < 1000; ++i) {
    const Mat3 C = camera_from_ned(test::uniform(rng, -0.4, 0.4), test::uniform(rng, -0.4, 0.4),
                                   test::uniform(rng, -3.1, 3.1), test::uniform(rng, -0.3, 0.3),
                                   test::uniform(rng, 1.0, 1.5));
    const Vec3 p_c(test::uniform(rng, -50, 50), test::uniform(rng, -50, 50), -80);
    const Vec3 axis = C.transpose() * Vec3::UnitZ();
    const Vec3 X = p_c + axis * (60.0 / axis.z()) + Vec3(test::uniform(rng, -5, 5), test::uniform(rng, -5, 5), 0);
    const Fix f = localize_flat(pixel(C, p_c, X), kK, C, 60.0, p_c);
    ASSERT_EQ(f.status, Status::ok);
    ASSERT_EIGEN_NEAR(f.p_ned, X, 1e-8);
  }
}

TEST(Localization, EstimateMatchesFlatEarthWithTheTrueAltitude) {
  const Mat3 C = camera_from_ned(0.05, -0.1, 1.2, 0.0, deg(75));
  const Vec3 p_c(10, 20, -45), P(14, 22, 0), Q(15.5, 21, 0);
  const Estimate e = estimate(pixel(C, p_c, P), pixel(C, p_c, Q), kK, C, (Q - P).norm(), p_c);
  ASSERT_EQ(e.status, Status::ok);
  EXPECT_NEAR(e.altitude, 45.0, 1e-9);
  const Fix f = localize_flat(pixel(C, p_c, P), kK, C, e.altitude, p_c);
  EXPECT_EIGEN_NEAR(f.p_ned, e.points_ned.row(0).transpose(), 1e-9);
  // Ground elevation: camera at 312.5 m above the datum, 45 m above the target → 267.5 m.
  EXPECT_NEAR(ground_elevation(312.5, e.altitude), 267.5, 1e-9);
  // The target lies h below the camera.
  EXPECT_NEAR(e.centroid_ned.z() - p_c.z(), e.altitude, 1e-9);
}

TEST(Localization, VelocityFromTwoFixes) {
  const Velocity v = velocity_from_fixes(Vec3(1, 2, 3), 10.0, Vec3(2, 0, 3), 10.5);
  ASSERT_EQ(v.status, Status::ok);
  EXPECT_EIGEN_NEAR(v.v_ned, Vec3(2, -4, 0), 1e-15);
  EXPECT_EQ(velocity_from_fixes(Vec3::Zero(), 1.0, Vec3::Ones(), 1.0).status, Status::bad_time);
  EXPECT_EQ(velocity_from_fixes(Vec3::Zero(), 2.0, Vec3::Ones(), 1.0).status, Status::bad_time);
  EXPECT_EQ(velocity_from_fixes(Vec3::Zero(), NAN, Vec3::Ones(), 1.0).status, Status::non_finite_input);
  EXPECT_TRUE(std::isnan(velocity_from_fixes(Vec3::Zero(), 2.0, Vec3::Ones(), 1.0).v_ned.x()));
}

TEST(Localization, EveryStatusOfEstimate) {
  const Mat3 C = camera_from_ned(0, 0, 0, 0, deg(90));
  const Vec2 a(600, 300), b(700, 400);
  EXPECT_EQ(estimate(a, b, kK, C, 1.0).status, Status::ok);
  EXPECT_EQ(estimate(Vec2(NAN, 1), b, kK, C, 1.0).status, Status::non_finite_input);
  EXPECT_EQ(estimate(a, Vec2(1, INFINITY), kK, C, 1.0).status, Status::non_finite_input);
  EXPECT_EQ(estimate(a, b, kK, C, NAN).status, Status::non_finite_input);
  Mat3 Cn = C;
  Cn(0, 0) = NAN;
  EXPECT_EQ(estimate(a, b, kK, Cn, 1.0).status, Status::non_finite_input);
  EXPECT_EQ(estimate(a, b, kK, C, 1.0, Vec3(0, NAN, 0)).status, Status::non_finite_input);
  EXPECT_EQ(estimate(a, b, kK, C, 0.0).status, Status::bad_length);
  EXPECT_EQ(estimate(a, b, kK, C, -2.0).status, Status::bad_length);
  Intrinsics K0 = kK;
  K0.fy = -1;
  EXPECT_EQ(estimate(a, b, K0, C, 1.0).status, Status::bad_intrinsics);
  K0 = kK;
  K0.cx = NAN;
  EXPECT_EQ(estimate(a, b, K0, C, 1.0).status, Status::bad_intrinsics);
  EXPECT_EQ(estimate(a, b, kK, Mat3(C * 1.01), 1.0).status, Status::bad_rotation);
  Mat3 refl = C;
  refl.row(2) *= -1;
  EXPECT_EQ(estimate(a, b, kK, refl, 1.0).status, Status::bad_rotation);
  // Within the documented tolerance a slightly non-orthonormal matrix (float telemetry) is accepted.
  EXPECT_EQ(estimate(a, b, kK, Mat3(C * (1 + 1e-7)), 1.0).status, Status::ok);
  EXPECT_EQ(estimate(a, b, kK, C, 1.0, Vec3::Zero(), Vec3::Zero()).status, Status::bad_plane_normal);
  const Intrinsics barrel{500, 500, 320, 240, {-0.4, 0, 0, 0, 0}};  // folds at r² = 5/6
  EXPECT_EQ(estimate(Vec2(1e6, 1e6), b, barrel, C, 1.0).status, Status::undistort_failed);
  EXPECT_EQ(estimate(a, a, kK, C, 1.0).status, Status::coincident_points);
  // Forward-looking camera: rows above the horizon (v < cy) never meet the ground.
  const Mat3 Cf = camera_from_ned(0, 0, 0, 0, 0);
  EXPECT_EQ(estimate(Vec2(600, 100), Vec2(700, 500), kK, Cf, 1.0).status, Status::ray_above_horizon);
  EXPECT_EQ(estimate(Vec2(600, 600), Vec2(700, 500), kK, Cf, 1.0).status, Status::ok);
  // An upward plane normal puts the plane behind the camera: no ray meets it.
  EXPECT_EQ(estimate(a, b, kK, C, 1.0, Vec3::Zero(), -Vec3::UnitZ()).status, Status::ray_above_horizon);
  // Bearings behind the camera (only reachable through estimate_from_bearings).
  EXPECT_EQ(estimate_from_bearings(Vec3(0, 0, -1), Vec3(0.1, 0, 1), C, 1.0).status, Status::behind_camera);
  // Failures carry NaN, never a plausible number.
  const Estimate bad = estimate(a, a, kK, C, 1.0);
  EXPECT_TRUE(std::isnan(bad.altitude));
  EXPECT_TRUE(bad.points_ned.array().isNaN().all());
  EXPECT_TRUE(bad.centroid_ned.array().isNaN().all());
  // Flat-earth statuses.
  EXPECT_EQ(localize_flat(a, kK, C, 0.0).status, Status::bad_altitude);
  EXPECT_EQ(localize_flat(a, kK, C, NAN).status, Status::non_finite_input);
  EXPECT_EQ(localize_flat(Vec2(600, 100), kK, Cf, 10.0).status, Status::ray_above_horizon);
  EXPECT_EQ(localize_flat(a, kK, Mat3(2 * C), 10.0).status, Status::bad_rotation);
}

TEST(Batch, EqualsSingleFrameByFrame) {
  std::mt19937_64 rng(31);
  const std::size_t n = 500;
  std::vector<double> px(4 * n), C(9 * n), len(n), cam(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Mat3 R = camera_from_ned(test::uniform(rng, -0.3, 0.3), test::uniform(rng, -0.3, 0.3),
                                   test::uniform(rng, -3, 3), 0, test::uniform(rng, 0.9, 1.57));
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> C_i(&C[9 * i]);
    C_i = R;
    for (int k = 0; k < 4; ++k) px[4 * i + k] = test::uniform(rng, 100, 700);
    len[i] = test::uniform(rng, 0.5, 5);
    for (int k = 0; k < 3; ++k) cam[3 * i + k] = test::uniform(rng, -10, 10);
  }
  px[4 * 7 + 0] = NAN;                         // a bad frame
  px[4 * 9 + 2] = px[4 * 9 + 0];               // coincident points
  px[4 * 9 + 3] = px[4 * 9 + 1];
  C[9 * 11] = 3.0;                             // not a rotation
  std::vector<Status> st(n);
  std::vector<double> alt(n), dep(2 * n), pts(6 * n), cen(3 * n);
  BatchInput in;
  in.n = n; in.pixels = px.data(); in.C_cv = C.data(); in.length = len.data();
  in.camera_ned = cam.data();
  estimate_batch(kK, in, BatchOutput{st.data(), alt.data(), dep.data(), pts.data(), cen.data()});
  int ok = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Mat3 R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&C[9 * i]);
    const Estimate e = estimate(Vec2(px[4 * i], px[4 * i + 1]), Vec2(px[4 * i + 2], px[4 * i + 3]), kK, R,
                                len[i], Vec3(cam[3 * i], cam[3 * i + 1], cam[3 * i + 2]));
    ASSERT_EQ(st[i], e.status) << i;
    if (e.status != Status::ok) {
      EXPECT_TRUE(std::isnan(alt[i]) && std::isnan(cen[3 * i]) && std::isnan(pts[6 * i + 5]));
      continue;
    }
    ++ok;
    ASSERT_EQ(alt[i], e.altitude);
    ASSERT_EQ(dep[2 * i + 1], e.depths.y());
    ASSERT_EQ(pts[6 * i + 4], e.points_ned(1, 1));
    ASSERT_EQ(cen[3 * i + 2], e.centroid_ned.z());
  }
  EXPECT_EQ(st[7], Status::non_finite_input);
  EXPECT_EQ(st[9], Status::coincident_points);
  EXPECT_EQ(st[11], Status::bad_rotation);
  EXPECT_GT(ok, 100);
  // A scalar length and no camera positions.
  in.length_stride = 0;
  in.camera_ned = nullptr;
  estimate_batch(kK, in, BatchOutput{st.data(), alt.data(), nullptr, nullptr, nullptr});
  const Mat3 R0 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&C[0]);
  for (std::size_t i : {0, 1, 2}) {
    const Estimate e = estimate(Vec2(px[4 * i], px[4 * i + 1]), Vec2(px[4 * i + 2], px[4 * i + 3]), kK,
                                Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&C[9 * i]),
                                len[0]);
    ASSERT_EQ(st[i], e.status);
    if (e.status == Status::ok) {
      EXPECT_EQ(alt[i], e.altitude);
    }
  }
  // One rotation for all frames.
  in.C_cv_stride = 0;
  estimate_batch(kK, in, BatchOutput{st.data(), alt.data(), nullptr, nullptr, nullptr});
  const Estimate e5 = estimate(Vec2(px[20], px[21]), Vec2(px[22], px[23]), kK, R0, len[0]);
  ASSERT_EQ(st[5], e5.status);
  ASSERT_EQ(e5.status, Status::ok);
  EXPECT_EQ(alt[5], e5.altitude);
}
