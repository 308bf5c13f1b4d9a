// markers.hpp: detection on real images (ViSP's AprilTag.pgm photo, 12 tags with published
// corners, and ViSP's AprilTag benchmark renders of three families), on markers rendered here with
// exact corners (cv::aruco::drawMarker warped by seeded homographies with cv::warpPerspective),
// on the simulator's marker target (corners vs the sim's truth, itself checked against
// cv::projectPoints), and bad input.
//
// The published corners (ground_truth_detection.txt, benchmark corners_*.txt) come from the
// AprilTag library, whose pixel centres are at +0.5 (AprilRobotics/apriltag issue #121): they are
// compared after −0.5 px in u and v, and in AprilTag's corner order (counter-clockwise in the
// image from the print's top-right: OpenCV corner k is published corner (1 − k) mod 4).
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>

#include "cv_oracle.hpp"
#include "eigen_gtest.hpp"
#include "relalt/markers.hpp"
#include "relalt/sim.hpp"
#include "apriltag_search.hpp"  // the library search itself (src/, internal)

using namespace relalt;

namespace {

const std::string kVisp = RELALT_VISP_DATA_DIR;
const std::string kPhoto = kVisp + "/AprilTag/AprilTag.pgm";
const std::string kBenchmark = kVisp + "/AprilTag/benchmark/640x480/";
const double kPi = 3.14159265358979323846;

using Corners = std::array<Vec2, 4>;

/// Published corners in relalt's convention: pixel centres at integers, OpenCV's order.
Corners from_apriltag(const std::array<Vec2, 4>& p) {
  Corners c;
  for (int k = 0; k < 4; ++k) c[std::size_t(k)] = p[std::size_t((5 - k) % 4)] - Vec2(0.5, 0.5);
  return c;
}

/// The photo's published corners per id (the file gives "36h11_id:_8" then four "v u" lines).
std::map<int, Corners> photo_corners() {
  std::ifstream f(kVisp + "/AprilTag/ground_truth_detection.txt");
  std::map<int, Corners> out;
  std::string tag;
  std::array<Vec2, 4> p;
  while (f >> tag) {
    for (Vec2& q : p) f >> q.y() >> q.x();
    out[std::stoi(tag.substr(tag.rfind('_') + 1))] = from_apriltag(p);
  }
  return out;
}

/// A benchmark family's published corners per id (lines "id u0 v0 u1 v1 u2 v2 u3 v3").
std::map<int, Corners> benchmark_corners(const std::string& family) {
  std::ifstream f(kBenchmark + "corners_tag" + family + ".txt");
  std::map<int, Corners> out;
  int id = 0;
  std::array<Vec2, 4> p;
  while (f >> id) {
    for (Vec2& q : p) f >> q.x() >> q.y();
    out[id] = from_apriltag(p);
  }
  return out;
}

/// Mean and max of corner errors [px], and their mean signed offset (a translation).
struct ErrorStats {
  int n = 0;
  double sum = 0, max = 0;
  Vec2 offset_sum = Vec2::Zero();
  void add(double e) {
    ++n;
    sum += e;
    max = std::max(max, e);
  }
  void add(const Corners& a, const Corners& b, const Vec2& shift = Vec2::Zero()) {
    for (std::size_t k = 0; k < 4; ++k) {
      add((a[k] + shift - b[k]).norm());
      offset_sum += a[k] + shift - b[k];
    }
  }
  void merge(const ErrorStats& o) {
    n += o.n;
    sum += o.sum;
    max = std::max(max, o.max);
    offset_sum += o.offset_sum;
  }
  double mean() const { return n ? sum / n : std::numeric_limits<double>::quiet_NaN(); }
  Vec2 offset() const { return offset_sum / std::max(n, 1); }
};

/// Errors of every detected marker against `truth` (an id missing from `truth` is a failure).
ErrorStats compare(const MarkerDetection& d, const std::map<int, Corners>& truth, const Vec2& shift = Vec2::Zero()) {
  ErrorStats s;
  for (const Marker& m : d.markers) {
    const auto it = truth.find(m.id);
    EXPECT_NE(it, truth.end()) << "id " << m.id << " is not in the image";
    if (it != truth.end()) s.add(m.corners, it->second, shift);
  }
  return s;
}

const cv::Mat& photo() {
  static const cv::Mat img = cv::imread(kPhoto, cv::IMREAD_UNCHANGED);
  EXPECT_FALSE(img.empty()) << "install Debian's visp-images-data: " << kPhoto;
  return img;
}

/// The default detection of the photo, made once (the apriltag pass costs ~70 ms).
const MarkerDetection& photo_detection() {
  static const MarkerDetection d = detect_markers(photo(), "apriltag_36h11");
  return d;
}

// ---- markers rendered with exact corners -------------------------------------------------

struct Rendered {
  cv::Mat image;
  int id = 0;
  double side = 0;  ///< nominal side [px]
  Corners corners;  ///< exact, OpenCV's order
};

/// Marker `id` of OpenCV's dictionary `dict` (drawn by cv::aruco, not by relalt) on a white
/// quiet zone, seen at a seeded pose: in-plane angle in [0, 2π), tilt up to 50° (perspective of a
/// camera 3 sides away), about `side` px a side, then Gaussian blur and noise. The texture is
/// warped 4× supersampled and box-filtered down (a sensor's pixel integrates), so the exact
/// corners are H × the texture's.
Rendered render_marker(cv::aruco::PREDEFINED_DICTIONARY_NAME dict, int id, double side, cv::RNG& rng,
                       double blur = 0.8, double noise = 2.0) {
  const cv::Ptr<cv::aruco::Dictionary> d = cv::aruco::getPredefinedDictionary(dict);
  const int cells = d->markerSize + 2, k = 16, q = 2 * k;  // 16 texture px per cell, 2-cell quiet zone
  cv::Mat mk, tex(cells * k + 2 * q, cells * k + 2 * q, CV_8U, cv::Scalar(255));
  d->drawMarker(id, cells * k, mk, 1);
  mk.copyTo(tex(cv::Rect(q, q, cells * k, cells * k)));
  tex.convertTo(tex, CV_8U, 215.0 / 255.0, 20.0);  // black 20, white 235
  const float a = float(q) - 0.5f, b = float(q + cells * k) - 0.5f;  // outer edges of the border
  const std::vector<cv::Point2f> src{{a, a}, {b, a}, {b, b}, {a, b}};  // print TL, TR, BR, BL

  const double angle = rng.uniform(0.0, 2 * kPi), tilt = rng.uniform(0.0, 50 * kPi / 180);
  const double dir = rng.uniform(0.0, 2 * kPi);
  cv::Matx33d Rt, Rz;
  cv::Rodrigues(cv::Vec3d(std::cos(dir), std::sin(dir), 0.0) * tilt, Rt);
  cv::Rodrigues(cv::Vec3d(0.0, 0.0, angle), Rz);
  const cv::Matx33d R = Rt * Rz;
  const int W = int(1.6 * side) + 32;
  const double f = 3.0 * side, cu = 0.5 * W + rng.uniform(-1.0, 1.0), cv_ = 0.5 * W + rng.uniform(-1.0, 1.0);
  Rendered r;
  r.id = id;
  r.side = side;
  std::vector<cv::Point2f> dst;
  for (int i = 0; i < 4; ++i) {
    const cv::Vec3d X = R * cv::Vec3d(i == 1 || i == 2 ? 0.5 : -0.5, i >= 2 ? 0.5 : -0.5, 0.0);
    const double z = 3.0 + X[2];
    r.corners[std::size_t(i)] = Vec2(cu + f * X[0] / z, cv_ + f * X[1] / z);
    dst.emplace_back(float(r.corners[std::size_t(i)].x()), float(r.corners[std::size_t(i)].y()));
  }
  // The float round trip of getPerspectiveTransform: the truth is what H maps the corners to.
  const cv::Matx33d H = cv::getPerspectiveTransform(src, dst);
  for (int i = 0; i < 4; ++i) {
    const cv::Vec3d p = H * cv::Vec3d(src[std::size_t(i)].x, src[std::size_t(i)].y, 1.0);
    r.corners[std::size_t(i)] = Vec2(p[0] / p[2], p[1] / p[2]);
  }
  constexpr int S = 4;  // output pixel (x, y) is the mean of hi-res pixels S·x .. S·x + S − 1
  const cv::Matx33d up(S, 0, 0.5 * (S - 1), 0, S, 0.5 * (S - 1), 0, 0, 1);
  cv::Mat hi;
  cv::warpPerspective(tex, hi, up * H, cv::Size(W * S, W * S), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      cv::Scalar(235));
  cv::resize(hi, r.image, cv::Size(W, W), 0, 0, cv::INTER_AREA);
  if (blur > 0) cv::GaussianBlur(r.image, r.image, cv::Size(0, 0), blur);
  if (noise > 0) {
    cv::Mat n(r.image.size(), CV_32F), img;
    rng.fill(n, cv::RNG::NORMAL, 0.0, noise);
    r.image.convertTo(img, CV_32F);
    img += n;
    img.convertTo(r.image, CV_8U);
  }
  return r;
}

const std::vector<double> kSizes{10, 14, 20, 28, 40, 60, 90, 140, 200};
constexpr int kPoses = 3;

/// The rendered set of the accuracy tests: apriltag_36h11 (the photo's family), kPoses seeded
/// poses per size, ids varying; built once.
const std::vector<Rendered>& rendered_set() {
  static const std::vector<Rendered> set = [] {
    std::vector<Rendered> v;
    cv::RNG rng(20251);
    for (double side : kSizes)
      for (int i = 0; i < kPoses; ++i)
        v.push_back(render_marker(cv::aruco::DICT_APRILTAG_36h11, int(v.size() % 587), side, rng));
    return v;
  }();
  return set;
}

MarkerOptions with(CornerRefinement method) {
  MarkerOptions o;
  o.refinement = method;
  o.contour_fallback = false;
  return o;
}

/// What the figures compare: each method alone, and the default (apriltag, contour fallback).
enum Method { kNone, kSubpix, kContour, kApriltag, kDefault, kMethods };
const char* const kMethodNames[kMethods] = {"none", "subpix", "contour", "apriltag", "default"};

MarkerOptions options_of(int m) { return m == kDefault ? MarkerOptions{} : with(static_cast<CornerRefinement>(m)); }

/// Rendered marker `i` detected by method `m`, each made once (per process: ctest runs each test
/// case alone, so a test computes only the methods it reads).
const MarkerDetection& rendered_detection(std::size_t i, int m) {
  static std::vector<std::array<std::unique_ptr<MarkerDetection>, kMethods>> cache(rendered_set().size());
  auto& slot = cache.at(i)[std::size_t(m)];
  if (!slot) slot = std::make_unique<MarkerDetection>(detect_markers(rendered_set()[i].image, "apriltag_36h11", options_of(m)));
  return *slot;
}

/// The rendered marker found with its id (and nothing else): its error added, true.
bool found_rendered(const Rendered& r, const MarkerDetection& d, ErrorStats& s, const Vec2& shift = Vec2::Zero()) {
  if (d.status != Status::ok) return false;
  EXPECT_EQ(d.markers.size(), 1u) << "side " << r.side;
  const Marker* m = d.find(r.id);
  EXPECT_NE(m, nullptr) << "side " << r.side << ": found id " << d.markers[0].id << " instead of " << r.id;
  if (m == nullptr) return false;
  s.add(m->corners, r.corners, shift);
  return true;
}

}  // namespace

// ---- real images -----------------------------------------------------------------------------

TEST(MarkersRealPhoto, EveryTagIsFoundWithItsIdAndThePublishedCorners) {
  const cv::Mat img = photo();
  ASSERT_EQ(img.type(), CV_8UC1);
  const std::map<int, Corners> truth = photo_corners();
  ASSERT_EQ(truth.size(), 12u);
  const MarkerDetection& d = photo_detection();
  ASSERT_EQ(d.status, Status::ok) << d.message;
  EXPECT_TRUE(d.message.empty());
  ASSERT_EQ(d.markers.size(), 12u);
  for (const auto& [id, c] : truth) {
    const Marker* m = d.find(id);
    ASSERT_NE(m, nullptr) << "tag " << id << " not found";
    EXPECT_EQ(m->refinement, CornerRefinement::apriltag);
    EXPECT_EQ(m->id, id);
  }
  // Measured: mean 0.166 px, max 0.386 px (MarkerFigures prints them).
  const ErrorStats s = compare(d, truth);
  EXPECT_EQ(s.n, 48);
  EXPECT_LT(s.mean(), 0.25);
  EXPECT_LT(s.max, 0.5);
  // Sorted by id.
  for (std::size_t i = 1; i < d.markers.size(); ++i) EXPECT_LT(d.markers[i - 1].id, d.markers[i].id);
}

TEST(MarkersRealPhoto, BgrGivesTheGreyResultAndARegionItsOwnCoordinates) {
  const cv::Mat img = photo();
  cv::Mat bgr;
  cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  const MarkerDetection &a = photo_detection(), b = detect_markers(bgr, "apriltag_36h11");
  ASSERT_EQ(a.markers.size(), b.markers.size());
  for (std::size_t i = 0; i < a.markers.size(); ++i) {
    EXPECT_EQ(a.markers[i].id, b.markers[i].id);
    for (std::size_t k = 0; k < 4; ++k) EXPECT_EIGEN_NEAR(a.markers[i].corners[k], b.markers[i].corners[k], 1e-9);
  }
  // A region (a view into the photo, not continuous): corners relative to its top-left pixel.
  const cv::Rect roi(0, 60, 360, 330);
  const MarkerDetection r = detect_markers(img(roi), "apriltag_36h11");
  ASSERT_EQ(r.status, Status::ok) << r.message;
  int inside = 0;
  for (const Marker& m : r.markers) {
    const Marker* full = a.find(m.id);
    ASSERT_NE(full, nullptr);
    for (std::size_t k = 0; k < 4; ++k)
      EXPECT_LT((m.corners[k] + Vec2(roi.x, roi.y) - full->corners[k]).norm(), 0.05) << "tag " << m.id;
    ++inside;
  }
  EXPECT_GE(inside, 3);
}

TEST(MarkersRealPhoto, ViSPBenchmarkFamiliesAreFoundAtThePublishedCorners) {
  // ViSP's benchmark: five tags per family rendered by ViSP, corners published.
  const std::pair<const char*, const char*> families[] = {
      {"36_11", "apriltag_36h11"}, {"16_05", "apriltag_16h5"}, {"25_09", "apriltag_25h9"}};
  for (const auto& [file, dict] : families) {
    const cv::Mat img = cv::imread(kBenchmark + "tag" + file + "_640x480.png", cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << file;
    const std::map<int, Corners> truth = benchmark_corners(file);
    ASSERT_EQ(truth.size(), 5u) << file;
    const MarkerDetection d = detect_markers(img, dict);
    ASSERT_EQ(d.markers.size(), 5u) << dict << ": " << d.message;
    // Measured: mean 0.14–0.15 px, max 0.40 px for each family.
    const ErrorStats s = compare(d, truth);
    EXPECT_LT(s.mean(), 0.25) << dict;
    EXPECT_LT(s.max, 0.5) << dict;
  }
}

// ---- rendered markers, exact corners -----------------------------------------------------

TEST(MarkersRendered, CornerOrderIsClockwiseFromThePrintsTopLeft) {
  // Upright, a quarter turn, a half turn: corner 0 follows the print's top-left corner.
  const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Mat mk, img(200, 200, CV_8U, cv::Scalar(255));
  dict->drawMarker(7, 120, mk, 1);  // 6 cells of 20 px
  mk.copyTo(img(cv::Rect(40, 40, 120, 120)));
  const Vec2 tl(39.5, 39.5), tr(159.5, 39.5), br(159.5, 159.5), bl(39.5, 159.5);
  const std::array<Corners, 3> expected{{{tl, tr, br, bl}, {tr, br, bl, tl}, {br, bl, tl, tr}}};
  for (int turn = 0; turn < 3; ++turn) {
    cv::Mat view = img.clone();
    if (turn == 1) cv::rotate(img, view, cv::ROTATE_90_CLOCKWISE);
    if (turn == 2) cv::rotate(img, view, cv::ROTATE_180);
    const MarkerDetection d = detect_markers(view, "aruco_4x4_50");
    ASSERT_EQ(d.status, Status::ok) << d.message;
    const Marker* m = d.find(7);
    ASSERT_NE(m, nullptr);
    for (std::size_t k = 0; k < 4; ++k)
      EXPECT_LT((m->corners[k] - expected[std::size_t(turn)][k]).norm(), 0.2) << "turn " << turn << " corner " << k;
    EXPECT_NEAR(m->side(), 120.0, 0.2);
  }
}

TEST(MarkersRendered, DefaultCornersAreSubPixelAtManyPosesAndSizes) {
  // apriltag_36h11 at seeded poses (tilt <= 50°), blur σ 0.8 px, noise σ 2: the default finds
  // every marker from 28 px a side (measured mean/max error per size printed).
  std::map<double, std::pair<int, ErrorStats>> by_size;
  for (std::size_t i = 0; i < rendered_set().size(); ++i) {
    const Rendered& r = rendered_set()[i];
    auto& [found, s] = by_size[r.side];
    found += found_rendered(r, rendered_detection(i, kDefault), s);
  }
  ErrorStats large;
  for (const auto& [side, fs] : by_size) {
    const auto& [found, s] = fs;
    std::printf("[markers] default, side %5.0f px: found %d/%d, corner error mean %.3f max %.3f px\n", side, found,
                kPoses, s.mean(), s.max);
    if (side >= 28) {
      EXPECT_EQ(found, kPoses) << "side " << side;
      large.merge(s);
    } else if (found > 0) {
      EXPECT_LT(s.max, 1.0) << "side " << side;
    }
  }
  EXPECT_LT(large.mean(), 0.15);
  EXPECT_LT(large.max, 0.6);
}

TEST(MarkersRendered, TheContourPassFindsSmallMarkersTheApriltagPassMisses) {
  // 18–24 px a side, sharp (blur σ 0.5, noise σ 1): apriltag alone finds few, the default more,
  // each from the contour pass, within a pixel.
  cv::RNG rng(77);
  int april = 0, fallback = 0;
  ErrorStats s;
  for (int i = 0; i < 12; ++i) {
    const Rendered r = render_marker(cv::aruco::DICT_APRILTAG_36h11, i, 18.0 + i / 2, rng, 0.5, 1.0);
    const MarkerDetection a = detect_markers(r.image, "apriltag_36h11", with(CornerRefinement::apriltag));
    const MarkerDetection d = detect_markers(r.image, "apriltag_36h11");
    april += a.status == Status::ok;
    if (a.status == Status::ok || d.status != Status::ok) continue;
    ASSERT_NE(d.find(i), nullptr);
    EXPECT_EQ(d.find(i)->refinement, CornerRefinement::contour);
    s.add(d.find(i)->corners, r.corners);
    ++fallback;
  }
  std::printf("[markers] 18-24 px: apriltag found %d/12, the contour pass %d more, error mean %.3f max %.3f px\n",
              april, fallback, s.mean(), s.max);
  EXPECT_GE(fallback, 3);
  EXPECT_LT(s.max, 1.0);
}

TEST(MarkersRendered, EveryDictionaryByNameIsOpenCVsAndFindsAMarker) {
  // The name table against OpenCV's own enum (not relalt's table) and its size.
  struct Expected {
    const char* name;
    cv::aruco::PREDEFINED_DICTIONARY_NAME dict;
    int size, cells;
  };
  const Expected all[] = {
      {"aruco_4x4_50", cv::aruco::DICT_4X4_50, 50, 6},          {"aruco_4x4_100", cv::aruco::DICT_4X4_100, 100, 6},
      {"aruco_4x4_250", cv::aruco::DICT_4X4_250, 250, 6},       {"aruco_4x4_1000", cv::aruco::DICT_4X4_1000, 1000, 6},
      {"aruco_5x5_50", cv::aruco::DICT_5X5_50, 50, 7},          {"aruco_5x5_100", cv::aruco::DICT_5X5_100, 100, 7},
      {"aruco_5x5_250", cv::aruco::DICT_5X5_250, 250, 7},       {"aruco_5x5_1000", cv::aruco::DICT_5X5_1000, 1000, 7},
      {"aruco_6x6_50", cv::aruco::DICT_6X6_50, 50, 8},          {"aruco_6x6_100", cv::aruco::DICT_6X6_100, 100, 8},
      {"aruco_6x6_250", cv::aruco::DICT_6X6_250, 250, 8},       {"aruco_6x6_1000", cv::aruco::DICT_6X6_1000, 1000, 8},
      {"aruco_7x7_50", cv::aruco::DICT_7X7_50, 50, 9},          {"aruco_7x7_100", cv::aruco::DICT_7X7_100, 100, 9},
      {"aruco_7x7_250", cv::aruco::DICT_7X7_250, 250, 9},       {"aruco_7x7_1000", cv::aruco::DICT_7X7_1000, 1000, 9},
      {"aruco_original", cv::aruco::DICT_ARUCO_ORIGINAL, 1024, 7}, {"apriltag_16h5", cv::aruco::DICT_APRILTAG_16h5, 30, 6},
      {"apriltag_25h9", cv::aruco::DICT_APRILTAG_25h9, 35, 7},  {"apriltag_36h10", cv::aruco::DICT_APRILTAG_36h10, 2320, 8},
      {"apriltag_36h11", cv::aruco::DICT_APRILTAG_36h11, 587, 8},
  };
  ASSERT_EQ(marker_dictionaries().size(), std::size(all));
  cv::RNG rng(11);
  for (const Expected& e : all) {
    EXPECT_EQ(marker_dictionary_size(e.name), e.size) << e.name;
    cv::Mat bits;
    ASSERT_EQ(marker_bitmap(e.name, e.size - 1, bits), Status::ok) << e.name;
    EXPECT_EQ(bits.rows, e.cells) << e.name;
    EXPECT_EQ(bits.cols, e.cells) << e.name;
    // The bitmap is OpenCV's marker, one pixel per cell, 0/1.
    cv::Mat ref;
    cv::aruco::getPredefinedDictionary(e.dict)->drawMarker(e.size - 1, e.cells, ref, 1);
    EXPECT_EQ(cv::norm(bits * 255, ref, cv::NORM_INF), 0.0) << e.name;
    // The last id whose cells are not symmetric under a turn (aruco_original has symmetric ones,
    // whose corner order no detector can know).
    int id = e.size - 1;
    for (;; --id) {
      ASSERT_EQ(marker_bitmap(e.name, id, bits), Status::ok);
      cv::Mat r90, r180;
      cv::rotate(bits, r90, cv::ROTATE_90_CLOCKWISE);
      cv::rotate(bits, r180, cv::ROTATE_180);
      if (cv::norm(bits, r90, cv::NORM_INF) > 0 && cv::norm(bits, r180, cv::NORM_INF) > 0) break;
    }
    const Rendered r = render_marker(e.dict, id, 60, rng);
    const MarkerDetection d = detect_markers(r.image, e.name);
    ASSERT_EQ(d.status, Status::ok) << e.name << ": " << d.message;
    const Marker* m = d.find(id);
    ASSERT_NE(m, nullptr) << e.name;
    ErrorStats s;
    s.add(m->corners, r.corners);
    EXPECT_LT(s.max, 0.6) << e.name;
  }
  // OpenCV's spelling and any case.
  EXPECT_EQ(marker_dictionary_size("DICT_APRILTAG_36h11"), 587);
  EXPECT_EQ(marker_dictionary_size("DICT_4X4_50"), 50);
  EXPECT_EQ(marker_dictionary_size("AprilTag_16H5"), 30);
  EXPECT_EQ(marker_dictionary_size("4x4_50"), 50);
}

// ---- the refinement methods compared (the figures of markers.hpp and docs/markers.md) ---------

TEST(MarkerFigures, RefinementMethodsOnThePhotoAndRenderedMarkers) {
  // Prints the table; asserts that apriltag (shifted to the pixel convention) is the most accurate
  // method on the real photo and on the rendered markers it finds, and that the shift is why.
  const cv::Mat& img = photo();
  const std::map<int, Corners> truth = photo_corners();
  std::printf("[markers] corner error [px] mean / max; photo: AprilTag.pgm vs the published corners; rendered: "
              "apriltag_36h11, %d poses per side, blur 0.8 px, noise 2\n", kPoses);
  std::printf("[markers] %-15s %8s  %-14s  %-16s found per side [px]:", "method", "photo", "photo", "rendered >= 28 px");
  for (double side : kSizes) std::printf(" %3.0f", side);
  std::printf("\n");
  ErrorStats photo_err[kMethods + 1], rendered_err[kMethods + 1];
  for (int m = 0; m <= kMethods; ++m) {
    if (m == kDefault) continue;  // = apriltag where apriltag finds the marker (MarkersRendered tests)
    const bool raw = m == kMethods;  // apriltag without the −0.5 px shift: OpenCV's own output
    const int method = raw ? kApriltag : m;
    const Vec2 shift = raw ? Vec2(0.5, 0.5) : Vec2::Zero();
    cv::TickMeter tm;
    tm.start();
    const MarkerDetection d = detect_markers(img, "apriltag_36h11", options_of(method));
    tm.stop();
    EXPECT_EQ(d.markers.size(), 12u) << kMethodNames[method];
    photo_err[m] = compare(d, truth, shift);
    std::map<double, int> found;
    for (std::size_t i = 0; i < rendered_set().size(); ++i) {
      const Rendered& r = rendered_set()[i];
      ErrorStats s;
      const bool ok = found_rendered(r, rendered_detection(i, method), s, shift);
      found[r.side] += ok;
      if (ok && r.side >= 28) rendered_err[m].merge(s);
    }
    std::printf("[markers] %-15s %5.0f ms  %.3f / %.3f   %.3f / %.3f     ", raw ? "apriltag (raw)" : kMethodNames[m],
                tm.getTimeMilli(), photo_err[m].mean(), photo_err[m].max, rendered_err[m].mean(), rendered_err[m].max);
    for (double side : kSizes) std::printf(" %d/%d", found[side], kPoses);
    std::printf("   mean offset (du, dv): photo (%+.2f, %+.2f), rendered (%+.2f, %+.2f)\n", photo_err[m].offset().x(),
                photo_err[m].offset().y(), rendered_err[m].offset().x(), rendered_err[m].offset().y());
  }
  for (int m : {kNone, kSubpix, kContour, kMethods}) {
    EXPECT_LT(photo_err[kApriltag].mean(), photo_err[m].mean()) << m;
    EXPECT_LT(rendered_err[kApriltag].mean(), rendered_err[m].mean()) << m;
  }
  EXPECT_GT(photo_err[kMethods].mean(), 0.4);  // without the shift apriltag is no better than contour
}

// ---- the simulator's marker target -------------------------------------------------------

namespace {

sim::Scenario marker_scenario(const std::string& preset, int id, double side, int frames) {
  sim::Scenario s = sim::scenario(preset, frames, 3);
  s.ground.tile = 512;  // the procedural ground (paper presets) builds in milliseconds
  cv::Mat bits;
  EXPECT_EQ(marker_bitmap("apriltag_36h11", id, bits), Status::ok);
  sim::set_marker_target(s, bits, side);
  return s;
}

/// paper-moving with a 125 mm apriltag_36h11 id 42, made once.
const sim::Simulator& paper_marker_sim() {
  static const sim::Simulator s(marker_scenario("paper-moving", 42, 0.125, 30));
  return s;
}

}  // namespace

TEST(MarkersSim, TruthCornersAreASquareWhosePixelsAreProjectPoints) {
  const sim::Simulator& s = paper_marker_sim();
  const sim::Scenario& sc = s.scenario();
  for (int k = 0; k < s.size(); k += 7) {
    const sim::Truth t = s.truth(k);
    // Points 0 and 1 are corners 0 and 1; the four corners a square of side l in the target plane.
    EXPECT_EIGEN_NEAR(t.corners_ned.topRows<2>(), t.points_ned, 0.0);
    EXPECT_EIGEN_NEAR(t.corner_pixels.topRows<2>(), t.pixels, 0.0);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR((t.corners_ned.row((i + 1) % 4) - t.corners_ned.row(i)).norm(), 0.125, 1e-12);
      EXPECT_NEAR(t.corners_ned(i, 2), sc.target_down(), 1e-12);
      const Vec2 oracle = test::cv_project(sc.camera.intrinsics, t.C_cv, t.camera_ned, t.corners_ned.row(i).transpose());
      EXPECT_EIGEN_NEAR(t.corner_pixels.row(i).transpose(), oracle, 1e-9);
    }
    // Clockwise seen from above (north → east): the print is not mirrored. With heading f, the
    // print lies to its left: corner 3 − corner 0 = l · (f.y, −f.x).
    const Vec3 f(std::cos(t.target_heading), std::sin(t.target_heading), 0.0);
    EXPECT_EIGEN_NEAR((t.corners_ned.row(3) - t.corners_ned.row(0)).transpose(), Vec3(0.125 * f.y(), -0.125 * f.x(), 0.0),
                      1e-12);
    EXPECT_TRUE(t.corners_visible);
  }
  // Other styles have no corners.
  sim::Scenario checker = sim::scenario("paper-stationary", 2, 1);
  checker.ground.tile = 256;
  const sim::Truth c = sim::Simulator(checker).truth(0);
  EXPECT_FALSE(c.corner_pixels.allFinite());
  EXPECT_FALSE(c.corners_visible);
}

TEST(MarkersSim, DetectorFindsTheSimsMarkerAtItsTruthCorners) {
  // paper-moving (the preset's blur 0.7 px and noise σ 2): the 125 mm tag at 1.0–1.6 m is
  // ~45–70 px a side; uav: a 1.5 m pad at ~50 m (~50 px) in a 1920×1080 frame with the preset's
  // motion blur, drift, noise and JPEG, detected in a 400 px window around it (the full frame
  // costs ~0.5 s here). Measured (printed): paper mean ~0.1–0.17 px, max 0.46 px (over all 30
  // frames: mean 0.10, max 0.46); uav mean 0.12, max 0.25 px.
  ErrorStats paper;
  const sim::Simulator& s = paper_marker_sim();
  for (int k = 0; k < s.size(); k += 10) {
    const sim::Frame f = s.render(k);
    ASSERT_TRUE(f.truth.corners_visible) << "frame " << k;
    const MarkerDetection d = detect_markers(f.image, "apriltag_36h11");
    ASSERT_EQ(d.status, Status::ok) << "frame " << k << ": " << d.message;
    const Marker* m = d.find(42);
    ASSERT_NE(m, nullptr) << "frame " << k;
    for (std::size_t i = 0; i < 4; ++i) paper.add((m->corners[i] - f.truth.corner_pixels.row(int(i)).transpose()).norm());
  }
  std::printf("[markers] sim paper-moving: %d corners, error mean %.3f max %.3f px\n", paper.n, paper.mean(), paper.max);
  EXPECT_LT(paper.mean(), 0.25);
  EXPECT_LT(paper.max, 0.6);

  const sim::Simulator uav(marker_scenario("uav", 7, 1.5, 1));
  const sim::Frame f = uav.render(0);
  ASSERT_TRUE(f.truth.corners_visible);
  const Vec2 mid = f.truth.corner_pixels.colwise().mean().transpose();
  const cv::Rect win = cv::Rect(int(mid.x()) - 200, int(mid.y()) - 200, 400, 400) & cv::Rect(0, 0, f.image.cols, f.image.rows);
  const MarkerDetection d = detect_markers(f.image(win), "apriltag_36h11");
  ASSERT_EQ(d.status, Status::ok) << d.message;
  const Marker* m = d.find(7);
  ASSERT_NE(m, nullptr);
  ErrorStats e;
  for (std::size_t i = 0; i < 4; ++i)
    e.add((m->corners[i] + Vec2(win.x, win.y) - f.truth.corner_pixels.row(int(i)).transpose()).norm());
  std::printf("[markers] sim uav: side %.1f px, error mean %.3f max %.3f px\n", m->side(), e.mean(), e.max);
  EXPECT_LT(e.max, 0.6);
}

TEST(MarkersSim, BadMarkerCellsAreNamed) {
  sim::Scenario s = sim::scenario("paper-stationary", 2, 0);
  s.target.style = sim::TargetStyle::marker;
  auto message = [&] {
    try {
      sim::validate(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message().find("target.marker_bits must be given"), std::string::npos);
  s.target.marker_bits = cv::Mat(8, 7, CV_8U, cv::Scalar(0));
  EXPECT_NE(message().find("square CV_8UC1"), std::string::npos);
  s.target.marker_bits = cv::Mat(8, 8, CV_16U, cv::Scalar(0));
  EXPECT_NE(message().find("square CV_8UC1"), std::string::npos);
  s.target.marker_bits = cv::Mat(8, 8, CV_8U, cv::Scalar(255));
  EXPECT_NE(message().find("only 0 (black) and 1 (white)"), std::string::npos);
  s.target.marker_bits = cv::Mat(8, 8, CV_8U, cv::Scalar(1));
  EXPECT_EQ(message(), "");
  EXPECT_THROW(sim::set_marker_target(s, s.target.marker_bits, 0.0), std::invalid_argument);
  EXPECT_THROW(sim::set_marker_target(s, cv::Mat(), 0.1), std::invalid_argument);
}

// ---- bad input ---------------------------------------------------------------------------------

TEST(MarkersBadInput, UnknownDictionaryIsNamedWithTheKnownOnes) {
  const cv::Mat img(64, 64, CV_8U, cv::Scalar(128));
  const MarkerDetection d = detect_markers(img, "apriltag_36h12");
  EXPECT_EQ(d.status, Status::unknown_dictionary);
  EXPECT_NE(d.message.find("'apriltag_36h12'"), std::string::npos);
  EXPECT_NE(d.message.find("apriltag_36h11"), std::string::npos);
  EXPECT_TRUE(d.markers.empty());
  cv::Mat bits(3, 3, CV_8U);
  EXPECT_EQ(marker_bitmap("", 0, bits), Status::unknown_dictionary);
  EXPECT_TRUE(bits.empty());
  EXPECT_EQ(marker_dictionary_size("dict_"), 0);
}

TEST(MarkersBadInput, EmptyFramesAndOddTypesAreAStatusNotACrash) {
  EXPECT_EQ(detect_markers(cv::Mat(), "aruco_4x4_50").status, Status::non_finite_input);
  EXPECT_EQ(detect_markers(cv::Mat(), "aruco_4x4_50").message, "frame is empty");
  for (int type : {CV_16UC1, CV_32FC1, CV_8UC2, CV_8UC4, CV_8SC1, CV_64FC3}) {
    const MarkerDetection d = detect_markers(cv::Mat(32, 32, type, cv::Scalar::all(0)), "aruco_4x4_50");
    EXPECT_EQ(d.status, Status::non_finite_input) << cv::typeToString(type);
    EXPECT_NE(d.message.find(cv::typeToString(type)), std::string::npos) << d.message;
  }
}

TEST(MarkersBadInput, TinyFramesAndFramesWithoutAMarkerAreMarkerNotFound) {
  cv::RNG rng(5);
  for (const cv::Size& size : {cv::Size(1, 1), cv::Size(3, 3), cv::Size(7, 5), cv::Size(1, 500), cv::Size(500, 1)}) {
    cv::Mat img(size, CV_8U);
    rng.fill(img, cv::RNG::UNIFORM, 0, 256);
    for (CornerRefinement m : {CornerRefinement::none, CornerRefinement::subpix, CornerRefinement::contour,
                               CornerRefinement::apriltag}) {
      const MarkerDetection d = detect_markers(img, "apriltag_36h11", with(m));
      EXPECT_EQ(d.status, Status::marker_not_found) << size << " " << to_string(m);
      EXPECT_TRUE(d.markers.empty());
    }
  }
  // A real photograph with no marker: the ViSP cube (calibrated sequence), and a uniform frame.
  const cv::Mat cube = cv::imread(kVisp + "/mbt/cube/image0000.pgm", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(cube.empty());
  for (const cv::Mat& img : {cube, cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 120, 200))}) {
    const MarkerDetection d = detect_markers(img, "apriltag_36h11");
    EXPECT_EQ(d.status, Status::marker_not_found);
    EXPECT_EQ(d.message, "no apriltag_36h11 marker in the frame");
  }
}

TEST(MarkersBadInput, AnIdThatIsNotInTheFrameIsNotFound) {
  const MarkerDetection& d = photo_detection();
  ASSERT_EQ(d.status, Status::ok);
  EXPECT_EQ(d.find(3), nullptr);   // the photo has ids 8–19
  EXPECT_EQ(d.find(-1), nullptr);
  EXPECT_NE(d.find(19), nullptr);
  // The photo's tags are not in another dictionary.
  EXPECT_EQ(detect_markers(photo(), "aruco_4x4_50").status, Status::marker_not_found);
}

TEST(MarkersBadInput, OptionsOutOfRangeAreNamed) {
  const cv::Mat img(64, 64, CV_8U, cv::Scalar(128));
  MarkerOptions o;
  EXPECT_STREQ(describe_marker_options(o), "");
  o.subpix_window = 0;
  EXPECT_EQ(detect_markers(img, "aruco_4x4_50", o).status, Status::non_finite_input);
  EXPECT_NE(detect_markers(img, "aruco_4x4_50", o).message.find("subpix_window"), std::string::npos);
  o = MarkerOptions{};
  for (double v : {3.0, std::nan(""), 1e6}) {
    o.min_side = v;
    EXPECT_NE(std::string(describe_marker_options(o)).find("min_side"), std::string::npos) << v;
  }
  o = MarkerOptions{};
  o.refinement = static_cast<CornerRefinement>(9);
  EXPECT_NE(std::string(describe_marker_options(o)).find("refinement"), std::string::npos);
  cv::Mat bits;
  EXPECT_EQ(marker_bitmap("aruco_4x4_50", 50, bits), Status::non_finite_input);
  EXPECT_EQ(marker_bitmap("aruco_4x4_50", -1, bits), Status::non_finite_input);
  EXPECT_TRUE(bits.empty());
}

// ---- the full-frame search through the AprilTag 3 library ---------------------------------------

constexpr int kContrast = MarkerSearchOptions{}.full_frame_apriltag_min_contrast;

TEST(MarkerSearchAprilTagLibrary, ThePhotosTagsAtThePublishedCorners) {
  if (!detail::apriltag_library_available()) GTEST_SKIP() << "relalt was built without the AprilTag 3 library";
  EXPECT_STRNE(apriltag_library_version(), "");
  // The library's corner order and half-pixel convention, converted: against the published
  // corners of a real photo (not a render of ours).
  ErrorStats s;
  for (const auto& [id, truth] : photo_corners()) {
    Corners got;
    ASSERT_TRUE(detail::apriltag_library_find(photo(), "apriltag_36h11", id, 1.0, kContrast, &got)) << "tag " << id;
    s.add(got, truth);
  }
  std::printf("[markers] AprilTag 3 library on the photo: %d corners, mean %.3f px, max %.3f px\n", s.n, s.mean(), s.max);
  EXPECT_EQ(s.n, 48);
  EXPECT_LT(s.max, 0.1);
  // The id asked for, not any tag of the family; a family the library has not is not searched.
  Corners none;
  EXPECT_FALSE(detail::apriltag_library_find(photo(), "apriltag_36h11", 7, 1.0, kContrast, &none));
  EXPECT_FALSE(detail::apriltag_library_decodes("apriltag_36h10"));
  EXPECT_FALSE(detail::apriltag_library_decodes("aruco_4x4_50"));
}

TEST(MarkerSearchAprilTagLibrary, TheFullFrameSearchFindsSmallMarkersOpenCVsSearchMisses) {
  if (!detail::apriltag_library_available()) GTEST_SKIP() << "relalt was built without the AprilTag 3 library";
  MarkerSearchOptions library, opencv;
  opencv.full_frame_apriltag_library = false;
  int n = 0, with_library = 0, with_opencv = 0;
  ErrorStats s;
  for (const Rendered& r : rendered_set()) {
    if (r.side > 20) continue;
    ++n;
    const MarkerFind a = find_marker(r.image, "apriltag_36h11", r.id, nullptr, library);
    const MarkerFind b = find_marker(r.image, "apriltag_36h11", r.id, nullptr, opencv);
    if (a.status == Status::ok) {
      ++with_library;
      EXPECT_EQ(a.search, MarkerSearch::full_frame);
      s.add(a.marker.corners, r.corners);
    }
    with_opencv += b.status == Status::ok;
  }
  std::printf("[markers] full-frame search of markers of 10-20 px: AprilTag 3 library %d/%d (corners mean %.3f px, "
              "max %.3f px), OpenCV %d/%d\n", with_library, n, s.mean(), s.max, with_opencv, n);
  EXPECT_GT(with_library, with_opencv);
  EXPECT_LT(s.mean(), 0.3);
}

TEST(MarkerSearchAprilTagLibrary, DecimationOptionIsChecked) {
  MarkerSearchOptions o;
  for (double d : {0.0, 1.0, 1.5, 2.0, 3.0, 8.0}) {
    o.full_frame_apriltag_decimate = d;
    EXPECT_STREQ(describe_marker_search_options(o), "") << d;
  }
  for (double d : {0.5, -1.0, 9.0, 2.5, 1.25, std::numeric_limits<double>::quiet_NaN()}) {
    o.full_frame_apriltag_decimate = d;
    EXPECT_STRNE(describe_marker_search_options(o), "") << d;
  }
  o.full_frame_apriltag_decimate = 0.0;
  // Both contrast floors: grey levels in [0, 255].
  for (int MarkerSearchOptions::*floor : {&MarkerSearchOptions::full_frame_apriltag_min_contrast,
                                          &MarkerSearchOptions::full_frame_apriltag_first_contrast}) {
    MarkerSearchOptions c = o;
    for (int v : {0, 30, 100, 255}) {
      c.*floor = v;
      EXPECT_STREQ(describe_marker_search_options(c), "") << v;
    }
    for (int v : {-1, 256}) {
      c.*floor = v;
      EXPECT_STRNE(describe_marker_search_options(c), "") << v;
    }
  }
}
