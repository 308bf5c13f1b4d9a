// frames.hpp against second constructions (Eigen AngleAxis / Quaternion, homogeneous transforms).
#include <Eigen/Geometry>

#include "eigen_gtest.hpp"
#include "relalt/frames.hpp"

using namespace relalt;
using relalt::test::deg;
using relalt::test::uniform;

namespace {

Mat3 Rx(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 Ry(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 Rz(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

// Body axes in NED: yaw about z, then pitch about the new y, then roll about the new x.
Mat3 C_bv_oracle(double roll, double pitch, double yaw) {
  return (Rz(yaw) * Ry(pitch) * Rx(roll)).transpose();
}

// PX4 matrix's Euler → quaternion (3-2-1), written out independently of frames.hpp.
Eigen::Vector4d q_from_euler(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
  return {cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
          cr * cp * sy - sr * sp * cy};
}

}  // namespace

TEST(Frames, EulerMatchesAngleAxisComposition) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 2000; ++i) {
    const double r = uniform(rng, -M_PI, M_PI), p = uniform(rng, -M_PI / 2, M_PI / 2),
                 y = uniform(rng, -M_PI, M_PI);
    const Mat3 C = body_from_ned(r, p, y);
    ASSERT_EIGEN_NEAR(C, C_bv_oracle(r, p, y), 1e-14);
    ASSERT_TRUE(is_rotation(C, 1e-12));
  }
}

TEST(Frames, SingularCornersPitchPlusMinus90AndHalfTurns) {
  for (double p : {-M_PI / 2, M_PI / 2}) {
    for (double r : {0.0, 0.3, M_PI, -M_PI}) {
      for (double y : {0.0, M_PI, -M_PI, 2.0}) {
        const Mat3 C = body_from_ned(r, p, y);
        EXPECT_EIGEN_NEAR(C, C_bv_oracle(r, p, y), 1e-15);
        EXPECT_TRUE(is_rotation(C, 1e-12));
        // Forward axis points straight down (p=+90°) or up (p=−90°).
        EXPECT_NEAR(C.row(0).z(), -std::sin(p), 1e-15);
      }
    }
  }
  // 180° about each axis.
  EXPECT_EIGEN_NEAR(body_from_ned(M_PI, 0, 0), Mat3(Vec3(1, -1, -1).asDiagonal()), 1e-15);
  EXPECT_EIGEN_NEAR(body_from_ned(0, M_PI, 0), Mat3(Vec3(-1, 1, -1).asDiagonal()), 1e-15);
  EXPECT_EIGEN_NEAR(body_from_ned(0, 0, M_PI), Mat3(Vec3(-1, -1, 1).asDiagonal()), 1e-15);
}

TEST(Frames, QuaternionMatchesEigenAndEuler) {
  std::mt19937_64 rng(2);
  for (int i = 0; i < 2000; ++i) {
    const double r = uniform(rng, -M_PI, M_PI), p = uniform(rng, -M_PI / 2, M_PI / 2),
                 y = uniform(rng, -M_PI, M_PI);
    const Eigen::Vector4d q = q_from_euler(r, p, y);
    const Mat3 C = body_from_ned_quaternion(q[0], q[1], q[2], q[3]);
    ASSERT_EIGEN_NEAR(C, body_from_ned(r, p, y), 1e-14);
    const Eigen::Quaterniond qe(q[0], q[1], q[2], q[3]);
    ASSERT_EIGEN_NEAR(C, qe.toRotationMatrix().transpose(), 1e-14);
    // Sign ambiguity and scale do not matter.
    ASSERT_EIGEN_NEAR(body_from_ned_quaternion(-3 * q[0], -3 * q[1], -3 * q[2], -3 * q[3]), C, 1e-14);
  }
  // 180° turns as quaternions: about z (heading south).
  EXPECT_EIGEN_NEAR(body_from_ned_quaternion(0, 0, 0, 1), body_from_ned(0, 0, M_PI), 1e-15);
  EXPECT_EIGEN_NEAR(body_from_ned_quaternion(0, 1, 0, 0), body_from_ned(M_PI, 0, 0), 1e-15);
}

TEST(Frames, GimbalMatchesAngleAxisAndPositiveElevationLooksDown) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 1000; ++i) {
    const double az = uniform(rng, -M_PI, M_PI), el = uniform(rng, -M_PI / 2, M_PI / 2);
    // Optical axis: turn about body z by az, then tilt down by el (a rotation of −el about y).
    const Mat3 C_bg = Rz(az) * Ry(-el);
    ASSERT_EIGEN_NEAR(gimbal_from_body(az, el), C_bg.transpose(), 1e-14);
  }
  const Vec3 axis_b = gimbal_from_body(0.0, deg(90)).transpose() * Vec3::UnitX();
  EXPECT_EIGEN_NEAR(axis_b, Vec3(0, 0, 1), 1e-15);  // nadir
  const Vec3 axis2 = gimbal_from_body(deg(90), deg(30)).transpose() * Vec3::UnitX();
  EXPECT_GT(axis2.z(), 0.0);  // down
  EXPECT_GT(axis2.y(), 0.0);  // to the right
}

TEST(Frames, MountsAreProperRotations) {
  EXPECT_TRUE(is_rotation(camera_from_gimbal(Mount::opencv), 0));
  EXPECT_TRUE(is_rotation(camera_from_gimbal(Mount::paper), 0));
  // Both put the optical axis (camera z) on gimbal x.
  EXPECT_EIGEN_NEAR(camera_from_gimbal(Mount::opencv).row(2), Vec3::UnitX().transpose(), 0);
  EXPECT_EIGEN_NEAR(camera_from_gimbal(Mount::paper).row(2), Vec3::UnitX().transpose(), 0);
}

TEST(Frames, NadirSanityNorthUpEastRight) {
  // docs/design.md, Conventions: nadir camera, level body, yaw 0, default mount.
  const Mat3 C_cv = camera_from_ned(0, 0, 0, 0, deg(90));
  const Vec3 north_c = C_cv * Vec3(1, 0, 10);  // a point north of and below the camera
  const Vec3 east_c = C_cv * Vec3(0, 1, 10);
  EXPECT_LT(north_c.y() / north_c.z(), 0.0);  // v < cy: above the centre
  EXPECT_NEAR(north_c.x(), 0.0, 1e-12);
  EXPECT_GT(east_c.x() / east_c.z(), 0.0);    // u > cx: right of the centre
  EXPECT_NEAR(east_c.y(), 0.0, 1e-12);
  // Heading east: east now appears up.
  const Mat3 C_e = camera_from_ned(0, 0, deg(90), 0, deg(90));
  const Vec3 e2 = C_e * Vec3(0, 1, 10);
  EXPECT_LT(e2.y(), 0.0);
  // Forward camera (elevation 0), level: the horizon is at the image centre row.
  const Mat3 C_f = camera_from_ned(0, 0, 0, 0, 0);
  EXPECT_EIGEN_NEAR(C_f * Vec3(1, 0, 0), Vec3(0, 0, 1), 1e-15);
  EXPECT_EIGEN_NEAR(C_f * Vec3(0, 0, 1), Vec3(0, 1, 0), 1e-15);  // down is image-down
}

TEST(Frames, CameraFromNedComposes) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 500; ++i) {
    const double r = uniform(rng, -1, 1), p = uniform(rng, -1, 1), y = uniform(rng, -3, 3),
                 az = uniform(rng, -3, 3), el = uniform(rng, 0, 1.5);
    for (Mount m : {Mount::opencv, Mount::paper}) {
      const Mat3 C = camera_from_ned(r, p, y, az, el, m);
      ASSERT_EIGEN_NEAR(C, camera_from_gimbal(m) * (Rz(az) * Ry(-el)).transpose() * C_bv_oracle(r, p, y),
                        1e-14);
    }
  }
}

TEST(Frames, CameraPositionMatchesHomogeneousTransforms) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 500; ++i) {
    const Vec3 p_uav(uniform(rng, -100, 100), uniform(rng, -100, 100), uniform(rng, -100, 0));
    const double r = uniform(rng, -1, 1), p = uniform(rng, -1, 1), y = uniform(rng, -3, 3),
                 az = uniform(rng, -3, 3), el = uniform(rng, 0, 1.5);
    const Vec3 r_b = Vec3::Random() * 0.3, r_g = Vec3::Random() * 0.05;
    // HTM chain: T_vb (body pose in NED), T_bg (gimbal pivot pose in body); camera at r_g in g.
    Eigen::Isometry3d T_vb = Eigen::Isometry3d::Identity();
    T_vb.linear() = Rz(y) * Ry(p) * Rx(r);
    T_vb.translation() = p_uav;
    Eigen::Isometry3d T_bg = Eigen::Isometry3d::Identity();
    T_bg.linear() = Rz(az) * Ry(-el);
    T_bg.translation() = r_b;
    const Vec3 expect = T_vb * (T_bg * r_g);
    const Mat3 C_bv = body_from_ned(r, p, y);
    ASSERT_EIGEN_NEAR(camera_position(p_uav, C_bv, r_b, gimbal_from_body(az, el), r_g), expect, 1e-12);
    ASSERT_EIGEN_NEAR(camera_position(p_uav, C_bv, r_b), Vec3(T_vb * r_b), 1e-12);
  }
}

TEST(Frames, IsRotationRejects) {
  Mat3 R = body_from_ned(0.1, 0.2, 0.3);
  EXPECT_TRUE(is_rotation(R));
  Mat3 S = R * 1.001;
  EXPECT_FALSE(is_rotation(S));
  Mat3 M = R;
  M.row(0) *= -1;  // reflection
  EXPECT_FALSE(is_rotation(M));
  Mat3 N = R;
  N(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(is_rotation(N));
  EXPECT_FALSE(is_rotation(Mat3::Zero()));
}
