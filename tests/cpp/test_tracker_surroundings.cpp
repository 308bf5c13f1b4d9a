// The tracker's surroundings (src/tracker_surroundings.hpp): the wide window sampled at pyramid
// level 1 through a deformation, and the correlation that compares two placements of it.
//
// Oracles: OpenCV's own resampling of a REAL photograph's level 1 (cv::pyrDown, as
// buildOpticalFlowPyramid builds it): cv::getRectSubPix for the undeformed grid, cv::warpAffine
// for rotated and scaled ones (its bilinear weights are quantized to 1/32 px, which bounds the
// difference by the local gradient); cv::matchTemplate (TM_CCOEFF_NORMED) for the correlation.
// Randomness is seeded.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "tracker_scenes.hpp"
#include "tracker_surroundings.hpp"  // src/, internal

using namespace relalt::detail;

namespace {

constexpr int kSide = surroundings_side(21);

cv::Mat level1_of(const char* name) {
  cv::Mat grey, l1;
  cv::cvtColor(relalt::test::scenes::load(name), grey, cv::COLOR_BGR2GRAY);
  cv::pyrDown(grey, l1);
  return l1;
}

const cv::Rect2d kAll(-1e9, -1e9, 2e9, 2e9);

TEST(Surroundings, SideIsThreeWindowsAtTwoPixels) {
  EXPECT_EQ(kSide, 31);  // 61 level-0 px for the default window of 21
  EXPECT_EQ(surroundings_side(11), 17);
}

TEST(Surroundings, UndeformedGridIsTheLevel1Patch) {
  const cv::Mat l1 = level1_of("graf1.png");
  cv::Mat l1f;
  l1.convertTo(l1f, CV_32F);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(80, 2.0 * l1.cols - 80), uy(80, 2.0 * l1.rows - 80);
  std::vector<float> s(kSide * kSide);
  for (int t = 0; t < 50; ++t) {
    const cv::Point2d c(ux(rng), uy(rng));  // level 0
    ASSERT_TRUE(sample_surroundings(l1, c, cv::Matx22d::eye(), kSide, kAll, s.data()));
    cv::Mat ref;
    cv::getRectSubPix(l1f, cv::Size(kSide, kSide), cv::Point2f(float(c.x / 2), float(c.y / 2)), ref, CV_32F);
    for (int k = 0; k < kSide * kSide; ++k) ASSERT_NEAR(s[k], ref.at<float>(k / kSide, k % kSide), 2e-3) << t;
  }
}

TEST(Surroundings, DeformedGridMatchesWarpAffine) {
  const cv::Mat l1 = level1_of("building.jpg");
  cv::Mat l1f, gx, gy;
  l1.convertTo(l1f, CV_32F);
  cv::Sobel(l1f, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(l1f, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  cv::Mat g = abs(gx) + abs(gy);
  cv::dilate(g, g, cv::Mat());  // the largest |∂x| + |∂y| around each pixel
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(120, 2.0 * l1.cols - 120), uy(120, 2.0 * l1.rows - 120);
  std::uniform_real_distribution<double> ua(-M_PI, M_PI), us(0.7, 1.4), ush(-0.2, 0.2);
  std::vector<float> s(kSide * kSide);
  const int h = kSide / 2;
  for (int t = 0; t < 50; ++t) {
    const cv::Point2d c(ux(rng), uy(rng));
    const double a = ua(rng), sc = us(rng);
    const cv::Matx22d M = cv::Matx22d(std::cos(a), -std::sin(a), std::sin(a), std::cos(a)) *
                          cv::Matx22d(sc, ush(rng), 0.0, sc * us(rng));
    ASSERT_TRUE(sample_surroundings(l1, c, M, kSide, kAll, s.data()));
    // Output pixel (i, j) of the inverse map reads level 1 at c/2 + M·(j − h, i − h).
    const cv::Matx23d A(M(0, 0), M(0, 1), c.x / 2 - h * (M(0, 0) + M(0, 1)),
                        M(1, 0), M(1, 1), c.y / 2 - h * (M(1, 0) + M(1, 1)));
    cv::Mat ref;
    cv::warpAffine(l1f, ref, cv::Mat(A), cv::Size(kSide, kSide), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
    for (int i = 0; i < kSide; ++i)
      for (int j = 0; j < kSide; ++j) {
        const double px = A(0, 0) * j + A(0, 1) * i + A(0, 2), py = A(1, 0) * j + A(1, 1) * i + A(1, 2);
        const cv::Point q(int(std::lround(px)), int(std::lround(py)));
        // Its weights come from a table of 1/32 px steps: up to 1/32 px off on each axis.
        ASSERT_NEAR(s[i * kSide + j], ref.at<float>(i, j), g.at<float>(q) / 24 + 0.02) << t << " " << i << " " << j;
      }
  }
}

TEST(Surroundings, OutsideTheValidRectIsNaNAndOutsideTheImageRefused) {
  const cv::Mat l1 = level1_of("graf1.png");
  std::vector<float> s(kSide * kSide);
  const cv::Point2d c(300.5, 250.25);
  // The frame ends 10 level-0 px right of c: the grid's columns beyond it are NaN, the rest not.
  const cv::Rect2d valid(0, 0, c.x + 10, 1e6);
  ASSERT_TRUE(sample_surroundings(l1, c, cv::Matx22d::eye(), kSide, valid, s.data()));
  for (int i = 0; i < kSide; ++i)
    for (int j = 0; j < kSide; ++j) {
      const bool out = c.x + 2.0 * (j - kSide / 2) > c.x + 10;
      EXPECT_EQ(std::isnan(s[i * kSide + j]), out) << i << " " << j;
    }
  EXPECT_FALSE(sample_surroundings(l1, cv::Point2d(20, 250), cv::Matx22d::eye(), kSide, kAll, s.data()));
  EXPECT_FALSE(sample_surroundings(l1, cv::Point2d(300, 2.0 * l1.rows - 20), cv::Matx22d::eye(), kSide, kAll, s.data()));
}

TEST(Surroundings, CorrelationIsMatchTemplatesOverTheSamplesBothHave) {
  std::mt19937 rng(3);
  std::normal_distribution<float> n(100.f, 30.f);
  std::uniform_real_distribution<double> u(0, 1);
  const int N = kSide * kSide;
  for (int t = 0; t < 40; ++t) {
    std::vector<float> a(N), b(N);
    for (int k = 0; k < N; ++k) a[k] = n(rng), b[k] = 0.6f * a[k] + 0.8f * n(rng);
    const double p = t < 10 ? 0.0 : 0.3 * u(rng);  // share of NaN in each
    std::vector<float> ca, cb;
    for (int k = 0; k < N; ++k) {
      if (u(rng) < p) a[k] = NAN;
      if (u(rng) < p) b[k] = NAN;
      if (!std::isnan(a[k]) && !std::isnan(b[k])) ca.push_back(a[k]), cb.push_back(b[k]);
    }
    cv::Mat r;
    cv::matchTemplate(cv::Mat(1, int(ca.size()), CV_32F, ca.data()), cv::Mat(1, int(cb.size()), CV_32F, cb.data()),
                      r, cv::TM_CCOEFF_NORMED);
    EXPECT_NEAR(correlation(a.data(), b.data(), N), r.at<float>(0, 0), 1e-5) << t;
  }
}

TEST(Surroundings, CorrelationIsNaNWhenFlatOrMostlyMissing) {
  const int N = kSide * kSide;
  std::vector<float> a(N), b(N, 50.f);
  for (int k = 0; k < N; ++k) a[k] = float(k % 17);
  EXPECT_TRUE(std::isnan(correlation(a.data(), b.data(), N)));  // b flat
  b = a;
  EXPECT_NEAR(correlation(a.data(), b.data(), N), 1.0, 1e-12);
  for (int k = 0; k < N / 2 + 1; ++k) b[k] = NAN;
  EXPECT_TRUE(std::isnan(correlation(a.data(), b.data(), N)));  // fewer than half left
}

}  // namespace
