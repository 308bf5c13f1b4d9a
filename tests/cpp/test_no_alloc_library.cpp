// No heap allocation per frame, the library half: the uncertainty, filter and telemetry calls in
// the whole library's build (OpenCV linked). test_no_alloc_estimator.cpp is the other half: the
// estimator alone, built with PX4's flags. Two executables because each replaces the global
// operator new to count (alloc_counter.hpp, once per executable) and each links another target.
#include "alloc_counter.hpp"
#include "eigen_gtest.hpp"
#include "relalt/relalt.hpp"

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
  double sink = 0;
  test::AllocationScope scope;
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
  EXPECT_EQ(scope.allocations(), 0);
  EXPECT_TRUE(std::isfinite(sink) || std::isnan(sink));
  // The counter does see allocations (so the check above can fail).
  const long mid = scope.allocations();
  TelemetryBuffer another(8);
  EXPECT_GT(scope.allocations(), mid);
}
