// The public Simulator (sim.hpp): construction and its checks, and the calls on a built one;
// the jobs themselves are Simulator::Impl's (simulator_impl.hpp).
#include "simulator_impl.hpp"

#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace relalt::sim {

namespace {

/// std::out_of_range unless 0 <= k < n.
void check_frame(int k, int n) {
  if (k < 0 || k >= n)
    throw std::out_of_range("frame index " + std::to_string(k) + " outside [0, " + std::to_string(n) + ")");
}

}  // namespace

Vec3 euler_from_body_from_ned(const Mat3& C) noexcept {
  const double roll = std::atan2(C(1, 2), C(2, 2));
  const double pitch = std::asin(std::clamp(-C(0, 2), -1.0, 1.0));
  const double yaw = std::atan2(C(0, 1), C(0, 0));
  return Vec3(roll, pitch, yaw);
}

Vec4 quaternion_from_body_from_ned(const Mat3& C_bv) noexcept {
  const Eigen::Quaterniond q(Mat3(C_bv.transpose()));  // R(q_vb) = C_vb
  Vec4 v(q.w(), q.x(), q.y(), q.z());
  if (v[0] < 0) v = -v;
  return v / v.norm();
}

Simulator::Simulator(Scenario s) : impl_(std::make_unique<Impl>()) {
  validate(s);
  Impl& I = *impl_;
  I.s = std::move(s);
  const std::uint64_t seed = I.s.seed;
  const auto& T = I.s.target;
  const auto& R = I.s.trajectory;
  I.tgt_r = Smooth(seed, 1, T.roughness_hz);
  I.tgt_s = Smooth(seed, 2, T.roughness_hz);
  for (int i = 0; i < 3; ++i) I.wander[i] = Smooth(seed, 3 + i, R.wander_hz);
  I.yaw_n = Smooth(seed, 6, R.attitude_hz);
  I.roll_n = Smooth(seed, 7, R.attitude_hz);
  I.pitch_n = Smooth(seed, 8, R.attitude_hz);
  I.jit_az = Smooth(seed, 9, R.attitude_hz);
  I.jit_el = Smooth(seed, 10, R.attitude_hz);
  I.gain_n = Smooth(seed, 11, I.s.noise.drift_hz);
  I.offset_n = Smooth(seed, 12, I.s.noise.drift_hz);
  for (int k = 0; k < I.s.timing.frames; ++k) {
    const Truth tr = I.truth_at(I.capture_time(k));
    if (!(tr.altitude > 0.0)) {
      std::ostringstream os;
      os << "trajectory: the camera is not above the target plane at frame " << k << " (h = " << tr.altitude << ")";
      bad(os.str());
    }
  }
  I.build_rays();
  I.build_footprint();
  I.build_ground();
  I.build_target();
  I.build_noise();
}

Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

const Scenario& Simulator::scenario() const noexcept { return impl_->s; }
int Simulator::size() const noexcept { return impl_->s.timing.frames; }
double Simulator::capture_time(int k) const { return impl_->capture_time(k); }
double Simulator::stamp(int k) const { return impl_->capture_time(k) + impl_->s.timing.camera_latency; }
Truth Simulator::truth_at(double t) const { return impl_->truth_at(t); }
double Simulator::telemetry_start() const noexcept { return impl_->telemetry_start(); }

TelemetrySample Simulator::telemetry_sample(long j) const {
  if (j < 0) throw std::out_of_range("telemetry sample index must be >= 0");
  const double t = impl_->telemetry_time(j);
  return impl_->telemetry_from(t, impl_->truth_at(t), true, std::uint64_t(j));
}

TelemetrySample Simulator::telemetry_exact(double t) const {
  return impl_->telemetry_from(t, impl_->truth_at(t), false, 0);
}

std::vector<TelemetrySample> Simulator::telemetry(double t0, double t1) const { return impl_->telemetry(t0, t1); }

void Simulator::render_truth(const Truth& truth, cv::Mat& out) const {
  out.create(impl_->s.camera.height, impl_->s.camera.width, CV_8U);
  impl_->render_clean(truth, out);
}

void Simulator::render_image(int k, cv::Mat& out) const {
  check_frame(k, size());
  out.create(impl_->s.camera.height, impl_->s.camera.width, CV_8U);
  const Truth tr = truth(k);
  impl_->render_exposure(tr.time, out);
  impl_->add_effects(k, tr, out);
}

std::vector<double> Simulator::exposure_times(int k) const {
  check_frame(k, size());
  return impl_->exposure_times(capture_time(k));
}

Frame Simulator::render(int k) const {
  Frame f;
  render_image(k, f.image);
  f.index = k;
  f.truth = truth(k);
  f.stamp = stamp(k);
  const double delay = impl_->s.timing.telemetry_delay;
  const double t0 = k == 0 ? -std::numeric_limits<double>::infinity() : stamp(k - 1) - delay;
  f.telemetry = telemetry(t0, f.stamp - delay);
  return f;
}

const cv::Mat& Simulator::ground_texture() const noexcept { return impl_->ground; }
double Simulator::ground_texel() const noexcept { return impl_->texel; }
double Simulator::nominal_footprint() const noexcept { return impl_->footprint; }

}  // namespace relalt::sim
