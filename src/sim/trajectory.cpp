// Simulator::Impl (simulator_impl.hpp): the target's motion, the camera's pose and the truth at
// a time; the frames' capture times.
#include "simulator_impl.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace relalt::sim {

Simulator::Impl::TargetState Simulator::Impl::target_at(double t) const {
  const TargetSpec& T = s.target;
  TargetState st;
  const double tr = 1.0 / (2.0 * kPi * T.roughness_hz);
  switch (T.motion) {
    case TargetMotion::stationary:
      st.c = T.center_ne;
      st.heading = T.heading;
      break;
    case TargetMotion::circle: {
      const double w0 = T.speed / T.radius;
      const double th = T.heading + w0 * (t + T.roughness * tr * tgt_s.value(t));
      const double thd = w0 * (1.0 + T.roughness * tr * tgt_s.deriv(t));
      const double r = T.radius * (1.0 + T.roughness * tgt_r.value(t));
      const double rd = T.radius * T.roughness * tgt_r.deriv(t);
      const Vec2 e(std::cos(th), std::sin(th)), et(-std::sin(th), std::cos(th));
      st.c = T.center_ne + r * e;
      st.v = rd * e + r * thd * et;
      st.heading = st.v.squaredNorm() > 0 ? std::atan2(st.v.y(), st.v.x()) : th + kPi / 2;
      break;
    }
    case TargetMotion::line: {
      const double sd = T.speed * (t + T.roughness * tr * tgt_s.value(t));
      const double sdd = T.speed * (1.0 + T.roughness * tr * tgt_s.deriv(t));
      const Vec2 d(std::cos(T.heading), std::sin(T.heading));
      st.c = T.center_ne + sd * d;
      st.v = sdd * d;
      st.heading = T.heading;
      break;
    }
  }
  return st;
}

Simulator::Impl::Pose Simulator::Impl::pose_at(double t, const TargetState& ts) const {
  const TrajectorySpec& R = s.trajectory;
  Pose p;
  p.uav = R.offset_ned + R.follow * Vec3(ts.c.x(), ts.c.y(), 0.0);
  for (int i = 0; i < 3; ++i) p.uav[i] += R.wander[i] * wander[i].value(t);
  p.euler = Vec3(R.roll_wander * roll_n.value(t), R.pitch_wander * pitch_n.value(t),
                 wrap_pi(R.yaw + R.yaw_rate * t + R.yaw_wander * yaw_n.value(t)));
  p.C_bv = body_from_ned(p.euler[0], p.euler[1], p.euler[2]);
  if (R.gimbal == GimbalMode::fixed) {
    p.az = R.azimuth;
    p.el = R.elevation;
  } else {
    const Vec3 aim(ts.c.x(), ts.c.y(), s.target_down());
    const Vec3 pivot = p.uav + p.C_bv.transpose() * R.lever_body;
    const Vec3 los_b = p.C_bv * (aim - pivot);
    p.az = std::atan2(los_b.y(), los_b.x()) + R.pointing_jitter * jit_az.value(t);
    p.el = std::atan2(los_b.z(), std::hypot(los_b.x(), los_b.y())) + R.pointing_jitter * jit_el.value(t);
    p.el = std::clamp(p.el, R.elevation_min, R.elevation_max);
  }
  p.C_gb = gimbal_from_body(p.az, p.el);
  return p;
}

Truth Simulator::Impl::truth_at(double t) const {
  Truth tr;
  tr.time = t;
  const TargetState ts = target_at(t);
  const Pose p = pose_at(t, ts);
  tr.C_bv = p.C_bv;
  tr.C_gb = p.C_gb;
  tr.C_cv = camera_from_gimbal(s.camera.mount) * p.C_gb * p.C_bv;
  tr.q_vb = quaternion_from_body_from_ned(p.C_bv);
  tr.euler = p.euler;
  tr.gimbal_azimuth = p.az;
  tr.gimbal_elevation = p.el;
  tr.uav_ned = p.uav;
  tr.camera_ned = camera_position(p.uav, p.C_bv, s.trajectory.lever_body, p.C_gb, s.trajectory.lever_gimbal);
  tr.camera_altitude = s.ground.origin_altitude - tr.camera_ned.z();
  tr.ground_elevation = s.ground.elevation;
  const double zt = s.target_down();
  tr.altitude = zt - tr.camera_ned.z();
  const Vec3 c(ts.c.x(), ts.c.y(), zt);
  const Vec3 f(std::cos(ts.heading), std::sin(ts.heading), 0.0);
  const double L = s.target.length;
  tr.points_ned.row(0) = (c + 0.5 * L * f).transpose();
  tr.points_ned.row(1) = (c - 0.5 * L * f).transpose();
  tr.centroid_ned = c;
  tr.velocity_ned = Vec3(ts.v.x(), ts.v.y(), 0.0);
  tr.target_heading = wrap_pi(ts.heading);
  tr.gain = 1.0 + s.noise.gain_drift * gain_n.value(t);
  tr.offset = s.noise.offset_drift * offset_n.value(t);
  if (s.target.style == TargetStyle::marker) marker_corners(f, tr);
  tr.visible = true;
  for (int i = 0; i < 2; ++i) {
    Vec2 uv;
    const Status st = project(s.camera.intrinsics, tr.C_cv * (tr.points_ned.row(i).transpose() - tr.camera_ned), &uv);
    if (st == Status::ok) {
      tr.pixels.row(i) = uv.transpose();
      tr.in_image[i] = uv.x() >= 0 && uv.y() >= 0 && uv.x() <= s.camera.width - 1 && uv.y() <= s.camera.height - 1;
    } else {
      tr.pixels.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      tr.in_image[i] = false;
    }
    tr.visible = tr.visible && tr.in_image[i];
  }
  return tr;
}

/// Truth::corners_ned / corner_pixels of the marker style: corners 0 and 1 are the points, the
/// print lies to the left of the heading f (its top edge runs front to rear).
void Simulator::Impl::marker_corners(const Vec3& f, Truth& tr) const {
  const Vec3 down_print(f.y(), -f.x(), 0.0);  // the print's +y: left of the heading (= −right)
  const double L = s.target.length;
  tr.corners_ned.row(0) = tr.points_ned.row(0);
  tr.corners_ned.row(1) = tr.points_ned.row(1);
  tr.corners_ned.row(2) = tr.points_ned.row(1) + L * down_print.transpose();
  tr.corners_ned.row(3) = tr.points_ned.row(0) + L * down_print.transpose();
  tr.corners_visible = true;
  for (int i = 0; i < 4; ++i) {
    Vec2 uv;
    const Status st = project(s.camera.intrinsics, tr.C_cv * (tr.corners_ned.row(i).transpose() - tr.camera_ned), &uv);
    const bool in = st == Status::ok && uv.x() >= 0 && uv.y() >= 0 && uv.x() <= s.camera.width - 1 &&
                    uv.y() <= s.camera.height - 1;
    if (st == Status::ok) tr.corner_pixels.row(i) = uv.transpose();
    tr.corners_visible = tr.corners_visible && in;
  }
}

double Simulator::Impl::capture_time(int k) const {
  const double dt = 1.0 / s.timing.fps;
  double t = k * dt;
  if (s.timing.frame_jitter > 0) {
    // Clamped to ±0.45 dt, so capture times stay strictly increasing; frame 0 is at t = 0.
    const double j = s.timing.frame_jitter * gauss(s.seed, kFrameJitter, std::uint64_t(k));
    if (k > 0) t += std::clamp(j, -0.45 * dt, 0.45 * dt);
  }
  return t;
}

}  // namespace relalt::sim
