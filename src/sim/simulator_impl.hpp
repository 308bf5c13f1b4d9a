// Internal to the simulator (src/sim/): Simulator::Impl, the state a Simulator keeps and the
// jobs done on it, each defined in its own file:
//   trajectory.cpp  the target's motion, the camera's pose, the truth at a time, capture times
//   telemetry.cpp   telemetry samples (exact or noisy) at their times
//   scene.cpp       what every frame is rendered from: the ray map, the footprint, the ground
//                   texture, the target's textures
//   render.cpp      one clean frame: the ground, then the target (built -fno-trapping-math)
//   effects.cpp     exposure (motion blur), optical blur, drift, pixel noise, JPEG
//   simulator.cpp   the public Simulator: construction, checks, the calls of sim.hpp
// The model and the conventions are sim.hpp's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "common.hpp"
#include "random.hpp"
#include "relalt/sim.hpp"

namespace relalt::sim {

using namespace detail;

struct Simulator::Impl {
  Scenario s;
  // Motion generators.
  Smooth tgt_r, tgt_s, wander[3], yaw_n, roll_n, pitch_n, jit_az, jit_el;
  Smooth gain_n, offset_n;  // exposure drift
  // Camera.
  Mat3 Kmat;
  cv::Mat rays;  // CV_32FC2 undistorted normalized (x, y) per pixel; NaN where undistortion fails
  // Ground texture.
  cv::Mat ground_pad;  // the tile with a wrapped border of `pad` texels
  cv::Mat ground;      // view of the tile inside ground_pad
  double texel = 0.0;
  int pad = kPad;      // wider for a (small) image tile, so that warpPerspective's fast path fits
  // Target texture (premultiplied gray and alpha), its texel, and the saddle coordinates.
  // Target textures at several resolutions (a mip ladder, ×1.25 per step); a frame uses the
  // finest whose texel is at least the pixel footprint, so bilinear sampling anti-aliases.
  struct TargetLevel {
    cv::Mat gray, alpha;  // gray is 0 outside the plate (premultiplied by alpha)
    double texel = 0.0, col_mid = 0.0, row_mid = 0.0;
  };
  std::vector<TargetLevel> tgt_levels;
  double fp_min = 0.0, fp_max = 0.0;
  double footprint = 0.0;
  std::vector<std::int16_t> noise_table;  // W·H + extra samples of σ·N(0,1), in 1/16 gray levels
  static constexpr std::size_t noise_table_extra = 1 << 16;

  void build_noise();

  // -- motion --
  struct TargetState {
    Vec2 c = Vec2::Zero(), v = Vec2::Zero();
    double heading = 0.0;
  };

  TargetState target_at(double t) const;

  struct Pose {
    Vec3 uav = Vec3::Zero();
    Vec3 euler = Vec3::Zero();
    Mat3 C_bv = Mat3::Identity(), C_gb = Mat3::Identity();
    double az = 0.0, el = 0.0;
  };

  Pose pose_at(double t, const TargetState& ts) const;

  Truth truth_at(double t) const;

  /// Truth::corners_ned / corner_pixels of the marker style: corners 0 and 1 are the points, the
  /// print lies to the left of the heading f (its top edge runs front to rear).
  void marker_corners(const Vec3& f, Truth& tr) const;

  double capture_time(int k) const;

  // -- telemetry --
  TelemetrySample telemetry_from(double stamp, const Truth& tr, bool noisy, std::uint64_t j) const;

  double telemetry_start() const { return -s.timing.telemetry_lead; }
  double telemetry_time(long j) const { return telemetry_start() + double(j) / s.timing.telemetry_rate; }

  std::vector<TelemetrySample> telemetry(double t0, double t1) const;

  // -- rendering --
  void build_rays();

  /// Metres per pixel (sqrt of the area) on the target plane at pixel uv, or NaN.
  double footprint_at(const Truth& tr, const Vec2& uv) const;

  void build_footprint();

  void build_ground();

  TargetLevel make_target_level(int nL) const;

  /// Car in plan view (x forward, y right, metres from the centre): body |x/a|^8 + |y/b|^2 <= 1
  /// (a = length/2, b = width/2: straight-ish sides, bumpers curved in plan with a radius of
  /// 4·b²/a at their ends, rounded corners), so its outline crosses the axis exactly at the two
  /// points (±a, 0). Windscreen and rear window dark, the windscreen the larger; a dark badge on
  /// the centre line near each end (a maker's badge on the bonnet and boot lid): a bumper alone
  /// fixes its end point only along the axis, the badge gives a tracker's window a 2-D feature.
  TargetLevel make_car_level(int nL, TargetLevel L) const;

  /// A marker (TargetSpec::marker_bits) of nL texels a side, nL a multiple of the cells, on a
  /// white quiet zone: corner 0 (point 0, front) at column c_front, corner 1 (point 1) at c_rear,
  /// both on row r_top; the print's x runs towards −column, its y towards −row (a 180° turn of
  /// the texture axes, so not mirrored).
  TargetLevel make_marker_level(int nL, TargetLevel L) const;

  void build_target();

  const TargetLevel& target_level(const Truth& tr) const;

  /// Texture → camera-ray homography pieces. Ground: X − p_c = A · (col, row, 1).
  Mat3 ground_A(const Truth& tr, double col0, double row0) const;

  Mat3 target_B(const Truth& tr, const TargetLevel& lv) const;

  static constexpr int kPad = 2;       // wrapped border around the ground tile [texels]
  static constexpr int kSky = 200;     // gray level of rays at or above the horizon
  static constexpr double kZmin = 0.02;  // rays within ~1° of the horizon show the sky

  void render_ground(const Truth& tr, cv::Mat& out) const;

  void render_target(const Truth& tr, cv::Mat& out) const;

  void render_clean(const Truth& tr, cv::Mat& out) const;

  /// Sub-render times of an exposure centred on t (sim.hpp, model: motion blur).
  std::vector<double> exposure_times(double t) const;

  /// The fewest sub-renders (1–16) that keep successive ones ≤ 0.5 px apart: the largest image
  /// motion over the exposure of the target points and of the ground seen at the image corners
  /// (one — the mid-exposure pose — when everything moves less than half a pixel).
  int auto_exposure_samples(double t, double E) const;

  /// The frame at capture time t: the mean of the exposure's sub-renders (float accumulation).
  void render_exposure(double t, cv::Mat& out) const;

  /// Optical blur, exposure drift, pixel noise, JPEG (sim.hpp, model: image degradations).
  void add_effects(int k, const Truth& tr, cv::Mat& out) const;
};

}  // namespace relalt::sim
