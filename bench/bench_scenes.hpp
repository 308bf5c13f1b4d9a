// bench_scenes.hpp — varied, realistic frames for the benchmarks (any benchmark may use them).
//
// Each frame is a UAV pose (roll, pitch within ±30°, any yaw), a gimbal (any azimuth, elevation
// 30°…90° down), a camera centre, and a ground target of known length (0.5…20 m) lying on the
// level plane 5…500 m below, both of whose points the 1920×1080 camera sees. The pixels are the
// exact projections (with the camera's distortion), so every frame estimates with Status::ok.
// Seeded: the same frames on every run. Varied, so the branch predictor cannot learn one frame.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "relalt/relalt.hpp"

namespace relalt::bench {

struct Frame {
  double roll, pitch, yaw, azimuth, elevation;  ///< [rad]
  Mat3 C_cv;                                    ///< camera_from_ned(the angles above)
  Vec2 uv1, uv2;                                ///< pixels of the target's two points
  double length;                                ///< [m]
  Vec3 p_c_ned;                                 ///< camera centre [m]
  double altitude;                              ///< true h [m]
};

/// 1920×1080 intrinsics, f = 1400 px; `distorted` adds a mild barrel lens (k1 = −0.08 …).
inline Intrinsics bench_intrinsics(bool distorted) {
  Intrinsics K;
  K.fx = 1400.0;
  K.fy = 1402.0;
  K.cx = 959.5;
  K.cy = 539.5;
  if (distorted) K.distortion = {-0.08, 0.012, 2e-4, -3e-4, 0.0};
  return K;
}

inline std::vector<Frame> make_frames(std::size_t n, const Intrinsics& K, std::uint64_t seed = 42) {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  std::mt19937_64 rng(seed);
  auto U = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  std::vector<Frame> frames;
  frames.reserve(n);
  while (frames.size() < n) {
    Frame f{};
    f.roll = U(-30, 30) * kDeg;
    f.pitch = U(-30, 30) * kDeg;
    f.yaw = U(-180, 180) * kDeg;
    f.azimuth = U(-180, 180) * kDeg;
    f.elevation = U(30, 90) * kDeg;
    f.C_cv = camera_from_ned(f.roll, f.pitch, f.yaw, f.azimuth, f.elevation);
    f.altitude = std::exp(U(std::log(5.0), std::log(500.0)));
    f.length = U(0.5, 20.0);
    f.p_c_ned = Vec3(U(-1000, 1000), U(-1000, 1000), -f.altitude - U(0, 50));
    // A ray through a random pixel (undistorted coordinates; projection adds the distortion).
    const Vec3 ray_c(U(-0.6, 0.6), U(-0.35, 0.35), 1.0);
    const Vec3 ray_v = f.C_cv.transpose() * ray_c;
    if (ray_v.z() < 0.1) continue;  // too near the horizon
    const Vec3 P = f.p_c_ned + ray_v * (f.altitude / ray_v.z());
    const double th = U(-180, 180) * kDeg;
    const Vec3 Q = P + f.length * Vec3(std::cos(th), std::sin(th), 0.0);
    if (project(K, f.C_cv * (P - f.p_c_ned), &f.uv1) != Status::ok) continue;
    if (project(K, f.C_cv * (Q - f.p_c_ned), &f.uv2) != Status::ok) continue;
    auto inside = [](const Vec2& uv) { return uv.x() >= 0 && uv.x() <= 1919 && uv.y() >= 0 && uv.y() <= 1079; };
    if (!inside(f.uv1) || !inside(f.uv2) || (f.uv1 - f.uv2).norm() < 2.0) continue;
    if (estimate(f.uv1, f.uv2, K, f.C_cv, f.length, f.p_c_ned).status != Status::ok) continue;
    frames.push_back(f);
  }
  return frames;
}

/// The same frames in estimate_batch()'s row-major arrays.
struct BatchArrays {
  std::vector<double> pixels, C_cv, length, camera_ned;
  explicit BatchArrays(const std::vector<Frame>& frames) {
    for (const Frame& f : frames) {
      pixels.insert(pixels.end(), {f.uv1.x(), f.uv1.y(), f.uv2.x(), f.uv2.y()});
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) C_cv.push_back(f.C_cv(r, c));
      length.push_back(f.length);
      camera_ned.insert(camera_ned.end(), {f.p_c_ned.x(), f.p_c_ned.y(), f.p_c_ned.z()});
    }
  }
  BatchInput input() const {
    BatchInput in;
    in.n = length.size();
    in.pixels = pixels.data();
    in.C_cv = C_cv.data();
    in.length = length.data();
    in.camera_ned = camera_ned.data();
    return in;
  }
};

/// Output buffers for estimate_batch().
struct BatchBuffers {
  std::vector<Status> status;
  std::vector<double> altitude, depths, points_ned, centroid_ned;
  explicit BatchBuffers(std::size_t n)
      : status(n), altitude(n), depths(2 * n), points_ned(6 * n), centroid_ned(3 * n) {}
  BatchOutput output() {
    return BatchOutput{status.data(), altitude.data(), depths.data(), points_ned.data(), centroid_ned.data()};
  }
};

}  // namespace relalt::bench
