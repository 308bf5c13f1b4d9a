// Pipeline: tracker → telemetry at capture time → estimate → filter, end to end on the sim.
#include <gtest/gtest.h>

#include <cmath>

#include "relalt/pipeline.hpp"
#include "relalt/sim.hpp"
#include "sim_telemetry.hpp"

namespace relalt {
namespace {

using test::to_sample;

PipelineOptions options_for(const sim::Scenario& sc) {
  PipelineOptions o = test::sim_pipeline_options(sc, 0.2, 1e-4);
  o.noise.altitude = sc.noise.altitude;
  return o;
}

TEST(Pipeline, RejectsBadConstruction) {
  const Intrinsics K{500, 500, 320, 240, {}};
  EXPECT_THROW(Pipeline(K, 0.0), std::invalid_argument);
  EXPECT_THROW(Pipeline(Intrinsics{-1, 500, 320, 240, {}}, 1.0), std::invalid_argument);
  PipelineOptions o;
  o.noise.pixel = -1;
  EXPECT_THROW(Pipeline(K, 1.0, o), std::invalid_argument);
  o = PipelineOptions{};
  o.tracker.window = 4;
  EXPECT_THROW(Pipeline(K, 1.0, o), std::invalid_argument);
}

TEST(Pipeline, StatusesWithoutTrackOrTelemetry) {
  const Intrinsics K{500, 500, 320, 240, {}};
  Pipeline p(K, 1.0);
  cv::Mat img(480, 640, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(p.process(0.0, img).status, PipelineStatus::not_started);
  const PipelineResult r = p.process_points(0.0, Vec2(300, 240), Vec2(340, 240));
  EXPECT_EQ(r.status, PipelineStatus::no_telemetry);
  EXPECT_EQ(r.telemetry_status, Status::stale_telemetry);
  EXPECT_TRUE(std::isnan(r.altitude));
  EXPECT_EQ(p.process_points(std::nan(""), Vec2(300, 240), Vec2(340, 240)).status, PipelineStatus::bad_input);
}

TEST(Pipeline, ProcessPointsIsExactWithExactTelemetry) {
  sim::Scenario sc = sim::scenario("uav", 30, 3);
  sc.ground.tile = 512;  // nothing is rendered here
  const sim::Simulator s(sc);
  PipelineOptions o = options_for(sc);
  Pipeline p(sc.camera.intrinsics, sc.target.length, o);
  for (double t = s.telemetry_start(); t < s.stamp(s.size() - 1) + 0.1; t += 0.02) {
    sim::TelemetrySample e = s.telemetry_exact(t);
    ASSERT_EQ(p.add_telemetry(to_sample(e)), Status::ok);
  }
  for (int k = 0; k < s.size(); ++k) {
    const sim::Truth tr = s.truth(k);
    const PipelineResult r =
        p.process_points(s.stamp(k), tr.pixels.row(0).transpose(), tr.pixels.row(1).transpose());
    ASSERT_EQ(r.status, PipelineStatus::ok) << k;
    EXPECT_NEAR(r.capture_time, tr.time, 1e-12);
    // Telemetry at 50 Hz, slerp/linear between exact samples: small interpolation error only.
    EXPECT_NEAR(r.altitude, tr.altitude, 2e-3 * tr.altitude) << k;
    EXPECT_LT((r.centroid_ned - tr.centroid_ned).norm(), 0.1) << k;
    EXPECT_NEAR(r.ground_raw, tr.ground_elevation, 0.1) << k;
    EXPECT_TRUE(r.centroid_cov.allFinite());
    EXPECT_GT(r.altitude_sigma, 0.0);
  }
}

// A telemetry sample whose position is all NaN is one without a position (no GNSS fix): h, σ_h
// and the target relative to the camera are those of the run with the position, exactly; the
// target's absolute position, the camera's and the filter are not there; the status is ok.
TEST(Pipeline, WithoutPositionHAndTheRelativeTargetAreUnchanged) {
  sim::Scenario sc = sim::scenario("uav", 30, 3);
  sc.ground.tile = 512;  // nothing is rendered here
  const sim::Simulator s(sc);
  const PipelineOptions o = options_for(sc);
  Pipeline with(sc.camera.intrinsics, sc.target.length, o);
  Pipeline without(sc.camera.intrinsics, sc.target.length, o);
  for (double t = s.telemetry_start(); t < s.stamp(s.size() - 1) + 0.1; t += 0.02) {
    TelemetrySample e = to_sample(s.telemetry_exact(t));
    ASSERT_EQ(with.add_telemetry(e), Status::ok);
    e.p_ned = Vec3::Constant(std::nan(""));
    ASSERT_EQ(without.add_telemetry(e), Status::ok);
  }
  TelemetrySample partial = to_sample(s.telemetry_exact(s.stamp(s.size() - 1) + 0.2));
  partial.p_ned.x() = std::nan("");  // one coordinate NaN is not "unknown": refused
  EXPECT_EQ(without.add_telemetry(partial), Status::non_finite_input);
  for (int k = 0; k < s.size(); ++k) {
    const sim::Truth tr = s.truth(k);
    const Vec2 a = tr.pixels.row(0).transpose(), b = tr.pixels.row(1).transpose();
    const PipelineResult r = with.process_points(s.stamp(k), a, b);
    const PipelineResult q = without.process_points(s.stamp(k), a, b);
    ASSERT_EQ(q.status, PipelineStatus::ok) << k;
    EXPECT_NEAR(q.altitude, r.altitude, 1e-12 * r.altitude) << k;  // h does not depend on where the UAV is
    EXPECT_NEAR(q.altitude_sigma, r.altitude_sigma, 1e-12 * r.altitude_sigma) << k;
    EXPECT_LT((q.relative_ned - r.relative_ned).norm(), 1e-9) << k;
    EXPECT_LT((r.relative_ned - (r.centroid_ned - r.camera_ned)).norm(), 1e-12) << k;
    EXPECT_NEAR(q.ground_raw, r.ground_raw, 1e-9) << k;
    EXPECT_TRUE(q.centroid_ned.array().isNaN().all() && q.camera_ned.array().isNaN().all()) << k;
    EXPECT_TRUE(q.points_ned.array().isNaN().all()) << k;
    EXPECT_FALSE(q.filter_valid) << k;
    EXPECT_TRUE(r.relative_velocity_ned.array().isNaN().all()) << k;  // with a position: the target's own
  }
}

// Without a position, the target's velocity relative to the UAV comes from a second filter fed
// with the relative positions: against the simulator's truth, d/dt of (target − UAV), where both
// move (a car driving, the UAV following).
TEST(Pipeline, WithoutPositionTheRelativeVelocityIsTheTruths) {
  sim::Scenario sc = sim::scenario("uav", 120, 5);
  sc.ground.tile = 512;
  const sim::Simulator s(sc);
  Pipeline p(sc.camera.intrinsics, sc.target.length, options_for(sc));
  for (double t = s.telemetry_start(); t < s.stamp(s.size() - 1) + 0.1; t += 0.02) {
    TelemetrySample e = to_sample(s.telemetry_exact(t));
    e.p_ned = Vec3::Constant(std::nan(""));
    ASSERT_EQ(p.add_telemetry(e), Status::ok);
  }
  int checked = 0;
  double v_rel_max = 0.0;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Truth tr = s.truth(k);
    const PipelineResult r = p.process_points(s.stamp(k), tr.pixels.row(0).transpose(), tr.pixels.row(1).transpose());
    ASSERT_EQ(r.status, PipelineStatus::ok) << k;
    EXPECT_TRUE(r.velocity_ned.array().isNaN().all()) << k;  // no absolute track
    if (k < s.size() / 2) continue;                          // converged after half the run
    const double dt = 1e-3;
    const Vec3 v_uav = (s.telemetry_exact(tr.time + dt).uav_ned - s.telemetry_exact(tr.time - dt).uav_ned) / (2 * dt);
    const Vec3 v_rel = tr.velocity_ned - v_uav;
    v_rel_max = std::max(v_rel_max, v_rel.norm());
    ASSERT_TRUE(r.relative_velocity_ned.allFinite()) << k;
    const double sigma = std::sqrt(r.relative_velocity_cov.trace());
    EXPECT_LT((r.relative_velocity_ned - v_rel).norm(), std::max(3.0 * sigma, 0.05 * v_rel.norm() + 0.05))
        << k << " truth " << v_rel.transpose() << " filter " << r.relative_velocity_ned.transpose();
    ++checked;
  }
  EXPECT_EQ(checked, s.size() - s.size() / 2);
  EXPECT_GT(v_rel_max, 0.5);  // the test means something only if the relative motion is not zero
}

// Clicks 2.2 px off the target's checker saddles, with corner refinement asked for (the paper's
// recipe; the default would track the clicks as given).
TEST(Pipeline, TracksThePaperStationaryTarget) {
  const sim::Scenario sc = sim::scenario("paper-stationary", 40, 1);
  const sim::Simulator s(sc);
  PipelineOptions opt = options_for(sc);
  opt.tracker.refine = Refine::corner;
  opt.tracker.seed_radius = 3.0;
  Pipeline p(sc.camera.intrinsics, sc.target.length, opt);
  int ok = 0;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Frame f = s.render(k);
    for (const auto& ts : f.telemetry) ASSERT_EQ(p.add_telemetry(to_sample(ts)), Status::ok);
    const PipelineResult r =
        k == 0 ? p.start(f.stamp, f.image, cv::Point2d(f.truth.pixels(0, 0) + 2, f.truth.pixels(0, 1) - 1),
                         cv::Point2d(f.truth.pixels(1, 0) - 1, f.truth.pixels(1, 1) + 2))
               : p.process(f.stamp, f.image);
    ASSERT_NE(r.status, PipelineStatus::track_failed)
        << to_string(r.track_status) << " " << to_string(r.points[0].cause) << " " << to_string(r.points[1].cause);
    if (r.status != PipelineStatus::ok) continue;
    ++ok;
    EXPECT_LT(std::abs(r.altitude - f.truth.altitude) / f.truth.altitude, 0.02) << k;
    EXPECT_LT((r.position_ned - f.truth.centroid_ned).head<2>().norm(), 0.015) << k;
  }
  EXPECT_GE(ok, 38);
  EXPECT_TRUE(p.filter().valid());
}

TEST(Pipeline, LostPointOnlyPredicts) {
  const sim::Scenario sc = sim::scenario("paper-moving", 12, 2);
  const sim::Simulator s(sc);
  Pipeline p(sc.camera.intrinsics, sc.target.length, options_for(sc));
  cv::Mat blank;
  PipelineResult r;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Frame f = s.render(k);
    for (const auto& ts : f.telemetry) p.add_telemetry(to_sample(ts));
    if (k == 0) {
      r = p.start(f.stamp, f.image, cv::Point2d(f.truth.pixels(0, 0), f.truth.pixels(0, 1)),
                  cv::Point2d(f.truth.pixels(1, 0), f.truth.pixels(1, 1)));
    } else if (k < 10) {
      r = p.process(f.stamp, f.image);
    } else {
      blank = cv::Mat(f.image.size(), CV_8UC1, cv::Scalar(128));  // target gone
      r = p.process(f.stamp, blank);
      EXPECT_EQ(r.status, PipelineStatus::point_lost);
      EXPECT_TRUE(std::isnan(r.altitude));
      EXPECT_TRUE(r.filter_valid);  // predicted
      EXPECT_NEAR(p.filter().time(), r.capture_time, 1e-12);
    }
  }
  // A wrong-size frame is bad input and changes nothing.
  cv::Mat small(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(p.process(100.0, small).status, PipelineStatus::bad_input);
  EXPECT_EQ(p.process(0.0, blank).status, PipelineStatus::bad_input);  // time went back
}

}  // namespace
}  // namespace relalt
