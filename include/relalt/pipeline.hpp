// relalt/pipeline.hpp — one call per frame: image + time → tracked points → telemetry at the
// capture time → estimate → uncertainty → filter → a result record (docs/design.md, Architecture: the pipeline).
//
// Conventions (docs/design.md, Conventions): metres, radians, seconds; NED local frame (x north, y east, z down);
// body FRD; gimbal azimuth/elevation with POSITIVE ELEVATION DOWN (+π/2 = nadir with a level
// body); OpenCV camera axes and pixels (u, v), origin at the centre of the top-left pixel.
// C_cv = C_cg(mount) · C_gb(azimuth, elevation) · C_bv(q_vb). A fixed-mount camera is a gimbal
// with constant angles in the telemetry (e.g. elevation +π/2 for a camera looking down).
// Altitudes are up; the camera's absolute altitude (telemetry `altitude`) is above a datum.
//
// Per frame, process(t, frame) with t the frame's time stamp (same clock as the telemetry):
//   1. Tracker::update(frame) (tracker.hpp): the two points and their states.
//   2. capture time t_c = t − options.telemetry.latency; telemetry interpolated at t_c
//      (telemetry.hpp): attitude (slerp), gimbal, position, absolute altitude.
//   3. camera centre p_c = p + C_vb·lever_body + C_vg·lever_gimbal (frames.hpp camera_position;
//      zero lever arms when the telemetry position is already the camera's).
//   4. estimate_with_uncertainty() (uncertainty.hpp) with the NoiseModel built from
//      options.noise (the pixels' covariance: noise.pixel, or with noise.pixel_from_tracker each
//      point's TrackedPoint::position_cov): h, σ_h, both target points, centroid and its
//      covariance — only when both points are measured (tracking or reacquired) in this frame.
//   5. TargetFilter::update(t_c, estimate) (filter.hpp): filtered position and velocity; with the
//      absolute altitude known, update_ground(): the ground elevation under the target A_c − h,
//      raw and filtered. Without a measurement the filter is only predicted to t_c.
// process_points(t, uv1, uv2) runs steps 2–5 for points tracked by other means.
// Telemetry is pushed with add_telemetry(sample) (time stamps increasing); samples may arrive
// before or after the frames that need them as long as they are in the buffer when the frame is
// processed (a frame whose capture time is past the newest sample gets
// PipelineStatus::no_telemetry).
//
// Known shapes (shape.hpp): a Pipeline made with a KnownShape follows N = 2..8 points (the
// tracker runs on pairs of them: points 2k, 2k+1; an odd last point is paired with point 0) and
// step 4 is estimate_shape(): h by least squares over every known distance, and its chi-square
// test; a frame whose p-value is below options.min_p_value gets PipelineStatus::inconsistent (no
// filter update). With a PointDetector (e.g. a marker's corners: markers.hpp marker_detector())
// the points need no click: start_detect() finds them, and process() finds them again every
// options.redetect_every frames, when a point is lost and after an inconsistent frame; a found
// target re-seeds the tracker in that frame (PipelineResult::detected).
//
// Landing pads (pad.hpp): a Pipeline made with a MarkerPad finds the pad's markers in every frame
// with a PadDetector (markers.hpp pad_detector(): find_pad() predicted from the last frames) — no
// tracker — and step 4 is estimate_pad(): every corner of every found marker in one planar fit
// (noise.pixel the corners' σ, the attitude noise common to all), σ_h (with noise.scale: ⊕ scale·h),
// χ² and p-value; a frame below options.min_p_value is `inconsistent`. The target is the PAD
// ORIGIN (the landing point of the pad frame): centroid_ned and the filter are the origin's
// (covariance: the fit's ⊕ the camera position's). A frame where no marker is found gets
// PipelineStatus::not_detected (the filter only predicts). process_pad() takes corners found
// elsewhere.
//
// Errors never throw per frame: PipelineResult::status says what happened, and the detailed
// statuses of each stage are kept (track_status, telemetry_status, estimate_status,
// filter_update). Numbers that could not be computed are NaN.
// Not thread-safe: one Pipeline per video stream.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>

#include <opencv2/core.hpp>

#include "relalt/filter.hpp"
#include "relalt/pad.hpp"
#include "relalt/shape.hpp"
#include "relalt/telemetry.hpp"
#include "relalt/tracker.hpp"
#include "relalt/uncertainty_types.hpp"

namespace relalt {

/// What the pipeline could do with one frame.
enum class PipelineStatus : std::uint8_t {
  ok = 0,             ///< estimate made and accepted by the filter
  not_started,        ///< process() before a successful start()
  track_failed,       ///< the tracker returned an error status (see track_status)
  point_lost,         ///< a point is lost in this frame: no estimate, the filter only predicts
  no_telemetry,       ///< no telemetry at the capture time (see telemetry_status)
  estimate_failed,    ///< the geometry failed (see estimate_status), e.g. a ray above the horizon
  rejected,           ///< estimate made, but the filter's gate rejected it (see filter_update)
  bad_input,          ///< non-finite time, a time earlier than the previous frame, bad frame
  inconsistent,       ///< known shape: the chi-square test failed (p_value < min_p_value); not fed to the filter
  not_detected,       ///< the detector did not find the target (see detect_status); pad: no marker found
};

/// Stable snake_case name, e.g. "point_lost".
const char* to_string(PipelineStatus s) noexcept;

/// Input noise used for the per-frame covariance (σ values; 0 = exact).
struct PipelineNoise {
  double pixel = 0.3;       ///< σ of each tracked pixel coordinate [px]
  double attitude = 0.0;    ///< σ of each body attitude axis (roll, pitch, yaw) [rad]
  double gimbal = 0.0;      ///< σ of the gimbal azimuth and elevation [rad]
  double length = 0.0;      ///< σ of the target length [m]
  double position = 0.0;    ///< σ of each camera position axis [m]
  double altitude = 0.0;    ///< σ of the camera's absolute altitude [m] (ground elevation)
  double scale = 0.0;       ///< known shape: σ of a scale error common to all its lengths (relative)
  /// Two points: each point's own covariance in this frame (TrackedPoint::position_cov, from the
  /// tracker's evidence; process_points' cov1, cov2) instead of `pixel`, for the estimate and so
  /// for the filter. `pixel` stays the σ of a point without one (the first frame, whose seed has
  /// none; process_points without covariances; a tracker without affine_refine).
  bool pixel_from_tracker = false;
};

struct PipelineOptions {
  TrackerOptions tracker{};
  TelemetryOptions telemetry{};    ///< latency: frame stamp − capture time [s]; max_gap
  std::size_t telemetry_capacity = 2048;  ///< samples kept (ring buffer)
  FilterOptions filter{};
  /// q of the filter of the target relative to the UAV (telemetry without a position) [m²/s³]:
  /// the UAV's own manoeuvres are in that motion, so it is far above a ground target's q.
  double relative_accel_psd = 2.0;
  PipelineNoise noise{};
  Mount mount = Mount::opencv;     ///< camera mount on the gimbal (frames.hpp)
  Vec3 lever_body = Vec3::Zero();  ///< r_b: gimbal pivot from the telemetry position, body axes [m]
  Vec3 lever_gimbal = Vec3::Zero();  ///< r_g: camera centre from the pivot, gimbal axes [m]
  Vec3 plane_normal = Vec3::UnitZ();  ///< target plane normal, NED (level ground: down)
  EstimateOptions estimate{};
  /// Known shape: frames with a chi-square p-value below this are `inconsistent` (0: no gate).
  double min_p_value = 1e-3;
  /// With a detector: find the target again every this many frames (0: only when lost or inconsistent).
  /// 1: detect in every frame; the tracker then runs only to bridge a frame where the detector
  /// fails, from the last detected frame and corners (PipelineResult::bridged).
  int redetect_every = 30;

  /// Empty string when valid, else the first bad field and its constraint.
  const char* describe_invalid() const noexcept;
};

/// One frame's outcome.
struct PipelineResult {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  PipelineStatus status = PipelineStatus::not_started;
  int frame = -1;                  ///< frames processed before this one (0 for the first)
  double time = nan;               ///< the frame's time stamp [s]
  double capture_time = nan;       ///< time − latency [s]: the instant of the telemetry and filter

  // Stage 1: tracker
  TrackStatus track_status = TrackStatus::not_initialized;
  std::array<TrackedPoint, 2> points{};  ///< positions [px] and states (process_points: tracking)

  // Stage 2–3: telemetry
  Status telemetry_status = Status::stale_telemetry;
  TelemetryState telemetry{};
  Mat3 C_cv = Mat3::Constant(nan);
  Vec3 camera_ned = Vec3::Constant(nan);  ///< camera centre [m]

  // Stage 4: estimate
  Status estimate_status = Status::not_initialized;
  double altitude = nan;           ///< h: camera height above the target plane [m]
  double altitude_sigma = nan;     ///< σ_h [m]
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> points_ned =
      Eigen::Matrix<double, 2, 3, Eigen::RowMajor>::Constant(nan);  ///< target points [m]
  Vec3 centroid_ned = Vec3::Constant(nan);  ///< their midpoint (a pad: its origin) [m] (NaN without the camera's position)
  Mat3 centroid_cov = Mat3::Constant(nan);  ///< [m²]
  /// The midpoint relative to the camera centre, NED [m]: known also when the telemetry has no
  /// position (then the points, the centroid and the camera are NaN and the filter is not fed).
  Vec3 relative_ned = Vec3::Constant(nan);
  double ground_raw = nan;         ///< A_c − h [m, up] (NaN without an absolute altitude)
  /// Two points: the covariance of each point's pixel the estimate used [px²] (NaN without one).
  std::array<Mat2, 2> pixel_cov{Mat2::Constant(nan), Mat2::Constant(nan)};

  // Stage 5: filter
  FilterUpdate filter_update{};    ///< of the centroid (status not_initialized when not fed)
  bool filter_valid = false;       ///< the filter holds a state at capture_time
  Vec3 position_ned = Vec3::Constant(nan);   ///< filtered centroid [m]
  Vec3 velocity_ned = Vec3::Constant(nan);   ///< filtered velocity [m/s]
  Mat3 position_cov = Mat3::Constant(nan);
  Mat3 velocity_cov = Mat3::Constant(nan);
  double ground_elevation = nan;   ///< filtered ground elevation [m, up] (NaN while unknown)
  double ground_sigma = nan;       ///< its σ [m]
  /// Without a position in the telemetry: the target's velocity relative to the UAV, NED axes
  /// [m/s], and its covariance [m²/s²], from a second filter fed with the target relative to the
  /// UAV (the frames' relative_ned). NaN on frames with a position (velocity_ned is then the
  /// target's own).
  Vec3 relative_velocity_ned = Vec3::Constant(nan);
  Mat3 relative_velocity_cov = Mat3::Constant(nan);

  // Known shape (Pipeline made with a KnownShape; n_points = 2 and these unused otherwise)
  int n_points = 2;
  std::array<TrackedPoint, kMaxShapePoints> shape_points{};  ///< the N points [px] and states (two-point: = points)
  ShapePoints shape_points_ned;    ///< (N, 3) target points [m] (empty before an estimate)
  double chi2 = nan;               ///< consistency of the known distances (shape.hpp)
  int dof = 0;
  double p_value = nan;
  Status detect_status = Status::not_initialized;  ///< the detector's, when it ran in this frame
  bool detected = false;           ///< the points of this frame come from the detector
  /// redetect_every = 1: the detector failed in this frame and tracked points measure it.
  bool bridged = false;

  // Landing pad (Pipeline made with a MarkerPad; n_pad_markers = 0 otherwise). n_points is then
  // the corners in the fit, shape_points the first kMaxShapePoints of them (in pad order).
  int n_pad_markers = 0;           ///< the pad's markers
  PadCorners pad_corners{};        ///< the corners found in this frame (found[m]), pad order
  std::uint32_t markers_found = 0; ///< bit m: marker m of the pad found in this frame
  std::uint32_t markers_used = 0;  ///< bit m: marker m's corners are in the fit
  int n_markers_used = 0;
  double pad_yaw = nan;            ///< the pad's x axis heading (pad.hpp φ) [rad]

  /// An estimate was made in this frame (status ok or rejected).
  bool has_estimate() const noexcept { return estimate_status == Status::ok; }
};

/// Finds a target's n points in a frame (Status::ok and `points` written, or why not), e.g. a
/// marker's four corners (markers.hpp marker_detector()). May allocate; called only to (re)detect.
/// On entry `points` holds where the pipeline predicts them (the last points moved by their
/// per-frame motion between the last two detections), or NaN when it has no prediction: a
/// detector may search only near them (markers.hpp marker_search_detector()).
using PointDetector = std::function<Status(const cv::Mat& frame, Vec2* points, int n)>;

/// Finds a landing pad's markers in a frame: Status::ok and `corners` written (found[m] for each
/// marker found, at least one), or why not (marker_not_found; non_finite_input for a bad frame).
/// May allocate. E.g. markers.hpp pad_detector() (its own prediction from the frames before).
using PadDetector = std::function<Status(const cv::Mat& frame, PadCorners& corners)>;

class Pipeline {
 public:
  /// Intrinsics of the camera, target length [m] (> 0), options. std::invalid_argument for
  /// invalid intrinsics, length or options (the message names the field).
  Pipeline(const Intrinsics& intrinsics, double length, const PipelineOptions& options = {});
  /// A target of known shape (2..8 points; shape.hpp). std::invalid_argument as above, and for a
  /// shape that estimate_shape() would reject (too few or many points, bad pairs, collinear).
  Pipeline(const Intrinsics& intrinsics, const KnownShape& shape, const PipelineOptions& options = {});
  /// A landing pad (pad.hpp): h from every found marker's corners, the pad origin filtered.
  /// std::invalid_argument as above, and for a pad check_pad() rejects.
  Pipeline(const Intrinsics& intrinsics, const MarkerPad& pad, const PipelineOptions& options = {});

  /// Feed one telemetry sample (time stamps strictly increasing). Status::ok or push()'s status.
  Status add_telemetry(const TelemetrySample& sample) noexcept;

  /// Start (or restart) tracking at seed pixels p1, p2 in `frame` and process that frame.
  /// On a tracker failure status is track_failed and the pipeline stays not started.
  PipelineResult start(double t, const cv::Mat& frame, const cv::Point2d& p1, const cv::Point2d& p2) noexcept;

  /// Known shape: start at the N seed pixels `seeds` (n = shape's N) in `frame`.
  PipelineResult start(double t, const cv::Mat& frame, const Vec2* seeds, int n) noexcept;

  /// Known shape: find the points with the detector (set_detector) in `frame`, start there.
  /// PipelineStatus::not_detected (detect_status says why) leaves the pipeline not started.
  PipelineResult start_detect(double t, const cv::Mat& frame) noexcept;

  /// The detector of start_detect() and of process()'s re-detection (known shape only).
  void set_detector(PointDetector detector);
  /// Pad: the detector of start_detect() and process() (every frame).
  void set_pad_detector(PadDetector detector);

  /// Track into the next frame and process it.
  PipelineResult process(double t, const cv::Mat& frame) noexcept;

  /// Points from elsewhere (both treated as measured); no tracker involved.
  PipelineResult process_points(double t, const Vec2& uv1, const Vec2& uv2) noexcept;
  /// The same with each point's covariance [px²] (used with noise.pixel_from_tracker; NaN: none).
  PipelineResult process_points(double t, const Vec2& uv1, const Vec2& uv2, const Mat2& cov1,
                                const Mat2& cov2) noexcept;
  /// Known shape: its N points from elsewhere.
  PipelineResult process_points(double t, const Vec2* uv, int n) noexcept;
  /// Pad: the corners of its markers found by other means (found[m]; none found: not_detected).
  PipelineResult process_pad(double t, const PadCorners& corners) noexcept;

  /// Forget the track and the filter (telemetry is kept).
  void reset() noexcept;

  bool started() const noexcept { return started_; }
  const PipelineOptions& options() const noexcept { return opt_; }
  const Intrinsics& intrinsics() const noexcept { return K_; }
  /// The target length (known shape: its first known distance).
  double length() const noexcept { return length_; }
  /// Known shape: the shape (n_points == 0 for a two-point Pipeline made with a length).
  const KnownShape& shape() const noexcept { return shape_; }
  bool has_shape() const noexcept { return shape_.n_points > 0; }
  /// Pad: the pad (n_markers == 0 otherwise).
  const MarkerPad& pad() const noexcept { return pad_; }
  bool has_pad() const noexcept { return pad_.n_markers > 0; }
  const TelemetryBuffer& telemetry() const noexcept { return tel_; }
  const TargetFilter& filter() const noexcept { return filter_; }
  const Tracker& tracker() const noexcept { return tracker_; }

 private:
  PipelineResult begin(double t) const noexcept;
  void estimate_stage(PipelineResult& r, bool measured) noexcept;
  void shape_estimate(PipelineResult& r, const NoiseModel& noise, bool have_pos) noexcept;
  void pad_estimate(PipelineResult& r, const NoiseModel& noise, bool have_pos) noexcept;
  void feed_ground(PipelineResult& r, double altitude, double altitude_sigma) noexcept;
  PipelineResult pad_frame(PipelineResult r, const cv::Mat* frame, const PadCorners* given) noexcept;
  void feed_filter(PipelineResult& r, const Vec3& centroid_ned, const Mat3& centroid_cov, bool have_pos) noexcept;
  void reset_filters() noexcept;
  Status init_trackers(const cv::Mat& frame, const Vec2* uv, PipelineResult& r) noexcept;
  bool track_shape(const cv::Mat& frame, PipelineResult& r) noexcept;
  bool detect(const cv::Mat& frame, PipelineResult& r) noexcept;
  bool detect_or_bridge(const cv::Mat& frame, PipelineResult& r) noexcept;
  void remember(const PipelineResult& r, bool measured) noexcept;
  bool every_frame() const noexcept { return opt_.redetect_every == 1 && detector_ != nullptr; }

  Intrinsics K_;
  double length_;
  PipelineOptions opt_;
  Tracker tracker_;
  KnownShape shape_{};
  std::array<Tracker, (kMaxShapePoints + 1) / 2> shape_trackers_;  ///< known shape: pairs
  PointDetector detector_;
  MarkerPad pad_{};
  PadDetector pad_detector_;
  int since_detect_ = 0;
  bool redetect_ = false;
  // The prediction given to the detector: the last measured points and their per-frame motion.
  std::array<Vec2, kMaxShapePoints> last_uv_{};
  std::array<Vec2, kMaxShapePoints> step_uv_{};
  bool have_last_ = false;
  int since_measured_ = 0;
  // redetect_every = 1: the last detected frame and corners, where a bridge starts tracking.
  cv::Mat key_frame_;
  std::array<Vec2, kMaxShapePoints> key_uv_{};
  int since_key_ = 0;
  bool bridging_ = false;
  TelemetryBuffer tel_;
  TargetFilter filter_;
  TargetFilter relative_filter_;  ///< fed while the telemetry has no position (about the UAV)
  NoiseModel noise_base_;
  bool started_ = false;
  int frames_ = 0;
  double last_t_ = -std::numeric_limits<double>::infinity();
};

}  // namespace relalt
