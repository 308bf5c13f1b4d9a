// validate(): every field of a Scenario in range, or std::invalid_argument naming it (sim.hpp).
#include "validate.hpp"

#include <cmath>

#include "common.hpp"

namespace relalt::sim {

using namespace detail;

namespace detail {

void check_marker_bits(const cv::Mat& bits) {
  if (bits.empty()) bad("target.marker_bits must be given for style marker (relalt::marker_bitmap())");
  if (bits.type() != CV_8UC1 || bits.rows != bits.cols || bits.rows < 3 || bits.rows > 256)
    bad("target.marker_bits must be a square CV_8UC1 bitmap of 3 to 256 cells a side");
  double lo = 0, hi = 0;
  cv::minMaxLoc(bits, &lo, &hi);
  if (hi > 1) bad("target.marker_bits must hold only 0 (black) and 1 (white)");
}


}  // namespace detail

void validate(const Scenario& s) {
  const CameraSpec& c = s.camera;
  if (c.width < 8 || c.height < 8 || c.width > 16384 || c.height > 16384)
    bad("camera.width and camera.height must be in [8, 16384]");
  if (!c.intrinsics.valid()) bad("camera.intrinsics must be finite with fx, fy > 0");
  const GroundSpec& g = s.ground;
  if (!std::isfinite(g.elevation) || !std::isfinite(g.origin_altitude))
    bad("ground.elevation and ground.origin_altitude must be finite");
  if (g.image.empty()) {
    if (g.tile < 256 || g.tile > 16384 || (g.tile & (g.tile - 1)) != 0)
      bad("ground.tile must be a power of two in [256, 16384]");
    if (!(g.texel >= 0.0) || !std::isfinite(g.texel)) bad("ground.texel must be >= 0 (0: automatic)");
    if (!(g.shape_coverage >= 0.0 && g.shape_coverage <= 10.0)) bad("ground.shape_coverage must be in [0, 10]");
  } else {
    if (g.image.depth() != CV_8U || (g.image.channels() != 1 && g.image.channels() != 3))
      bad("ground.image must be 8-bit with 1 or 3 channels");
    if (g.image.cols < 16 || g.image.rows < 16 || g.image.cols > 8192 || g.image.rows > 8192)
      bad("ground.image must be 16 to 8192 pixels a side");
    if (!(g.image_gsd > 0.0) || !std::isfinite(g.image_gsd)) bad("ground.image_gsd must be > 0");
  }
  if (g.road.enabled && !(g.road.width > 0 && g.road.line_width > 0 && g.road.dash > 0 &&
                          std::isfinite(g.road.east)))
    bad("ground.road: width, line_width, dash must be > 0 and east finite");
  const TargetSpec& t = s.target;
  if (t.style != TargetStyle::checker && t.style != TargetStyle::dots && t.style != TargetStyle::car &&
      t.style != TargetStyle::marker)
    bad("target.style must be checker, dots, car or marker");
  if (!(t.length > 0.0) || !std::isfinite(t.length)) bad("target.length must be > 0");
  if (t.style == TargetStyle::marker) {
    check_marker_bits(t.marker_bits);
  } else {
    if (!(t.marker > 0.0) || !std::isfinite(t.marker)) bad("target.marker must be > 0");
    if (!(t.marker < 0.5 * t.length)) bad("target.marker must be < target.length / 2");
  }
  if (!(t.width > 0.0) || !std::isfinite(t.width)) bad("target.width must be > 0");
  if (!(t.margin >= 0.0) || !std::isfinite(t.margin)) bad("target.margin must be >= 0");
  if (t.plate_gray < 0 || t.plate_gray > 255) bad("target.plate_gray must be in [0, 255]");
  if (t.dot_gray < 0 || t.dot_gray > 255) bad("target.dot_gray must be in [0, 255]");
  if (t.style == TargetStyle::dots && t.dot_gray == t.plate_gray)
    bad("target.dot_gray must differ from target.plate_gray (the dots would be invisible)");
  if (!std::isfinite(t.height)) bad("target.height must be finite");
  if (!t.center_ne.allFinite() || !std::isfinite(t.heading) || !std::isfinite(t.speed))
    bad("target.center_ne, heading and speed must be finite");
  if (t.motion == TargetMotion::circle && !(t.radius > 0.0)) bad("target.radius must be > 0");
  if (!(t.roughness >= 0.0 && t.roughness < 1.0)) bad("target.roughness must be in [0, 1)");
  if (!(t.roughness_hz > 0.0) || !std::isfinite(t.roughness_hz)) bad("target.roughness_hz must be > 0");
  const TrajectorySpec& r = s.trajectory;
  if (!finite(r.offset_ned) || !finite(r.wander) || !finite(r.lever_body) || !finite(r.lever_gimbal))
    bad("trajectory vectors must be finite");
  if ((r.wander.array() < 0).any()) bad("trajectory.wander must be >= 0");
  if (!(r.wander_hz > 0.0) || !(r.attitude_hz > 0.0)) bad("trajectory.wander_hz and attitude_hz must be > 0");
  for (double a : {r.follow, r.yaw, r.yaw_rate, r.yaw_wander, r.roll_wander, r.pitch_wander, r.azimuth,
                   r.elevation, r.elevation_min, r.elevation_max, r.pointing_jitter})
    if (!std::isfinite(a)) bad("trajectory angles and follow must be finite");
  if (r.gimbal == GimbalMode::track && !(r.elevation_min <= r.elevation_max))
    bad("trajectory.elevation_min must be <= elevation_max");
  const NoiseSpec& n = s.noise;
  for (double a : {n.attitude, n.gimbal, n.position, n.altitude, n.image, n.blur})
    if (!(a >= 0.0) || !std::isfinite(a)) bad("noise σ values must be finite and >= 0");
  if (!finite(n.attitude_bias) || !finite(n.position_bias) || !std::isfinite(n.altitude_bias))
    bad("noise biases must be finite");
  const TimingSpec& m = s.timing;
  // The exposure fits in a frame interval (checked with fps below, which must be valid first).
  if (!(n.exposure >= 0.0) || !std::isfinite(n.exposure)) bad("noise.exposure must be >= 0 [s]");
  if (m.fps > 0.0 && std::isfinite(m.fps) && !(n.exposure <= 1.0 / m.fps))
    bad("noise.exposure must be <= 1 / timing.fps (one frame interval)");
  if (n.exposure_samples < 0 || n.exposure_samples > 64) bad("noise.exposure_samples must be in [0, 64] (0: automatic)");
  if (!(n.gain_drift >= 0.0 && n.gain_drift < 1.0)) bad("noise.gain_drift must be in [0, 1)");
  if (!(n.offset_drift >= 0.0 && n.offset_drift <= 255.0)) bad("noise.offset_drift must be in [0, 255] gray levels");
  if (!(n.drift_hz > 0.0) || !std::isfinite(n.drift_hz)) bad("noise.drift_hz must be > 0");
  if (n.jpeg_quality < 0 || n.jpeg_quality > 100) bad("noise.jpeg_quality must be in [0, 100] (0: no JPEG)");
  if (m.frames < 1 || m.frames > 10000000) bad("timing.frames must be >= 1");
  if (!(m.fps > 0.0) || !std::isfinite(m.fps)) bad("timing.fps must be > 0");
  if (!(m.frame_jitter >= 0.0) || !std::isfinite(m.frame_jitter)) bad("timing.frame_jitter must be >= 0");
  if (!(m.camera_latency >= 0.0) || !std::isfinite(m.camera_latency)) bad("timing.camera_latency must be >= 0");
  if (!(m.telemetry_rate > 0.0) || !std::isfinite(m.telemetry_rate)) bad("timing.telemetry_rate must be > 0");
  if (!(m.telemetry_lead >= 0.0) || !std::isfinite(m.telemetry_lead)) bad("timing.telemetry_lead must be >= 0");
  if (!(m.telemetry_delay >= 0.0) || !std::isfinite(m.telemetry_delay)) bad("timing.telemetry_delay must be >= 0");
}

}  // namespace relalt::sim
