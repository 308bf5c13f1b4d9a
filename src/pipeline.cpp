// Pipeline: tracker → telemetry at capture time → estimate with covariance → filter.
#include "relalt/pipeline.hpp"
#include "relalt/uncertainty.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace relalt {

const char* to_string(PipelineStatus s) noexcept {
  switch (s) {
    case PipelineStatus::ok: return "ok";
    case PipelineStatus::not_started: return "not_started";
    case PipelineStatus::track_failed: return "track_failed";
    case PipelineStatus::point_lost: return "point_lost";
    case PipelineStatus::no_telemetry: return "no_telemetry";
    case PipelineStatus::estimate_failed: return "estimate_failed";
    case PipelineStatus::rejected: return "rejected";
    case PipelineStatus::bad_input: return "bad_input";
    case PipelineStatus::inconsistent: return "inconsistent";
    case PipelineStatus::not_detected: return "not_detected";
  }
  return "unknown";
}

namespace {
bool finite_nonneg(double x) { return std::isfinite(x) && x >= 0.0; }
bool shape_finite(const KnownShape& s) {
  for (int k = 0; k < s.n_pairs && k < kMaxShapePairs; ++k)
    if (!std::isfinite(s.pairs[static_cast<std::size_t>(k)].length)) return false;
  for (int i = 0; i < s.n_points && i < kMaxShapePoints; ++i)
    if (!s.points_2d[static_cast<std::size_t>(i)].allFinite()) return false;
  return true;
}
}  // namespace

const char* PipelineOptions::describe_invalid() const noexcept {
  const char* t = Tracker::describe_options(tracker);
  if (t[0] != '\0') return t;
  if (!telemetry.valid()) return "telemetry: latency must be finite and max_gap > 0";
  if (telemetry_capacity < 2) return "telemetry_capacity must be >= 2";
  if (!finite_nonneg(relative_accel_psd)) return "relative_accel_psd must be finite and >= 0";
  if (!filter.valid()) return "filter: options out of range (see FilterOptions::valid)";
  if (!(finite_nonneg(noise.pixel) && finite_nonneg(noise.attitude) && finite_nonneg(noise.gimbal) &&
        finite_nonneg(noise.length) && finite_nonneg(noise.position) && finite_nonneg(noise.altitude)))
    return "noise: every sigma must be finite and >= 0";
  if (!(noise.pixel > 0.0 || noise.attitude > 0.0 || noise.gimbal > 0.0 || noise.position > 0.0))
    return "noise: at least one of pixel, attitude, gimbal, position sigma must be > 0 (the filter needs a covariance)";
  if (!(lever_body.allFinite() && lever_gimbal.allFinite())) return "lever arms must be finite";
  if (!(plane_normal.allFinite() && plane_normal.norm() > 0.0)) return "plane_normal must be finite and non-zero";
  if (!finite_nonneg(noise.scale)) return "noise: every sigma must be finite and >= 0";
  if (!(min_p_value >= 0.0 && min_p_value < 1.0)) return "min_p_value must be in [0, 1)";
  if (redetect_every < 0) return "redetect_every must be >= 0";
  return "";
}

namespace {

FilterOptions relative_filter_options(const PipelineOptions& o) noexcept {
  FilterOptions f = o.filter;
  f.accel_psd = o.relative_accel_psd;
  return f;
}

}  // namespace

Pipeline::Pipeline(const Intrinsics& intrinsics, double length, const PipelineOptions& options)
    : K_(intrinsics),
      length_(length),
      opt_(options),
      tracker_(options.tracker),
      tel_(options.telemetry_capacity < 2 ? 2 : options.telemetry_capacity, options.telemetry),
      filter_(options.filter),
      relative_filter_(relative_filter_options(options)) {
  if (!K_.valid()) throw std::invalid_argument("intrinsics: fx, fy must be > 0 and every value finite");
  if (!(std::isfinite(length) && length > 0.0)) throw std::invalid_argument("length must be > 0");
  const char* bad = opt_.describe_invalid();
  if (bad[0] != '\0') throw std::invalid_argument(std::string("options: ") + bad);
  noise_base_ = NoiseModel::pixels(opt_.noise.pixel);
  noise_base_.length_sigma = opt_.noise.length;
  noise_base_.camera_cov = Mat3::Identity() * (opt_.noise.position * opt_.noise.position);
}

Pipeline::Pipeline(const Intrinsics& intrinsics, const KnownShape& shape, const PipelineOptions& options)
    : Pipeline(intrinsics, 1.0, options) {
  // The shape is checked by the estimator itself, on pixels that any valid shape accepts: the
  // shape's own points (or a regular polygon) seen from 10 units straight above.
  const int n = shape.n_points;
  if (!(n >= 2 && n <= kMaxShapePoints)) throw std::invalid_argument("shape: 2 to 8 points");
  std::array<Vec2, kMaxShapePoints> uv;
  const Intrinsics K{100.0, 100.0, 0.0, 0.0, {}};
  for (int i = 0; i < n; ++i) {
    const double a = 6.283185307179586 * i / n;
    uv[static_cast<std::size_t>(i)] = Vec2(std::cos(a), std::sin(a)) * 10.0;
  }
  const ShapeEstimate e = estimate_shape(uv.data(), n, K, Mat3::Identity(), shape);
  if (e.status == Status::bad_shape || e.status == Status::degenerate_shape || e.status == Status::bad_length ||
      e.status == Status::too_few_points || (e.status == Status::non_finite_input && !shape_finite(shape)))
    throw std::invalid_argument(std::string("shape: ") + describe(e.status));
  shape_ = shape;
  length_ = shape.pairs[0].length;
  for (auto& t : shape_trackers_) t = Tracker(opt_.tracker);
}

Pipeline::Pipeline(const Intrinsics& intrinsics, const MarkerPad& pad, const PipelineOptions& options)
    : Pipeline(intrinsics, 1.0, options) {
  const Status s = check_pad(pad);
  if (s != Status::ok) throw std::invalid_argument(std::string("pad: ") + describe(s));
  pad_ = pad;
  length_ = pad.markers[0].side;
}

void Pipeline::set_detector(PointDetector detector) { detector_ = std::move(detector); }

void Pipeline::set_pad_detector(PadDetector detector) { pad_detector_ = std::move(detector); }

Status Pipeline::add_telemetry(const TelemetrySample& sample) noexcept { return tel_.push(sample); }

void Pipeline::reset_filters() noexcept {
  filter_.reset();
  relative_filter_.reset();
}

// With a position, the target's own track; without, the estimate was made about the UAV at the
// origin, so a second filter tracks the target relative to the UAV (its velocity is the relative
// one). Two filters, because a track that mixed both frames would jump when the fix comes or goes.
void Pipeline::feed_filter(PipelineResult& r, const Vec3& centroid_ned, const Mat3& centroid_cov,
                           bool have_pos) noexcept {
  if (have_pos)
    r.filter_update = filter_.update(r.capture_time, centroid_ned, centroid_cov);
  else
    relative_filter_.update(r.capture_time, centroid_ned, centroid_cov);
}

void Pipeline::reset() noexcept {
  tracker_.reset();
  for (auto& t : shape_trackers_) t.reset();
  reset_filters();
  started_ = false;
  have_last_ = false;
  bridging_ = false;
  key_frame_.release();
}

PipelineResult Pipeline::begin(double t) const noexcept {
  PipelineResult r;
  r.frame = frames_;
  r.time = t;
  r.capture_time = t - opt_.telemetry.latency;
  return r;
}

void Pipeline::estimate_stage(PipelineResult& r, bool measured) noexcept {
  if (!has_shape() && !has_pad()) r.shape_points[0] = r.points[0], r.shape_points[1] = r.points[1];
  ++frames_;
  last_t_ = r.time;
  // Telemetry at the capture time.
  r.telemetry = tel_.at(r.capture_time);
  r.telemetry_status = r.telemetry.status;
  const bool have_tel = r.telemetry_status == Status::ok;
  // Without a position (NaN: no fix) the estimate is made about the UAV at the origin: h and
  // the target relative to the camera do not depend on where the UAV is; the rest is NaN.
  const bool have_pos = have_tel && r.telemetry.p_ned.allFinite();
  if (have_tel) {
    const Mat3 C_bv = r.telemetry.C_bv();
    const Mat3 C_gb = r.telemetry.C_gb();
    r.C_cv = camera_from_gimbal(opt_.mount) * C_gb * C_bv;
    r.camera_ned = camera_position(have_pos ? r.telemetry.p_ned : Vec3::Zero(), C_bv, opt_.lever_body, C_gb,
                                   opt_.lever_gimbal);
  }
  // Estimate with covariance.
  if (measured && have_tel) {
    NoiseModel noise = noise_base_;
    if (opt_.noise.attitude > 0.0 || opt_.noise.gimbal > 0.0) {
      const Vec3 eu = r.telemetry.euler();
      Eigen::Matrix<double, 5, 1> sig;
      sig << opt_.noise.attitude, opt_.noise.attitude, opt_.noise.attitude, opt_.noise.gimbal, opt_.noise.gimbal;
      noise.attitude_cov = attitude_cov_from_angles(eu.x(), eu.y(), eu.z(), r.telemetry.azimuth,
                                                    r.telemetry.elevation, sig);
    }
    if (has_pad()) {
      pad_estimate(r, noise, have_pos);
    } else if (has_shape()) {
      shape_estimate(r, noise, have_pos);
    } else {
    const Vec2 uv1(r.points[0].position.x, r.points[0].position.y);
    const Vec2 uv2(r.points[1].position.x, r.points[1].position.y);
    for (int i = 0; i < 2; ++i) {
      const cv::Matx22d& c = r.points[static_cast<std::size_t>(i)].position_cov;
      Mat2& P = i ? noise.pixel2_cov : noise.pixel1_cov;
      // A point's own covariance when asked for and usable (finite, positive definite).
      if (opt_.noise.pixel_from_tracker && std::isfinite(c(0, 0)) && std::isfinite(c(0, 1)) &&
          std::isfinite(c(1, 0)) && std::isfinite(c(1, 1)) && c(0, 0) > 0.0 && c(1, 1) > 0.0 &&
          c(0, 0) * c(1, 1) - c(0, 1) * c(1, 0) > 0.0)
        P << c(0, 0), 0.5 * (c(0, 1) + c(1, 0)), 0.5 * (c(0, 1) + c(1, 0)), c(1, 1);
      r.pixel_cov[static_cast<std::size_t>(i)] = P;
    }
    const EstimateWithCovariance e = estimate_with_uncertainty(uv1, uv2, K_, r.C_cv, length_, noise, r.camera_ned,
                                                               opt_.plane_normal, opt_.estimate);
    r.estimate_status = e.status;
    if (e.status == Status::ok) {
      r.altitude = e.altitude;
      r.altitude_sigma = e.altitude_sigma;
      r.points_ned = e.points_ned;
      r.centroid_ned = e.centroid_ned;
      r.centroid_cov = e.centroid_cov;
      r.relative_ned = e.centroid_ned - r.camera_ned;
      feed_filter(r, e.centroid_ned, e.centroid_cov, have_pos);
      if (std::isfinite(r.telemetry.altitude)) {
        r.ground_raw = ground_elevation(r.telemetry.altitude, e.altitude);
        filter_.update_ground(r.capture_time, r.telemetry.altitude, opt_.noise.altitude, e);
      }
    }
    }
  }
  if (r.filter_update.status == Status::not_initialized && filter_.valid()) {
    // No measurement this frame: propagate (invalidates on timeout).
    if (filter_.time() <= r.capture_time) filter_.predict(r.capture_time);
  }
  if (relative_filter_.valid() && relative_filter_.time() < r.capture_time) relative_filter_.predict(r.capture_time);
  // Status.
  if (!measured && has_pad()) {
    r.status = PipelineStatus::not_detected;
  } else if (!measured) {
    r.status = r.track_status == TrackStatus::ok ? PipelineStatus::point_lost : PipelineStatus::track_failed;
  } else if (!have_tel) {
    r.status = PipelineStatus::no_telemetry;
  } else if (r.estimate_status == Status::inconsistent_shape) {
    r.status = PipelineStatus::inconsistent;
  } else if (r.estimate_status != Status::ok) {
    r.status = PipelineStatus::estimate_failed;
  } else if (have_pos && !r.filter_update.accepted) {
    r.status = PipelineStatus::rejected;
  } else {
    r.status = PipelineStatus::ok;
  }
  if (have_tel && !have_pos) {  // computed about the origin: not the target's position
    r.points_ned.setConstant(PipelineResult::nan);
    r.centroid_ned.setConstant(PipelineResult::nan);
    r.centroid_cov.setConstant(PipelineResult::nan);
    r.camera_ned.setConstant(PipelineResult::nan);
    for (Eigen::Index i = 0; i < r.shape_points_ned.rows(); ++i) r.shape_points_ned.row(i).setConstant(PipelineResult::nan);
  }
  // Filter output.
  r.filter_valid = filter_.valid();
  if (r.filter_valid) {
    r.position_ned = filter_.position();
    r.velocity_ned = filter_.velocity();
    r.position_cov = filter_.position_cov();
    r.velocity_cov = filter_.velocity_cov();
  }
  if (have_tel && !have_pos && relative_filter_.valid()) {
    r.relative_velocity_ned = relative_filter_.velocity();
    r.relative_velocity_cov = relative_filter_.velocity_cov();
  }
  if (filter_.ground_valid()) {
    r.ground_elevation = filter_.ground_elevation();
    r.ground_sigma = std::sqrt(filter_.ground_variance());
  }
}

PipelineResult Pipeline::start(double t, const cv::Mat& frame, const cv::Point2d& p1,
                               const cv::Point2d& p2) noexcept {
  if (has_shape()) {  // a two-point known shape: its own start; others need N seeds
    const Vec2 uv[2] = {Vec2(p1.x, p1.y), Vec2(p2.x, p2.y)};
    return start(t, frame, uv, 2);
  }
  PipelineResult r = begin(t);
  if (!std::isfinite(t) || has_pad()) {  // a pad's markers are found, not seeded
    r.status = PipelineStatus::bad_input;
    return r;
  }
  reset_filters();
  started_ = false;
  last_t_ = -std::numeric_limits<double>::infinity();
  const TrackResult tr = tracker_.init(frame, p1, p2);
  r.track_status = tr.status;
  r.points = tr.points;
  if (tr.status != TrackStatus::ok) {
    r.status = PipelineStatus::track_failed;
    return r;
  }
  started_ = true;
  estimate_stage(r, tr.both_measured());
  return r;
}

PipelineResult Pipeline::process(double t, const cv::Mat& frame) noexcept {
  PipelineResult r = begin(t);
  if (!started_) {
    r.status = PipelineStatus::not_started;
    return r;
  }
  if (!(std::isfinite(t) && t >= last_t_)) {
    r.status = PipelineStatus::bad_input;
    return r;
  }
  if (has_pad()) return pad_frame(r, &frame, nullptr);
  if (has_shape()) {
    r.n_points = shape_.n_points;
    ++since_detect_;
    if (every_frame()) {
      const bool measured = detect_or_bridge(frame, r);
      if (r.detect_status == Status::non_finite_input && !measured) {
        r.status = PipelineStatus::bad_input;  // a bad frame (empty, wrong type)
        return r;
      }
      remember(r, measured);
      estimate_stage(r, measured);
      return r;
    }
    const bool tracking = shape_trackers_[0].initialized();
    const bool due = detector_ && (!tracking || redetect_ ||
                                   (opt_.redetect_every > 0 && since_detect_ >= opt_.redetect_every));
    bool measured = due && detect(frame, r);
    if (!measured && tracking) {
      measured = track_shape(frame, r);
      if (r.track_status != TrackStatus::ok && r.track_status != TrackStatus::internal_error) {
        r.status = PipelineStatus::bad_input;  // a bad frame (empty, wrong type or size)
        return r;
      }
      // A lost point: look for the target in this very frame.
      if (!measured && detector_ && !due) measured = detect(frame, r);
    }
    remember(r, measured);
    estimate_stage(r, measured);
    return r;
  }
  const TrackResult tr = tracker_.update(frame);
  r.track_status = tr.status;
  r.points = tr.points;
  if (tr.status != TrackStatus::ok && tr.status != TrackStatus::internal_error) {
    // Bad frame (empty, wrong type or size): nothing changed.
    r.status = PipelineStatus::bad_input;
    return r;
  }
  if (tr.status == TrackStatus::internal_error) started_ = false;
  estimate_stage(r, tr.both_measured());
  return r;
}

PipelineResult Pipeline::process_points(double t, const Vec2& uv1, const Vec2& uv2) noexcept {
  return process_points(t, uv1, uv2, Mat2::Constant(std::numeric_limits<double>::quiet_NaN()),
                        Mat2::Constant(std::numeric_limits<double>::quiet_NaN()));
}

PipelineResult Pipeline::process_points(double t, const Vec2& uv1, const Vec2& uv2, const Mat2& cov1,
                                        const Mat2& cov2) noexcept {
  if (has_shape()) {
    const Vec2 uv[2] = {uv1, uv2};
    return process_points(t, uv, 2);
  }
  PipelineResult r = begin(t);
  if (!(std::isfinite(t) && t >= last_t_ && uv1.allFinite() && uv2.allFinite()) || has_pad()) {
    r.status = PipelineStatus::bad_input;
    return r;
  }
  r.track_status = TrackStatus::ok;
  for (int i = 0; i < 2; ++i) {
    auto& p = r.points[static_cast<std::size_t>(i)];
    const Vec2& uv = i ? uv2 : uv1;
    p.state = PointState::tracking;
    p.cause = LossCause::none;
    p.position = cv::Point2d(uv.x(), uv.y());
    const Mat2& c = i ? cov2 : cov1;
    p.position_cov = cv::Matx22d(c(0, 0), c(0, 1), c(1, 0), c(1, 1));
  }
  estimate_stage(r, true);
  return r;
}

}  // namespace relalt

namespace relalt {

void Pipeline::shape_estimate(PipelineResult& r, const NoiseModel& noise, bool have_pos) noexcept {
  const int n = shape_.n_points;
  std::array<Vec2, kMaxShapePoints> uv;
  for (int i = 0; i < n; ++i) {
    const cv::Point2d& p = r.shape_points[static_cast<std::size_t>(i)].position;
    uv[static_cast<std::size_t>(i)] = Vec2(p.x, p.y);
  }
  ShapeOptions so;
  so.estimate = opt_.estimate;
  so.noise.pixel_cov = ShapeNoise::filled(noise.pixel1_cov);
  so.noise.attitude_cov = noise.attitude_cov;
  so.noise.length_sigma = opt_.noise.length;
  so.noise.scale_sigma = opt_.noise.scale;
  so.noise.camera_cov = noise.camera_cov;
  so.min_p_value = opt_.min_p_value;
  const ShapeEstimate e = estimate_shape(uv.data(), n, K_, r.C_cv, shape_, r.camera_ned, opt_.plane_normal, so);
  r.estimate_status = e.status;
  r.chi2 = e.chi2;
  r.dof = e.dof;
  r.p_value = e.p_value;
  if (e.status == Status::inconsistent_shape) redetect_ = true;
  if (e.status != Status::ok) return;
  r.altitude = e.altitude;
  r.altitude_sigma = e.altitude_sigma;
  r.shape_points_ned = e.points_ned;
  r.points_ned = e.points_ned.topRows<2>();
  r.centroid_ned = e.centroid_ned;
  r.centroid_cov = e.centroid_cov;
  r.relative_ned = e.centroid_ned - r.camera_ned;
  feed_filter(r, e.centroid_ned, e.centroid_cov, have_pos);
  feed_ground(r, e.altitude, e.altitude_sigma);
}

void Pipeline::feed_ground(PipelineResult& r, double altitude, double altitude_sigma) noexcept {
  if (!std::isfinite(r.telemetry.altitude)) return;
  r.ground_raw = ground_elevation(r.telemetry.altitude, altitude);
  const double s = opt_.noise.altitude;
  filter_.update_ground(r.capture_time, r.ground_raw, s * s + altitude_sigma * altitude_sigma);
}

void Pipeline::pad_estimate(PipelineResult& r, const NoiseModel& noise, bool have_pos) noexcept {
  PlanarFitOptions o;
  o.estimate = opt_.estimate;
  o.pixel_sigma = opt_.noise.pixel;
  o.attitude_cov = noise.attitude_cov;
  o.min_p_value = opt_.min_p_value;
  const PadEstimate e = estimate_pad(pad_, r.pad_corners, K_, r.C_cv, r.camera_ned, opt_.plane_normal, o);
  r.estimate_status = e.fit.status;
  r.markers_used = e.markers_used;
  r.n_markers_used = e.n_markers_used;
  r.chi2 = e.fit.chi2;
  r.dof = e.fit.dof;
  r.p_value = e.fit.p_value;
  if (e.fit.status != Status::ok) return;
  // A scale error of the print scales the whole pad about the camera: h and the origin's offset.
  const double k = opt_.noise.scale;
  r.altitude = e.fit.altitude;
  r.altitude_sigma = std::hypot(e.fit.altitude_sigma, k * e.fit.altitude);
  r.pad_yaw = e.fit.yaw;
  r.centroid_ned = e.fit.origin_ned;
  r.relative_ned = e.fit.origin_ned - r.camera_ned;
  r.centroid_cov = e.fit.origin_cov + noise.camera_cov + (k * k) * (r.relative_ned * r.relative_ned.transpose());
  feed_filter(r, r.centroid_ned, r.centroid_cov, have_pos);
  feed_ground(r, r.altitude, r.altitude_sigma);
}

// Pad, one frame: the corners (the detector's in `frame`, or `given`), then the estimate stage.
// Not started (start_detect), a frame without a marker leaves the pipeline not started.
PipelineResult Pipeline::pad_frame(PipelineResult r, const cv::Mat* frame, const PadCorners* given) noexcept {
  r.n_pad_markers = pad_.n_markers;
  r.n_points = 0;
  Status s = Status::marker_not_found;
  if (given != nullptr) {
    r.pad_corners = *given;
    s = Status::ok;
  } else if (pad_detector_) {
    try {
      s = pad_detector_(*frame, r.pad_corners);
    } catch (...) {  // a user's detector that throws: not found
      s = Status::marker_not_found;
    }
  }
  r.detect_status = s;
  if (s == Status::non_finite_input) {
    r.status = PipelineStatus::bad_input;  // a bad frame (empty, wrong type)
    return r;
  }
  for (int m = 0; m < kMaxPadMarkers; ++m) {
    const auto um = static_cast<std::size_t>(m);
    bool& found = r.pad_corners.found[um];
    found = found && s == Status::ok && m < pad_.n_markers;
    for (int c = 0; found && c < 4; ++c) {
      if (r.pad_corners.corners[um][static_cast<std::size_t>(c)].allFinite()) continue;
      if (given != nullptr) {
        r.status = PipelineStatus::bad_input;
        return r;
      }
      found = false;
    }
    if (!found) continue;
    r.markers_found |= std::uint32_t{1} << m;
    for (int c = 0; c < 4; ++c, ++r.n_points) {
      if (r.n_points >= kMaxShapePoints) continue;
      const Vec2& uv = r.pad_corners.corners[um][static_cast<std::size_t>(c)];
      TrackedPoint& p = r.shape_points[static_cast<std::size_t>(r.n_points)];
      p.position = cv::Point2d(uv.x(), uv.y());
      p.state = PointState::tracking;
      p.cause = LossCause::none;
    }
  }
  const bool measured = r.markers_found != 0;
  if (r.detect_status == Status::ok && !measured) r.detect_status = Status::marker_not_found;
  if (!measured && given == nullptr && !started_) {
    r.status = PipelineStatus::not_detected;
    return r;
  }
  if (given == nullptr) started_ = true;
  r.detected = measured;
  r.track_status = TrackStatus::ok;
  r.points[0] = r.shape_points[0];
  r.points[1] = r.shape_points[1];
  estimate_stage(r, measured);
  return r;
}

namespace {

/// Tracker k follows points 2k and 2k+1 (an odd last point with point 0).
int partner(int k, int n) { return 2 * k + 1 < n ? 2 * k + 1 : 0; }

void copy_points(PipelineResult& r, int n) {
  r.n_points = n;
  r.points[0] = r.shape_points[0];
  r.points[1] = r.shape_points[1];
}

}  // namespace

Status Pipeline::init_trackers(const cv::Mat& frame, const Vec2* uv, PipelineResult& r) noexcept {
  const int n = shape_.n_points;
  r.track_status = TrackStatus::ok;
  for (int k = 0; 2 * k < n; ++k) {
    const Vec2& a = uv[2 * k];
    const Vec2& b = uv[partner(k, n)];
    const TrackResult tr = shape_trackers_[static_cast<std::size_t>(k)].init(frame, cv::Point2d(a.x(), a.y()),
                                                                            cv::Point2d(b.x(), b.y()));
    r.shape_points[static_cast<std::size_t>(2 * k)] = tr.points[0];
    if (2 * k + 1 < n) r.shape_points[static_cast<std::size_t>(2 * k + 1)] = tr.points[1];
    if (tr.status != TrackStatus::ok) {
      r.track_status = tr.status;
      for (auto& t : shape_trackers_) t.reset();
      copy_points(r, n);
      return Status::not_initialized;
    }
  }
  copy_points(r, n);
  return Status::ok;
}

bool Pipeline::track_shape(const cv::Mat& frame, PipelineResult& r) noexcept {
  const int n = shape_.n_points;
  bool all = true;
  r.track_status = TrackStatus::ok;
  for (int k = 0; 2 * k < n; ++k) {
    const TrackResult tr = shape_trackers_[static_cast<std::size_t>(k)].update(frame);
    if (tr.status != TrackStatus::ok) r.track_status = tr.status;
    r.shape_points[static_cast<std::size_t>(2 * k)] = tr.points[0];
    if (2 * k + 1 < n) r.shape_points[static_cast<std::size_t>(2 * k + 1)] = tr.points[1];
    all = all && tr.both_measured();
  }
  copy_points(r, n);
  return all && r.track_status == TrackStatus::ok;
}

bool Pipeline::detect(const cv::Mat& frame, PipelineResult& r) noexcept {
  if (!detector_) return false;
  const int n = shape_.n_points;
  std::array<Vec2, kMaxShapePoints> uv;
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    uv[k] = have_last_ ? Vec2(last_uv_[k] + double(since_measured_ + 1) * step_uv_[k])
                       : Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  Status s = Status::marker_not_found;
  try {
    s = detector_(frame, uv.data(), n);
  } catch (...) {  // a user's detector that throws: not found
    s = Status::marker_not_found;
  }
  r.detect_status = s;
  since_detect_ = 0;
  if (s != Status::ok) return false;
  for (int i = 0; i < shape_.n_points; ++i)
    if (!uv[static_cast<std::size_t>(i)].allFinite()) {
      r.detect_status = Status::non_finite_input;
      return false;
    }
  // Every frame detected: no tracker until a frame needs a bridge (detect_or_bridge), so the
  // frame is kept instead (a copy: the caller may reuse its buffer).
  if (every_frame()) {
    frame.copyTo(key_frame_);
    key_uv_ = uv;
    since_key_ = 0;
    bridging_ = false;
    for (int i = 0; i < n; ++i) {
      auto& p = r.shape_points[static_cast<std::size_t>(i)];
      p.position = cv::Point2d(uv[static_cast<std::size_t>(i)].x(), uv[static_cast<std::size_t>(i)].y());
      p.state = PointState::tracking;
      p.cause = LossCause::none;
    }
    copy_points(r, n);
    r.track_status = TrackStatus::ok;
    r.detected = true;
    return true;
  }
  // The trackers start from the detector's points; if they cannot (an untrackable corner), the
  // points still measure this frame and the next frame detects again.
  const bool tracked = init_trackers(frame, uv.data(), r) == Status::ok;
  for (int i = 0; i < shape_.n_points; ++i) {
    auto& p = r.shape_points[static_cast<std::size_t>(i)];
    p.position = cv::Point2d(uv[static_cast<std::size_t>(i)].x(), uv[static_cast<std::size_t>(i)].y());
    if (!tracked) {
      p.state = PointState::tracking;
      p.cause = LossCause::none;
    }
  }
  copy_points(r, shape_.n_points);
  r.track_status = TrackStatus::ok;
  r.detected = true;
  redetect_ = !tracked;
  return true;
}

bool Pipeline::detect_or_bridge(const cv::Mat& frame, PipelineResult& r) noexcept {
  ++since_key_;
  if (detect(frame, r)) return true;
  if (key_frame_.empty()) return false;
  // Track from the last detected frame, then on from frame to frame while detection fails.
  if (!bridging_) {
    if (init_trackers(key_frame_, key_uv_.data(), r) != Status::ok) return false;
    bridging_ = true;
  }
  const bool measured = track_shape(frame, r);
  r.bridged = measured;
  return measured;
}

void Pipeline::remember(const PipelineResult& r, bool measured) noexcept {
  const int n = shape_.n_points;
  if (!measured) {
    ++since_measured_;
    return;
  }
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Vec2 uv(r.shape_points[k].position.x, r.shape_points[k].position.y);
    step_uv_[k] = have_last_ ? Vec2((uv - last_uv_[k]) / double(since_measured_ + 1)) : Vec2::Zero();
    last_uv_[k] = uv;
  }
  have_last_ = true;
  since_measured_ = 0;
}

PipelineResult Pipeline::start(double t, const cv::Mat& frame, const Vec2* seeds, int n) noexcept {
  PipelineResult r = begin(t);
  if (!has_shape() || n != shape_.n_points || seeds == nullptr || !std::isfinite(t)) {
    r.status = PipelineStatus::bad_input;
    return r;
  }
  for (int i = 0; i < n; ++i)
    if (!seeds[i].allFinite()) {
      r.status = PipelineStatus::bad_input;
      return r;
    }
  reset_filters();
  started_ = false;
  have_last_ = bridging_ = false;
  last_t_ = -std::numeric_limits<double>::infinity();
  if (init_trackers(frame, seeds, r) != Status::ok) {
    r.status = PipelineStatus::track_failed;
    return r;
  }
  started_ = true;
  since_detect_ = 0;
  bool all = true;
  for (int i = 0; i < n; ++i) all = all && r.shape_points[static_cast<std::size_t>(i)].state != PointState::lost;
  remember(r, all);
  estimate_stage(r, all);
  return r;
}

PipelineResult Pipeline::start_detect(double t, const cv::Mat& frame) noexcept {
  PipelineResult r = begin(t);
  if (has_pad() && pad_detector_ && std::isfinite(t)) {
    reset_filters();
    started_ = false;
    last_t_ = -std::numeric_limits<double>::infinity();
    return pad_frame(r, &frame, nullptr);
  }
  if (!has_shape() || !detector_ || !std::isfinite(t)) {
    r.status = PipelineStatus::bad_input;
    return r;
  }
  r.n_points = shape_.n_points;
  reset_filters();
  started_ = false;
  have_last_ = bridging_ = false;
  key_frame_.release();
  last_t_ = -std::numeric_limits<double>::infinity();
  if (!detect(frame, r)) {
    r.status = r.detect_status == Status::ok ? PipelineStatus::track_failed : PipelineStatus::not_detected;
    return r;
  }
  started_ = true;
  remember(r, true);
  estimate_stage(r, true);
  return r;
}

PipelineResult Pipeline::process_points(double t, const Vec2* uv, int n) noexcept {
  PipelineResult r = begin(t);
  bool ok = has_shape() && uv != nullptr && n == shape_.n_points && std::isfinite(t) && t >= last_t_;
  for (int i = 0; ok && i < n; ++i) ok = uv[i].allFinite();
  if (!ok) {
    r.status = PipelineStatus::bad_input;
    return r;
  }
  r.track_status = TrackStatus::ok;
  for (int i = 0; i < n; ++i) {
    auto& p = r.shape_points[static_cast<std::size_t>(i)];
    p.state = PointState::tracking;
    p.cause = LossCause::none;
    p.position = cv::Point2d(uv[i].x(), uv[i].y());
  }
  copy_points(r, n);
  estimate_stage(r, true);
  return r;
}

}  // namespace relalt

namespace relalt {

PipelineResult Pipeline::process_pad(double t, const PadCorners& corners) noexcept {
  PipelineResult r = begin(t);
  if (!(has_pad() && std::isfinite(t) && t >= last_t_)) {
    r.status = PipelineStatus::bad_input;
    return r;
  }
  return pad_frame(r, nullptr, &corners);
}

}  // namespace relalt
