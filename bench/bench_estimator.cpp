// Benchmarks of the estimator's per-frame cost.
//
//   BM_estimate_from_C_cv        estimate() given C_cv, no distortion          target ≤ 60 ns
//   BM_estimate_from_C_cv_distorted   the same through the Newton undistortion  (no target)
//   BM_estimate_from_angles      camera_from_ned(Euler, gimbal) + estimate()   target ≤ 120 ns
//   BM_camera_from_ned           the rotation builder alone (trigonometry)
//   BM_estimate_batch            estimate_batch() over 10⁵ frames, per_frame   target ≤ 30 ns
//
// Each per-frame benchmark cycles through 1024 different frames (bench_scenes.hpp), so neither
// the branch predictor nor the optimizer sees one constant frame; "Time" is ns per frame.
// Other parts (uncertainty, filter update, tracker, pipeline) add their own bench_<part>.cpp to
// RELALT_BENCH_SOURCES in bench/CMakeLists.txt.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstddef>
#include <vector>

#include "bench_scenes.hpp"

namespace relalt::bench {
namespace {

constexpr std::size_t kPool = 1024;  // power of two: index with a mask
constexpr std::size_t kBatch = 100000;

const std::vector<Frame>& pool(bool distorted) {
  static const std::vector<Frame> plain = make_frames(kPool, bench_intrinsics(false), 1);
  static const std::vector<Frame> dist = make_frames(kPool, bench_intrinsics(true), 2);
  return distorted ? dist : plain;
}

void estimate_from_C_cv(benchmark::State& state, bool distorted) {
  const Intrinsics K = bench_intrinsics(distorted);
  const std::vector<Frame>& frames = pool(distorted);
  std::size_t i = 0;
  for (auto _ : state) {
    const Frame& f = frames[i++ & (kPool - 1)];
    Estimate e = estimate(f.uv1, f.uv2, K, f.C_cv, f.length, f.p_c_ned);
    benchmark::DoNotOptimize(e);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_estimate_from_C_cv(benchmark::State& state) { estimate_from_C_cv(state, false); }
void BM_estimate_from_C_cv_distorted(benchmark::State& state) { estimate_from_C_cv(state, true); }

void BM_estimate_from_angles(benchmark::State& state) {
  const Intrinsics K = bench_intrinsics(false);
  const std::vector<Frame>& frames = pool(false);
  std::size_t i = 0;
  for (auto _ : state) {
    const Frame& f = frames[i++ & (kPool - 1)];
    const Mat3 C_cv = camera_from_ned(f.roll, f.pitch, f.yaw, f.azimuth, f.elevation);
    Estimate e = estimate(f.uv1, f.uv2, K, C_cv, f.length, f.p_c_ned);
    benchmark::DoNotOptimize(e);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_camera_from_ned(benchmark::State& state) {
  const std::vector<Frame>& frames = pool(false);
  std::size_t i = 0;
  for (auto _ : state) {
    const Frame& f = frames[i++ & (kPool - 1)];
    Mat3 C_cv = camera_from_ned(f.roll, f.pitch, f.yaw, f.azimuth, f.elevation);
    benchmark::DoNotOptimize(C_cv);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

// estimate_batch over kBatch frames (or the first range(1) of them): arg 0 = no distortion
// (per-frame C_cv, length, camera), 1 = distorted lens, 2 = no distortion with one shared C_cv,
// length and camera. 10⁵ frames move 23 MB through memory per call (136 B in, 97 B out per
// frame); the 10⁴-frame run (2.3 MB, about the L2 cache) shows the cost without that traffic.
void BM_estimate_batch(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  const std::size_t n = static_cast<std::size_t>(state.range(1));
  const Intrinsics K = bench_intrinsics(variant == 1);
  static const BatchArrays plain(make_frames(kBatch, bench_intrinsics(false), 3));
  static const BatchArrays dist(make_frames(kBatch, bench_intrinsics(true), 4));
  const BatchArrays& arrays = variant == 1 ? dist : plain;
  BatchInput in = arrays.input();
  in.n = n;
  if (variant == 2) in.C_cv_stride = in.length_stride = in.camera_stride = 0;
  BatchBuffers buf(n);
  const BatchOutput out = buf.output();
  for (auto _ : state) {
    estimate_batch(K, in, out);
    benchmark::ClobberMemory();
  }
  state.SetLabel(variant == 0 ? "no distortion" : variant == 1 ? "distorted" : "no distortion, shared pose");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  // Seconds of CPU time per frame, printed with an SI prefix: "26.1n" is 26.1 ns per frame.
  state.counters["per_frame"] = benchmark::Counter(
      static_cast<double>(state.iterations() * n),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// On a shared machine the minimum over repetitions is the figure least disturbed by others:
// run with --benchmark_repetitions=N to get it next to the mean and median.
double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

}  // namespace

BENCHMARK(BM_estimate_from_C_cv)->ComputeStatistics("min", min_of);
BENCHMARK(BM_estimate_from_C_cv_distorted)->ComputeStatistics("min", min_of);
BENCHMARK(BM_estimate_from_angles)->ComputeStatistics("min", min_of);
BENCHMARK(BM_camera_from_ned)->ComputeStatistics("min", min_of);
BENCHMARK(BM_estimate_batch)
    ->ArgNames({"variant", "frames"})
    ->Args({0, kBatch})
    ->Args({1, kBatch})
    ->Args({2, kBatch})
    ->Args({0, 10000})
    ->Unit(benchmark::kMillisecond)
    ->ComputeStatistics("min", min_of);

}  // namespace relalt::bench
