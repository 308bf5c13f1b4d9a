// The benchmark's tracker sequence (bench_tracker.cpp, tracker_instructions.cpp): OpenCV's
// graf1.png (Debian opencv-doc) at native scale, mirrored to fill the frame, moved ~8 px per frame
// with a slow rotation, played forwards then backwards; two fixed corners near the centre.
#pragma once

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace relalt::bench {

constexpr int kFrames = 12;  // forward; played back and forth

struct Sequence {
  std::vector<cv::Mat> grey, bgr;
  cv::Point2d p1, p2;  // seeds in frame 0
};

inline const Sequence& sequence(int width, int height) {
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

inline int frame_index(long i) {  // 0 1 .. n-1 n-2 .. 1 0 1 ..
  const long period = 2 * (kFrames - 1);
  const long j = i % period;
  return static_cast<int>(j < kFrames ? j : period - j);
}

}  // namespace relalt::bench
