// Pipeline + marker_detector (markers.hpp): a marker found without a click, its four corners
// tracked, re-detected, and h by estimate_shape — on the simulator's rendered marker target, against
// its truth (h, the corners' NED positions), and the two-point run on the same frames beside it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

#include <opencv2/imgproc.hpp>

#include "relalt/markers.hpp"
#include "relalt/pipeline.hpp"
#include "relalt/sim.hpp"
#include "sim_telemetry.hpp"

namespace relalt {
namespace {

using test::to_sample;

sim::Scenario marker_scenario(const std::string& preset, int id, double side, int frames) {
  sim::Scenario s = sim::scenario(preset, frames, 1);
  s.ground.tile = 512;  // the procedural ground builds in milliseconds
  cv::Mat bits;
  EXPECT_EQ(marker_bitmap("apriltag_36h11", id, bits), Status::ok);
  sim::set_marker_target(s, bits, side);
  return s;
}

PipelineOptions options_for(const sim::Scenario& sc) {
  PipelineOptions o = test::sim_pipeline_options(sc, 0.3, 1e-3);
  o.redetect_every = 10;
  return o;
}

struct RunStats {
  int frames = 0, estimates = 0, detections = 0, inconsistent = 0;
  double max_rel = 0.0, sum_rel = 0.0;
};

TEST(MarkerPipeline, FindsTracksAndMeasuresTheSimMarkerWithoutAClick) {
  const double side = 0.125;
  const sim::Scenario sc = marker_scenario("paper-moving", 42, side, 40);
  const sim::Simulator s(sc);
  Pipeline marker(sc.camera.intrinsics, KnownShape::square(side), options_for(sc));
  marker.set_detector(marker_detector("apriltag_36h11", 42));
  Pipeline two(sc.camera.intrinsics, side, options_for(sc));  // corners 0 and 1, clicked exactly
  RunStats m, t;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Frame f = s.render(k);
    for (const auto& ts : f.telemetry) {
      ASSERT_EQ(marker.add_telemetry(to_sample(ts)), Status::ok);
      ASSERT_EQ(two.add_telemetry(to_sample(ts)), Status::ok);
    }
    const PipelineResult r = k == 0 ? marker.start_detect(f.stamp, f.image) : marker.process(f.stamp, f.image);
    if (k == 0) {
      ASSERT_TRUE(r.detected) << to_string(r.detect_status);
    }
    ++m.frames;
    m.detections += r.detected;
    m.inconsistent += r.status == PipelineStatus::inconsistent;
    if (r.has_estimate()) {
      ++m.estimates;
      const double e = std::abs(r.altitude - f.truth.altitude) / f.truth.altitude;
      m.max_rel = std::max(m.max_rel, e);
      m.sum_rel += e;
      // The centroid within 4 σ of its covariance (the sim's attitude noise dominates: ~h·σ_θ), the
      // fitted square's side within 2 % of the truth.
      Vec3 c_true = Vec3::Zero();
      for (int i = 0; i < 4; ++i) c_true += f.truth.corners_ned.row(i).transpose() / 4;
      for (int j = 0; j < 2; ++j)
        EXPECT_LT(std::abs(r.centroid_ned(j) - c_true(j)), 4 * std::sqrt(r.centroid_cov(j, j)) + 1e-3) << k;
      EXPECT_NEAR((r.shape_points_ned.row(0) - r.shape_points_ned.row(1)).norm(), side, 0.02 * side) << k;
    }
    const PipelineResult q =
        k == 0 ? two.start(f.stamp, f.image, cv::Point2d(f.truth.pixels(0, 0), f.truth.pixels(0, 1)),
                           cv::Point2d(f.truth.pixels(1, 0), f.truth.pixels(1, 1)))
               : two.process(f.stamp, f.image);
    if (q.has_estimate()) {
      ++t.estimates;
      const double e = std::abs(q.altitude - f.truth.altitude) / f.truth.altitude;
      t.max_rel = std::max(t.max_rel, e);
      t.sum_rel += e;
    }
  }
  std::printf("[marker pipeline] %d frames: marker %d estimates (%d detections, %d inconsistent), |dh|/h mean "
              "%.3f %% max %.3f %%; two corners clicked: %d estimates, mean %.3f %% max %.3f %%\n",
              m.frames, m.estimates, m.detections, m.inconsistent, 100 * m.sum_rel / std::max(m.estimates, 1),
              100 * m.max_rel, t.estimates, 100 * t.sum_rel / std::max(t.estimates, 1), 100 * t.max_rel);
  EXPECT_GE(m.estimates, 36);
  EXPECT_GE(m.detections, 4);  // the start and every 10 frames
  EXPECT_LT(m.max_rel, 0.02);  // the clicked two-point run: ~0.9 % (printed)
  // Four corners and six distances do better than one side in the worst frame (the same frames,
  // the same tracker); on average both are near the same floor (~0.3 %).
  EXPECT_LT(m.max_rel, t.max_rel);
  EXPECT_LT(m.sum_rel / m.estimates, 1.1 * t.sum_rel / std::max(t.estimates, 1));
}

// redetect_every = 1 with marker_search_detector: every frame detected in a window around the
// prediction; a frame where the code is hidden (the detector cannot decode it) is bridged by the
// corners tracked from the last detected frame, and says so; the detector is handed the prediction.
TEST(MarkerPipeline, EveryFrameDetectedAndAHiddenFrameBridgedByTracking) {
  const double side = 0.125;
  const sim::Scenario sc = marker_scenario("paper-moving", 42, side, 24);
  const sim::Simulator s(sc);
  PipelineOptions o = options_for(sc);
  o.redetect_every = 1;
  Pipeline p(sc.camera.intrinsics, KnownShape::square(side), o);
  const PointDetector search = marker_search_detector("apriltag_36h11", 42);
  int predicted = 0, windowed = 0;
  double worst_prediction = 0.0;
  sim::Frame f;
  // Wraps the detector to see what the pipeline predicts (the truth is this frame's corners).
  p.set_detector([&](const cv::Mat& frame, Vec2* pts, int n) {
    if (pts[0].allFinite()) {
      ++predicted;
      for (int i = 0; i < 4; ++i)
        worst_prediction = std::max(worst_prediction, (pts[i] - f.truth.corner_pixels.row(i).transpose()).norm());
      const MarkerFind m = find_marker(frame, "apriltag_36h11", 42, pts);
      windowed += m.search == MarkerSearch::window;
    }
    return search(frame, pts, n);
  });
  const std::set<int> hidden = {9, 10, 17};
  for (int k = 0; k < s.size(); ++k) {
    f = s.render(k);
    for (const auto& ts : f.telemetry) ASSERT_EQ(p.add_telemetry(to_sample(ts)), Status::ok);
    cv::Mat img = f.image.clone();
    if (hidden.count(k)) {  // a grey disc over the code cells: the border stays trackable
      Vec2 c = Vec2::Zero();
      for (int i = 0; i < 4; ++i) c += f.truth.corner_pixels.row(i).transpose() / 4;
      const double r = 0.25 * (f.truth.corner_pixels.row(0) - f.truth.corner_pixels.row(1)).norm();
      cv::circle(img, cv::Point(int(c.x()), int(c.y())), int(r), cv::Scalar::all(128), cv::FILLED);
    }
    const PipelineResult r = k == 0 ? p.start_detect(f.stamp, img) : p.process(f.stamp, img);
    ASSERT_TRUE(r.has_estimate()) << k << " " << to_string(r.status);
    EXPECT_LT(std::abs(r.altitude - f.truth.altitude) / f.truth.altitude, hidden.count(k) ? 0.03 : 0.01) << k;
    if (hidden.count(k)) {
      EXPECT_FALSE(r.detected) << k;
      EXPECT_TRUE(r.bridged) << k;
      EXPECT_EQ(r.detect_status, Status::marker_not_found) << k;
    } else {
      EXPECT_TRUE(r.detected) << k;
      EXPECT_FALSE(r.bridged) << k;
      for (int i = 0; i < 4; ++i)  // the detected corners, not the tracked ones
        EXPECT_LT((Vec2(r.shape_points[std::size_t(i)].position.x, r.shape_points[std::size_t(i)].position.y) -
                   f.truth.corner_pixels.row(i).transpose()).norm(), 0.3) << k << " corner " << i;
    }
  }
  EXPECT_EQ(predicted, s.size() - 1);  // every frame after the first has a prediction
  EXPECT_GE(windowed, s.size() - 1 - int(hidden.size()));
  EXPECT_LT(worst_prediction, 12.0);   // within the window's margin
}

TEST(MarkerPipeline, AbsentMarkerAndBadDictionary) {
  const sim::Scenario sc = marker_scenario("paper-moving", 42, 0.125, 1);
  const sim::Simulator s(sc);
  const sim::Frame f = s.render(0);
  Pipeline p(sc.camera.intrinsics, KnownShape::square(0.125), options_for(sc));
  p.set_detector(marker_detector("apriltag_36h11", 43));  // another id
  PipelineResult r = p.start_detect(f.stamp, f.image);
  EXPECT_EQ(r.status, PipelineStatus::not_detected);
  EXPECT_EQ(r.detect_status, Status::marker_not_found);
  p.set_detector(marker_detector("no_such_dictionary", 1));
  r = p.start_detect(f.stamp, f.image);
  EXPECT_EQ(r.detect_status, Status::unknown_dictionary);
  Vec2 pts[3];
  EXPECT_EQ(marker_detector("apriltag_36h11", 42)(f.image, pts, 3), Status::bad_shape);
}

}  // namespace
}  // namespace relalt
