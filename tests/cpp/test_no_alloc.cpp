// The per-frame calls of the uncertainty, filter and telemetry rooms allocate nothing: the global
// operator new is replaced by a counting one, and the count must not move across the calls.
#include <atomic>
#include <cstdlib>
#include <new>

#include "eigen_gtest.hpp"
#include "relalt/relalt.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

using namespace relalt;

TEST(NoAlloc, UncertaintyFilterAndTelemetryPerFrameCalls) {
  const Intrinsics K{900, 910, 640.3, 359.6, {-0.1, 0.02, 1e-4, -2e-4, 0.0}};
  const Mat3 C = camera_from_ned(0.02, -0.03, 0.7, 0.1, 1.2);
  NoiseModel m = NoiseModel::pixels(1.0);
  m.attitude_cov = attitude_cov_from_angles(0.02, -0.03, 0.7, 0.1, 1.2,
                                            Eigen::Matrix<double, 5, 1>::Constant(0.003));
  m.length_sigma = 0.05;
  m.camera_cov = Mat3::Identity() * 0.1;
  TargetFilter kf;
  TelemetryBuffer tel(64);  // the one allocation, before the count starts
  const long before = g_allocations.load();
  double sink = 0;
  for (int k = 0; k < 1000; ++k) {
    const double t = 0.05 * k;
    tel.push(TelemetrySample::from_euler(t, 0.02, -0.03, 0.7 + 0.01 * t, 0.1, 1.2, Vec3(t, 0, -50), 300));
    const TelemetryState s = tel.at(t - 0.02);
    const EstimateWithCovariance e =
        estimate_with_uncertainty(Vec2(600 + 0.01 * k, 300), Vec2(700, 400), K, C, 3.0, m, Vec3(0, 0, -50));
    const FilterUpdate u = kf.update(t, e);
    kf.update_ground(t, 300.0, 1.0, e);
    kf.predict(t + 0.01);
    sink += e.altitude_sigma + u.nis + s.azimuth + kf.position().x();
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sink) || std::isnan(sink));
  // The counter does see allocations (so the check above can fail).
  const long mid = g_allocations.load();
  TelemetryBuffer another(8);
  EXPECT_GT(g_allocations.load(), mid);
}
