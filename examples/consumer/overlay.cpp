// relalt::overlay from the installed package: one annotated frame and its video writer.
#include <relalt/overlay.hpp>

#include <cstdio>

int main() {
  using namespace relalt;
  const cv::Mat frame(480, 640, CV_8UC1, cv::Scalar(90));
  FrameAnnotation a;
  a.points = {cv::Point2d(300.4, 250.6), cv::Point2d(420.2, 330.8)};
  a.states = {PointState::tracking, PointState::lost};
  a.status = "point_lost: point 2 lost (not_found)";
  cv::Mat out;
  if (draw_frame(frame, a, out) != OverlayStatus::ok) return 1;
  const cv::Vec3b c = out.at<cv::Vec3b>(251, 300);
  std::printf("relalt::overlay: point 1 drawn in (%d, %d, %d)\n", c[0], c[1], c[2]);
  return c == cv::Vec3b(0, 255, 0) ? 0 : 1;
}
