// camera.hpp against cv::projectPoints, and the undistortion round trip over whole images.
#include <opencv2/calib3d.hpp>

#include "eigen_gtest.hpp"
#include "relalt/camera.hpp"

using namespace relalt;
using relalt::test::uniform;

namespace {

struct Cam {
  Intrinsics K;
  int width, height;
};

// The calibrated lens of OpenCV's left*.jpg (left_intrinsics.yml), a mild lens, a wide lens, none.
std::vector<Cam> cameras() {
  std::vector<Cam> c;
  Intrinsics real{535.91573396163199, 535.91573396163199, 342.28315473308373, 235.57082909788173,
                  {-0.26637260909660682, -0.038588898922304653, 0.0017831947042852964,
                   -0.00028122100441115472, 0.23839153080878486}};
  c.push_back({real, 640, 480});
  c.push_back({Intrinsics{1400, 1402, 959.5, 539.5, {-0.08, 0.03, 0.0005, -0.0004, -0.005}}, 1920, 1080});
  c.push_back({Intrinsics{1800, 1800, 1920.3, 1079.7, {0.12, -0.2, -0.001, 0.0015, 0.09}}, 3840, 2160});
  c.push_back({Intrinsics{800, 800, 319.5, 239.5, {}}, 640, 480});
  return c;
}

cv::Vec2d cv_project(const Intrinsics& K, const Vec3& X) {
  std::vector<cv::Point3d> obj{{X.x(), X.y(), X.z()}};
  std::vector<cv::Point2d> img;
  const cv::Matx33d A(K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
  const std::vector<double> dist(K.distortion.begin(), K.distortion.end());
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), A, dist, img);
  return {img[0].x, img[0].y};
}

}  // namespace

TEST(Camera, ProjectMatchesOpenCV) {
  std::mt19937_64 rng(11);
  for (const Cam& c : cameras()) {
    for (int i = 0; i < 2000; ++i) {
      const Vec3 X(uniform(rng, -0.6, 0.6), uniform(rng, -0.45, 0.45), 1.0);
      const Vec3 Xs = X * uniform(rng, 0.1, 1000.0);
      Vec2 uv;
      ASSERT_EQ(project(c.K, Xs, &uv), Status::ok);
      const cv::Vec2d ref = cv_project(c.K, Xs);
      ASSERT_NEAR(uv.x(), ref[0], 1e-9);
      ASSERT_NEAR(uv.y(), ref[1], 1e-9);
    }
  }
}

TEST(Camera, RoundTripOverTheWholeImageWithin1e6Pixel) {
  for (const Cam& c : cameras()) {
    double worst = 0.0;
    const int step = c.width / 64;
    for (int v = 0; v <= c.height; v += step) {
      for (int u = 0; u <= c.width; u += step) {
        const Vec2 uv(u - 0.5, v - 0.5);  // pixel edges, including the corners of the image
        Vec3 b;
        ASSERT_EQ(unproject(c.K, uv, &b), Status::ok) << uv.transpose();
        ASSERT_NEAR(b.norm(), 1.0, 1e-15);
        const cv::Vec2d back = cv_project(c.K, b);  // independent forward model
        worst = std::max(worst, std::hypot(back[0] - uv.x(), back[1] - uv.y()));
      }
    }
    EXPECT_LE(worst, 1e-6) << "fx " << c.K.fx;
  }
}

TEST(Camera, UndistortAgreesWithIteratedOpenCV) {
  const Cam c = cameras()[1];
  const cv::Matx33d A(c.K.fx, 0, c.K.cx, 0, c.K.fy, c.K.cy, 0, 0, 1);
  const std::vector<double> dist(c.K.distortion.begin(), c.K.distortion.end());
  std::mt19937_64 rng(12);
  for (int i = 0; i < 200; ++i) {
    const Vec2 uv(uniform(rng, 0, c.width), uniform(rng, 0, c.height));
    std::vector<cv::Point2d> in{{uv.x(), uv.y()}}, out;
    cv::undistortPoints(in, out, A, dist, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
    Vec2 xy;
    ASSERT_EQ(undistort(c.K, uv, &xy), Status::ok);
    EXPECT_NEAR(xy.x(), out[0].x, 1e-8);
    EXPECT_NEAR(xy.y(), out[0].y, 1e-8);
  }
}

TEST(Camera, NoDistortionIsThePinhole) {
  const Intrinsics K{500, 600, 320, 240, {}};
  Vec3 b;
  ASSERT_EQ(unproject(K, Vec2(820, 840), &b), Status::ok);
  EXPECT_EIGEN_NEAR(b, Vec3(1, 1, 1).normalized(), 1e-15);
}

TEST(Camera, StatusesForBadInput) {
  const Intrinsics K = cameras()[0].K;
  Vec3 b = Vec3::Zero();
  Vec2 uv;
  EXPECT_EQ(unproject(K, Vec2(NAN, 1), &b), Status::non_finite_input);
  EXPECT_EQ(project(K, Vec3(0, 0, -1), &uv), Status::behind_camera);
  EXPECT_EQ(project(K, Vec3(1, 0, 0), &uv), Status::behind_camera);
  EXPECT_EQ(project(K, Vec3(INFINITY, 0, 1), &uv), Status::non_finite_input);
  // This real lens' radial map is monotone everywhere: even far pixels have a unique inverse.
  ASSERT_EQ(unproject(K, Vec2(1e4, 1e4), &b), Status::ok);
  ASSERT_EQ(project(K, b, &uv), Status::ok);
  EXPECT_NEAR(uv.x(), 1e4, 1e-6);
  // Strong barrel (k1 = −0.4): r·ρ(r) peaks at r² = 5/6, x_d ≈ 0.609; beyond, no inverse exists.
  const Intrinsics barrel{500, 500, 320, 240, {-0.4, 0, 0, 0, 0}};
  EXPECT_EQ(unproject(barrel, Vec2(320 + 500 * 0.6, 240), &b), Status::ok);
  EXPECT_EQ(unproject(barrel, Vec2(320 + 500 * 0.62, 240), &b), Status::undistort_failed);
  EXPECT_EQ(unproject(barrel, Vec2(1e5, 1e5), &b), Status::undistort_failed);
  EXPECT_EQ(unproject(barrel, Vec2(-4000, 240), &b), Status::undistort_failed);
  Intrinsics bad = K;
  EXPECT_TRUE(bad.valid());
  bad.fx = 0;
  EXPECT_FALSE(bad.valid());
  bad = K;
  bad.distortion[4] = NAN;
  EXPECT_FALSE(bad.valid());
}
