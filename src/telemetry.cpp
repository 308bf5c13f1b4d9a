#include "relalt/telemetry.hpp"

#include <algorithm>
#include <cmath>

namespace relalt {

Eigen::Quaterniond quaternion_from_euler(double roll, double pitch, double yaw) noexcept {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vec3::UnitZ())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(pitch, Vec3::UnitY())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(roll, Vec3::UnitX()));
}

Vec3 euler_from_body_from_ned(const Mat3& C) noexcept {
  const double pitch = -std::asin(std::clamp(C(0, 2), -1.0, 1.0));
  return Vec3(std::atan2(C(1, 2), C(2, 2)), pitch, std::atan2(C(0, 1), C(0, 0)));
}

TelemetrySample TelemetrySample::from_euler(double t, double roll, double pitch, double yaw,
                                            double azimuth, double elevation, const Vec3& p_ned,
                                            double altitude) noexcept {
  TelemetrySample s;
  s.t = t;
  s.q_vb = quaternion_from_euler(roll, pitch, yaw);
  s.azimuth = azimuth;
  s.elevation = elevation;
  s.p_ned = p_ned;
  s.altitude = altitude;
  return s;
}

bool TelemetryOptions::valid() const noexcept {
  return std::isfinite(latency) && std::isfinite(max_gap) && max_gap > 0.0;
}

TelemetryBuffer::TelemetryBuffer(std::size_t capacity, const TelemetryOptions& options)
    : buf_(std::max<std::size_t>(capacity, 2)), opt_(options) {}

double TelemetryBuffer::oldest_time() const noexcept {
  return size_ ? sample(0).t : std::numeric_limits<double>::quiet_NaN();
}

double TelemetryBuffer::newest_time() const noexcept {
  return size_ ? sample(size_ - 1).t : std::numeric_limits<double>::quiet_NaN();
}

Status TelemetryBuffer::push(const TelemetrySample& s) noexcept {
  // A position all NaN is an unknown one (no GNSS fix): h needs only the attitude and gimbal.
  const bool position_ok = s.p_ned.allFinite() || s.p_ned.array().isNaN().all();
  if (!(std::isfinite(s.t) && s.q_vb.coeffs().allFinite() && std::isfinite(s.azimuth) &&
        std::isfinite(s.elevation) && position_ok && !std::isinf(s.altitude)))
    return Status::non_finite_input;
  Eigen::Vector4d q = s.q_vb.coeffs();
  double n = q.norm();
  if (!std::isfinite(n)) {  // |q|² overflowed (a coefficient beyond ~1e154): scale it down first
    q /= q.cwiseAbs().maxCoeff();
    n = q.norm();
  }
  if (!(n > 1e-12)) return Status::bad_rotation;
  if (size_ && !(s.t > newest_time())) return Status::bad_time;
  const std::size_t cap = buf_.size();
  std::size_t slot;
  if (size_ < cap) {
    slot = (head_ + size_) % cap;
    ++size_;
  } else {
    slot = head_;
    head_ = (head_ + 1) % cap;
  }
  buf_[slot] = s;
  buf_[slot].q_vb.coeffs() = q / n;
  return Status::ok;
}

namespace {

double wrap_pi(double a) noexcept {
  a = std::remainder(a, 2.0 * M_PI);  // [−π, π]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

/// a + s·(b − a) for s in [0, 1]; when b − a overflows (a and b of opposite signs beyond
/// DBL_MAX/2) the weighted sum (1 − s)·a + s·b instead, which cannot. NaN if either is NaN.
double lerp(double a, double b, double s) noexcept {
  const double d = b - a;
  return std::isfinite(d) ? a + s * d : (1.0 - s) * a + s * b;
}

}  // namespace

TelemetryState TelemetryBuffer::at(double t) const noexcept {
  TelemetryState r;
  r.t = t;
  if (!std::isfinite(t)) {
    r.status = Status::non_finite_input;
    return r;
  }
  if (size_ == 0 || t < oldest_time() || t > newest_time()) {
    r.status = Status::stale_telemetry;
    return r;
  }
  // First sample with time >= t (binary search over logical indices).
  std::size_t lo = 0, hi = size_ - 1;
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (sample(mid).t < t) lo = mid + 1;
    else hi = mid;
  }
  const TelemetrySample& b = sample(lo);
  if (b.t == t) {
    r.status = Status::ok;
    r.q_vb = b.q_vb;
    r.azimuth = b.azimuth;
    r.elevation = b.elevation;
    r.p_ned = b.p_ned;
    r.altitude = b.altitude;
    return r;
  }
  const TelemetrySample& a = sample(lo - 1);  // lo >= 1 since t > oldest
  const double span = b.t - a.t;
  // Fails closed: a NaN max_gap (options not valid()) allows no gap at all; an infinite span is
  // a gap even when max_gap is inf.
  if (!(span <= opt_.max_gap) || !std::isfinite(span)) {
    r.status = Status::telemetry_gap;
    return r;
  }
  const double s = (t - a.t) / span;
  r.status = Status::ok;
  r.q_vb = a.q_vb.slerp(s, b.q_vb);
  double daz = b.azimuth - a.azimuth;
  if (!std::isfinite(daz)) daz = wrap_pi(b.azimuth) - wrap_pi(a.azimuth);  // overflowed: wrap each first
  r.azimuth = a.azimuth + s * wrap_pi(daz);
  r.elevation = lerp(a.elevation, b.elevation, s);
  for (int k = 0; k < 3; ++k) r.p_ned[k] = lerp(a.p_ned[k], b.p_ned[k], s);
  r.altitude = lerp(a.altitude, b.altitude, s);  // NaN if either is NaN
  return r;
}

}  // namespace relalt
