// The overlay: the marks land on the pixels they stand for, crops are exact
// nearest-neighbour magnifications, the contact sheet puts each mark where its point is, and the
// video writer's files open with cv::VideoCapture (or fall back to PNGs) with every frame.
// Frames are a real aerial photo (Debian opencv-doc: aero1.jpg); randomness is seeded.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "relalt/overlay.hpp"

namespace relalt {
namespace {

namespace fs = std::filesystem;
const std::string kData = RELALT_OPENCV_DATA_DIR;

cv::Mat aero(cv::Size size = {640, 480}) {
  cv::Mat m = cv::imread(kData + "/aero1.jpg", cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(m.empty()) << "install Debian's opencv-doc: " << kData << "/aero1.jpg";
  return m(cv::Rect(0, 0, size.width, size.height)).clone();
}

cv::Vec3b bgr(const cv::Scalar& c) { return {uchar(c[0]), uchar(c[1]), uchar(c[2])}; }

cv::Vec3b at(const cv::Mat& img, const cv::Point2d& p) { return img.at<cv::Vec3b>(cvRound(p.y), cvRound(p.x)); }

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("relalt_test_overlay_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

FrameAnnotation sample_annotation() {
  FrameAnnotation a;
  a.frame = 7;
  a.time = 0.28;
  a.points = {cv::Point2d(300.3, 250.7), cv::Point2d(420.6, 330.2)};
  a.states = {PointState::tracking, PointState::lost};
  a.altitude = 12.3456;
  a.altitude_sigma = 0.0512;
  a.has_estimate = true;
  a.status = "ok";
  a.clicks = {cv::Point2d(292.0, 256.0), cv::Point2d(425.0, 320.0)};
  return a;
}

TEST(Overlay, MarksCarryTheirColourAtTheirPositions) {
  const cv::Mat grey = aero();
  const FrameAnnotation a = sample_annotation();
  cv::Mat out;
  ASSERT_EQ(draw_frame(grey, a, out), OverlayStatus::ok);
  ASSERT_EQ(out.type(), CV_8UC3);
  ASSERT_EQ(out.size(), grey.size());
  EXPECT_EQ(at(out, a.points[0]), bgr(overlay_colour::tracking));
  EXPECT_EQ(at(out, a.points[1]), bgr(overlay_colour::lost));
  EXPECT_EQ(at(out, a.clicks[0]), bgr(overlay_colour::click));
  EXPECT_EQ(at(out, a.clicks[1]), bgr(overlay_colour::click));
  // The circle around a tracked point is at its radius (8 px for 480 rows): a ring pixel, not the centre only.
  EXPECT_EQ(out.at<cv::Vec3b>(cvRound(a.points[0].y), cvRound(a.points[0].x + 8)), bgr(overlay_colour::tracking));
  // The segment runs between the points: its midpoint is cyan.
  EXPECT_EQ(at(out, (a.points[0] + a.points[1]) * 0.5), bgr(overlay_colour::segment));
  // Far from every mark and from the text box the frame is unchanged (grey → BGR).
  const cv::Vec3b far = out.at<cv::Vec3b>(400, 100);
  const uchar g = grey.at<uchar>(400, 100);
  EXPECT_EQ(far, cv::Vec3b(g, g, g));
}

TEST(Overlay, MovedPointsMoveTheMarks) {
  // A mark drawn at the wrong place would leave these pixels unpainted.
  const cv::Mat grey = aero();
  FrameAnnotation a = sample_annotation();
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> u(40, 600), v(140, 440);
  for (int k = 0; k < 20; ++k) {
    a.points = {cv::Point2d(u(rng), v(rng)), cv::Point2d(u(rng), v(rng))};
    a.clicks = {a.points[0] + cv::Point2d(11.3, -4.2), a.points[1] + cv::Point2d(-9.6, 7.1)};
    a.states = {PointState::reacquired, PointState::tracking};
    cv::Mat out;
    ASSERT_EQ(draw_frame(grey, a, out), OverlayStatus::ok);
    EXPECT_EQ(at(out, a.points[0]), bgr(overlay_colour::reacquired)) << k;
    EXPECT_EQ(at(out, a.points[1]), bgr(overlay_colour::tracking)) << k;
    EXPECT_EQ(at(out, a.clicks[0]), bgr(overlay_colour::click)) << k;
  }
}

TEST(Overlay, TextBoxMovesAwayFromThePoints) {
  const cv::Mat grey = aero();
  FrameAnnotation a = sample_annotation();
  a.points = {cv::Point2d(20, 20), cv::Point2d(60, 30)};
  a.clicks = {cv::Point2d(NAN, NAN), cv::Point2d(NAN, NAN)};
  cv::Mat out;
  ASSERT_EQ(draw_frame(grey, a, out), OverlayStatus::ok);
  EXPECT_EQ(at(out, a.points[0]), bgr(overlay_colour::tracking));
  EXPECT_EQ(at(out, a.points[1]), bgr(overlay_colour::lost));
  // The box went to the bottom-left corner: darkened there (35 %), the top-left untouched.
  const uchar g_bottom = grey.at<uchar>(grey.rows - 3, 2);
  EXPECT_LE(out.at<cv::Vec3b>(grey.rows - 3, 2)[0], g_bottom * 0.35 + 1);
  const uchar g_top = grey.at<uchar>(2, 2);
  EXPECT_EQ(out.at<cv::Vec3b>(2, 2), cv::Vec3b(g_top, g_top, g_top));
}

TEST(Overlay, NonFinitePointsAreNotDrawnAndBgrInputIsKept) {
  cv::Mat colour;
  cv::cvtColor(aero(), colour, cv::COLOR_GRAY2BGR);
  colour.forEach<cv::Vec3b>([](cv::Vec3b& p, const int*) { p[2] = uchar(255 - p[2]); });  // not grey
  FrameAnnotation a;  // never started: NaN points, no estimate
  a.points = {cv::Point2d(NAN, 3), cv::Point2d(INFINITY, 5)};
  a.status = "not_started: tracking has not started";
  cv::Mat out;
  ASSERT_EQ(draw_frame(colour, a, out), OverlayStatus::ok);
  // Only the text box changed anything.
  cv::Mat diff;
  cv::absdiff(out, colour, diff);
  cv::Mat changed;
  cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
  const cv::Rect bbox = cv::boundingRect(changed > 0);
  EXPECT_EQ(bbox.x, 0);
  EXPECT_LT(bbox.width, colour.cols);
  EXPECT_LT(bbox.height, colour.rows / 4);
}

TEST(Overlay, BadImagesAreAStatus) {
  cv::Mat out;
  const FrameAnnotation a = sample_annotation();
  EXPECT_EQ(draw_frame(cv::Mat(), a, out), OverlayStatus::empty_frame);
  EXPECT_EQ(draw_frame(cv::Mat(10, 10, CV_32F, cv::Scalar(0)), a, out), OverlayStatus::bad_frame_type);
  EXPECT_EQ(draw_frame(cv::Mat(10, 10, CV_8UC4, cv::Scalar(0)), a, out), OverlayStatus::bad_frame_type);
  EXPECT_EQ(zoom_crop(cv::Mat(), {1, 1}, 3, 2, out), OverlayStatus::empty_frame);
  EXPECT_EQ(zoom_crop(aero(), {1, 1}, 0, 2, out), OverlayStatus::bad_argument);
  EXPECT_EQ(zoom_crop(aero(), {1, 1}, 3, 0, out), OverlayStatus::bad_argument);
  EXPECT_EQ(zoom_crop(aero(), {1, 1}, 3, 33, out), OverlayStatus::bad_argument);
  EXPECT_STREQ(to_string(OverlayStatus::frame_size_changed), "frame_size_changed");
}

// ---- crops --------------------------------------------------------------------------------------

TEST(Overlay, ZoomCropIsExactNearestNeighbour) {
  std::mt19937_64 rng(1616);
  cv::Mat grey(40, 50, CV_8UC1), colour(40, 50, CV_8UC3);
  cv::randu(grey, 0, 256);
  cv::randu(colour, cv::Scalar::all(0), cv::Scalar::all(256));
  for (const cv::Mat* src : {&grey, &colour}) {
    for (int trial = 0; trial < 30; ++trial) {
      // Centres inside and beyond the frame's edges, radius and zoom varied.
      const cv::Point2d c(std::uniform_real_distribution<double>(-6, 56)(rng),
                          std::uniform_real_distribution<double>(-6, 46)(rng));
      const int r = std::uniform_int_distribution<int>(1, 8)(rng);
      const int z = std::uniform_int_distribution<int>(1, 6)(rng);
      cv::Mat out;
      ASSERT_EQ(zoom_crop(*src, c, r, z, out), OverlayStatus::ok);
      ASSERT_EQ(out.size(), cv::Size((2 * r + 1) * z, (2 * r + 1) * z));
      ASSERT_EQ(out.type(), CV_8UC3);
      const int ox = static_cast<int>(std::round(c.x)) - r, oy = static_cast<int>(std::round(c.y)) - r;
      for (int y = 0; y < out.rows; ++y)
        for (int x = 0; x < out.cols; ++x) {
          const int sx = ox + x / z, sy = oy + y / z;  // the source pixel of this block
          cv::Vec3b want = bgr(overlay_colour::outside);
          if (sx >= 0 && sy >= 0 && sx < src->cols && sy < src->rows)
            want = src->channels() == 1 ? cv::Vec3b::all(src->at<uchar>(sy, sx)) : src->at<cv::Vec3b>(sy, sx);
          ASSERT_EQ(out.at<cv::Vec3b>(y, x), want) << "trial " << trial << " at " << x << "," << y;
        }
    }
  }
}

TEST(Overlay, CropPositionIsTheBlockCentre) {
  // Source pixel (sx, sy) is the block [(sx − ox)·z, (sx − ox)·z + z − 1]; its centre maps to
  // the block's centre, and half a pixel either way to the block's outer edges.
  const cv::Point2d centre(20.4, 10.6);
  const int r = 5, z = 4;
  const cv::Point2d q = crop_position({22.0, 9.0}, centre, r, z);  // ox = 15, oy = 6
  EXPECT_DOUBLE_EQ(q.x, (22 - 15) * z + 1.5);
  EXPECT_DOUBLE_EQ(q.y, (9 - 6) * z + 1.5);
  const cv::Point2d lo = crop_position({21.5, 8.5}, centre, r, z);
  EXPECT_DOUBLE_EQ(lo.x, (22 - 15) * z - 0.5);  // the left edge of the block's first pixel
  EXPECT_DOUBLE_EQ(lo.y, (9 - 6) * z - 0.5);
}

TEST(Overlay, CropOfANonFiniteCentreIsAllOutside) {
  cv::Mat out;
  ASSERT_EQ(zoom_crop(aero(), {NAN, 5}, 4, 3, out), OverlayStatus::ok);
  cv::Mat mask;
  cv::inRange(out, overlay_colour::outside, overlay_colour::outside, mask);
  EXPECT_EQ(cv::countNonZero(mask), out.rows * out.cols);
}

// ---- contact sheet ------------------------------------------------------------------------------

TEST(Overlay, ContactSheetPutsEveryMarkOnItsPoint) {
  const cv::Mat base = aero();
  std::vector<cv::Mat> frames;
  std::vector<FrameAnnotation> ann;
  for (int k = 0; k < 5; ++k) {
    cv::Mat f;
    cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 3.0 * k, 0, 1, -2.0 * k);
    cv::warpAffine(base, f, M, base.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    FrameAnnotation a = sample_annotation();
    a.frame = 10 * k;
    a.points = {cv::Point2d(300.3 + 3 * k, 250.7 - 2 * k), cv::Point2d(420.6 + 3 * k, 330.2 - 2 * k)};
    a.states = {k == 2 ? PointState::lost : PointState::tracking, k == 3 ? PointState::reacquired : PointState::tracking};
    if (k > 0) a.clicks = {cv::Point2d(NAN, NAN), cv::Point2d(NAN, NAN)};
    frames.push_back(f);
    ann.push_back(a);
  }
  ContactSheetOptions o;
  o.columns = 3;
  cv::Mat sheet;
  ContactSheetLayout layout;
  ASSERT_EQ(contact_sheet(frames, ann, {"a note"}, o, sheet, &layout), OverlayStatus::ok);
  ASSERT_EQ(layout.crops.size(), frames.size());
  // Header: the first frame at 1:1 with its marks.
  EXPECT_DOUBLE_EQ(layout.header_scale, 1.0);
  const cv::Point2d h0(layout.header.x, layout.header.y);
  EXPECT_EQ(at(sheet, h0 + ann[0].points[0]), bgr(overlay_colour::tracking));
  EXPECT_EQ(at(sheet, h0 + ann[0].clicks[1]), bgr(overlay_colour::click));
  // A header pixel away from the marks is the frame's own pixel.
  EXPECT_EQ(sheet.at<cv::Vec3b>(layout.header.y + 460, layout.header.x + 600),
            cv::Vec3b::all(base.at<uchar>(460, 600)));
  const int side = (2 * o.crop_radius + 1) * o.zoom;
  for (std::size_t i = 0; i < frames.size(); ++i)
    for (std::size_t j = 0; j < 2; ++j) {
      const cv::Rect& rc = layout.crops[i][j];
      ASSERT_EQ(rc.size(), cv::Size(side, side));
      const cv::Point2d p = ann[i].points[j];
      const cv::Point2d tl(rc.x, rc.y);
      EXPECT_EQ(at(sheet, tl + crop_position(p, p, o.crop_radius, o.zoom)), bgr(state_colour(ann[i].states[j])))
          << i << " " << j;
      // The crop's corner block is the frame's pixel there, magnified (nothing drawn on it).
      const int sx = cvRound(p.x) + o.crop_radius, sy = cvRound(p.y) + o.crop_radius;
      EXPECT_EQ(sheet.at<cv::Vec3b>(rc.y + side - 1, rc.x + side - 1), cv::Vec3b::all(frames[i].at<uchar>(sy, sx)));
      // The border around the crop has the state's colour.
      EXPECT_EQ(sheet.at<cv::Vec3b>(rc.y - 1, rc.x + side / 2), bgr(state_colour(ann[i].states[j])));
    }
  // The first panel shows the clicks too, 8 px and 10 px from the tracked points: inside the crop.
  const cv::Point2d p0 = ann[0].points[0];
  const cv::Point2d tl0(layout.crops[0][0].x, layout.crops[0][0].y);
  EXPECT_EQ(at(sheet, tl0 + crop_position(ann[0].clicks[0], p0, o.crop_radius, o.zoom)), bgr(overlay_colour::click));
}

TEST(Overlay, ContactSheetShrinksAWideFirstFrame) {
  cv::Mat wide;
  cv::resize(aero(), wide, cv::Size(1920, 1440), 0, 0, cv::INTER_LINEAR);
  FrameAnnotation a = sample_annotation();
  a.points = {cv::Point2d(900.2, 700.9), cv::Point2d(1500.5, 1000.1)};
  a.clicks = {cv::Point2d(910, 690), cv::Point2d(1490, 1010)};
  ContactSheetOptions o;
  o.max_header_width = 960;
  cv::Mat sheet;
  ContactSheetLayout layout;
  ASSERT_EQ(contact_sheet({wide}, {a}, {}, o, sheet, &layout), OverlayStatus::ok);
  EXPECT_DOUBLE_EQ(layout.header_scale, 0.5);
  EXPECT_EQ(layout.header.width, 960);
  const cv::Point2d h0(layout.header.x, layout.header.y);
  const auto shown = [&](const cv::Point2d& p) { return h0 + (p + cv::Point2d(0.5, 0.5)) * 0.5 - cv::Point2d(0.5, 0.5); };
  EXPECT_EQ(at(sheet, shown(a.points[0])), bgr(overlay_colour::tracking));
  EXPECT_EQ(at(sheet, shown(a.points[1])), bgr(overlay_colour::lost));
  EXPECT_EQ(at(sheet, shown(a.clicks[0])), bgr(overlay_colour::click));
}

TEST(Overlay, ContactSheetBadArguments) {
  const cv::Mat f = aero();
  const FrameAnnotation a = sample_annotation();
  cv::Mat out;
  EXPECT_EQ(contact_sheet({}, {}, {}, {}, out), OverlayStatus::bad_argument);
  EXPECT_EQ(contact_sheet({f, f}, {a}, {}, {}, out), OverlayStatus::bad_argument);
  EXPECT_EQ(contact_sheet({f, cv::Mat()}, {a, a}, {}, {}, out), OverlayStatus::empty_frame);
  EXPECT_EQ(contact_sheet({cv::Mat(4, 4, CV_16U)}, {a}, {}, {}, out), OverlayStatus::bad_frame_type);
  ContactSheetOptions o;
  o.zoom = 0;
  EXPECT_EQ(contact_sheet({f}, {a}, {}, o, out), OverlayStatus::bad_argument);
  EXPECT_STREQ(describe_overlay_options(o), "zoom must be in [1, 16]");
  o = {};
  o.columns = 65;
  EXPECT_STREQ(describe_overlay_options(o), "columns must be in [1, 64]");
  EXPECT_STREQ(describe_overlay_options(ContactSheetOptions{}), "");
}

// ---- status text ----------------------------------------------------------------------------------

TEST(Overlay, StatusTextSaysWhyThereIsNoEstimate) {
  PipelineResult r;
  r.status = PipelineStatus::point_lost;
  r.frame = 12;
  r.time = 0.5;
  r.points[0].state = PointState::tracking;
  r.points[0].cause = LossCause::none;
  r.points[0].position = {10.5, 20.25};
  r.points[1].state = PointState::lost;
  r.points[1].cause = LossCause::not_found;
  EXPECT_EQ(status_text(r), "point_lost: point 2 lost (not_found)");
  r.points[0].state = PointState::lost;
  r.points[0].cause = LossCause::left_frame;
  EXPECT_EQ(status_text(r), "point_lost: point 1 lost (left_frame), point 2 lost (not_found)");
  r.status = PipelineStatus::no_telemetry;
  r.telemetry_status = Status::telemetry_gap;
  EXPECT_EQ(status_text(r), "no_telemetry: telemetry_gap");
  r.status = PipelineStatus::estimate_failed;
  r.estimate_status = Status::ray_above_horizon;
  EXPECT_EQ(status_text(r), "estimate_failed: ray_above_horizon");
  r.status = PipelineStatus::inconsistent;
  r.chi2 = 31.25;
  r.dof = 4;
  EXPECT_EQ(status_text(r), "inconsistent: the known distances disagree (chi2 31.2, 4 dof)");
  r.n_pad_markers = 2;  // a pad's fit: its corners against its layout, not distances
  EXPECT_EQ(status_text(r), "inconsistent: the corners and the pad's layout disagree (chi2 31.2, 4 dof)");
  r.n_pad_markers = 0;
  {  // a pad: the annotation holds every found marker's corners, in pad order, skipping the others
    PipelineResult p = r;
    p.n_pad_markers = 3;
    for (int m = 0; m < 3; ++m)
      for (int k = 0; k < 4; ++k) p.pad_corners.corners[std::size_t(m)][std::size_t(k)] = Vec2(100.0 * m + k, 7.0 * k);
    p.pad_corners.found = {true, false, true};
    const FrameAnnotation pa = annotation(p);
    ASSERT_EQ(pa.n_points, 8);
    EXPECT_EQ(pa.outline, 4);
    EXPECT_EQ(pa.points[5], cv::Point2d(201.0, 7.0));
    p.pad_corners.found = {true, true, true};
    EXPECT_EQ(annotation(p).n_points, 12);
    EXPECT_EQ(annotation(p).points[11], cv::Point2d(203.0, 21.0));
  }
  r.status = PipelineStatus::ok;
  r.estimate_status = Status::ok;
  r.altitude = 3.5;
  EXPECT_EQ(status_text(r), "ok");
  const FrameAnnotation a = annotation(r);
  EXPECT_EQ(a.frame, 12);
  EXPECT_EQ(a.time, 0.5);
  EXPECT_EQ(a.points[0], cv::Point2d(10.5, 20.25));
  EXPECT_EQ(a.states[0], PointState::lost);
  EXPECT_EQ(a.altitude, 3.5);
  EXPECT_TRUE(a.has_estimate);
  EXPECT_EQ(a.status, "ok");
}

// ---- video writer ---------------------------------------------------------------------------------

std::vector<cv::Mat> annotated_frames(int n) {
  std::vector<cv::Mat> out;
  const cv::Mat base = aero();
  for (int k = 0; k < n; ++k) {
    FrameAnnotation a = sample_annotation();
    a.frame = k;
    a.points[0].x += 4 * k;
    cv::Mat img;
    EXPECT_EQ(draw_frame(base, a, img), OverlayStatus::ok);
    out.push_back(img);
  }
  return out;
}

TEST(Overlay, WriterVideoOpensWithVideoCaptureWithEveryFrame) {
  const fs::path d = temp_dir("video");
  const std::vector<cv::Mat> frames = annotated_frames(9);
  OverlayWriter w;
  ASSERT_EQ(w.open((d / "overlay").string(), 12.5, frames[0].size()), OverlayStatus::ok);
  // Debian's OpenCV has FFmpeg: the first codec of the chain opens.
  ASSERT_EQ(w.output(), OverlayOutput::video);
  EXPECT_EQ(w.codec(), "mp4v");
  EXPECT_EQ(w.path(), (d / "overlay.mp4").string());
  for (const cv::Mat& f : frames) ASSERT_EQ(w.write(f), OverlayStatus::ok);
  EXPECT_EQ(w.write(cv::Mat(10, 10, CV_8UC3)), OverlayStatus::frame_size_changed);
  EXPECT_EQ(w.write(cv::Mat()), OverlayStatus::empty_frame);
  EXPECT_EQ(w.frames(), 9);
  w.close();
  EXPECT_EQ(w.write(frames[0]), OverlayStatus::not_open);

  cv::VideoCapture cap(w.path());
  ASSERT_TRUE(cap.isOpened());
  EXPECT_NEAR(cap.get(cv::CAP_PROP_FPS), 12.5, 1e-6);
  int n = 0;
  cv::Mat f;
  while (cap.read(f)) {
    ASSERT_EQ(f.size(), frames[0].size());
    // Lossy, but close to what was written (the marks included: a wrong frame would differ more).
    EXPECT_LT(cv::norm(f, frames[static_cast<std::size_t>(n)], cv::NORM_L1) / f.total() / 3, 6.0) << n;
    ++n;
  }
  EXPECT_EQ(n, 9);
}

TEST(Overlay, WriterFallsBackAlongTheChainThenToPngs) {
  const fs::path d = temp_dir("fallback");
  const std::vector<cv::Mat> frames = annotated_frames(4);
  {
    OverlayWriter w;  // an unknown codec first: the next one is used
    OverlayWriterOptions o;
    o.codecs = {"ZZZZ", "MJPG"};
    ASSERT_EQ(w.open((d / "chain").string(), 10, frames[0].size(), o), OverlayStatus::ok);
    EXPECT_EQ(w.codec(), "MJPG");
    EXPECT_EQ(w.path(), (d / "chain.avi").string());
    for (const cv::Mat& f : frames) ASSERT_EQ(w.write(f), OverlayStatus::ok);
  }  // the destructor finishes the file
  cv::VideoCapture cap((d / "chain.avi").string());
  int n = 0;
  for (cv::Mat f; cap.read(f);) ++n;
  EXPECT_EQ(n, 4);

  OverlayWriter w;
  OverlayWriterOptions o;
  o.codecs = {"ZZZZ"};
  ASSERT_EQ(w.open((d / "overlay").string(), 10, frames[0].size(), o), OverlayStatus::ok);
  EXPECT_EQ(w.output(), OverlayOutput::png_folder);
  EXPECT_EQ(w.codec(), "png");
  for (const cv::Mat& f : frames) ASSERT_EQ(w.write(f), OverlayStatus::ok);
  cv::Mat grey;
  cv::cvtColor(frames[0], grey, cv::COLOR_BGR2GRAY);
  ASSERT_EQ(w.write(grey), OverlayStatus::ok);  // grey frames are written as BGR
  w.close();
  for (int k = 0; k < 4; ++k) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d.png", k);
    const cv::Mat back = cv::imread((d / "overlay" / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(back.empty()) << name;
    EXPECT_EQ(cv::norm(back, frames[static_cast<std::size_t>(k)], cv::NORM_INF), 0.0) << name;  // lossless
  }
  EXPECT_EQ(cv::imread((d / "overlay" / "000004.png").string(), cv::IMREAD_UNCHANGED).channels(), 3);
  EXPECT_FALSE(fs::exists(d / "overlay.avi"));  // no empty file left by the failed codec

  OverlayWriter none;
  o.png_fallback = false;
  EXPECT_EQ(none.open((d / "none").string(), 10, frames[0].size(), o), OverlayStatus::cannot_write);
  EXPECT_EQ(none.output(), OverlayOutput::none);
  EXPECT_EQ(none.write(frames[0]), OverlayStatus::not_open);
}

TEST(Overlay, WriterBadArguments) {
  const fs::path d = temp_dir("bad");
  OverlayWriter w;
  const std::string stem = (d / "x").string();
  EXPECT_EQ(w.open(stem, 0.0, {64, 48}), OverlayStatus::bad_argument);
  EXPECT_EQ(w.open(stem, NAN, {64, 48}), OverlayStatus::bad_argument);
  EXPECT_EQ(w.open(stem, INFINITY, {64, 48}), OverlayStatus::bad_argument);
  EXPECT_EQ(w.open(stem, 10.0, {0, 48}), OverlayStatus::bad_argument);
  EXPECT_EQ(w.open("", 10.0, {64, 48}), OverlayStatus::bad_argument);
  OverlayWriterOptions o;
  o.codecs = {"mp4"};
  EXPECT_EQ(w.open(stem, 10.0, {64, 48}, o), OverlayStatus::bad_argument);
  EXPECT_EQ(w.output(), OverlayOutput::none);
}

}  // namespace
}  // namespace relalt
