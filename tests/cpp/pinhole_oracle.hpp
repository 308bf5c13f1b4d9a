// The estimator tests' projection oracle where OpenCV is not available (the estimator suite is
// built without OpenCV, with PX4's flags, also for ARM): OpenCV's documented camera model
// (calib3d, "Detailed description": k1, k2, p1, p2, k3) written out here, independently of
// camera.hpp (which inverts it iteratively). test_oracle.cpp checks this function against
// cv::projectPoints at random poses, so the chain to OpenCV's own code is kept.
#pragma once

#include <Eigen/Core>

#include "relalt/camera.hpp"
#include "relalt/frames.hpp"

namespace relalt::test {

/// Pixel of X_ned seen by a camera at p_c with attitude C_cv and intrinsics K.
inline Vec2 project(const Intrinsics& K, const Mat3& C_cv, const Vec3& p_c, const Vec3& X_ned) {
  const Vec3 X = C_cv * (X_ned - p_c);
  const double x = X.x() / X.z(), y = X.y() / X.z();
  const double k1 = K.distortion[0], k2 = K.distortion[1], p1 = K.distortion[2],
               p2 = K.distortion[3], k3 = K.distortion[4];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  return {K.fx * xd + K.cx, K.fy * yd + K.cy};
}

}  // namespace relalt::test
