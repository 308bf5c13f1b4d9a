// Markers: OpenCV's aruco detection behind relalt's conventions (see markers.hpp).
#include "relalt/markers.hpp"

#include "apriltag_search.hpp"
#include "marker_edges.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Eigenvalues>

#include <memory>
#include <stdexcept>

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
  p->useAruco3Detection = o.aruco3 && method != CornerRefinement::apriltag;
  p->aprilTagQuadDecimate = static_cast<float>(o.apriltag_decimate);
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

/// Every pass of `o` on a grey image (the contour fallback included).
void detect_grey(const cv::Mat& grey, const cv::Ptr<cv::aruco::Dictionary>& dict, const MarkerOptions& o,
                 std::vector<Marker>& out) {
  detect_pass(grey, dict, o, o.refinement, out);
  if (out.empty() && o.refinement == CornerRefinement::apriltag && o.contour_fallback)
    detect_pass(grey, dict, o, CornerRefinement::contour, out);
}

/// The frame as grey, or why not (empty when it is fine).
std::string grey_of(const cv::Mat& frame, cv::Mat& grey) {
  if (frame.empty()) return "frame is empty";
  if (frame.type() != CV_8UC1 && frame.type() != CV_8UC3)
    return "frame must be 8-bit grey (CV_8UC1) or BGR (CV_8UC3), got " + cv::typeToString(frame.type());
  grey = frame;
  if (frame.channels() == 3) cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  return "";
}

/// The markers detected in `roi` of `grey` resampled by `scale`, in full-frame pixels.
void detect_all_in(const cv::Mat& grey, const cv::Rect& roi, double scale, const cv::Ptr<cv::aruco::Dictionary>& dict,
                   const MarkerOptions& o, std::vector<Marker>& ms) {
  ms.clear();
  if (roi.width < 8 || roi.height < 8) return;
  const cv::Mat crop = grey(roi);
  cv::Mat img = crop;
  if (std::abs(scale - 1.0) > 1e-3)
    cv::resize(crop, img, cv::Size(), scale, scale, scale < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
  // cv::resize maps pixel centres as x' = (x + 0.5)·s − 0.5, with the scale it actually used.
  const double sx = double(img.cols) / crop.cols, sy = double(img.rows) / crop.rows;
  detect_grey(img, dict, o, ms);
  for (Marker& m : ms)
    for (Vec2& c : m.corners) c = Vec2((c.x() + 0.5) / sx - 0.5 + roi.x, (c.y() + 0.5) / sy - 0.5 + roi.y);
}

/// Marker `id` detected in `roi` of `grey` resampled by `scale`, in full-frame pixels.
bool detect_in(const cv::Mat& grey, const cv::Rect& roi, double scale, const cv::Ptr<cv::aruco::Dictionary>& dict,
               const MarkerOptions& o, int id, Marker& found) {
  std::vector<Marker> ms;
  detect_all_in(grey, roi, scale, dict, o, ms);
  for (const Marker& m : ms)
    if (m.id == id) {
      found = m;
      return true;
    }
  return false;
}

/// The predicted corners' bounding box grown by the margins, clipped to the frame; their side.
cv::Rect window_of(const Vec2* c, const cv::Size& size, const MarkerSearchOptions& o, double& side) {
  Marker m;
  for (std::size_t k = 0; k < 4; ++k) m.corners[k] = c[k];
  side = m.side();
  double u0 = c[0].x(), u1 = u0, v0 = c[0].y(), v1 = v0;
  for (int k = 1; k < 4; ++k) {
    u0 = std::min(u0, c[k].x()), u1 = std::max(u1, c[k].x());
    v0 = std::min(v0, c[k].y()), v1 = std::max(v1, c[k].y());
  }
  const double g = o.margin * side + o.margin_px;
  const cv::Rect r(cv::Point(int(std::floor(std::max(u0 - g, -1.0))), int(std::floor(std::max(v0 - g, -1.0)))),
                   cv::Point(int(std::ceil(std::min(u1 + g, 1e7))) + 1, int(std::ceil(std::min(v1 + g, 1e7))) + 1));
  return r & cv::Rect(0, 0, size.width, size.height);
}

/// The marker's edges refined at full resolution, as the options say.
void refine_at_full_resolution(const cv::Mat& grey, const cv::Ptr<cv::aruco::Dictionary>& dict,
                               const MarkerSearchOptions& o, Marker& m) {
  const double cell = m.side() / (dict->markerSize + 2);
  if (!(o.refine_cell_fraction > 0.0 && m.side() >= o.refine_min_side)) return;
  // At most 3 px: beyond what any detection in the window is off by (≤ 1.7 px on a 160-px
  // marker), and the cost of a large marker's profiles grows with it.
  const double reach = std::clamp(o.refine_cell_fraction * cell, 1.0, 3.0);
  // Again from the refined corners while they still move: a small marker's contour corners lie
  // up to a cell's half inside the border, where one pass's edge search, clipped at the reach,
  // only goes part of the way (0.3 px left of 0.7 on a 17-px marker).
  for (int pass = 0; pass < 3; ++pass) {
    const std::array<Vec2, 4> before = m.corners;
    if (!detail::refine_edges(grey, m.corners, reach, detail::EdgeLocation::halfway, cell)) return;
    double moved = 0.0;
    for (std::size_t k = 0; k < 4; ++k) moved = std::max(moved, (m.corners[k] - before[k]).norm());
    if (moved < 0.05) break;
  }
  // Small cells: the profile model once, from where the halfway crossings settled.
  if (cell < detail::kModelCell) detail::refine_edges(grey, m.corners, reach, detail::EdgeLocation::model, cell);
}

/// The window search around `predicted`, then the edges refined at full resolution.
bool window_search(const cv::Mat& grey, const Vec2* predicted, const cv::Ptr<cv::aruco::Dictionary>& dict,
                   const MarkerSearchOptions& o, int id, Marker& found) {
  double side = 0.0;
  const cv::Rect roi = window_of(predicted, grey.size(), o, side);
  if (!(side > 1.0) || roi.empty()) return false;
  // Enlarging beyond 3× adds pixels, not detections.
  const double scale = std::clamp(o.window_side / side, 1.0 / 64.0, 3.0);
  // A marker the resampled window misses may still be found at its own scale (the smallest:
  // interpolation softens their 2-px cells).
  const bool large = side >= o.large_side;
  if (!(large && detect_in(grey, roi, scale, dict, o.large, id, found)) &&
      !detect_in(grey, roi, scale, dict, o.detect, id, found) &&
      !(std::abs(scale - 1.0) > 1e-3 && detect_in(grey, roi, 1.0, dict, o.detect, id, found)))
    return false;
  refine_at_full_resolution(grey, dict, o, found);
  return true;
}

/// The checks every search starts with: the dictionary, the options (`bad_options`: their
/// describe_...() text, empty when valid) and the frame as grey. Status::ok, else why not.
Status search_inputs(const std::string& dictionary, const char* bad_options, const cv::Mat& frame,
                     const DictionaryName*& d, cv::Mat& grey, std::string& message) {
  d = lookup(dictionary);
  if (d == nullptr) {
    message = "unknown marker dictionary '" + dictionary + "' (known: " + known_names() + ")";
    return Status::unknown_dictionary;
  }
  if (*bad_options) {
    message = std::string("options: ") + bad_options;
    return Status::non_finite_input;
  }
  message = grey_of(frame, grey);
  return message.empty() ? Status::ok : Status::non_finite_input;
}

MarkerDetection failure(Status s, std::string message) {
  MarkerDetection d;
  d.status = s;
  d.message = std::move(message);
  return d;
}

/// The AprilTag library's quad decimation for a frame whose larger side is `big` px.
double full_frame_decimate(const MarkerSearchOptions& o, int big) noexcept {
  if (o.full_frame_apriltag_decimate > 0.0) return o.full_frame_apriltag_decimate;
  // The library decimates by whole factors, and by 1.5 as a special case.
  if (big <= 1000) return 1.0;
  if (big <= 1500) return 1.5;
  return std::max(2.0, std::round(big / 960.0));
}

/// The markers of `dictionary` on the whole frame, only located (their corners then come from a
/// window search there): through the AprilTag 3 library for its families when relalt has it and
/// the options ask for it, else OpenCV's search scaled to full_frame_max_side. Full-frame pixels.
/// The library first skips every region under full_frame_apriltag_first_contrast (most of a
/// textured ground: a fraction of the time), and searches down to full_frame_apriltag_min_contrast
/// only when that found no marker `wanted` says is one of the caller's.
template <typename Wanted>
void locate_in_frame(const cv::Mat& grey, const std::string& dictionary, const cv::Ptr<cv::aruco::Dictionary>& dict,
                     const MarkerSearchOptions& o, const Wanted& wanted, std::vector<Marker>& out) {
  const int big = std::max(grey.cols, grey.rows);
  if (o.full_frame_apriltag_library && detail::apriltag_library_decodes(dictionary)) {
    const int floor = o.full_frame_apriltag_min_contrast;
    const int first = std::max(floor, o.full_frame_apriltag_first_contrast);
    for (const int contrast : {first, floor}) {
      out.clear();
      bool any = false;
      for (const auto& [id, corners] :
           detail::apriltag_library_find_all(grey, dictionary, full_frame_decimate(o, big), contrast)) {
        Marker m;
        m.id = id;
        m.corners = corners;
        m.refinement = CornerRefinement::apriltag;
        out.push_back(m);
        any = any || wanted(id);
      }
      if (any || contrast == floor) return;
    }
    return;
  }
  const double f = o.full_frame_max_side > 0 && big > o.full_frame_max_side ? double(o.full_frame_max_side) / big : 1.0;
  detect_all_in(grey, cv::Rect(0, 0, grey.cols, grey.rows), f, dict, o.full_frame, out);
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
  if (!(o.apriltag_decimate >= 1.0 && o.apriltag_decimate <= 8.0)) return "apriltag_decimate must be in [1, 8]";
  return "";
}

const char* describe_marker_search_options(const MarkerSearchOptions& o) noexcept {
  if (const char* bad = describe_marker_options(o.detect); *bad) return bad;
  if (const char* bad = describe_marker_options(o.full_frame); *bad) return bad;
  if (const char* bad = describe_marker_options(o.large); *bad) return bad;
  if (!(o.large_side >= 0.0 && o.large_side <= 1e5)) return "large_side must be in [0, 100000] px";
  if (!(o.margin >= 0.0 && o.margin <= 10.0)) return "margin must be in [0, 10]";
  if (!(o.margin_px >= 0.0 && o.margin_px <= 1000.0)) return "margin_px must be in [0, 1000] px";
  if (!(o.window_side >= 16.0 && o.window_side <= 1000.0)) return "window_side must be in [16, 1000] px";
  if (!(o.refine_cell_fraction >= 0.0 && o.refine_cell_fraction <= 0.5)) return "refine_cell_fraction must be in [0, 0.5]";
  if (!(o.refine_min_side >= 0.0 && o.refine_min_side <= 1e5)) return "refine_min_side must be in [0, 100000] px";
  if (o.full_frame_max_side < 0 || o.full_frame_max_side > 100000) return "full_frame_max_side must be in [0, 100000] px";
  // The library decimates by whole factors and by 1.5; any other factor decimates by its whole
  // part but scales the quads back by the factor itself (2.5 found no marker at all).
  const double dec = o.full_frame_apriltag_decimate;
  if (!(dec == 0.0 || dec == 1.5 || (dec >= 1.0 && dec <= 8.0 && dec == std::floor(dec))))
    return "full_frame_apriltag_decimate must be 0 (from the frame's size), 1.5 or a whole number in [1, 8]";
  if (!(o.full_frame_apriltag_min_contrast >= 0 && o.full_frame_apriltag_min_contrast <= 255))
    return "full_frame_apriltag_min_contrast must be in [0, 255] grey levels";
  if (!(o.full_frame_apriltag_first_contrast >= 0 && o.full_frame_apriltag_first_contrast <= 255))
    return "full_frame_apriltag_first_contrast must be in [0, 255] grey levels";
  return "";
}

const char* to_string(MarkerSearch s) noexcept {
  switch (s) {
    case MarkerSearch::none: return "none";
    case MarkerSearch::window: return "window";
    case MarkerSearch::full_frame: return "full_frame";
  }
  return "unknown";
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
    cv::Mat grey;
    if (std::string bad = grey_of(frame, grey); !bad.empty()) return failure(Status::non_finite_input, bad);
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(d->id);
    MarkerDetection out;
    detect_grey(grey, dict, options, out.markers);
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

const char* apriltag_library_version() noexcept { return detail::apriltag_library_version(); }

MarkerFind find_marker(const cv::Mat& frame, const std::string& dictionary, int id, const Vec2* predicted,
                       const MarkerSearchOptions& options) noexcept {
  MarkerFind out;
  try {
    const DictionaryName* d = nullptr;
    cv::Mat grey;
    out.status = search_inputs(dictionary, describe_marker_search_options(options), frame, d, grey, out.message);
    if (out.status != Status::ok) return out;
    out.status = Status::marker_not_found;
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(d->id);
    bool have = predicted != nullptr;
    for (int k = 0; have && k < 4; ++k) have = predicted[k].allFinite();
    if (have && window_search(grey, predicted, dict, options, id, out.marker)) {
      out.status = Status::ok;
      out.search = MarkerSearch::window;
      return out;
    }
    // The whole frame, only to locate the marker: the corners come from a window search there.
    std::vector<Marker> all;
    locate_in_frame(grey, d->name, dict, options, [id](int found) { return found == id; }, all);
    const auto it = std::find_if(all.begin(), all.end(), [id](const Marker& m) { return m.id == id; });
    if (it != all.end()) {
      const Marker located = *it;
      out.status = Status::ok;
      out.search = MarkerSearch::full_frame;
      if (!window_search(grey, located.corners.data(), dict, options, id, out.marker)) {
        // The window's detector misses some markers the full-frame search finds (the library's,
        // under ~20 px): their edges are still refined at full resolution, as the window's are.
        out.marker = located;
        refine_at_full_resolution(grey, dict, options, out.marker);
      }
      return out;
    }
    out.message = "marker " + std::to_string(id) + " of " + d->name + " is not in the frame";
    return out;
  } catch (const std::exception& e) {
    out = MarkerFind{};
    out.message = std::string("marker search failed: ") + e.what();
    return out;
  } catch (...) {
    out = MarkerFind{};
    out.message = "marker search failed";
    return out;
  }
}

PointDetector marker_search_detector(const std::string& dictionary, int id, const MarkerSearchOptions& options) {
  return [dictionary, id, options](const cv::Mat& frame, Vec2* points, int n) -> Status {
    if (n != 4) return Status::bad_shape;
    const MarkerFind f = find_marker(frame, dictionary, id, points, options);
    if (f.status != Status::ok) return f.status;
    for (int i = 0; i < 4; ++i) points[i] = f.marker.corners[static_cast<std::size_t>(i)];
    return Status::ok;
  };
}

// ---- landing pads --------------------------------------------------------------------------------

namespace {

/// The plane → image homography of n ≥ 4 point pairs (normalized DLT; the smallest eigenvector of
/// AᵀA). False when the points are degenerate.
bool fit_homography(const Vec2* xy, const Vec2* uv, int n, Eigen::Matrix3d& H) {
  if (n < 4) return false;
  auto normalizer = [n](const Vec2* p) {
    Vec2 c = Vec2::Zero();
    for (int i = 0; i < n; ++i) c += p[i];
    c /= n;
    double r = 0.0;
    for (int i = 0; i < n; ++i) r += (p[i] - c).norm();
    r /= n;
    const double s = r > 0.0 ? std::sqrt(2.0) / r : 1.0;
    Eigen::Matrix3d T;
    T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
    return T;
  };
  const Eigen::Matrix3d Tx = normalizer(xy), Tu = normalizer(uv);
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x = Tx * Eigen::Vector3d(xy[i].x(), xy[i].y(), 1.0);
    const Eigen::Vector3d u = Tu * Eigen::Vector3d(uv[i].x(), uv[i].y(), 1.0);
    Eigen::Matrix<double, 9, 1> r1, r2;
    r1 << x.x(), x.y(), 1.0, 0, 0, 0, -u.x() * x.x(), -u.x() * x.y(), -u.x();
    r2 << 0, 0, 0, x.x(), x.y(), 1.0, -u.y() * x.x(), -u.y() * x.y(), -u.y();
    AtA.noalias() += r1 * r1.transpose() + r2 * r2.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(AtA);
  if (es.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 9, 1> v = es.eigenvectors().col(0);
  Eigen::Matrix3d Hn;
  Hn << v(0), v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8);
  H = Tu.inverse() * Hn * Tx;
  return H.allFinite() && std::abs(H(2, 2)) + H.norm() > 0.0;
}

Vec2 apply(const Eigen::Matrix3d& H, const Vec2& xy) {
  const Eigen::Vector3d p = H * Eigen::Vector3d(xy.x(), xy.y(), 1.0);
  return p.z() > 0.0 || p.z() < 0.0 ? Vec2(p.x() / p.z(), p.y() / p.z())
                                    : Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
}

/// The predicted corners are all finite, inside the frame by edge px, and the marker large enough.
bool worth_looking(const Vec2* c, const cv::Size& size, const PadSearchOptions& o) {
  Marker m;
  for (std::size_t k = 0; k < 4; ++k) {
    if (!c[k].allFinite()) return false;
    if (!(c[k].x() >= o.edge_px && c[k].y() >= o.edge_px && c[k].x() <= size.width - 1 - o.edge_px &&
          c[k].y() <= size.height - 1 - o.edge_px))
      return false;
    m.corners[k] = c[k];
  }
  return m.side() >= o.min_side;
}

}  // namespace

const char* describe_pad_search_options(const PadSearchOptions& o) noexcept {
  if (const char* bad = describe_marker_search_options(o.search); *bad) return bad;
  if (!(o.edge_px >= 0.0 && o.edge_px <= 1000.0)) return "edge_px must be in [0, 1000]";
  if (!(o.min_side >= 4.0 && o.min_side <= 100000.0)) return "min_side must be in [4, 100000]";
  return "";
}

PadFind find_pad(const cv::Mat& frame, const std::string& dictionary, const MarkerPad& pad,
                 const Vec2* predicted, const PadSearchOptions& options) noexcept {
  PadFind out;
  for (auto& q : out.projected) q.fill(Vec2::Constant(std::numeric_limits<double>::quiet_NaN()));
  try {
    const DictionaryName* d = nullptr;
    cv::Mat grey;
    out.status = search_inputs(dictionary, describe_pad_search_options(options), frame, d, grey, out.message);
    if (out.status != Status::ok) return out;
    if (const Status s = check_pad(pad); s != Status::ok) {
      out.status = s;
      out.message = std::string("pad: ") + to_string(s);
      return out;
    }
    out.status = Status::marker_not_found;
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(d->id);
    const MarkerSearchOptions& so = options.search;
    const int nm = pad.n_markers;
    out.n_markers = nm;
    std::array<bool, kMaxPadMarkers> tried{};
    auto look = [&](int m, const Vec2* at, MarkerSearch how) {
      const auto um = static_cast<std::size_t>(m);
      Marker found;
      if (!window_search(grey, at, dict, so, pad.markers[um].id, found)) return false;
      out.corners.corners[um] = found.corners;
      out.corners.found[um] = true;
      out.search[um] = how;
      ++out.n_found;
      return true;
    };
    // 1. Each marker where it is predicted.
    if (predicted != nullptr)
      for (int m = 0; m < nm; ++m)
        if (worth_looking(predicted + 4 * m, grey.size(), options)) {
          tried[static_cast<std::size_t>(m)] = true;
          look(m, predicted + 4 * m, MarkerSearch::window);
        }
    // 2. Nothing: the whole frame once, for every id of the pad (as find_marker's).
    if (out.n_found == 0) {
      std::vector<Marker> ms;
      locate_in_frame(grey, d->name, dict, so, [&pad](int found) { return pad.index_of(found) >= 0; }, ms);
      for (Marker& mk : ms) {
        const int m = pad.index_of(mk.id);
        if (m < 0 || out.corners.found[static_cast<std::size_t>(m)]) continue;
        tried[static_cast<std::size_t>(m)] = true;
        if (!look(m, mk.corners.data(), MarkerSearch::full_frame)) {
          // The window missed what the whole frame found: its edges refined here all the same.
          refine_at_full_resolution(grey, dict, so, mk);
          const auto um = static_cast<std::size_t>(m);
          out.corners.corners[um] = mk.corners;
          out.corners.found[um] = true;
          out.search[um] = MarkerSearch::full_frame;
          ++out.n_found;
        }
      }
    }
    if (out.n_found == 0) {
      out.message = std::string("no marker of the pad (") + d->name + ") is in the frame";
      return out;
    }
    // 3. The pad's homography from what was found: the others where it puts them.
    auto project_all = [&]() {
      std::array<Vec2, kMaxPadPoints> xy, uv;
      int n = 0;
      for (int m = 0; m < nm; ++m)
        if (out.corners.found[static_cast<std::size_t>(m)])
          for (int k = 0; k < 4; ++k, ++n) {
            xy[static_cast<std::size_t>(n)] = pad.corner(m, k);
            uv[static_cast<std::size_t>(n)] = out.corners.corners[static_cast<std::size_t>(m)][static_cast<std::size_t>(k)];
          }
      Eigen::Matrix3d H;
      if (!fit_homography(xy.data(), uv.data(), n, H)) return false;
      for (int m = 0; m < nm; ++m)
        for (int k = 0; k < 4; ++k)
          out.projected[static_cast<std::size_t>(m)][static_cast<std::size_t>(k)] = apply(H, pad.corner(m, k));
      return true;
    };
    if (project_all()) {
      bool more = false;
      for (int m = 0; m < nm; ++m) {
        const auto um = static_cast<std::size_t>(m);
        if (tried[um] || out.corners.found[um] || !worth_looking(out.projected[um].data(), grey.size(), options))
          continue;
        more |= look(m, out.projected[um].data(), MarkerSearch::window);
      }
      if (more) project_all();
    }
    out.status = Status::ok;
    return out;
  } catch (const std::exception& e) {
    PadFind f;
    f.message = std::string("pad search failed: ") + e.what();
    return f;
  } catch (...) {
    PadFind f;
    f.message = "pad search failed";
    return f;
  }
}

PadTracker::PadTracker(std::string dictionary, const MarkerPad& pad, const PadSearchOptions& options)
    : dictionary_(std::move(dictionary)), pad_(pad), options_(options) {
  const int size = marker_dictionary_size(dictionary_);
  if (size == 0) throw std::invalid_argument("unknown marker dictionary '" + dictionary_ + "'");
  if (const Status s = check_pad(pad_); s != Status::ok)
    throw std::invalid_argument(std::string("pad: ") + to_string(s));
  for (int m = 0; m < pad_.n_markers; ++m)
    if (pad_.markers[static_cast<std::size_t>(m)].id >= size)
      throw std::invalid_argument("pad: marker id " + std::to_string(pad_.markers[static_cast<std::size_t>(m)].id) +
                                  " is beyond " + dictionary_ + " (" + std::to_string(size) + " ids)");
  if (const char* bad = describe_pad_search_options(options_); *bad)
    throw std::invalid_argument(std::string("options: ") + bad);
}

void PadTracker::reset() noexcept {
  have_ = 0;
  since_ = 0;
}

PadFind PadTracker::find(const cv::Mat& frame) noexcept {
  std::array<Vec2, kMaxPadPoints> pred;
  pred.fill(Vec2::Constant(std::numeric_limits<double>::quiet_NaN()));
  const int n = 4 * pad_.n_markers;
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    // One frame remembered: no motion yet (step_ is not set: 0 times it could be NaN).
    pred[ui] = have_ == 0 ? Vec2::Constant(std::numeric_limits<double>::quiet_NaN())
               : have_ == 1 ? last_[ui]
                            : Vec2(last_[ui] + double(since_ + 1) * step_[ui]);
  }
  PadFind f = find_pad(frame, dictionary_, pad_, have_ ? pred.data() : nullptr, options_);
  bool all = f.status == Status::ok;
  for (int i = 0; all && i < n; ++i) all = f.projected[static_cast<std::size_t>(i / 4)][static_cast<std::size_t>(i % 4)].allFinite();
  if (!all) {
    ++since_;
    return f;
  }
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const Vec2 now = f.projected[ui / 4][ui % 4];
    if (have_ > 0) step_[ui] = (now - last_[ui]) / double(since_ + 1);
    last_[ui] = now;
  }
  have_ = std::min(have_ + 1, 2);
  since_ = 0;
  return f;
}

PadDetector pad_detector(const std::string& dictionary, const MarkerPad& pad, const PadSearchOptions& options) {
  // Shared: a PadDetector is a copyable std::function, the tracker's motion is one.
  auto tracker = std::make_shared<PadTracker>(dictionary, pad, options);
  return [tracker](const cv::Mat& frame, PadCorners& corners) {
    const PadFind f = tracker->find(frame);
    corners = f.corners;
    return f.status;
  };
}

}  // namespace relalt
