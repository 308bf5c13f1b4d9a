// Pipeline: tracker → telemetry at capture time → estimate with covariance → filter.
#include "relalt/pipeline.hpp"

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
  }
  return "unknown";
}

namespace {
bool finite_nonneg(double x) { return std::isfinite(x) && x >= 0.0; }
}  // namespace

const char* PipelineOptions::describe_invalid() const noexcept {
  const char* t = Tracker::describe_options(tracker);
  if (t[0] != '\0') return t;
  if (!telemetry.valid()) return "telemetry: latency must be finite and max_gap > 0";
  if (telemetry_capacity < 2) return "telemetry_capacity must be >= 2";
  if (!filter.valid()) return "filter: options out of range (see FilterOptions::valid)";
  if (!(finite_nonneg(noise.pixel) && finite_nonneg(noise.attitude) && finite_nonneg(noise.gimbal) &&
        finite_nonneg(noise.length) && finite_nonneg(noise.position) && finite_nonneg(noise.altitude)))
    return "noise: every sigma must be finite and >= 0";
  if (!(noise.pixel > 0.0 || noise.attitude > 0.0 || noise.gimbal > 0.0 || noise.position > 0.0))
    return "noise: at least one of pixel, attitude, gimbal, position sigma must be > 0 (the filter needs a covariance)";
  if (!(lever_body.allFinite() && lever_gimbal.allFinite())) return "lever arms must be finite";
  if (!(plane_normal.allFinite() && plane_normal.norm() > 0.0)) return "plane_normal must be finite and non-zero";
  return "";
}

Pipeline::Pipeline(const Intrinsics& intrinsics, double length, const PipelineOptions& options)
    : K_(intrinsics),
      length_(length),
      opt_(options),
      tracker_(options.tracker),
      tel_(options.telemetry_capacity < 2 ? 2 : options.telemetry_capacity, options.telemetry),
      filter_(options.filter) {
  if (!K_.valid()) throw std::invalid_argument("intrinsics: fx, fy must be > 0 and every value finite");
  if (!(std::isfinite(length) && length > 0.0)) throw std::invalid_argument("length must be > 0");
  const char* bad = opt_.describe_invalid();
  if (bad[0] != '\0') throw std::invalid_argument(std::string("options: ") + bad);
  noise_base_ = NoiseModel::pixels(opt_.noise.pixel);
  noise_base_.length_sigma = opt_.noise.length;
  noise_base_.camera_cov = Mat3::Identity() * (opt_.noise.position * opt_.noise.position);
}

Status Pipeline::add_telemetry(const TelemetrySample& sample) noexcept { return tel_.push(sample); }

void Pipeline::reset() noexcept {
  tracker_.reset();
  filter_.reset();
  started_ = false;
}

PipelineResult Pipeline::begin(double t) const noexcept {
  PipelineResult r;
  r.frame = frames_;
  r.time = t;
  r.capture_time = t - opt_.telemetry.latency;
  return r;
}

void Pipeline::estimate_stage(PipelineResult& r, bool measured) noexcept {
  ++frames_;
  last_t_ = r.time;
  // Telemetry at the capture time.
  r.telemetry = tel_.at(r.capture_time);
  r.telemetry_status = r.telemetry.status;
  const bool have_tel = r.telemetry_status == Status::ok;
  if (have_tel) {
    const Mat3 C_bv = r.telemetry.C_bv();
    const Mat3 C_gb = r.telemetry.C_gb();
    r.C_cv = camera_from_gimbal(opt_.mount) * C_gb * C_bv;
    r.camera_ned = camera_position(r.telemetry.p_ned, C_bv, opt_.lever_body, C_gb, opt_.lever_gimbal);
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
    const Vec2 uv1(r.points[0].position.x, r.points[0].position.y);
    const Vec2 uv2(r.points[1].position.x, r.points[1].position.y);
    const EstimateWithCovariance e = estimate_with_uncertainty(uv1, uv2, K_, r.C_cv, length_, noise, r.camera_ned,
                                                               opt_.plane_normal, opt_.estimate);
    r.estimate_status = e.status;
    if (e.status == Status::ok) {
      r.altitude = e.altitude;
      r.altitude_sigma = e.altitude_sigma;
      r.points_ned = e.points_ned;
      r.centroid_ned = e.centroid_ned;
      r.centroid_cov = e.centroid_cov;
      r.filter_update = filter_.update(r.capture_time, e);
      if (std::isfinite(r.telemetry.altitude)) {
        r.ground_raw = ground_elevation(r.telemetry.altitude, e.altitude);
        filter_.update_ground(r.capture_time, r.telemetry.altitude, opt_.noise.altitude, e);
      }
    }
  }
  if (r.filter_update.status == Status::not_initialized && filter_.valid()) {
    // No measurement this frame: propagate (invalidates on timeout).
    if (filter_.time() <= r.capture_time) filter_.predict(r.capture_time);
  }
  // Status.
  if (!measured) {
    r.status = r.track_status == TrackStatus::ok ? PipelineStatus::point_lost : PipelineStatus::track_failed;
  } else if (!have_tel) {
    r.status = PipelineStatus::no_telemetry;
  } else if (r.estimate_status != Status::ok) {
    r.status = PipelineStatus::estimate_failed;
  } else if (!r.filter_update.accepted) {
    r.status = PipelineStatus::rejected;
  } else {
    r.status = PipelineStatus::ok;
  }
  // Filter output.
  r.filter_valid = filter_.valid();
  if (r.filter_valid) {
    r.position_ned = filter_.position();
    r.velocity_ned = filter_.velocity();
    r.position_cov = filter_.position_cov();
    r.velocity_cov = filter_.velocity_cov();
  }
  if (filter_.ground_valid()) {
    r.ground_elevation = filter_.ground_elevation();
    r.ground_sigma = std::sqrt(filter_.ground_variance());
  }
}

PipelineResult Pipeline::start(double t, const cv::Mat& frame, const cv::Point2d& p1,
                               const cv::Point2d& p2) noexcept {
  PipelineResult r = begin(t);
  if (!std::isfinite(t)) {
    r.status = PipelineStatus::bad_input;
    return r;
  }
  filter_.reset();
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
  PipelineResult r = begin(t);
  if (!(std::isfinite(t) && t >= last_t_ && uv1.allFinite() && uv2.allFinite())) {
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
  }
  estimate_stage(r, true);
  return r;
}

}  // namespace relalt
