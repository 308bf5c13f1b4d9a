// Per-frame cost of the parts after the estimator: uncertainty, a known shape (4 and 8 points, with
// a full noise model: the fit, the covariance and the χ² test), a filter update, one pipeline
// frame (process_points: telemetry in, telemetry query, estimate, uncertainty, filter).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <vector>

#include "bench_scenes.hpp"
#include "relalt/shape.hpp"

namespace {

using namespace relalt;
using namespace relalt::bench;

constexpr std::size_t kPool = 1024;

const std::vector<Frame>& frames() {
  static const std::vector<Frame> f = make_frames(kPool, bench_intrinsics(false), 11);
  return f;
}

/// As a flight controller and gimbal give it: σ per pixel coordinate (diagonal), and the attitude
/// covariance from σ of roll, pitch, yaw, azimuth, elevation (a full 3×3, so the general
/// is_covariance() path is timed, not the diagonal shortcut).
NoiseModel noise_model() {
  const Frame& f = frames()[0];
  NoiseModel m;
  m.pixel1_cov = Mat2::Identity() * 0.25;
  m.pixel2_cov = Mat2::Identity() * 0.25;
  Eigen::Matrix<double, 5, 1> sigmas;
  sigmas << 0.005, 0.005, 0.02, 0.003, 0.003;
  m.attitude_cov = attitude_cov_from_angles(f.roll, f.pitch, f.yaw, f.azimuth, f.elevation, sigmas);
  m.length_sigma = 0.05;
  m.camera_cov = Mat3::Identity() * 0.09;
  return m;
}

void BM_uncertainty(benchmark::State& state) {
  const Intrinsics K = bench_intrinsics(false);
  const NoiseModel noise = noise_model();
  std::size_t i = 0;
  for (auto _ : state) {
    const Frame& f = frames()[i++ & (kPool - 1)];
    EstimateWithCovariance e = estimate_with_uncertainty(f.uv1, f.uv2, K, f.C_cv, f.length, noise, f.p_c_ned);
    benchmark::DoNotOptimize(e);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_filter_update(benchmark::State& state) {
  TargetFilter filter;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 0.3);
  std::vector<Vec3> z(kPool);
  for (std::size_t k = 0; k < kPool; ++k) z[k] = Vec3(n(rng), n(rng), n(rng));  // fix noise
  // A centroid covariance as an oblique view gives it: elongated along the line of sight (a
  // full 3×3, so the general is_covariance() path is timed, not the diagonal shortcut).
  const Mat3 rot = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Mat3 R = rot * Vec3(0.01, 0.02, 0.25).asDiagonal() * rot.transpose();
  double t = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    t += 0.1;
    // A target moving at 1 m/s north, noised.
    const Vec3 zi = Vec3(t, 2.0, 0.0) + z[i & (kPool - 1)];
    ++i;
    FilterUpdate u = filter.update(t, zi, R);
    benchmark::DoNotOptimize(u);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

/// N points of a regular polygon of circumradius 2 m on the ground below frames()[0]'s camera,
/// projected into it; estimate_shape() with per-point pixel noise, attitude, length and scale σ.
void BM_estimate_shape(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Intrinsics K = bench_intrinsics(false);
  const Frame& f = frames()[0];
  const Vec3 centre = f.p_c_ned + Vec3(0.0, 0.0, f.altitude);  // h below the camera (level ground)
  std::vector<Vec2> xy(static_cast<std::size_t>(n)), uv(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * 3.14159265358979 * i / n;
    xy[static_cast<std::size_t>(i)] = Vec2(2.0 * std::cos(a), 2.0 * std::sin(a));
    const Vec3 X_ned = centre + Vec3(xy[static_cast<std::size_t>(i)].x(), xy[static_cast<std::size_t>(i)].y(), 0.0);
    if (project(K, f.C_cv * (X_ned - f.p_c_ned), &uv[static_cast<std::size_t>(i)]) != Status::ok) {
      state.SkipWithError("a polygon point does not project");
      return;
    }
  }
  const KnownShape shape = KnownShape::from_points(xy.data(), n);
  ShapeOptions opt;
  for (int i = 0; i < n; ++i) opt.noise.pixel_cov[static_cast<std::size_t>(i)] = Mat2::Identity() * 0.25;
  opt.noise.attitude_cov = noise_model().attitude_cov;
  opt.noise.length_sigma = 0.002;
  opt.noise.scale_sigma = 0.003;
  for (auto _ : state) {
    ShapeEstimate e = estimate_shape(uv.data(), n, K, f.C_cv, shape, f.p_c_ned, Vec3::UnitZ(), opt);
    benchmark::DoNotOptimize(e);
    if (e.status != Status::ok) {
      state.SkipWithError(to_string(e.status));
      return;
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_pipeline_frame(benchmark::State& state) {
  const Intrinsics K = bench_intrinsics(false);
  const Frame& f0 = frames()[0];
  Pipeline pipe(K, f0.length);
  double t = 0.0;
  pipe.add_telemetry(TelemetrySample::from_euler(t, f0.roll, f0.pitch, f0.yaw, f0.azimuth, f0.elevation,
                                                 f0.p_c_ned, 120.0));
  for (auto _ : state) {
    t += 0.033;
    pipe.add_telemetry(TelemetrySample::from_euler(t, f0.roll, f0.pitch, f0.yaw, f0.azimuth, f0.elevation,
                                                   f0.p_c_ned, 120.0));
    PipelineResult r = pipe.process_points(t, f0.uv1, f0.uv2);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

}  // namespace

BENCHMARK(BM_uncertainty);
BENCHMARK(BM_estimate_shape)->Arg(4)->Arg(8);
BENCHMARK(BM_filter_update);
BENCHMARK(BM_pipeline_frame);
