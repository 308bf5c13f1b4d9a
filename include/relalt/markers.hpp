// relalt/markers.hpp — ArUco and AprilTag markers found in a frame, each with its id and four
// sub-pixel corners, so that a target is acquired without a click.
//
// OpenCV's aruco module (OpenCV 4.6, Debian's libopencv-contrib-dev) does the detection. Library
// target relalt::markers (it links opencv_aruco, which the flight library relalt::relalt does
// not); not included by relalt.hpp. marker_bitmap() gives the simulator (sim.hpp, style marker)
// its cells, so the simulator itself stays free of the contrib module.
//
// Conventions
//   Pixels (u, v): u right, v down, origin at the CENTRE of the top-left pixel (OpenCV, docs/design.md, Conventions).
//   Corners: the four OUTER corners of the marker's black border, in OpenCV's order: clockwise
//     as seen in the image, starting at the top-left corner of the marker as printed (0 top-left,
//     1 top-right, 2 bottom-right, 3 bottom-left of the printed marker, wherever the marker is
//     turned in the image). The side between corners 0 and 1 is the top of the print.
//   Bitmaps (marker_bitmap): (n + 2) × (n + 2) cells, CV_8UC1, 1 = white and 0 = black, row 0 the
//     top of the print, including the one-cell black border (n = the dictionary's bits per side).
//     The marker needs a white quiet zone around it (≥ 1 cell) to be found.
//   Frames: 8-bit, 1 channel (grey) or 3 channels (BGR, converted to grey), any size.
//
// Corner refinement, measured (printed by `ctest --test-dir build/test -R MarkerFigures -V`;
// docs/markers.md has the details). Mean / max corner error [px] in the convention above:
//                          real photo, 12 tags    rendered, 28–200 px    photo 640×480
//     none                 0.82 / 1.96            0.66 / 1.61            14–21 ms
//     subpix (window 5)    0.88 / 4.65            0.27 / 1.32            13–17 ms
//     contour              0.69 / 1.08            0.50 / 0.98            11–16 ms
//     apriltag, OpenCV's   0.62 / 0.95            0.66 / 0.96            70–130 ms
//     apriltag (default)   0.17 / 0.39            0.09 / 0.36            70–130 ms
//   Real photo: ViSP's AprilTag.pgm (visp-images-data) against the published corners of its 12
//   tags, which are in the AprilTag library's pixel convention (pixel centres at +0.5:
//   AprilRobotics/apriltag issue #121), compared after −0.5 px in u and v. Rendered:
//   apriltag_36h11 drawn by cv::aruco, warped by seeded homographies (tilt ≤ 50°, 4× supersampled
//   cv::warpPerspective), blur σ 0.8 px, noise σ 2; corners exact. Every method found every
//   rendered marker from 28 px a side, none at 20 px or less.
//   The default, apriltag (CORNER_REFINE_APRILTAG, OpenCV's AprilTag 2 quad fit), keeps the
//   AprilTag convention: its raw corners are (+0.47, +0.46) px off on the rendered markers, so
//   detect_markers() subtracts 0.5 px in u and v (a residual (−0.03, −0.04) px: the library's
//   edge refinement, apriltag issues #334, #345). It is the slowest (470 ms on a 1920×1080 frame,
//   2 shared cores) and misses small markers the others find (sharp, 18–24 px: 3 of 12, where a
//   contour pass finds 8 more within 0.5 px): when it finds none at all, a contour pass follows
//   (MarkerOptions::contour_fallback); Marker::refinement says which method gave a marker. none
//   and contour trace the dark pixels (≈ 0.5 px inside the border); subpix's fixed window is
//   pulled by the code cells of small markers (4.6 px off on the photo).
//
// Landing pads (pad.hpp: several markers with their poses on the pad): find_pad() looks for every
// marker of a pad in a frame (each in its window, the others predicted by the pad's homography),
// PadTracker over a video; estimate_pad() (pad.hpp) fits h to all their corners at once.
//
// Errors: a MarkerDetection's status, never an exception or a crash: unknown_dictionary for a
// dictionary name OpenCV does not have, marker_not_found when no marker is in the frame (and for
// find() of an absent id, which returns nullptr), non_finite_input for an empty frame, a frame
// that is not CV_8UC1/CV_8UC3, or options out of range; `message` says what, in words.
// Cost: detection allocates (OpenCV's candidate lists). detect_markers() on a whole frame is for
// acquisition; find_marker() is for every frame: a window around the predicted corners (1–3 ms
// whatever the frame size, docs/markers.md), the whole frame only when the marker is not there.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "relalt/frames.hpp"
#include "relalt/pad.hpp"
#include "relalt/pipeline.hpp"
#include "relalt/status.hpp"

namespace relalt {

/// How the corners are refined after a marker is found (OpenCV's cornerRefinementMethod).
enum class CornerRefinement : std::uint8_t {
  none = 0,  ///< the polygon through the contour's pixels
  subpix,    ///< cv::cornerSubPix in a (2·subpix_window + 1)² window
  contour,   ///< lines fitted to the contour's pixels
  apriltag,  ///< AprilTag 2 quad detection and fit (the default; corrected to the pixel convention)
};

/// Stable snake_case name, e.g. "apriltag".
const char* to_string(CornerRefinement r) noexcept;

struct MarkerOptions {
  CornerRefinement refinement = CornerRefinement::apriltag;
  /// refinement == apriltag: when it finds no marker at all, detect again with contour (which
  /// finds smaller markers; see the header comment); Marker::refinement says which gave each.
  bool contour_fallback = true;
  int subpix_window = 5;        ///< subpix: half-size of the window [px], [1, 64]
  double min_side = 10.0;       ///< smallest marker side looked for [px], [4, 100000]
  bool detect_inverted = false; ///< also find markers printed white-on-black
  /// refinement != apriltag: OpenCV's ArUco3 candidate search (useAruco3Detection).
  bool aruco3 = false;
  /// refinement == apriltag: quads found on the frame decimated by this (aprilTagQuadDecimate),
  /// [1, 8]; 1 = full resolution.
  double apriltag_decimate = 1.0;
};

/// Empty when valid, else the first bad field and its range.
const char* describe_marker_options(const MarkerOptions& o) noexcept;

/// One marker found in a frame.
struct Marker {
  int id = -1;                       ///< its index in the dictionary
  std::array<Vec2, 4> corners{};     ///< (u, v) [px], the order of the header comment
  CornerRefinement refinement = CornerRefinement::none;  ///< the method that gave the corners
  /// Mean of the four sides [px].
  double side() const noexcept;
};

/// All the markers of one dictionary found in a frame.
struct MarkerDetection {
  Status status = Status::marker_not_found;  ///< ok when at least one marker was found
  std::string message;                       ///< empty when ok, else why not, in words
  std::vector<Marker> markers;               ///< sorted by id (equal ids in detection order)
  /// The first marker with this id, or nullptr.
  const Marker* find(int id) const noexcept;
};

/// The markers of `dictionary` (see marker_dictionaries()) in an 8-bit grey or BGR frame.
MarkerDetection detect_markers(const cv::Mat& frame, const std::string& dictionary,
                               const MarkerOptions& options = {}) noexcept;

/// The dictionary names: "aruco_4x4_50" ... "aruco_7x7_1000", "aruco_original", "apriltag_16h5",
/// "apriltag_25h9", "apriltag_36h10", "apriltag_36h11". Names are matched case-insensitively, and
/// OpenCV's own names are accepted too ("DICT_4X4_50", "DICT_APRILTAG_36h11").
std::vector<std::string> marker_dictionaries();

/// Number of markers (ids 0 .. n − 1) in `dictionary`, or 0 for an unknown name.
int marker_dictionary_size(const std::string& dictionary) noexcept;

/// The cells of marker `id` (see the header comment) into `bits`. unknown_dictionary, or
/// non_finite_input for an id outside [0, marker_dictionary_size()); `bits` is then empty.
Status marker_bitmap(const std::string& dictionary, int id, cv::Mat& bits) noexcept;

/// How find_marker() looks for one marker (see find_marker()).
struct MarkerSearchOptions {
  MarkerOptions detect{};         ///< the detection run in the window
  /// ... for a marker predicted at least large_side px a side: the classic candidate search is 4×
  /// cheaper than the AprilTag quad detector and, the edges refined after, as accurate on such a
  /// marker (docs/markers.md); `detect` runs when it misses.
  MarkerOptions large = {CornerRefinement::subpix, false, 3, 10.0, false, false, 1.0};
  double large_side = 30.0;       ///< [0, 100000] px; 100000: always `detect`
  /// The window: the predicted corners' bounding box grown by margin × their side + margin_px
  /// each way (the prediction's error: motion the prediction did not foresee).
  double margin = 0.5;            ///< [0, 10]
  double margin_px = 12.0;        ///< [0, 1000] px
  /// The window is resampled so that the marker is about this many px a side in it: the cost no
  /// longer grows with the marker, and a small marker is enlarged for the quad detector, which
  /// misses markers under ~25 px. [16, 1000] px
  double window_side = 48.0;
  /// The corners are then refined at full resolution: the border's four outer edges found along
  /// their normals within ± this fraction of a cell (the marker's side / (bits + 2): inside the
  /// border cell and the quiet zone; at least 1 px, at most 3), a line fitted to each, the corners
  /// their intersections.
  /// [0, 0.5]; 0 = the window detection's corners as they are.
  double refine_cell_fraction = 0.4;
  /// ... for markers at least this large [px] (a smaller one's cells are too few pixels). [0, 100000]
  double refine_min_side = 0.0;
  /// Full-frame search (no prediction, or the marker is not in the window): the frame scaled down
  /// so that its larger side is at most this [px] (0 = full resolution), then the window search
  /// at full resolution around what it found. [0, 100000]
  int full_frame_max_side = 0;
  /// The full-frame search's detection: it only locates the marker (the window search then gives
  /// the corners), so the cheapest that finds small ones: the classic candidate search (ArUco3
  /// mode missed every marker under 45 px at 640×480, docs/markers.md).
  MarkerOptions full_frame = {CornerRefinement::none, false, 5, 10.0, false, false, 1.0};
  /// The full-frame search of an AprilTag family (apriltag_16h5, apriltag_25h9, apriltag_36h11)
  /// through the AprilTag 3 library when relalt is built with it (apriltag_library_version()):
  /// measured, it finds markers of 16–24 px that OpenCV's search misses and locates a marker at
  /// 1080p in about half its time (docs/markers.md). false: OpenCV's search (`full_frame`).
  bool full_frame_apriltag_library = true;
  /// The library's quad decimation (its quads found at 1/decimate resolution, their edges at full
  /// resolution): 0 = from the frame's larger side, 1 up to 1000 px, 1.5 up to 1500 px, else
  /// side / 960 rounded (1080p: 2, 4K: 4); or 1.5 or a whole number in [1, 8] (the library's
  /// decimation: other factors find nothing).
  double full_frame_apriltag_decimate = 0.0;
  /// The library's segmentation skips regions whose local contrast (white − black around a pixel)
  /// is below this [grey levels, 0–255]: flat texture costs no cluster and no quad fit. Measured at
  /// 1080p over an aerial photo: 5 (the library's default) 28 ms, 30 22 ms, 40 21 ms, every marker of
  /// 20–160 px still found down to a contrast of ~50 levels (a marker at a fifth of full scale);
  /// 50 lost those (docs/markers.md).
  int full_frame_apriltag_min_contrast = 30;
  /// A first pass of the library that skips regions under this contrast [grey levels, 0–255];
  /// the search goes down to full_frame_apriltag_min_contrast only when it found none of the
  /// markers asked for. A marker in clear light (~150–250 levels from black to white) costs the
  /// first pass only; a frame without the marker, or a hazy one, costs both. Measured at 1080p over
  /// an aerial photo (bench/marker_landing.py speed): marker found 9 ms (one pass at 30: 27 ms),
  /// marker absent 31 ms (25 ms). At most full_frame_apriltag_min_contrast: one pass.
  int full_frame_apriltag_first_contrast = 100;
};

/// The AprilTag 3 library's version that relalt was built with ("3.3.0"), or "" without it.
const char* apriltag_library_version() noexcept;

/// Empty when valid, else the first bad field and its range.
const char* describe_marker_search_options(const MarkerSearchOptions& o) noexcept;

/// Where find_marker() found the marker.
enum class MarkerSearch : std::uint8_t {
  none = 0,    ///< not found
  window,      ///< in the window around the predicted corners
  full_frame,  ///< by the full-frame search
};

/// Stable snake_case name, e.g. "window".
const char* to_string(MarkerSearch s) noexcept;

/// One marker looked for by find_marker().
struct MarkerFind {
  Status status = Status::marker_not_found;  ///< ok, marker_not_found, or as detect_markers()
  std::string message;                       ///< empty when ok, else why not
  Marker marker{};                           ///< the marker's corners when found
  MarkerSearch search = MarkerSearch::none;  ///< where it was found
};

/// Marker `id` of `dictionary` in `frame`, looked for first in a window around `predicted` (its 4
/// corners in the order above, e.g. the last ones moved by the tracker; nullptr or a non-finite
/// corner: no prediction), then, when it is not there, in the whole frame at a reduced
/// resolution. The corners always come from a detection at (or refined at) full resolution
/// where it finds the marker; their accuracy and cost are measured in docs/markers.md.
MarkerFind find_marker(const cv::Mat& frame, const std::string& dictionary, int id, const Vec2* predicted,
                       const MarkerSearchOptions& options = {}) noexcept;

/// A PointDetector for Pipeline (pipeline.hpp, known shape: KnownShape::square(side)): the four
/// corners of marker `id` of `dictionary`, in the order above. It returns unknown_dictionary,
/// marker_not_found (the marker is not in the frame), bad_shape (the pipeline's shape has not 4
/// points), or detect_markers()'s status for a bad frame.
PointDetector marker_detector(const std::string& dictionary, int id, const MarkerOptions& options = {});

/// A PointDetector that runs find_marker(): the points the pipeline passes in are the prediction
/// (pipeline.hpp), the points out the found corners.
PointDetector marker_search_detector(const std::string& dictionary, int id, const MarkerSearchOptions& options = {});

// ---- landing pads: several markers of one dictionary (pad.hpp: the pad frame and the fit) -------

/// How find_pad() looks for the markers of a pad.
struct PadSearchOptions {
  MarkerSearchOptions search{};  ///< each marker's window search, and the full-frame search
  /// A marker is looked for only when its predicted corners are all inside the frame by this many
  /// px and its predicted side is at least min_side px (a marker beyond the frame's edge or too
  /// small to decode costs a window search and finds nothing).
  double edge_px = 2.0;          ///< [0, 1000]
  double min_side = 12.0;        ///< [4, 100000] px
};

/// Empty when valid, else the first bad field and its range.
const char* describe_pad_search_options(const PadSearchOptions& o) noexcept;

/// The markers of a pad found in one frame.
struct PadFind {
  Status status = Status::marker_not_found;  ///< ok when at least one marker was found
  std::string message;                       ///< empty when ok, else why not
  PadCorners corners{};                      ///< corners[m] of marker m when found[m] (pad.hpp)
  std::array<MarkerSearch, kMaxPadMarkers> search{};  ///< where each was found (none: not found)
  int n_markers = 0;                         ///< the pad's
  int n_found = 0;
  /// Every marker's corners where the pad's plane homography (fitted to the found corners) puts
  /// them, found or not (NaN when nothing was found): the prediction of the next frame.
  std::array<std::array<Vec2, 4>, kMaxPadMarkers> projected{};
};

/// The markers of `pad` (dictionary `dictionary`) in `frame`. `predicted`: 4 corners per marker
/// (pad order, 4·n_markers points; nullptr or a non-finite corner: no prediction for that marker).
///   1. each marker predicted inside the frame and at least min_side px: the window search of
///      find_marker() (no full-frame search per marker);
///   2. none found: one full-frame search for all the pad's ids, then each one's window search;
///   3. the markers not yet looked for: predicted by the homography of the found markers' corners
///      (pad plane → image), and window-searched where that puts them inside the frame, so a
///      marker entering the view is found in the frame it enters.
/// Statuses: ok, marker_not_found, unknown_dictionary, check_pad()'s, non_finite_input (frame,
/// options). May allocate (OpenCV's detection).
PadFind find_pad(const cv::Mat& frame, const std::string& dictionary, const MarkerPad& pad,
                 const Vec2* predicted, const PadSearchOptions& options = {}) noexcept;

/// find_pad() over a video: each frame's prediction is the last frame's projected corners moved by
/// their per-frame motion between the last two frames where the pad was found.
class PadTracker {
 public:
  /// std::invalid_argument for an unknown dictionary, a pad check_pad() rejects, an id beyond the
  /// dictionary, or bad options.
  PadTracker(std::string dictionary, const MarkerPad& pad, const PadSearchOptions& options = {});
  /// The pad in the next frame (find_pad() with the prediction); remembers it for the next.
  PadFind find(const cv::Mat& frame) noexcept;
  /// Forget the motion (the next frame is searched without a prediction).
  void reset() noexcept;
  const MarkerPad& pad() const noexcept { return pad_; }
  const std::string& dictionary() const noexcept { return dictionary_; }

 private:
  std::string dictionary_;
  MarkerPad pad_;
  PadSearchOptions options_;
  std::array<Vec2, kMaxPadPoints> last_{}, step_{};
  int have_ = 0;  ///< frames with the pad remembered (0, 1, 2: with a motion)
  int since_ = 0; ///< frames since the last one where it was found
};

/// A PadDetector for Pipeline (pipeline.hpp, made with the same MarkerPad): a PadTracker's find()
/// per frame (its own prediction from the frames before). std::invalid_argument as PadTracker.
PadDetector pad_detector(const std::string& dictionary, const MarkerPad& pad, const PadSearchOptions& options = {});

}  // namespace relalt
