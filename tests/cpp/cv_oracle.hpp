// The independent projection oracle of the tests: a NED point through a camera pose by
// cv::projectPoints (OpenCV's own pinhole + distortion model, not camera.hpp).
#pragma once

#include <opencv2/calib3d.hpp>

#include <vector>

#include "relalt/camera.hpp"
#include "relalt/frames.hpp"

namespace relalt::test {

/// Pixel of X_ned seen by a camera at p_c with attitude C_cv and intrinsics K.
inline Vec2 cv_project(const Intrinsics& K, const Mat3& C_cv, const Vec3& p_c, const Vec3& X_ned) {
  cv::Matx33d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = C_cv(i, j);
  cv::Vec3d rvec;
  cv::Rodrigues(R, rvec);
  const Vec3 t = -C_cv * p_c;
  std::vector<cv::Point3d> obj{{X_ned.x(), X_ned.y(), X_ned.z()}};
  std::vector<cv::Point2d> img;
  const cv::Matx33d A(K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
  const std::vector<double> dist(K.distortion.begin(), K.distortion.end());
  cv::projectPoints(obj, rvec, cv::Vec3d(t.x(), t.y(), t.z()), A, dist, img);
  return {img[0].x, img[0].y};
}

}  // namespace relalt::test
