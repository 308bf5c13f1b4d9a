// altitude.hpp and paper.hpp: every status, the tilted plane, and the Eq. 14 regression.
#include <set>
#include <string>

#include "eigen_gtest.hpp"
#include "relalt/batch.hpp"
#include "relalt/localization.hpp"
#include "relalt/paper.hpp"

using namespace relalt;
using relalt::test::deg;

namespace {
// Bearing towards a NED point seen from p_c.
Vec3 bearing(const Mat3& C_cv, const Vec3& p_c, const Vec3& X) { return (C_cv * (X - p_c)).normalized(); }
}  // namespace

TEST(Altitude, NadirTextbookCase) {
  // Two points symmetric about nadir, h = 10, l = 2: tan(α) = 1/10.
  const Vec3 s = Vec3(-0.1, 0, 1).normalized(), t = Vec3(0.1, 0, 1).normalized();
  const AltitudeResult r = altitude_from_bearings(s, t, Vec3::UnitZ(), 2.0);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_NEAR(r.altitude, 10.0, 1e-12);
  EXPECT_NEAR(r.depths.x(), std::sqrt(101.0), 1e-12);
  EXPECT_NEAR(r.cos.alpha, 10 / std::sqrt(101.0), 1e-15);
  EXPECT_NEAR(r.cos.delta, (100 - 1) / 101.0, 1e-15);
}

TEST(Altitude, EqualsThePapersEq15WhereEq14HasTheRightSign) {
  // Eq. 15 with the correct j (d = C_cv e3) is the same number as h = l/|a-b|.
  std::mt19937_64 rng(7);
  for (int i = 0; i < 1000; ++i) {
    const Mat3 C = camera_from_ned(test::uniform(rng, -0.5, 0.5), test::uniform(rng, -0.5, 0.5),
                                   test::uniform(rng, -3, 3), 0, test::uniform(rng, 1.0, 1.57));
    const Vec3 p_c(0, 0, -20), P(test::uniform(rng, -5, 5), test::uniform(rng, -5, 5), 0);
    const Vec3 Q = P + Vec3(1.5, -0.7, 0);
    const Vec3 s = bearing(C, p_c, P), t = bearing(C, p_c, Q), d = C.col(2);
    const double ca = s.dot(d), cb = t.dot(d), cd = s.dot(t), q = ca / cb;
    const double eq15 = ca * std::sqrt((Q - P).squaredNorm() / (1 + q * q - 2 * q * cd));
    const AltitudeResult r = altitude_from_bearings(s, t, d, (Q - P).norm());
    ASSERT_EQ(r.status, Status::ok);
    ASSERT_NEAR(r.altitude, 20.0, 1e-10);
    ASSERT_NEAR(r.altitude, eq15, 1e-9);
  }
}

TEST(Altitude, PaperEq14RegressionNadirHeading120) {
  // Nadir camera, level body, heading 120°, default mount: tr C_cv = 1 − 2 sin ψ < 1.
  const Mat3 C_cv = camera_from_ned(0, 0, deg(120), 0, deg(90));
  EXPECT_LT(C_cv.trace(), 1.0);
  const Vec3 p_c(0, 0, -30);
  const Vec3 P(2, 1, 0), Q(3.5, -1, 0);
  const double f = 800, l = (Q - P).norm();
  // Image-plane vectors [s_x, s_y, f] (fx = fy = f, centred).
  const Vec3 sc = C_cv * (P - p_c), tc = C_cv * (Q - p_c);
  const Vec3 s = sc * (f / sc.z()), t = tc * (f / tc.z());
  const PaperResult paper = paper_altitude(s, t, C_cv, f, l);
  ASSERT_EQ(paper.status, Status::ok);
  EXPECT_LT(paper.jvz, 0.0);
  EXPECT_NEAR(paper.altitude, -30.0, 1e-9);  // the paper's literal formula: −h
  const AltitudeResult ours = altitude_from_bearings(s, t, vertical_in_camera(C_cv), l);
  ASSERT_EQ(ours.status, Status::ok);
  EXPECT_NEAR(ours.altitude, 30.0, 1e-9);
  // Heading −120°: tr > 1, the paper happens to be right.
  const Mat3 C2 = camera_from_ned(0, 0, deg(-120), 0, deg(90));
  const Vec3 s2 = C2 * (P - p_c), t2 = C2 * (Q - p_c);
  EXPECT_NEAR(paper_altitude(s2 * (f / s2.z()), t2 * (f / t2.z()), C2, f, l).altitude, 30.0, 1e-9);
  // Heading 0: tr = 1, Eq. 14 divides by zero.
  const Mat3 C0 = camera_from_ned(0, 0, 0, 0, deg(90));
  EXPECT_EQ(paper_altitude(s, t, C0, f, l).status, Status::singular);
}

TEST(Altitude, TiltedPlane) {
  // A plane through the origin with normal n (pointing away from the camera); the camera 25 m
  // from it along n. Two points in that plane, l apart.
  const Vec3 n = Vec3(0.2, -0.3, 1).normalized();
  const Vec3 p_c = -25.0 * n;
  const Vec3 e1 = n.cross(Vec3::UnitX()).normalized(), e2 = n.cross(e1);
  const Vec3 P = 3 * e1 - 2 * e2, Q = P + 4.0 * (0.6 * e1 + 0.8 * e2);
  const Mat3 C_cv = camera_from_ned(0.1, -0.2, 2.0, 0.3, deg(80));
  const Estimate e = estimate_from_bearings(bearing(C_cv, p_c, P), bearing(C_cv, p_c, Q), C_cv, 4.0, p_c, n);
  ASSERT_EQ(e.status, Status::ok);
  EXPECT_NEAR(e.altitude, 25.0, 1e-10);
  EXPECT_EIGEN_NEAR(e.points_ned.row(0).transpose(), P, 1e-10);
  EXPECT_EIGEN_NEAR(e.points_ned.row(1).transpose(), Q, 1e-10);
  // Ignoring the tilt (level-ground assumption) gives a different, wrong answer.
  const Estimate flat = estimate_from_bearings(bearing(C_cv, p_c, P), bearing(C_cv, p_c, Q), C_cv, 4.0, p_c);
  ASSERT_EQ(flat.status, Status::ok);
  EXPECT_GT((flat.points_ned.row(0).transpose() - P).norm(), 0.01);
}

TEST(Altitude, EveryStatus) {
  const Vec3 s = Vec3(-0.1, 0, 1).normalized(), t = Vec3(0.1, 0, 1).normalized(), d = Vec3::UnitZ();
  EXPECT_EQ(altitude_from_bearings(Vec3(NAN, 0, 1), t, d, 1).status, Status::non_finite_input);
  EXPECT_EQ(altitude_from_bearings(s, t, Vec3(0, INFINITY, 1), 1).status, Status::non_finite_input);
  EXPECT_EQ(altitude_from_bearings(s, t, d, NAN).status, Status::non_finite_input);
  EXPECT_EQ(altitude_from_bearings(s, t, d, INFINITY).status, Status::non_finite_input);
  EXPECT_EQ(altitude_from_bearings(s, t, d, 0.0).status, Status::bad_length);
  EXPECT_EQ(altitude_from_bearings(s, t, d, -1.0).status, Status::bad_length);
  EXPECT_EQ(altitude_from_bearings(s, t, Vec3::Zero(), 1).status, Status::bad_plane_normal);
  EXPECT_EQ(altitude_from_bearings(Vec3(0, 0, -1), t, d, 1).status, Status::behind_camera);
  EXPECT_EQ(altitude_from_bearings(s, Vec3::Zero(), d, 1).status, Status::behind_camera);
  // Camera looking at the horizon: a ray exactly horizontal, and one above it.
  const Vec3 d_fwd(0, 1, 0);  // down is image-down for a level forward camera
  EXPECT_EQ(altitude_from_bearings(Vec3(0, 0, 1), Vec3(0, 0.1, 1), d_fwd, 1).status,
            Status::ray_above_horizon);
  EXPECT_EQ(altitude_from_bearings(Vec3(0, 0.1, 1), Vec3(0, -0.1, 1), d_fwd, 1).status,
            Status::ray_above_horizon);
  EXPECT_EQ(altitude_from_bearings(s, s, d, 1).status, Status::coincident_points);
  // The NaN outputs only ever travel with a failure status.
  const AltitudeResult bad = altitude_from_bearings(s, s, d, 1);
  EXPECT_TRUE(std::isnan(bad.altitude));
  // Far apart in the image but coincident on the ground is impossible; nearly coincident is fine.
  const AltitudeResult near = altitude_from_bearings(s, Vec3(-0.1 + 1e-7, 0, 1).normalized(), d, 1);
  EXPECT_EQ(near.status, Status::ok);
  EXPECT_GT(near.altitude, 1e6);
}

TEST(Altitude, StatusNamesAreDistinct) {
  std::set<std::string> names;
  for (int i = 0; i <= static_cast<int>(Status::singular); ++i) {
    names.insert(to_string(static_cast<Status>(i)));
    EXPECT_STRNE(describe(static_cast<Status>(i)), "unknown status");
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(Status::singular) + 1);
  EXPECT_STREQ(to_string(Status::ray_above_horizon), "ray_above_horizon");
}
