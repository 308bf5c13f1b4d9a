// Pipeline with a known shape (N points, estimate_shape, chi-square gate) and a point detector.
// Oracle: the target's corners in NED around the sim's truth points, projected by
// cv::projectPoints (cv_oracle.hpp) with the sim's true camera pose.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "cv_oracle.hpp"
#include "relalt/pipeline.hpp"
#include "relalt/sim.hpp"
#include "sim_telemetry.hpp"

namespace relalt {
namespace {

using test::cv_project;

using test::to_sample;

/// A rectangle on the (level) ground: the sim's two points P, Q and P, Q moved sideways by
/// `width`; corners in order P, Q, Q + w, P + w. Its shape in its own plane: (0,0), (l,0), (l,w), (0,w).
std::array<Vec3, 4> rectangle_ned(const sim::Truth& t, double width) {
  const Vec3 P = t.points_ned.row(0).transpose(), Q = t.points_ned.row(1).transpose();
  const Vec3 w = Vec3::UnitZ().cross(Q - P).normalized() * width;
  return {P, Q, Q + w, P + w};
}

struct Fixture {
  sim::Scenario sc = sim::scenario("uav", 30, 3);
  std::unique_ptr<sim::Simulator> s;
  PipelineOptions o;
  double l = 0.0, w = 0.0;
  KnownShape shape;

  Fixture() {
    sc.ground.tile = 512;  // nothing is rendered here
    s = std::make_unique<sim::Simulator>(sc);
    o.telemetry.latency = sc.timing.camera_latency;
    o.lever_body = sc.trajectory.lever_body;
    o.lever_gimbal = sc.trajectory.lever_gimbal;
    o.noise.pixel = 0.2;
    o.noise.attitude = 1e-4;
    l = sc.target.length;
    w = 0.5 * l;
    shape = KnownShape::rectangle(l, w);
  }
  void feed(Pipeline& p) const {
    for (double t = s->telemetry_start(); t < s->stamp(s->size() - 1) + 0.1; t += 0.02)
      ASSERT_EQ(p.add_telemetry(to_sample(s->telemetry_exact(t))), Status::ok);
  }
  std::array<Vec2, 4> pixels(int k) const {
    const sim::Truth t = s->truth(k);
    const std::array<Vec3, 4> X = rectangle_ned(t, w);
    std::array<Vec2, 4> uv;
    for (int i = 0; i < 4; ++i) uv[i] = cv_project(sc.camera.intrinsics, t.C_cv, t.camera_ned, X[i]);
    return uv;
  }
};

TEST(PipelineShape, RejectsBadShapes) {
  const Intrinsics K{500, 500, 320, 240, {}};
  const Vec2 line[3] = {Vec2(0, 0), Vec2(1, 0), Vec2(2, 0)};
  EXPECT_THROW(Pipeline(K, KnownShape::from_points(line, 3)), std::invalid_argument);
  EXPECT_THROW(Pipeline(K, KnownShape::from_points(line, 1)), std::invalid_argument);
  const ShapePair bad[2] = {{0, 1, 1.0}, {0, 1, 2.0}};
  EXPECT_THROW(Pipeline(K, KnownShape::from_pairs(bad, 2, 2)), std::invalid_argument);
  const ShapePair neg[1] = {{0, 1, -1.0}};
  EXPECT_THROW(Pipeline(K, KnownShape::from_pairs(neg, 1, 2)), std::invalid_argument);
  PipelineOptions o;
  o.min_p_value = 1.0;
  EXPECT_THROW(Pipeline(K, KnownShape::square(1.0), o), std::invalid_argument);
  o = PipelineOptions{};
  o.redetect_every = -1;
  EXPECT_THROW(Pipeline(K, KnownShape::square(1.0), o), std::invalid_argument);
  const Pipeline p(K, KnownShape::rectangle(2.0, 1.0));
  EXPECT_TRUE(p.has_shape());
  EXPECT_EQ(p.length(), 2.0);
}

TEST(PipelineShape, ProcessPointsOfARectangleIsExactWithExactTelemetry) {
  Fixture f;
  Pipeline p(f.sc.camera.intrinsics, f.shape, f.o);
  f.feed(p);
  for (int k = 0; k < f.s->size(); ++k) {
    const sim::Truth tr = f.s->truth(k);
    const std::array<Vec2, 4> uv = f.pixels(k);
    const PipelineResult r = p.process_points(f.s->stamp(k), uv.data(), 4);
    ASSERT_EQ(r.status, PipelineStatus::ok) << k << " " << to_string(r.estimate_status);
    EXPECT_EQ(r.n_points, 4);
    EXPECT_EQ(r.dof, 4);  // 2N − 4: a planar rectangle
    EXPECT_GT(r.p_value, 0.5) << k;  // exact pixels, 50 Hz telemetry: far inside the noise
    EXPECT_NEAR(r.altitude, tr.altitude, 2e-3 * tr.altitude) << k;
    const std::array<Vec3, 4> X = rectangle_ned(tr, f.w);
    Vec3 c = Vec3::Zero();
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT((r.shape_points_ned.row(i).transpose() - X[i]).norm(), 0.1) << k;
      c += X[i] / 4;
    }
    EXPECT_LT((r.centroid_ned - c).norm(), 0.1) << k;
    EXPECT_GT(r.altitude_sigma, 0.0);
    EXPECT_TRUE(r.filter_update.accepted);
  }
  // The four-point fit is tighter than the two-point one on the same frame (more distances).
  Pipeline two(f.sc.camera.intrinsics, f.l, f.o);
  f.feed(two);
  const std::array<Vec2, 4> uv = f.pixels(0);
  const PipelineResult a = two.process_points(f.s->stamp(0), uv[0], uv[1]);
  Pipeline four(f.sc.camera.intrinsics, f.shape, f.o);
  f.feed(four);
  const PipelineResult b = four.process_points(f.s->stamp(0), uv.data(), 4);
  EXPECT_LT(b.altitude_sigma, a.altitude_sigma);
}

TEST(PipelineShape, SwappedCornersAreInconsistentAndNotFiltered) {
  Fixture f;
  Pipeline p(f.sc.camera.intrinsics, f.shape, f.o);
  f.feed(p);
  std::array<Vec2, 4> uv = f.pixels(0);
  ASSERT_EQ(p.process_points(f.s->stamp(0), uv.data(), 4).status, PipelineStatus::ok);
  uv = f.pixels(1);
  std::swap(uv[1], uv[2]);
  const PipelineResult r = p.process_points(f.s->stamp(1), uv.data(), 4);
  EXPECT_EQ(r.status, PipelineStatus::inconsistent);
  EXPECT_EQ(r.estimate_status, Status::inconsistent_shape);
  EXPECT_LT(r.p_value, f.o.min_p_value);
  EXPECT_TRUE(std::isnan(r.altitude));
  EXPECT_EQ(r.filter_update.status, Status::not_initialized);  // not fed
  EXPECT_TRUE(r.filter_valid);                                 // only predicted
  // Bad input: the wrong number of points, NaN.
  EXPECT_EQ(p.process_points(f.s->stamp(2), uv.data(), 3).status, PipelineStatus::bad_input);
  uv[0].x() = NAN;
  EXPECT_EQ(p.process_points(f.s->stamp(2), uv.data(), 4).status, PipelineStatus::bad_input);
}

/// Rendered frames of the paper scenario (its two checker saddles: trackable points) with a
/// detector that returns their projections, counting its calls; frames 15–17 it finds nothing.
TEST(PipelineShape, DetectorStartsReDetectsAndRecoversALostTrack) {
  sim::Scenario sc = sim::scenario("paper-stationary", 24, 1);
  const sim::Simulator s(sc);
  PipelineOptions o;
  o.telemetry.latency = sc.timing.camera_latency;
  o.lever_body = sc.trajectory.lever_body;
  o.lever_gimbal = sc.trajectory.lever_gimbal;
  o.noise.pixel = 0.3;
  o.noise.attitude = std::max(sc.noise.attitude, 1e-3);
  o.redetect_every = 5;
  const Vec2 ends[2] = {Vec2(0, 0), Vec2(sc.target.length, 0)};
  Pipeline p(sc.camera.intrinsics, KnownShape::from_points(ends, 2), o);
  int calls = 0, frame = 0;
  bool found = true;
  p.set_detector([&](const cv::Mat& img, Vec2* pts, int n) {
    ++calls;
    EXPECT_EQ(n, 2);
    EXPECT_FALSE(img.empty());
    if (!found) return Status::marker_not_found;
    const sim::Truth t = s.truth(frame);
    for (int i = 0; i < 2; ++i)
      pts[i] = cv_project(sc.camera.intrinsics, t.C_cv, t.camera_ned, t.points_ned.row(i).transpose());
    return Status::ok;
  });
  std::vector<int> detected_frames, ok_frames;
  for (frame = 0; frame < s.size(); ++frame) {
    const sim::Frame fr = s.render(frame);
    for (const auto& ts : fr.telemetry) ASSERT_EQ(p.add_telemetry(to_sample(ts)), Status::ok);
    found = !(frame >= 15 && frame < 18);
    cv::Mat img = fr.image;
    if (frame == 16) img = cv::Mat(fr.image.size(), fr.image.type(), cv::Scalar(128));  // target gone
    const PipelineResult r = frame == 0 ? p.start_detect(fr.stamp, img) : p.process(fr.stamp, img);
    if (r.detected) detected_frames.push_back(frame);
    if (frame == 0) {
      ASSERT_EQ(r.status, PipelineStatus::ok) << to_string(r.status);
      EXPECT_TRUE(r.detected);
    }
    if (r.detected) {
      EXPECT_EQ(r.detect_status, Status::ok);
    }
    if (frame == 16) {
      EXPECT_FALSE(r.detected);
      EXPECT_EQ(r.detect_status, Status::marker_not_found);  // lost → the detector was asked at once
      EXPECT_EQ(r.status, PipelineStatus::point_lost);
    }
    if (r.status == PipelineStatus::ok) {
      ok_frames.push_back(frame);
      EXPECT_NEAR(r.altitude, fr.truth.altitude, 0.02 * fr.truth.altitude) << frame;
    }
  }
  // Detections: the start, then every 5 frames (attempts: 5, 10 found, 15 not found); frame 16 lost
  // a point, so the detector was asked at once (not found either; the count restarts there), then
  // 21. The tracker re-acquired the points itself in between (ok_frames).
  EXPECT_EQ(detected_frames, (std::vector<int>{0, 5, 10, 21}));
  EXPECT_NE(std::find(ok_frames.begin(), ok_frames.end(), 18), ok_frames.end());
  EXPECT_EQ(calls, 6);
}

TEST(PipelineShape, StartDetectWithoutATargetOrADetector) {
  const Intrinsics K{500, 500, 320, 240, {}};
  Pipeline p(K, KnownShape::square(1.0));
  const cv::Mat img(480, 640, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(p.start_detect(0.0, img).status, PipelineStatus::bad_input);  // no detector
  p.set_detector([](const cv::Mat&, Vec2*, int) { return Status::marker_not_found; });
  PipelineResult r = p.start_detect(0.0, img);
  EXPECT_EQ(r.status, PipelineStatus::not_detected);
  EXPECT_EQ(r.detect_status, Status::marker_not_found);
  EXPECT_FALSE(p.started());
  p.set_detector([](const cv::Mat&, Vec2*, int) -> Status { throw std::runtime_error("user bug"); });
  r = p.start_detect(0.0, img);
  EXPECT_EQ(r.status, PipelineStatus::not_detected);
  const Vec2 seeds[3] = {Vec2(1, 1), Vec2(2, 2), Vec2(3, 3)};
  EXPECT_EQ(p.start(0.0, img, seeds, 3).status, PipelineStatus::bad_input);  // 3 seeds, 4 points
  Pipeline two(K, 1.0);
  EXPECT_EQ(two.start_detect(0.0, img).status, PipelineStatus::bad_input);  // no shape
}

}  // namespace
}  // namespace relalt
