// Test scenes for the tracker: REAL photographs (Debian opencv-doc) warped with known
// homographies H_k (photo → frame k) by cv::warpPerspective (bilinear, the photo mirrored
// beyond its edges), so that a point of the photo is at H_k·X in frame k exactly.
#pragma once

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace relalt::test::scenes {

inline const std::string kData = RELALT_OPENCV_DATA_DIR;

inline cv::Mat load(const std::string& name) {
  cv::Mat m = cv::imread(kData + "/" + name, cv::IMREAD_COLOR);
  EXPECT_FALSE(m.empty()) << "install Debian's opencv-doc: " << kData << "/" << name;
  return m;
}

inline cv::Point2d apply(const cv::Matx33d& H, const cv::Point2d& p) {
  const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1.0);
  return {v[0] / v[2], v[1] / v[2]};
}

inline cv::Mat render(const cv::Mat& photo, const cv::Matx33d& H, const cv::Size& size) {
  cv::Mat out;
  cv::warpPerspective(photo, out, cv::Mat(H), size, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  return out;
}

/// A smooth camera path: sinusoidal translation of peak speed `speed` px/frame, rotation,
/// scale and a perspective term, about the frame centre, plus a fixed offset.
struct Path {
  double speed = 12.5;   // px/frame, peak, of the translation
  double rot = 0.05;     // rad, amplitude
  double scale = 0.05;   // relative, amplitude
  double persp = 2e-5;   // 1/px, amplitude
  cv::Point2d offset{0, 0};
};

inline cv::Matx33d pose(const Path& p, int k, const cv::Size& frame, const cv::Size& photo) {
  const double w = 0.19;  // rad/frame: a period of 33 frames, so the motion reverses
  const double A = p.speed / w;
  const double tx = A * std::sin(w * k) + p.offset.x, ty = 0.6 * A * std::sin(0.7 * w * k + 1.0) + p.offset.y;
  const double th = p.rot * std::sin(0.1 * k), s = 1.0 + p.scale * std::sin(0.13 * k);
  const double px = p.persp * std::sin(0.11 * k);
  const cv::Matx33d Tc(1, 0, frame.width / 2.0 + tx, 0, 1, frame.height / 2.0 + ty, 0, 0, 1);
  const cv::Matx33d R(s * std::cos(th), -s * std::sin(th), 0, s * std::sin(th), s * std::cos(th), 0, 0, 0, 1);
  const cv::Matx33d P(1, 0, 0, 0, 1, 0, px, 0, 1);
  const cv::Matx33d Tp(1, 0, -photo.width / 2.0, 0, 1, -photo.height / 2.0, 0, 0, 1);
  return Tc * R * P * Tp;
}

/// Pure translation by t_k (photo centred in the frame at t = 0).
inline cv::Matx33d translation(const cv::Point2d& t, const cv::Size& frame, const cv::Size& photo) {
  return cv::Matx33d(1, 0, frame.width / 2.0 - photo.width / 2.0 + t.x,
                     0, 1, frame.height / 2.0 - photo.height / 2.0 + t.y, 0, 0, 1);
}

struct Sequence {
  std::vector<cv::Mat> frames;
  std::vector<cv::Matx33d> H;
};

template <typename PoseFn>
Sequence make_sequence(const cv::Mat& photo, const cv::Size& size, int n, PoseFn fn) {
  Sequence s;
  for (int k = 0; k < n; ++k) {
    s.H.push_back(fn(k));
    s.frames.push_back(render(photo, s.H.back(), size));
  }
  return s;
}

inline cv::Mat grey(const cv::Mat& m) {
  if (m.channels() == 1) return m;
  cv::Mat g;
  cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
  return g;
}

}  // namespace relalt::test::scenes
