// Per-frame cost of Tracker::update (2 points) against full-frame cv::calcOpticalFlowPyrLK on the
// same frames, at 640×480, 1920×1080 and 3840×2160, on one core (cv::setNumThreads(1)).
//
// Frames: OpenCV's graf1.png (Debian opencv-doc) at its native scale, mirrored to fill the frame
// (so a 4K frame holds more scene, not a blurrier one), moved along a smooth path of ~8 px per
// frame with a slow rotation; the sequence is played forwards then backwards so consecutive
// frames are always neighbours. The same two corners (near the frame centre) are tracked at
// every size. Counters: `lost` = fraction of point-updates not tracking (must be 0 for the time
// to mean anything).
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "relalt/tracker.hpp"
#include "tracker_sequence.hpp"

namespace {

using relalt::bench::frame_index;
using relalt::bench::sequence;
using relalt::bench::Sequence;

void run_tracker(benchmark::State& state, bool colour) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Sequence& s = sequence(w, h);
  const std::vector<cv::Mat>& frames = colour ? s.bgr : s.grey;
  relalt::Tracker tracker;
  const relalt::TrackResult r0 = tracker.init(frames[0], s.p1, s.p2);
  if (r0.status != relalt::TrackStatus::ok) {
    state.SkipWithError(relalt::to_string(r0.status));
    return;
  }
  long i = 1, lost = 0, n = 0;
  for (auto _ : state) {
    const relalt::TrackResult r = tracker.update(frames[static_cast<size_t>(frame_index(i++))]);
    benchmark::DoNotOptimize(r);
    for (const auto& p : r.points) lost += p.state != relalt::PointState::tracking;
    n += 2;
  }
  state.counters["lost"] = n ? static_cast<double>(lost) / n : 0.0;
  state.SetLabel(std::to_string(w) + "x" + std::to_string(h) + (colour ? " BGR" : " grey"));
}

void BM_TrackerUpdate(benchmark::State& state) { run_tracker(state, false); }
void BM_TrackerUpdateBGR(benchmark::State& state) { run_tracker(state, true); }

/// The reference: cv::calcOpticalFlowPyrLK on the full frames (2 points, same window and levels),
/// which builds both frames' pyramids every call. No forward–backward pass (it would double
/// the figure).
void BM_FullFrameLK(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Sequence& s = sequence(w, h);
  const relalt::TrackerOptions opt;
  std::vector<cv::Point2f> pts{cv::Point2f(s.p1), cv::Point2f(s.p2)}, next;
  std::vector<uchar> status;
  std::vector<float> err;
  long i = 1;
  for (auto _ : state) {
    const int a = frame_index(i - 1), b = frame_index(i);
    ++i;
    cv::calcOpticalFlowPyrLK(s.grey[static_cast<size_t>(a)], s.grey[static_cast<size_t>(b)], pts, next,
                             status, err, cv::Size(opt.window, opt.window), opt.max_level);
    benchmark::DoNotOptimize(next.data());
  }
  state.SetLabel(std::to_string(w) + "x" + std::to_string(h) + " grey");
}

void sizes(benchmark::internal::Benchmark* b) {
  b->Args({640, 480})->Args({1920, 1080})->Args({3840, 2160})->Unit(benchmark::kMicrosecond);
}

}  // namespace

BENCHMARK(BM_TrackerUpdate)->Apply(sizes);
BENCHMARK(BM_TrackerUpdateBGR)->Apply(sizes);
BENCHMARK(BM_FullFrameLK)->Apply(sizes);
