// telemetry.hpp: interpolation against hand-computable cases (a constant-rate yaw), latency, the
// stale / gap / ordering statuses, the ring buffer.
#include "eigen_gtest.hpp"
#include "relalt/frames.hpp"
#include "relalt/telemetry.hpp"

using namespace relalt;
using relalt::test::deg;

namespace {

/// Samples every `dt` s from t0: yaw = ω·t at fixed roll/pitch, gimbal sweeping, UAV flying at v.
TelemetryBuffer constant_rate(double omega, double roll, double pitch, double dt, int n,
                              const TelemetryOptions& o = {}, double t0 = 0.0) {
  TelemetryBuffer buf(64, o);
  for (int k = 0; k < n; ++k) {
    const double t = t0 + k * dt;
    EXPECT_EQ(buf.push(TelemetrySample::from_euler(t, roll, pitch, omega * t, 0.1 * t, deg(60) + 0.2 * t,
                                                   Vec3(3 * t, -t, -50 + 0.5 * t), 500 + 2 * t)),
              Status::ok);
  }
  return buf;
}

}  // namespace

TEST(Telemetry, EulerQuaternionRoundTripMatchesTheRotationBuilders) {
  std::mt19937_64 rng(7001);
  for (int i = 0; i < 500; ++i) {
    const double r = test::uniform(rng, -3, 3), p = test::uniform(rng, -1.5, 1.5), y = test::uniform(rng, -3, 3);
    const Eigen::Quaterniond q = quaternion_from_euler(r, p, y);
    EXPECT_EIGEN_NEAR(body_from_ned_quaternion(q.w(), q.x(), q.y(), q.z()), body_from_ned(r, p, y), 1e-14);
    EXPECT_EIGEN_NEAR(euler_from_body_from_ned(body_from_ned(r, p, y)), Vec3(r, p, y), 1e-9);
  }
}

TEST(Telemetry, ConstantRateYawIsInterpolatedExactly) {
  // Slerp between two attitudes that differ by a yaw about NED down is that yaw at the fraction:
  // q(t) = q_z(ωt)·q_y(θ)·q_x(φ) for every t, roll and pitch untouched.
  const double omega = 0.8, roll = deg(10), pitch = deg(-5);
  const TelemetryBuffer buf = constant_rate(omega, roll, pitch, 0.1, 30);
  for (double t : {0.0, 0.05, 0.137, 1.0, 1.2345, 2.9}) {
    const TelemetryState s = buf.at(t);
    ASSERT_EQ(s.status, Status::ok) << t;
    EXPECT_EIGEN_NEAR(s.euler(), Vec3(roll, pitch, omega * t), 1e-12);
    EXPECT_EIGEN_NEAR(s.C_bv(), body_from_ned(roll, pitch, omega * t), 1e-12);
    EXPECT_NEAR(s.azimuth, 0.1 * t, 1e-14);
    EXPECT_NEAR(s.elevation, deg(60) + 0.2 * t, 1e-14);
    EXPECT_EIGEN_NEAR(s.p_ned, Vec3(3 * t, -t, -50 + 0.5 * t), 1e-12);
    EXPECT_NEAR(s.altitude, 500 + 2 * t, 1e-12);
    EXPECT_EIGEN_NEAR(s.C_cv(), camera_from_ned(roll, pitch, omega * t, 0.1 * t, deg(60) + 0.2 * t), 1e-12);
  }
  // Hand value: halfway between yaw 0.8 rad (t = 1.0) and 0.88 rad (t = 1.1) is 0.84 rad.
  EXPECT_NEAR(buf.at(1.05).euler().z(), 0.84, 1e-12);
}

TEST(Telemetry, LatencyShiftsTheQueryBack) {
  TelemetryOptions o;
  o.latency = 0.12;
  const TelemetryBuffer buf = constant_rate(0.5, 0, 0, 0.1, 20, o);
  const TelemetryState s = buf.at_frame(1.0);  // captured at 0.88 s
  ASSERT_EQ(s.status, Status::ok);
  EXPECT_NEAR(s.t, 0.88, 1e-15);
  EXPECT_NEAR(s.euler().z(), 0.5 * 0.88, 1e-12);
  EXPECT_NEAR(s.p_ned.x(), 3 * 0.88, 1e-12);
  // The newest sample is at 1.9 s; a frame stamped 2.0 s was captured at 1.88 s: still inside.
  EXPECT_EQ(buf.at_frame(2.0).status, Status::ok);
  EXPECT_EQ(buf.at_frame(2.03).status, Status::stale_telemetry);
}

TEST(Telemetry, QuaternionSignAndShortestArc) {
  TelemetryBuffer buf(8);
  TelemetrySample a = TelemetrySample::from_euler(0.0, 0, 0, deg(170), 0, 0, Vec3::Zero());
  TelemetrySample b = TelemetrySample::from_euler(1.0 / 4, 0, 0, deg(-170), 0, 0, Vec3::Zero());
  b.q_vb.coeffs() *= -2.0;  // same rotation: other sign, not normalized
  TelemetryOptions o;
  o.max_gap = 1.0;
  buf.set_options(o);
  ASSERT_EQ(buf.push(a), Status::ok);
  ASSERT_EQ(buf.push(b), Status::ok);
  EXPECT_NEAR(buf.sample(1).q_vb.norm(), 1.0, 1e-15);
  // Through 180°, not back through 0°.
  EXPECT_NEAR(std::abs(buf.at(0.125).euler().z()), M_PI, 1e-12);
  EXPECT_NEAR(buf.at(0.0625).euler().z(), deg(175), 1e-12);
}

TEST(Telemetry, GimbalAzimuthTakesTheShortWayAcrossPi) {
  TelemetryBuffer buf(8);
  ASSERT_EQ(buf.push(TelemetrySample::from_euler(0.0, 0, 0, 0, 3.1, 1.0, Vec3::Zero())), Status::ok);
  ASSERT_EQ(buf.push(TelemetrySample::from_euler(0.1, 0, 0, 0, -3.1, 1.2, Vec3::Zero())), Status::ok);
  const TelemetryState s = buf.at(0.05);
  EXPECT_NEAR(std::abs(std::remainder(s.azimuth, 2 * M_PI)), M_PI, 1e-12);
  EXPECT_NEAR(s.elevation, 1.1, 1e-14);
}

TEST(Telemetry, StaleGapAndOrderingStatuses) {
  TelemetryOptions o;
  o.max_gap = 0.5;
  TelemetryBuffer buf(16, o);
  EXPECT_EQ(buf.at(0.0).status, Status::stale_telemetry);  // empty
  EXPECT_TRUE(std::isnan(buf.oldest_time()));
  const Vec3 p = Vec3::Zero();
  ASSERT_EQ(buf.push(TelemetrySample::from_euler(0.0, 0, 0, 0, 0, 0, p)), Status::ok);
  ASSERT_EQ(buf.push(TelemetrySample::from_euler(0.1, 0, 0, 0, 0, 0, p)), Status::ok);
  ASSERT_EQ(buf.push(TelemetrySample::from_euler(1.0, 0, 0, 0, 0, 0, p)), Status::ok);  // 0.9 s gap
  // Ordering: equal or earlier time stamps are refused and change nothing.
  EXPECT_EQ(buf.push(TelemetrySample::from_euler(1.0, 0, 0, 1, 0, 0, p)), Status::bad_time);
  EXPECT_EQ(buf.push(TelemetrySample::from_euler(0.5, 0, 0, 1, 0, 0, p)), Status::bad_time);
  EXPECT_EQ(buf.size(), 3u);
  EXPECT_EQ(buf.newest_time(), 1.0);
  // Bad samples.
  EXPECT_EQ(buf.push(TelemetrySample::from_euler(NAN, 0, 0, 0, 0, 0, p)), Status::non_finite_input);
  EXPECT_EQ(buf.push(TelemetrySample::from_euler(2.0, 0, 0, 0, 0, 0, Vec3(0, INFINITY, 0))), Status::non_finite_input);
  TelemetrySample zero = TelemetrySample::from_euler(2.0, 0, 0, 0, 0, 0, p);
  zero.q_vb.coeffs().setZero();
  EXPECT_EQ(buf.push(zero), Status::bad_rotation);
  // Queries.
  EXPECT_EQ(buf.at(0.05).status, Status::ok);
  EXPECT_EQ(buf.at(0.1).status, Status::ok);                 // exactly on a sample before the gap
  EXPECT_EQ(buf.at(1.0).status, Status::ok);                 // exactly on the newest
  const TelemetryState g = buf.at(0.5);
  EXPECT_EQ(g.status, Status::telemetry_gap);
  EXPECT_TRUE(std::isnan(g.p_ned.x()) && std::isnan(g.azimuth) && std::isnan(g.q_vb.w()));
  EXPECT_EQ(buf.at(-0.01).status, Status::stale_telemetry);  // before the oldest
  EXPECT_EQ(buf.at(1.0001).status, Status::stale_telemetry); // after the newest
  EXPECT_EQ(buf.at(NAN).status, Status::non_finite_input);
  // Altitude missing on one side → NaN, the rest fine.
  EXPECT_TRUE(std::isnan(buf.at(0.05).altitude));
}

TEST(Telemetry, RingBufferDropsTheOldest) {
  TelemetryBuffer buf(4);
  EXPECT_EQ(buf.capacity(), 4u);
  for (int k = 0; k < 10; ++k)
    ASSERT_EQ(buf.push(TelemetrySample::from_euler(0.1 * k, 0, 0, 0.1 * k, 0, 0, Vec3(k, 0, 0), 100.0 + k)),
              Status::ok);
  EXPECT_EQ(buf.size(), 4u);
  EXPECT_NEAR(buf.oldest_time(), 0.6, 1e-15);
  EXPECT_NEAR(buf.newest_time(), 0.9, 1e-15);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(buf.sample(i).p_ned.x(), 6.0 + i, 0.0);
  EXPECT_EQ(buf.at(0.55).status, Status::stale_telemetry);  // dropped
  const TelemetryState s = buf.at(0.75);
  ASSERT_EQ(s.status, Status::ok);
  EXPECT_NEAR(s.p_ned.x(), 7.5, 1e-12);
  EXPECT_NEAR(s.altitude, 107.5, 1e-12);
  // Binary search against a linear scan at many instants across the wrapped storage.
  for (int k = 0; k <= 300; ++k) {
    const double t = buf.oldest_time() + (buf.newest_time() - buf.oldest_time()) * k / 300.0;
    const TelemetryState q = buf.at(t);
    ASSERT_EQ(q.status, Status::ok);
    EXPECT_NEAR(q.p_ned.x(), 10 * t, 1e-12);
  }
  buf.clear();
  EXPECT_TRUE(buf.empty());
  EXPECT_EQ(buf.at(0.75).status, Status::stale_telemetry);
  EXPECT_EQ(TelemetryBuffer(0).capacity(), 2u);
}

TEST(Telemetry, OptionsValidity) {
  EXPECT_TRUE(TelemetryOptions{}.valid());
  TelemetryOptions o;
  o.max_gap = 0;
  EXPECT_FALSE(o.valid());
  o = TelemetryOptions{};
  o.latency = NAN;
  EXPECT_FALSE(o.valid());
  o.latency = -0.01;  // a clock that runs behind: allowed
  EXPECT_TRUE(o.valid());
}

TEST(Telemetry, InvalidMaxGapFailsClosed) {
  // Options that are not valid() (a NaN max_gap) never let the buffer interpolate across a gap;
  // a sample's own time still answers with that sample. An infinite max_gap allows any finite gap.
  TelemetryOptions nan_gap;
  nan_gap.max_gap = std::numeric_limits<double>::quiet_NaN();
  ASSERT_FALSE(nan_gap.valid());
  const TelemetryBuffer a = constant_rate(0.5, 0.0, 0.0, 0.1, 5, nan_gap);
  EXPECT_EQ(a.at(0.15).status, Status::telemetry_gap);
  EXPECT_EQ(a.at(0.2).status, Status::ok);
  TelemetryOptions inf_gap;
  inf_gap.max_gap = std::numeric_limits<double>::infinity();
  const TelemetryBuffer b = constant_rate(0.5, 0.0, 0.0, 10.0, 3, inf_gap);
  EXPECT_EQ(b.at(15.0).status, Status::ok);
}
