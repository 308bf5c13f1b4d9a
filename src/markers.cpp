// Markers: OpenCV's aruco detection behind relalt's conventions (see markers.hpp).
#include "relalt/markers.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace relalt {

namespace {

struct DictionaryName {
  const char* name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME id;
};

constexpr DictionaryName kDictionaries[] = {
    {"aruco_4x4_50", cv::aruco::DICT_4X4_50},         {"aruco_4x4_100", cv::aruco::DICT_4X4_100},
    {"aruco_4x4_250", cv::aruco::DICT_4X4_250},       {"aruco_4x4_1000", cv::aruco::DICT_4X4_1000},
    {"aruco_5x5_50", cv::aruco::DICT_5X5_50},         {"aruco_5x5_100", cv::aruco::DICT_5X5_100},
    {"aruco_5x5_250", cv::aruco::DICT_5X5_250},       {"aruco_5x5_1000", cv::aruco::DICT_5X5_1000},
    {"aruco_6x6_50", cv::aruco::DICT_6X6_50},         {"aruco_6x6_100", cv::aruco::DICT_6X6_100},
    {"aruco_6x6_250", cv::aruco::DICT_6X6_250},       {"aruco_6x6_1000", cv::aruco::DICT_6X6_1000},
    {"aruco_7x7_50", cv::aruco::DICT_7X7_50},         {"aruco_7x7_100", cv::aruco::DICT_7X7_100},
    {"aruco_7x7_250", cv::aruco::DICT_7X7_250},       {"aruco_7x7_1000", cv::aruco::DICT_7X7_1000},
    {"aruco_original", cv::aruco::DICT_ARUCO_ORIGINAL}, {"apriltag_16h5", cv::aruco::DICT_APRILTAG_16h5},
    {"apriltag_25h9", cv::aruco::DICT_APRILTAG_25h9}, {"apriltag_36h10", cv::aruco::DICT_APRILTAG_36h10},
    {"apriltag_36h11", cv::aruco::DICT_APRILTAG_36h11},
};

/// The table entry for a name (case-insensitive; OpenCV's "DICT_..." names too), or nullptr.
const DictionaryName* lookup(const std::string& name) noexcept {
  std::string s(name.size(), '\0');
  std::transform(name.begin(), name.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (s.rfind("dict_", 0) == 0) s.erase(0, 5);
  if (!s.empty() && std::isdigit(static_cast<unsigned char>(s[0]))) s = "aruco_" + s;  // "4x4_50"
  for (const DictionaryName& d : kDictionaries)
    if (s == d.name) return &d;
  return nullptr;
}

std::string known_names() {
  std::string s;
  for (const DictionaryName& d : kDictionaries) s += (s.empty() ? "" : ", ") + std::string(d.name);
  return s;
}

int opencv_method(CornerRefinement r) noexcept {
  switch (r) {
    case CornerRefinement::none: return cv::aruco::CORNER_REFINE_NONE;
    case CornerRefinement::subpix: return cv::aruco::CORNER_REFINE_SUBPIX;
    case CornerRefinement::contour: return cv::aruco::CORNER_REFINE_CONTOUR;
    case CornerRefinement::apriltag: return cv::aruco::CORNER_REFINE_APRILTAG;
  }
  return cv::aruco::CORNER_REFINE_NONE;
}

/// One detectMarkers pass with `method`, appended to `out` in relalt's pixel convention.
void detect_pass(const cv::Mat& grey, const cv::Ptr<cv::aruco::Dictionary>& dict, const MarkerOptions& o,
                 CornerRefinement method, std::vector<Marker>& out) {
  const cv::Ptr<cv::aruco::DetectorParameters> p = cv::aruco::DetectorParameters::create();
  p->cornerRefinementMethod = opencv_method(method);
  p->cornerRefinementWinSize = o.subpix_window;
  p->detectInvertedMarker = o.detect_inverted;
  // OpenCV takes the smallest perimeter as a fraction of the frame's larger side.
  p->minMarkerPerimeterRate = std::min(4.0 * o.min_side / std::max(grey.cols, grey.rows), p->maxMarkerPerimeterRate);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey, dict, corners, ids, p);
  // The AprilTag quad fit puts pixel centres at +0.5 (the AprilTag library's convention).
  const double shift = method == CornerRefinement::apriltag ? 0.5 : 0.0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (corners[i].size() != 4) continue;
    Marker m;
    m.id = ids[i];
    m.refinement = method;
    bool finite = true;
    for (std::size_t k = 0; k < 4; ++k) {
      m.corners[k] = Vec2(double(corners[i][k].x) - shift, double(corners[i][k].y) - shift);
      finite = finite && m.corners[k].allFinite();
    }
    if (finite) out.push_back(m);
  }
}

MarkerDetection failure(Status s, std::string message) {
  MarkerDetection d;
  d.status = s;
  d.message = std::move(message);
  return d;
}

}  // namespace

const char* to_string(CornerRefinement r) noexcept {
  switch (r) {
    case CornerRefinement::none: return "none";
    case CornerRefinement::subpix: return "subpix";
    case CornerRefinement::contour: return "contour";
    case CornerRefinement::apriltag: return "apriltag";
  }
  return "unknown";
}

const char* describe_marker_options(const MarkerOptions& o) noexcept {
  if (static_cast<int>(o.refinement) > static_cast<int>(CornerRefinement::apriltag))
    return "refinement must be none, subpix, contour or apriltag";
  if (o.subpix_window < 1 || o.subpix_window > 64) return "subpix_window must be in [1, 64] px";
  if (!(o.min_side >= 4.0 && o.min_side <= 1e5)) return "min_side must be in [4, 100000] px";
  return "";
}

double Marker::side() const noexcept {
  double s = 0.0;
  for (std::size_t k = 0; k < 4; ++k) s += (corners[(k + 1) % 4] - corners[k]).norm();
  return 0.25 * s;
}

const Marker* MarkerDetection::find(int id) const noexcept {
  for (const Marker& m : markers)
    if (m.id == id) return &m;
  return nullptr;
}

MarkerDetection detect_markers(const cv::Mat& frame, const std::string& dictionary,
                               const MarkerOptions& options) noexcept {
  try {
    const DictionaryName* d = lookup(dictionary);
    if (d == nullptr)
      return failure(Status::unknown_dictionary,
                     "unknown marker dictionary '" + dictionary + "' (known: " + known_names() + ")");
    if (const char* bad = describe_marker_options(options); *bad)
      return failure(Status::non_finite_input, std::string("options: ") + bad);
    if (frame.empty()) return failure(Status::non_finite_input, "frame is empty");
    if (frame.type() != CV_8UC1 && frame.type() != CV_8UC3)
      return failure(Status::non_finite_input, "frame must be 8-bit grey (CV_8UC1) or BGR (CV_8UC3), got " +
                                                   cv::typeToString(frame.type()));
    cv::Mat grey = frame;
    if (frame.channels() == 3) cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(d->id);
    MarkerDetection out;
    detect_pass(grey, dict, options, options.refinement, out.markers);
    if (out.markers.empty() && options.refinement == CornerRefinement::apriltag && options.contour_fallback)
      detect_pass(grey, dict, options, CornerRefinement::contour, out.markers);
    std::stable_sort(out.markers.begin(), out.markers.end(),
                     [](const Marker& a, const Marker& b) { return a.id < b.id; });
    if (out.markers.empty()) {
      out.status = Status::marker_not_found;
      out.message = std::string("no ") + d->name + " marker in the frame";
    } else {
      out.status = Status::ok;
    }
    return out;
  } catch (const std::exception& e) {
    // OpenCV out of memory or an internal assertion: reported, never thrown through.
    return failure(Status::marker_not_found, std::string("marker detection failed: ") + e.what());
  } catch (...) {
    return failure(Status::marker_not_found, "marker detection failed");
  }
}

std::vector<std::string> marker_dictionaries() {
  std::vector<std::string> v;
  for (const DictionaryName& d : kDictionaries) v.emplace_back(d.name);
  return v;
}

int marker_dictionary_size(const std::string& dictionary) noexcept {
  try {
    const DictionaryName* d = lookup(dictionary);
    return d == nullptr ? 0 : cv::aruco::getPredefinedDictionary(d->id)->bytesList.rows;
  } catch (...) {
    return 0;
  }
}

Status marker_bitmap(const std::string& dictionary, int id, cv::Mat& bits) noexcept {
  bits.release();
  try {
    const DictionaryName* d = lookup(dictionary);
    if (d == nullptr) return Status::unknown_dictionary;
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(d->id);
    if (id < 0 || id >= dict->bytesList.rows) return Status::non_finite_input;
    const int cells = dict->markerSize + 2;
    cv::Mat img;
    dict->drawMarker(id, cells, img, 1);  // one pixel per cell, 0 or 255
    bits = img / 255;
    return Status::ok;
  } catch (...) {
    bits.release();
    return Status::non_finite_input;
  }
}

PointDetector marker_detector(const std::string& dictionary, int id, const MarkerOptions& options) {
  return [dictionary, id, options](const cv::Mat& frame, Vec2* points, int n) -> Status {
    if (n != 4) return Status::bad_shape;
    const MarkerDetection d = detect_markers(frame, dictionary, options);
    if (d.status != Status::ok) return d.status;
    const Marker* m = d.find(id);
    if (m == nullptr) return Status::marker_not_found;
    for (int i = 0; i < 4; ++i) points[i] = m->corners[static_cast<std::size_t>(i)];
    return Status::ok;
  };
}

}  // namespace relalt
