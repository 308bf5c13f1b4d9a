// relalt/sim.hpp — a flight simulator with exact ground truth: textured ground plane, a target of
// known length (stationary or moving), a camera trajectory, telemetry noise and camera latency.
//
// The sim is the embedded default scene for the demo and the source of end-to-end tests. It
// uses only frames.hpp and camera.hpp of the estimator (docs/design.md, Architecture).
//
// Conventions (docs/design.md, Conventions):
//   units    metres, radians, seconds; pixels for image coordinates.
//   v / I    local NED: x north, y east, z down. The NED origin is at absolute altitude
//            `ground.origin_altitude` above the datum, so a point's absolute altitude (up) is
//            origin_altitude − z. The ground is the plane z = plane_down() =
//            origin_altitude − ground.elevation.
//   b        body FRD; attitude 3-2-1 Euler (roll φ, pitch θ, yaw ψ), C_bv = paper Eq. 13;
//            quaternions are Hamilton (w, x, y, z), body → NED (q_vb, as PX4).
//   g        gimbal: azimuth about body z then elevation, POSITIVE ELEVATION DOWN (+π/2 nadir).
//   c        camera, OpenCV axes (x right, y down, z optical axis); C_cv = C_cg C_gb C_bv.
//   pixels   (u, v), origin at the centre of the top-left pixel (OpenCV).
//   camera centre  p_c = p_uav + C_vb r_b + C_vg r_g (frames.hpp camera_position()).
//
// Model.
//   * Ground: a periodic texture tile (procedural multi-octave value noise plus sharp-edged
//     shapes, rich in corners; or a user image with its ground sample distance, wrapped or
//     mirror-tiled) laid on the plane; texel (col, row) ↔ (north, east) = (−row·texel,
//     col·texel), wrapped. The road (RoadSpec) is painted on either. The `uav` preset uses a
//     real aerial photograph when one is installed (see scenario()); Scenario::note says which.
//   * Target: a flat plate on a plane parallel to the ground at `target.height` above it, with
//     the two target points exactly `target.length` apart along the target's heading; point 0
//     is the front (centre + l/2 · forward), point 1 the rear. TargetStyle says what marks them:
//       checker  a dark rectangle with a 2×2 checker marker at each end; the checker saddles
//                ARE the points (corners). The rear checker is the inverse of the front one.
//       dots     a plate with a disc of diameter `marker` (gray `dot_gray`, bright lamps by
//                default; darker than the plate for dark markers) centred exactly on each point:
//                NOT corners; the disc's intensity-weighted centroid is the point (up to the
//                perspective bias of a projected disc, ~f·(r/Z)²·tan(tilt) px: < 0.01 px in the
//                presets).
//       car      a car in plan view, `length` bumper to bumper and `width` wide, body gray
//                `plate_gray`, dark windscreen and rear window (the front one larger), ends
//                rounded in plan (superellipse): the points are the front and rear bumper ends
//                on the centre line — the body's extreme points along its axis, where its
//                outline crosses the axis. Not corners: along the axis they are an edge, across
//                it only the bumper's curvature fixes them (sliding across moves l by ~δ²/2ℓ).
//       marker   a square fiducial marker (ArUco / AprilTag) of side `length`, its cells given by
//                the caller (`marker_bits`, e.g. relalt::marker_bitmap() of markers.hpp: the sim
//                does not link OpenCV's contrib module), black 20 / white 235, on a white (235)
//                quiet zone `margin` wide: the two points are its corners 0 and 1 (the top edge
//                of the print: point 0, the front, is the print's top-left corner), the print
//                lying to the LEFT of the heading (its top edge runs front to rear, its left
//                edge to the left of the target's track), not mirrored seen from above. Truth::
//                corners_ned / corner_pixels give all four corners, in the detector's order
//                (markers.hpp: clockwise from the print's top-left). The texel ladder has a
//                whole number of texels per cell, so cell edges are texel edges.
//     Target textures are coverage-anti-aliased (supersampled) with the points on texel
//     corners, so each point is exactly where its mark says.
//   * Rendering: each image pixel's undistorted ray is intersected with the ground plane: a
//     homography of the texture. cv::warpPerspective when there is no distortion and the view
//     fits in the padded tile; otherwise a per-pixel map (the undistortion map is precomputed
//     once; coordinates wrapped into the tile) fed to cv::remap in its fixed-point format. The
//     target is composited on top with its own homography inside its bounding box, from a
//     ladder of target textures (×1.25 resolution steps) so that its texel is never finer
//     than a pixel; each target pixel is the mean of 3 × 3 bilinear samples over the pixel's
//     area (a sensor's integration; point samples of the texel grid alias), so the points stay
//     exact: a dot's intensity centroid within 0.006 px, a bumper end's edge within 0.05 px,
//     the checker saddles within ~0.1 px by cv::cornerSubPix (tests). Rays within ~1° of the
//     horizon or above show a uniform sky (gray 200). Images are 8-bit gray (CV_8UC1).
//   * Image degradations (NoiseSpec), in the order a camera applies them, each rounded to 8 bit:
//       1. motion blur: with an exposure time E, the mean of N sub-renders at the true poses at
//          t_k + E·((i + ½)/N − ½), i = 0..N−1 (accumulated in float); the frame's truth is the
//          MID-EXPOSURE pose (t_k). N = exposure_samples, or automatic: the fewest that keep
//          successive sub-frames ≤ 0.5 px apart at the target points and image corners, in
//          [1, 16] (1: all motion within the exposure < 0.5 px). exposure_times(k) lists the t_i.
//       2. optical blur (Gaussian σ = blur px);
//       3. exposure drift: I' = g·I + o with g = 1 + gain_drift·n₁(t) ∈ [1 − a, 1 + a] and
//          o = offset_drift·n₂(t) ∈ [−b, b] gray levels, n₁, n₂ smooth bounded random functions
//          of the capture time (frequencies ≤ drift_hz); Truth::gain/offset give their values;
//       4. additive Gaussian pixel noise (σ = image gray levels);
//       5. JPEG: cv::imdecode(cv::imencode(".jpg", I, quality)) when jpeg_quality is 1–100.
//     render_truth() renders one pose without any of them.
//     Cost (one thread; the RenderCost test prints it): ~2–4 ms per 640×480 frame and
//     ~20–25 ms per 1920×1080 sub-render on a quiet machine (the first RenderCost figures); the
//     uav preset's full frame (sub-renders, blur, drift, noise, JPEG: the round trip ~10 ms of
//     it) measured 70 ms on a 2-core machine shared at load ~3, where a sub-render took ~30 ms.
//     Construction 0.3 s (4096² tile) to 2 s (8192² tile) procedural, ~0.2 s with the photograph.
//   * Time: frame k is captured at t_k = k / fps (+ optional jitter, kept monotonic). Its
//     reported time stamp is t_k + camera_latency: the frame arrives late and is stamped on
//     arrival, so a consumer must look telemetry up at stamp − latency.
//   * Telemetry: one stream of samples at `telemetry_rate` (all fields in each sample),
//     stamped at their true measurement time and delivered `telemetry_delay` later (with the
//     first frame that arrives after that), with noise (white + constant bias) on attitude,
//     gimbal angles, position and absolute altitude. The rendering always uses the true pose.
//   * Trajectory: smooth bounded random functions (sums of sinusoids) of time, so the truth
//     has exact derivatives and can be queried at any time. A tracking gimbal aims at the
//     target centroid (plus a smooth aiming error) with its elevation clamped; its azimuth is
//     ill-conditioned when the line of sight passes through the nadir (keep the UAV offset).
//   * Determinism: everything is a function of (scenario, seed, index); rendering frame k twice,
//     in any order, gives identical bytes. Random numbers come from a portable counter-based
//     generator (splitmix64), not from <random>'s implementation-defined distributions.
//
// Use (a tracker/pipeline test):
//   const sim::Simulator s(sim::scenario("paper-moving", /*frames=*/100, /*seed=*/1));
//   for (int k = 0; k < s.size(); ++k) {
//     const sim::Frame f = s.render(k);   // f.image CV_8UC1, f.stamp, f.telemetry, f.truth
//     track(f.image) ... compare with f.truth.pixels (row i = point i, (u, v))
//     estimate(..., telemetry at f.stamp − latency ...) ... compare with f.truth.altitude
//   }
// Presets are plain structs: edit any field (noise off, distortion on, ...) before building.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "relalt/camera.hpp"
#include "relalt/frames.hpp"

namespace relalt::sim {

using RowMat22 = Eigen::Matrix<double, 2, 2, Eigen::RowMajor>;
using RowMat23 = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;
using RowMat42 = Eigen::Matrix<double, 4, 2, Eigen::RowMajor>;
using RowMat43 = Eigen::Matrix<double, 4, 3, Eigen::RowMajor>;
using Vec4 = Eigen::Vector4d;

// ---- scenario description ------------------------------------------------------------------

struct CameraSpec {
  int width = 640, height = 480;          ///< image size [px]
  Intrinsics intrinsics{554.2562584220407, 554.2562584220407, 319.5, 239.5, {}};
  Mount mount = Mount::opencv;
};

struct RoadSpec {
  bool enabled = false;
  double east = 0.0;         ///< east coordinate of the road's centre line [m]; the road runs north
  double width = 7.0;        ///< [m]
  double line_width = 0.15;  ///< edge and centre line width [m]
  double dash = 3.0;         ///< centre-line dash length (gap equal) [m]
};

struct GroundSpec {
  double elevation = 0.0;        ///< ground height above the datum [m, up]
  double origin_altitude = 0.0;  ///< the NED origin's height above the datum [m, up]
  double texel = 0.0;            ///< procedural texture resolution [m/texel]; 0: the nominal pixel footprint at the target
  int tile = 4096;               ///< procedural tile size [texels], a power of two in [256, 16384]
  double shape_coverage = 0.8;   ///< sharp-edged shapes (corners for a tracker): expected area covered, overlaps counted
  RoadSpec road{};
  /// Optional user texture (8-bit, 1 or 3 channels; converted to gray) replacing the procedural
  /// one, `image_gsd` metres per pixel, wrapped periodically. Its north-west corner is at
  /// (north, east) = (0, 0) and image rows run south, columns east: pixel (col, row) is at
  /// (−row·image_gsd, col·image_gsd). (The renderer halves its resolution, keeping that
  /// convention, while its texel is at most half the nominal pixel footprint.)
  cv::Mat image;
  double image_gsd = 0.0;
  /// Tile the image by mirroring (period 2W × 2H: the image, flipped left-right to its east,
  /// flipped up-down to its south, both to the south-east) instead of wrapping it: a photograph
  /// that is not periodic then has no seams (its edges are not lines with corners).
  bool image_mirror = false;
};

enum class TargetMotion : std::uint8_t { stationary = 0, circle = 1, line = 2 };

/// What marks the two target points (see the model above): checker saddles (corners), discs
/// centred on them (not corners), a car's bumper ends (not corners), or two corners of a square
/// fiducial marker (whose four corners are all in the truth).
enum class TargetStyle : std::uint8_t { checker = 0, dots = 1, car = 2, marker = 3 };

struct TargetSpec {
  TargetStyle style = TargetStyle::checker;
  double length = 0.125;   ///< distance between the two target points [m]
  double width = 0.08;     ///< plate (car) width [m]
  double marker = 0.02;    ///< checker: square size [m] (each marker is 2 × 2 squares); dots: disc diameter [m]; car, marker: unused
  double margin = 0.02;    ///< checker, dots: plate beyond the markers [m]; marker: white quiet zone [m]; car: unused
  // With margin >= marker and width >= 4 · marker the plate is point-symmetric about each saddle
  // within a radius of 2 · marker. A corner refiner is unbiased when its window stays inside one
  // square (cv::cornerSubPix winSize <= marker in pixels − 1): the outer square edges pull it.
  int plate_gray = 55;     ///< plate (checker, dots) or car body brightness (0–255)
  int dot_gray = 235;      ///< dots: disc brightness (0–255), != plate_gray
  double height = 0.0;     ///< plate above the ground [m] (a plane parallel to it)
  TargetMotion motion = TargetMotion::stationary;
  Vec2 center_ne = Vec2::Zero();  ///< stationary position / circle centre / line start (north, east) [m]
  double heading = 0.0;    ///< stationary/line: heading of the front point [rad, from north]; circle: start angle
  double radius = 0.3;     ///< circle radius [m]
  double speed = 0.04;     ///< circle/line mean speed [m/s]; circle: > 0 clockwise seen from above (north → east)
  double roughness = 0.0;  ///< relative variation of radius and speed (0 = perfect circle/line)
  double roughness_hz = 0.1;  ///< highest frequency of that variation [Hz]
  /// style marker: the marker's cells, CV_8UC1, square, 3–256 a side, 1 = white, 0 = black, row 0
  /// the top of the print, the black border included (relalt::marker_bitmap()); side = length.
  /// A landing pad of several markers is one bitmap too: the markers on one grid of cells, on white
  /// (relalt.sim.pad_target() in Python); the corners in the truth are then the bitmap's.
  cv::Mat marker_bits;
};

enum class GimbalMode : std::uint8_t { fixed = 0, track = 1 };

struct TrajectorySpec {
  /// UAV position = offset_ned + follow · (target centre, north/east only) + wander(t).
  Vec3 offset_ned{0.0, 0.0, -1.3};
  double follow = 0.0;               ///< 0: independent of the target, 1: keeps station on it
  Vec3 wander{0.0, 0.0, 0.0};        ///< peak smooth random excursion per NED axis [m]
  double wander_hz = 0.1;            ///< highest wander frequency [Hz]
  double yaw = 0.0;                  ///< mean yaw [rad]
  double yaw_rate = 0.0;             ///< constant yaw rate [rad/s]
  double yaw_wander = 0.0;           ///< peak smooth yaw excursion [rad]
  double roll_wander = 0.0, pitch_wander = 0.0;  ///< peak roll/pitch excursions [rad]
  double attitude_hz = 0.3;          ///< highest attitude wander frequency [Hz]
  GimbalMode gimbal = GimbalMode::fixed;
  double azimuth = 0.0;              ///< fixed mode: gimbal azimuth [rad]
  double elevation = 1.5707963267948966;  ///< fixed mode: elevation [rad], +π/2 nadir
  double elevation_min = 1.0471975511965976, elevation_max = 1.5707963267948966;  ///< track mode limits
  double pointing_jitter = 0.0;      ///< track mode: peak smooth aiming error [rad]
  Vec3 lever_body = Vec3::Zero();    ///< r_b: gimbal pivot from the UAV reference point, body axes [m]
  Vec3 lever_gimbal = Vec3::Zero();  ///< r_g: camera centre from the pivot, gimbal axes [m]
};

struct NoiseSpec {
  // Telemetry (never the rendering):
  double attitude = 0.0;             ///< σ of a small random rotation of the body attitude, per axis [rad]
  Vec3 attitude_bias = Vec3::Zero(); ///< constant rotation vector added to the body attitude [rad]
  double gimbal = 0.0;               ///< σ of gimbal azimuth and elevation [rad]
  double position = 0.0;             ///< σ of UAV/camera position per axis [m]
  Vec3 position_bias = Vec3::Zero(); ///< [m]
  double altitude = 0.0;             ///< σ of the camera's absolute altitude [m]
  double altitude_bias = 0.0;        ///< [m]
  // Image (applied in this order; see the model above):
  double exposure = 0.0;             ///< exposure time [s], <= 1/fps: motion blur (0: an instant)
  int exposure_samples = 0;          ///< sub-renders averaged over the exposure, 1–64; 0: automatic (≤ 0.5 px apart, 1–16)
  double blur = 0.0;                 ///< σ of the Gaussian optical blur [px] (0: none)
  double gain_drift = 0.0;           ///< a: exposure gain 1 + a·n₁(t) ∈ [1 − a, 1 + a], a in [0, 1)
  double offset_drift = 0.0;         ///< b: exposure offset b·n₂(t) ∈ [−b, b] [gray levels]
  double drift_hz = 0.05;            ///< highest frequency of the gain and offset drift [Hz]
  double image = 0.0;                ///< σ of additive pixel noise [gray levels]
  int jpeg_quality = 0;              ///< JPEG round trip at this quality, 1–100 (0: none)
};

struct TimingSpec {
  int frames = 300;               ///< number of frames
  double fps = 10.0;              ///< frame rate [Hz]
  double frame_jitter = 0.0;      ///< σ of capture-time jitter [s], clamped to ±0.45/fps (monotonic)
  double camera_latency = 0.0;    ///< frame stamp − capture time [s]
  double telemetry_rate = 100.0;  ///< telemetry sample rate [Hz]
  double telemetry_lead = 0.5;    ///< telemetry starts this long before the first capture [s]
  double telemetry_delay = 0.0;   ///< transport delay: a sample reaches the consumer this long after its stamp [s]
};

struct Scenario {
  std::string name = "custom";
  std::uint64_t seed = 0;
  /// One line on what a preset chose from what is installed (the ground photograph or the
  /// procedural fallback); informational, not read by the simulator.
  std::string note;
  CameraSpec camera{};
  GroundSpec ground{};
  TargetSpec target{};
  TrajectorySpec trajectory{};
  NoiseSpec noise{};
  TimingSpec timing{};

  /// z (down) of the ground plane in NED [m].
  double plane_down() const noexcept { return ground.origin_altitude - ground.elevation; }
  /// z (down) of the target plane in NED [m].
  double target_down() const noexcept { return plane_down() - target.height; }
};

/// Names of the presets: "paper-stationary", "paper-moving", "uav".
std::vector<std::string> scenario_names();

/// A named preset (std::invalid_argument for an unknown name). `frames` < 0 keeps the preset's
/// count (tests pass a small number for reduced lengths); `seed` drives every random choice.
///   paper-stationary  640×480, 60° HFOV webcam held 1–1.6 m above a 125 mm stationary target,
///                     moved by hand (small roll/pitch wobble, yaw changes), 10 fps, 300 frames,
///                     OptiTrack-like telemetry at 100 Hz, 50 ms camera latency.
///   paper-moving      the same camera following the target moved by hand in a rough circle of
///                     0.3 m radius at ~4 cm/s, 450 frames.
///   uav               1920×1080, 60° HFOV, 50 m above the ground, the ground at 37 m above the
///                     datum (the NED origin on the ground), a 4.5 m × 1.8 m car (style car: the
///                     points are its bumper ends) driving north along a road at ~10 m/s; a
///                     tracking gimbal at 60–90° elevation; 30 fps, 600 frames; GNSS/baro/
///                     AHRS-like telemetry at 50 Hz; 80 ms camera latency; a 1 ms exposure,
///                     ±8 % gain and ±4 gray levels of exposure drift, JPEG quality 90.
///                     Ground: the real aerial photograph aero1.jpg (opencv-doc; a 640×480
///                     oblique city view) as an orthophoto at 0.1 m/px, mirror-tiled (period
///                     128 m × 96 m), with the road painted on it; where it is not installed, the
///                     procedural ground (8192² tile), and `note` says so. The photograph is
///                     searched in $RELALT_SIM_DATA when that is set (only there), else in
///                     $OPENCV_SAMPLES_DATA_PATH, /usr/share/doc/opencv-doc/examples/data and
///                     /usr/share/opencv4/samples/data.
///   The paper presets keep the procedural floor (no floor photograph is installed with the
///   allowed data) and the checker target, with no motion blur, drift or JPEG.
Scenario scenario(const std::string& name, int frames = -1, std::uint64_t seed = 0);

/// std::invalid_argument naming the first bad field (e.g. "target.length must be > 0").
void validate(const Scenario& s);

/// Makes the target of `s` (any preset) a square marker of side `side` [m] with the cells `bits`
/// (TargetSpec::marker_bits; relalt::marker_bitmap() of markers.hpp gives them): style marker,
/// length = side, a quiet zone of one cell. The motion is the preset's (the uav car drives at
/// 10 m/s; set target.motion = stationary for a landing pad). std::invalid_argument for bad bits
/// or a side that is not > 0.
void set_marker_target(Scenario& s, const cv::Mat& bits, double side);

// ---- per-frame records ---------------------------------------------------------------------

/// One telemetry sample, as an autopilot would publish it (noisy unless the noise is zero).
struct TelemetrySample {
  double stamp = 0.0;               ///< measurement time [s] (same clock as Truth::time)
  Vec4 q_vb = Vec4(1, 0, 0, 0);     ///< attitude quaternion (w, x, y, z), Hamilton, body → NED, w >= 0
  Vec3 euler = Vec3::Zero();        ///< (roll, pitch, yaw) [rad], 3-2-1, of the same attitude
  double gimbal_azimuth = 0.0;      ///< [rad]
  double gimbal_elevation = 0.0;    ///< [rad], positive down
  Vec3 uav_ned = Vec3::Zero();      ///< UAV reference point, NED [m]
  Vec3 camera_ned = Vec3::Zero();   ///< camera centre from the (noisy) UAV pose and lever arms, NED [m]
  double camera_altitude = 0.0;     ///< camera's absolute altitude above the datum [m, up] (a baro/GNSS altitude)
};

/// The exact state at a capture time.
struct Truth {
  double time = 0.0;                ///< capture time [s]
  Mat3 C_bv = Mat3::Identity();     ///< NED → body
  Mat3 C_gb = Mat3::Identity();     ///< body → gimbal
  Mat3 C_cv = Mat3::Identity();     ///< NED → camera (what relalt::estimate takes)
  Vec4 q_vb = Vec4(1, 0, 0, 0);     ///< body attitude quaternion (w, x, y, z), w >= 0
  Vec3 euler = Vec3::Zero();        ///< (roll, pitch, yaw) [rad]
  double gimbal_azimuth = 0.0, gimbal_elevation = 0.0;  ///< [rad]
  Vec3 uav_ned = Vec3::Zero();      ///< [m]
  Vec3 camera_ned = Vec3::Zero();   ///< camera centre [m]
  double camera_altitude = 0.0;     ///< camera's absolute altitude above the datum [m, up]
  double ground_elevation = 0.0;    ///< ground height above the datum [m, up]
  double altitude = 0.0;            ///< h: camera height above the target plane [m] (what estimate() returns)
  RowMat23 points_ned = RowMat23::Zero();  ///< target points (front, rear), NED [m]
  Vec3 centroid_ned = Vec3::Zero(); ///< their midpoint [m]
  Vec3 velocity_ned = Vec3::Zero(); ///< d(centroid)/dt [m/s] (exact derivative)
  double gain = 1.0, offset = 0.0;  ///< exposure drift at this time: rendered gray g·I + o (NoiseSpec)
  double target_heading = 0.0;      ///< heading of the front point from the centroid [rad]
  RowMat22 pixels = RowMat22::Zero();  ///< exact pixels of the two points (relalt::project, with distortion)
  std::array<bool, 2> in_image{{false, false}};  ///< point projects in front of the camera, inside the image
  bool visible = false;             ///< both points in the image
  /// style marker: the marker's four outer corners, clockwise from the print's top-left (rows 0
  /// and 1 are the two points), NED [m] and exact pixels; NaN for the other styles.
  RowMat43 corners_ned = RowMat43::Constant(std::numeric_limits<double>::quiet_NaN());
  RowMat42 corner_pixels = RowMat42::Constant(std::numeric_limits<double>::quiet_NaN());
  bool corners_visible = false;     ///< style marker: all four corners in the image
};

/// One rendered frame with what arrived alongside it.
struct Frame {
  int index = 0;
  double stamp = 0.0;    ///< reported time stamp = truth.time + camera_latency [s]
  cv::Mat image;         ///< CV_8UC1, camera.height × camera.width
  Truth truth;
  /// Telemetry samples that arrived (stamp + telemetry_delay) in (previous frame's stamp, this
  /// stamp] — for frame 0 everything up to its stamp — in time order: what a live consumer has
  /// received by the time this frame arrives.
  std::vector<TelemetrySample> telemetry;
};

// ---- simulator -----------------------------------------------------------------------------

/// Renders a scenario. Construction builds the textures and the undistortion map (the costly
/// part: ~0.1–1 s); after that every query is const and thread-compatible.
class Simulator {
 public:
  explicit Simulator(Scenario s);  ///< validates (std::invalid_argument) and prepares
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;

  const Scenario& scenario() const noexcept;
  int size() const noexcept;                ///< frame count
  double capture_time(int k) const;         ///< t_k [s]
  double stamp(int k) const;                ///< t_k + camera_latency [s]

  /// The exact state at any time (no rendering).
  Truth truth_at(double t) const;
  Truth truth(int k) const { return truth_at(capture_time(k)); }

  /// Telemetry sample j (time telemetry_start() + j / rate), noisy per the scenario.
  TelemetrySample telemetry_sample(long j) const;
  /// The exact telemetry at time t (no noise).
  TelemetrySample telemetry_exact(double t) const;
  /// All samples with stamp in (t0, t1].
  std::vector<TelemetrySample> telemetry(double t0, double t1) const;
  double telemetry_start() const noexcept;

  /// Render frame k (index in [0, size())): image, truth and the telemetry that arrived with it.
  Frame render(int k) const;
  /// Render only the image of frame k into `out` (reused when already the right size/type).
  void render_image(int k, cv::Mat& out) const;
  /// Render the image at an arbitrary truth's pose alone: no motion blur, optical blur, drift,
  /// noise or JPEG (tests, custom poses).
  void render_truth(const Truth& truth, cv::Mat& out) const;
  /// The sub-render times of frame k's exposure (one, t_k, without motion blur).
  std::vector<double> exposure_times(int k) const;

  /// The ground texture (texel row/col as in GroundSpec) and its resolution [m/texel].
  const cv::Mat& ground_texture() const noexcept;
  double ground_texel() const noexcept;
  /// Nominal ground footprint of a pixel at the target [m/px] (median over the flight).
  double nominal_footprint() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Euler angles (roll, pitch, yaw) of C_bv (3-2-1; pitch in [−π/2, π/2]).
Vec3 euler_from_body_from_ned(const Mat3& C_bv) noexcept;
/// q_vb (w, x, y, z), w >= 0, of C_bv.
Vec4 quaternion_from_body_from_ned(const Mat3& C_bv) noexcept;

}  // namespace relalt::sim
