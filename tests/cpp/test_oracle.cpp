// The estimator against an independent oracle: known 3-D points projected with cv::projectPoints
// at >= 10^4 seeded random poses (docs/design.md, The math).
#include "cv_oracle.hpp"
#include "pinhole_oracle.hpp"
#include "eigen_gtest.hpp"
#include "relalt/localization.hpp"

using namespace relalt;
using relalt::test::cv_project;
using relalt::test::deg;
using relalt::test::log_uniform;
using relalt::test::uniform;

namespace {

struct Scene {
  Intrinsics K;
  int width = 0, height = 0;
  Mat3 C_cv;
  Vec3 p_c;
  double h = 0, l = 0;
  Vec3 P, Q;    // true target points, NED
  Vec2 uv1, uv2;  // their pixels from cv::projectPoints
};

// A point beyond the fold of the radial model (where r·ρ(r) stops increasing) projects to a pixel
// whose inverse is a different ray: such poses are not observable with this lens. Checked by
// sampling, independently of camera.hpp.
bool before_fold(const Intrinsics& K, const Mat3& C_cv, const Vec3& p_c, const Vec3& X) {
  const Vec3 x = C_cv * (X - p_c);
  const double r_end = std::hypot(x.x() / x.z(), x.y() / x.z());
  const auto& k = K.distortion;
  double prev = 0;
  for (int i = 1; i <= 2000; ++i) {
    const double r = r_end * i / 2000.0, r2 = r * r;
    const double rd = r * (1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2);
    if (rd <= prev) return false;
    prev = rd;
  }
  return true;
}

bool in_image(const Scene& s, const Vec2& uv) {
  return uv.x() >= 0 && uv.y() >= 0 && uv.x() <= s.width - 1 && uv.y() <= s.height - 1;
}

// Draws a pose within the tested ranges (focal length, distortion, attitude, altitude, length) and
// two visible target points; false to redraw.
bool draw(std::mt19937_64& rng, bool distorted, Scene* s) {
  s->width = 1920;
  s->height = 1080;
  const double f = uniform(rng, 600, 3000);
  s->K = Intrinsics{f, f * uniform(rng, 0.98, 1.02), uniform(rng, 940, 980), uniform(rng, 520, 560), {}};
  if (distorted)
    s->K.distortion = {uniform(rng, -0.2, 0.1), uniform(rng, -0.05, 0.05), uniform(rng, -1e-3, 1e-3),
                       uniform(rng, -1e-3, 1e-3), uniform(rng, -0.02, 0.02)};
  const double roll = uniform(rng, -deg(60), deg(60)), pitch = uniform(rng, -deg(60), deg(60));
  const double yaw = uniform(rng, -M_PI, M_PI), az = uniform(rng, -M_PI, M_PI);
  const double el = uniform(rng, 0, deg(90));
  s->C_cv = camera_from_ned(roll, pitch, yaw, az, el);
  s->h = log_uniform(rng, 0.5, 2000);
  s->l = log_uniform(rng, 0.05, 50);
  s->p_c = Vec3(uniform(rng, -500, 500), uniform(rng, -500, 500), uniform(rng, -300, 0));
  // First point: a pinhole ray through a random pixel, hit with the plane z = p_c.z + h.
  const Vec3 ray_c((uniform(rng, 0, s->width) - s->K.cx) / s->K.fx,
                   (uniform(rng, 0, s->height) - s->K.cy) / s->K.fy, 1.0);
  const Vec3 ray_v = s->C_cv.transpose() * ray_c.normalized();
  if (ray_v.z() < 0.05) return false;  // at or near the horizon
  s->P = s->p_c + ray_v * (s->h / ray_v.z());
  const double th = uniform(rng, -M_PI, M_PI);
  s->Q = s->P + s->l * Vec3(std::cos(th), std::sin(th), 0.0);
  const Vec3 q_v = (s->Q - s->p_c).normalized();
  if (q_v.z() < 0.05 || (s->C_cv * (s->Q - s->p_c)).z() <= 0) return false;
  s->uv1 = cv_project(s->K, s->C_cv, s->p_c, s->P);
  s->uv2 = cv_project(s->K, s->C_cv, s->p_c, s->Q);
  // At least one pixel apart: closer points are one blob to any tracker, and h is then
  // ill-conditioned (σ_h/h ≈ √2·σ_px/ℓ_px) far beyond double precision's reach of 1e-9.
  return in_image(*s, s->uv1) && in_image(*s, s->uv2) && (s->uv1 - s->uv2).norm() >= 1.0 &&
         before_fold(s->K, s->C_cv, s->p_c, s->P) && before_fold(s->K, s->C_cv, s->p_c, s->Q);
}

void run_oracle(bool distorted, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  int n = 0;
  double worst_h = 0, worst_p = 0;
  while (n < 10000) {
    Scene s;
    if (!draw(rng, distorted, &s)) continue;
    ++n;
    const Estimate e = estimate(s.uv1, s.uv2, s.K, s.C_cv, s.l, s.p_c);
    ASSERT_EQ(e.status, Status::ok) << "pose " << n;
    const double eh = std::abs(e.altitude - s.h) / s.h;
    const double ep = std::max((e.points_ned.row(0).transpose() - s.P).norm(),
                               (e.points_ned.row(1).transpose() - s.Q).norm()) / s.h;
    const double ec = (e.centroid_ned - 0.5 * (s.P + s.Q)).norm() / s.h;
    worst_h = std::max(worst_h, eh);
    worst_p = std::max(worst_p, std::max(ep, ec));
    ASSERT_LE(eh, 1e-9) << "pose " << n << " h " << s.h << " l " << s.l;
    ASSERT_LE(ep, 1e-9) << "pose " << n;
    ASSERT_LE(ec, 1e-9) << "pose " << n;
    ASSERT_NEAR(e.depths.x(), (s.P - s.p_c).norm(), 1e-9 * s.h);
    ASSERT_NEAR(e.depths.y(), (s.Q - s.p_c).norm(), 1e-9 * s.h);
  }
  std::printf("[oracle] %s: %d poses, max |dh|/h = %.3g, max |dp|/h = %.3g\n",
              distorted ? "distorted" : "pinhole", n, worst_h, worst_p);
}

}  // namespace

TEST(Oracle, TenThousandPosesPinhole) { run_oracle(false, 20261214); }
TEST(Oracle, TenThousandPosesDistorted) { run_oracle(true, 4242); }

TEST(Oracle, PinholeOracleIsOpenCVsProjectPoints) {
  // The estimator suite (built without OpenCV, also for ARM) projects with pinhole_oracle.hpp:
  // here that function meets cv::projectPoints at random poses and lenses, inside the image.
  std::mt19937_64 rng(151515);
  double worst = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double d = i % 2 ? 1.0 : 0.0;
    const Intrinsics K{uniform(rng, 300, 3000), uniform(rng, 300, 3000), uniform(rng, 200, 1000),
                       uniform(rng, 200, 700),
                       {d * uniform(rng, -0.3, 0.3), d * uniform(rng, -0.1, 0.1), d * uniform(rng, -1e-3, 1e-3),
                        d * uniform(rng, -1e-3, 1e-3), d * uniform(rng, -0.02, 0.02)}};
    const Mat3 C_cv = camera_from_ned(uniform(rng, -M_PI, M_PI), uniform(rng, -M_PI / 2, M_PI / 2),
                                      uniform(rng, -M_PI, M_PI), uniform(rng, -M_PI, M_PI),
                                      uniform(rng, -M_PI / 2, M_PI / 2));
    const Vec3 p_c(uniform(rng, -100, 100), uniform(rng, -100, 100), uniform(rng, -300, 0));
    const Vec3 ray(uniform(rng, -0.6, 0.6), uniform(rng, -0.4, 0.4), 1.0);
    const Vec3 X = p_c + C_cv.transpose() * (log_uniform(rng, 1, 1000) * ray);
    const Vec2 a = test::project(K, C_cv, p_c, X), b = cv_project(K, C_cv, p_c, X);
    const double err = (a - b).norm();
    worst = std::max(worst, err);
    ASSERT_LT(err, 1e-9 * (1.0 + b.norm())) << "pose " << i << ": " << a.transpose() << " vs " << b.transpose();
  }
  std::printf("[oracle] pinhole_oracle vs cv::projectPoints: 10000 poses, max |d uv| = %.3g px\n", worst);
}

TEST(Oracle, SingularCorners) {
  // Pitch ±90° (Euler gimbal lock), 180° roll/yaw, gimbal azimuth ±180°: the camera still sees the
  // target and the estimate must be exact.
  const Intrinsics K{1000, 1000, 960, 540, {}};
  int checked = 0;
  for (double roll : {0.0, M_PI, -M_PI / 2}) {
    for (double pitch : {-M_PI / 2, M_PI / 2, 0.0}) {
      for (double yaw : {0.0, M_PI, -M_PI, M_PI / 2}) {
        for (double az : {0.0, M_PI, -M_PI}) {
          for (double el : {0.0, M_PI / 2, M_PI / 4}) {
            const Mat3 C_cv = camera_from_ned(roll, pitch, yaw, az, el);
            const Vec3 axis_v = C_cv.transpose() * Vec3::UnitZ();
            if (axis_v.z() < 0.3) continue;  // camera does not look down
            const Vec3 p_c(3, -4, -50);
            const double h = 37.0;
            const Vec3 P = p_c + axis_v * (h / axis_v.z());
            // Second point 2 m away in the plane, perpendicular to the axis' ground track.
            Vec3 dir = Vec3::UnitZ().cross(axis_v);
            if (dir.norm() < 1e-9) dir = Vec3::UnitX();
            const Vec3 Q = P + 2.0 * dir.normalized();
            Scene s;
            s.K = K;
            const Vec2 uv1 = cv_project(K, C_cv, p_c, P), uv2 = cv_project(K, C_cv, p_c, Q);
            const Estimate e = estimate(uv1, uv2, K, C_cv, 2.0, p_c);
            ASSERT_EQ(e.status, Status::ok);
            EXPECT_NEAR(e.altitude, h, 1e-9 * h);
            EXPECT_EIGEN_NEAR(e.centroid_ned, Vec3(0.5 * (P + Q)), 1e-9 * h);
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 50);
}
