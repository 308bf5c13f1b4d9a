// examples/onboard — a 30 Hz flight loop around TargetAltitudeModule: a UAV 60 m above sloped
// ground follows a car (l = 4.5 m) driving at 5 m/s; the tracker's pixels come with 1 px noise,
// dropouts, one NaN frame and one outlier frame. Exits 0 only if the module tracked the car (final
// position within 1 m, velocity within 0.5 m/s, mean |dh|/h below 2 % and ≤ 1 % of frames beyond
// 3 σ_h), counted the bad frames with their statuses, and allocated nothing after start-up
// (operator new is counted here).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "target_altitude_module.hpp"

namespace {
long g_news = 0;  // operator new calls (single-threaded program)
}  // namespace
void* operator new(std::size_t n) {
  ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  std::abort();  // no exceptions here (PX4's rules)
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

using relalt::Mat3;
using relalt::Status;
using relalt::Vec2;
using relalt::Vec3;

/// Deterministic N(0, 1) (xorshift + Box–Muller): the same noise on every architecture.
struct Noise {
  unsigned long long s = 0x9E3779B97F4A7C15ull;
  double uniform() {
    s ^= s << 13; s ^= s >> 7; s ^= s << 17;
    return (static_cast<double>(s >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double gauss() { return std::sqrt(-2.0 * std::log(uniform())) * std::cos(6.283185307179586 * uniform()); }
};

double ground_up(double n, double e) { return 300.0 + 0.05 * n + 0.02 * e; }  // sloped terrain [m]

}  // namespace

int main() {
  onboard::ModuleConfig cfg;
  cfg.K = relalt::Intrinsics{1400.0, 1400.0, 959.5, 539.5, {-0.08, 0.03, 0.0, 0.0, 0.0}};
  onboard::TargetAltitudeModule module;
  if (module.init(cfg) != Status::ok) {
    std::printf("init failed\n");
    return 1;
  }
  Noise noise;
  const double rate = 30.0, duration = 20.0;
  const int n_cycles = static_cast<int>(rate * duration);
  const Vec3 car_v(3.0, 4.0, 0.0);  // 5 m/s, heading 53°
  const Vec3 car_dir = car_v.normalized();
  const long news_before = g_news;
  double worst_h = 0.0, sum_h = 0.0, loop_s = 0.0;
  int n_h = 0, n_out_3sigma = 0;
  onboard::TargetTopic out;
  for (int k = 0; k < n_cycles; ++k) {
    const double t = k / rate;
    // Truth: the car's centre on the terrain; the UAV 60 m above it, 10 m behind, yawing.
    const Vec3 car_xy = Vec3(10.0, -5.0, 0.0) + t * car_v;
    const Vec3 car(car_xy.x(), car_xy.y(), -ground_up(car_xy.x(), car_xy.y()));
    const double yaw = 0.9 + 0.02 * t, roll = 0.03 * std::sin(t), pitch = -0.04 + 0.02 * std::cos(0.7 * t);
    const Vec3 p_cam = car - 10.0 * car_dir + Vec3(0.0, 0.0, -60.0);
    // Attitude as PX4 publishes it: q (body → NED) from the Euler angles.
    const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Vec3::UnitZ()) *
                                 Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
                                 Eigen::AngleAxisd(roll, Vec3::UnitX());
    onboard::AttitudeTopic att;
    att.timestamp_us = static_cast<std::uint64_t>(std::llround(t * 1e6));
    att.q[0] = q.w(); att.q[1] = q.x(); att.q[2] = q.y(); att.q[3] = q.z();
    onboard::GimbalTopic gim;
    gim.azimuth = 0.0;
    gim.elevation = 1.35;  // 77° down
    onboard::CameraPositionTopic cam;
    for (int i = 0; i < 3; ++i) cam.p_ned[i] = p_cam[i] + 0.3 * noise.gauss();
    cam.altitude_amsl = -p_cam.z() + 0.5 * noise.gauss();
    cam.altitude_amsl_sigma = 0.5;
    // The tracker: front and rear of the car projected, 1 px noise; sometimes nothing or garbage.
    const Mat3 C_cv = relalt::camera_from_gimbal() * relalt::gimbal_from_body(gim.azimuth, gim.elevation) *
                      relalt::body_from_ned_quaternion(q.w(), q.x(), q.y(), q.z());
    const Vec3 front = car + 2.25 * car_dir, rear = car - 2.25 * car_dir;
    onboard::TrackedPixelsTopic px;
    px.timestamp_us = att.timestamp_us;
    Vec2 a, b;
    px.valid = relalt::project(cfg.K, C_cv * (front - p_cam), &a) == Status::ok &&
               relalt::project(cfg.K, C_cv * (rear - p_cam), &b) == Status::ok && k % 50 != 49;
    for (int i = 0; i < 2; ++i) {
      px.uv1[i] = a[i] + noise.gauss();
      px.uv2[i] = b[i] + noise.gauss();
    }
    if (k == 100) px.uv1[0] = std::nan("");  // a corrupted frame
    if (k == 200) px.uv2[1] += 400.0;        // the tracker jumped to another object

    const auto t0 = std::chrono::steady_clock::now();
    const Status s = module.cycle(att, gim, cam, px, &out);
    loop_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (s == Status::ok && out.altitude_valid) {
      const double h_true = -(p_cam.z() - car.z());
      const double rel = std::abs(out.altitude - h_true) / h_true;
      worst_h = std::fmax(worst_h, rel);
      sum_h += rel;
      ++n_h;
      if (std::abs(out.altitude - h_true) > 3.0 * out.altitude_sigma) ++n_out_3sigma;
    }
  }
  const long news = g_news - news_before;

  const double t_end = (n_cycles - 1) / rate;
  const Vec3 car_xy = Vec3(10.0, -5.0, 0.0) + t_end * car_v;
  const Vec3 car(car_xy.x(), car_xy.y(), -ground_up(car_xy.x(), car_xy.y()));
  const Vec3 p(out.p_ned[0], out.p_ned[1], out.p_ned[2]), v(out.v_ned[0], out.v_ned[1], out.v_ned[2]);
  const double dp = (p - car).norm(), dv = (v - car_v).norm();
  const double dg = std::abs(out.ground_elevation - ground_up(car_xy.x(), car_xy.y()));
  const onboard::ModuleHealth& hl = module.health();
  const auto count = [&](Status st) { return hl.by_status[static_cast<unsigned>(st)]; };
  std::printf("onboard: %u cycles at %.0f Hz, %u estimates ok, %u without pixels, %u non_finite_input, "
              "%u rejected_outlier\n", hl.cycles, rate, hl.estimates_ok, hl.no_pixels,
              count(Status::non_finite_input), count(Status::rejected_outlier));
  std::printf("onboard: |dh|/h mean %.3f %% max %.3f %%, %d of %d beyond 3 sigma_h; final |dp| %.3f m, "
              "|dv| %.3f m/s, ground %.3f m\n", 100.0 * sum_h / n_h, 100.0 * worst_h, n_out_3sigma, n_h, dp, dv, dg);
  std::printf("onboard: %.2f us per cycle (estimate_with_uncertainty + filter), %ld heap allocations in the loop\n",
              1e6 * loop_s / n_cycles, news);
  // h: 1 px on a ~100 px car is σ_h ≈ 1.4 %: the mean error and the 3σ count test h and σ_h.
  const bool ok = out.position_valid && dp < 1.0 && dv < 0.5 && sum_h / n_h < 0.02 &&
                  n_out_3sigma <= n_h / 100 && dg < 2.0 && news == 0 &&
                  count(Status::non_finite_input) == 1 && count(Status::rejected_outlier) >= 1 &&
                  hl.no_pixels == static_cast<unsigned>(n_cycles / 50);
  std::printf("onboard: %s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}
