// Simulator::Impl (simulator_impl.hpp): telemetry samples, exact or noisy, at their times.
#include "simulator_impl.hpp"

#include <algorithm>
#include <cmath>

namespace relalt::sim {

TelemetrySample Simulator::Impl::telemetry_from(double stamp, const Truth& tr, bool noisy, std::uint64_t j) const {
  TelemetrySample o;
  o.stamp = stamp;
  Mat3 C_bv = tr.C_bv;
  double az = tr.gimbal_azimuth, el = tr.gimbal_elevation;
  Vec3 uav = tr.uav_ned;
  double alt = tr.camera_altitude;
  if (noisy) {
    const NoiseSpec& n = s.noise;
    auto g = [&](std::uint64_t k) { return gauss(s.seed, kTelemetry, 16 * j + k); };
    const Vec3 dr = n.attitude_bias + n.attitude * Vec3(g(0), g(1), g(2));
    if (dr.squaredNorm() > 0) C_bv = rotation_from_vector(dr) * C_bv;
    az += n.gimbal * g(3);
    el += n.gimbal * g(4);
    uav += n.position_bias + n.position * Vec3(g(5), g(6), g(7));
    alt += n.altitude_bias + n.altitude * g(8);
  }
  o.q_vb = quaternion_from_body_from_ned(C_bv);
  o.euler = noisy ? euler_from_body_from_ned(C_bv) : tr.euler;
  o.gimbal_azimuth = az;
  o.gimbal_elevation = el;
  o.uav_ned = uav;
  o.camera_ned = noisy ? camera_position(uav, C_bv, s.trajectory.lever_body, gimbal_from_body(az, el),
                                         s.trajectory.lever_gimbal)
                       : tr.camera_ned;
  o.camera_altitude = alt;
  return o;
}

std::vector<TelemetrySample> Simulator::Impl::telemetry(double t0, double t1) const {
  std::vector<TelemetrySample> out;
  const double rate = s.timing.telemetry_rate;
  long j = 0;
  if (t0 > telemetry_start()) j = std::max(0L, long(std::floor((t0 - telemetry_start()) * rate)) - 1);
  for (; telemetry_time(j) <= t1; ++j) {
    const double tj = telemetry_time(j);
    if (tj > t0) out.push_back(telemetry_from(tj, truth_at(tj), true, std::uint64_t(j)));
  }
  return out;
}

}  // namespace relalt::sim
