// relalt::markers from the installed package: a marker drawn from its cells, found again.
#include <relalt/markers.hpp>

#include <opencv2/imgproc.hpp>

#include <cstdio>

int main() {
  using namespace relalt;
  cv::Mat bits, cells;
  if (marker_bitmap("apriltag_36h11", 7, bits) != Status::ok) return 1;
  cv::resize(bits * 255, cells, cv::Size(), 20, 20, cv::INTER_NEAREST);  // 8 cells of 20 px
  cv::Mat frame(240, 320, CV_8UC1, cv::Scalar(255));
  cells.copyTo(frame(cv::Rect(80, 40, cells.cols, cells.rows)));
  const MarkerDetection d = detect_markers(frame, "apriltag_36h11");
  const Marker* m = d.find(7);
  if (m == nullptr) {
    std::printf("relalt::markers: %s\n", d.message.c_str());
    return 1;
  }
  // The print's top-left corner is the outer corner of pixel (80, 40): (79.5, 39.5).
  std::printf("relalt::markers: id 7 at (%.2f, %.2f), side %.2f px (%s)\n", m->corners[0].x(), m->corners[0].y(),
              m->side(), to_string(m->refinement));
  return (m->corners[0] - Vec2(79.5, 39.5)).norm() < 0.3 ? 0 : 1;
}
