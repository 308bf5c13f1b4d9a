// Per-frame cost of the rooms after the estimator: uncertainty, a filter update, one pipeline
// frame (process_points: telemetry in, telemetry query, estimate, uncertainty, filter).
#include <benchmark/benchmark.h>

#include <cstddef>
#include <vector>

#include "bench_scenes.hpp"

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
BENCHMARK(BM_filter_update);
BENCHMARK(BM_pipeline_frame);
