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

namespace {

constexpr int kFrames = 12;  // forward; played back and forth

struct Sequence {
  std::vector<cv::Mat> grey, bgr;
  cv::Point2d p1, p2;  // seeds in frame 0
};

const Sequence& sequence(int width, int height) {
  static std::map<long, Sequence> cache;
  const long key = static_cast<long>(width) * 100000 + height;
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  cv::setNumThreads(1);
  const cv::Mat photo = cv::imread(std::string(RELALT_OPENCV_DATA_DIR) + "/graf1.png", cv::IMREAD_COLOR);
  if (photo.empty()) throw std::runtime_error("graf1.png not found: install Debian's opencv-doc");
  Sequence s;
  for (int k = 0; k < kFrames; ++k) {
    const double th = 0.003 * k, tx = 8.0 * k, ty = 3.0 * k;
    // Photo centre → frame centre, rotated by th, translated by (tx, ty).
    const cv::Matx33d Tc(1, 0, width / 2.0 + tx, 0, 1, height / 2.0 + ty, 0, 0, 1);
    const cv::Matx33d R(std::cos(th), -std::sin(th), 0, std::sin(th), std::cos(th), 0, 0, 0, 1);
    const cv::Matx33d Tp(1, 0, -photo.cols / 2.0, 0, 1, -photo.rows / 2.0, 0, 0, 1);
    cv::Mat bgr, grey;
    cv::warpPerspective(photo, bgr, cv::Mat(Tc * R * Tp), cv::Size(width, height), cv::INTER_LINEAR,
                        cv::BORDER_REFLECT_101);
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    s.bgr.push_back(bgr);
    s.grey.push_back(grey);
  }
  // Two well-textured corners of the photo, the same at every frame size: the strongest corners
  // within 30 px of photo points (330, 250) and (480, 400), in frame 0.
  auto corner_near = [&](double px, double py) {
    const cv::Point2d c(width / 2.0 - photo.cols / 2.0 + px, height / 2.0 - photo.rows / 2.0 + py);
    cv::Mat mask = cv::Mat::zeros(s.grey[0].size(), CV_8U);
    cv::circle(mask, cv::Point(static_cast<int>(c.x), static_cast<int>(c.y)), 30, cv::Scalar(255), cv::FILLED);
    std::vector<cv::Point2f> q;
    cv::goodFeaturesToTrack(s.grey[0], q, 1, 0.01, 1.0, mask, 3);
    if (q.empty()) throw std::runtime_error("no corner near the benchmark seed");
    return cv::Point2d(q[0]);
  };
  s.p1 = corner_near(330, 250);
  s.p2 = corner_near(480, 400);
  return cache.emplace(key, std::move(s)).first->second;
}

int frame_index(long i) {  // 0 1 .. n-1 n-2 .. 1 0 1 ..
  const long period = 2 * (kFrames - 1);
  const long j = i % period;
  return static_cast<int>(j < kFrames ? j : period - j);
}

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
