// relalt/markers.hpp — ArUco and AprilTag markers found in a frame, each with its id and four
// sub-pixel corners (room "markers", issue 11), so that a target is acquired without a click.
//
// OpenCV's aruco module (OpenCV 4.6, Debian's libopencv-contrib-dev) does the detection. Library
// target relalt::markers (it links opencv_aruco, which the flight library relalt::relalt does
// not); not included by relalt.hpp. marker_bitmap() gives the simulator (sim.hpp, style marker)
// its cells, so the simulator itself stays free of the contrib module.
//
// Conventions
//   Pixels (u, v): u right, v down, origin at the CENTRE of the top-left pixel (OpenCV, DESIGN §1).
//   Corners: the four OUTER corners of the marker's black border, in OpenCV's order: clockwise
//     as seen in the image, starting at the top-left corner of the marker as printed (0 top-left,
//     1 top-right, 2 bottom-right, 3 bottom-left of the printed marker, wherever the marker is
//     turned in the image). The side between corners 0 and 1 is the top of the print.
//   Bitmaps (marker_bitmap): (n + 2) × (n + 2) cells, CV_8UC1, 1 = white and 0 = black, row 0 the
//     top of the print, including the one-cell black border (n = the dictionary's bits per side).
//     The marker needs a white quiet zone around it (≥ 1 cell) to be found.
//   Frames: 8-bit, 1 channel (grey) or 3 channels (BGR, converted to grey), any size.
//
// Corner refinement, measured (the figures: `ctest --test-dir build/test -R MarkerFigures
// --output-on-failure -V`, which prints them; docs/markers.md has the tables). Mean / max corner
// error in px, in the convention above:
//                          real photo (12 tags)   rendered, 30–200 px      found (rendered)
//     none                 0.82 / 1.96            0.60–0.78 / 2.1          from ~14 px
//     subpix (window 5)    0.81 / 4.15            0.19–0.40 / 1.2          from ~14 px
//     contour              0.69 / 1.08            0.26–0.71 / 0.96         from ~14 px
//     apriltag (raw)       0.61 / 0.95            0.65 / 1.05              from ~25 px
//     apriltag (default)   0.17 / 0.39            0.06–0.12 / 0.50         from ~25 px
//   Real photo: ViSP's AprilTag.pgm (visp-images-data), against the published corners of its 12
//   tags, which are in AprilTag's pixel convention (pixel centres at +0.5: AprilRobotics/apriltag
//   issue #121) and are compared here after −0.5 px in u and v. Rendered: apriltag_36h11 markers
//   warped by seeded homographies (cv::warpPerspective, 4× supersampled), Gaussian blur σ 0.8 px
//   and noise σ 2 gray levels; corners exact.
//   The default, apriltag: OpenCV's AprilTag 2 quad fit (CORNER_REFINE_APRILTAG) has the same
//   +0.5 px convention as the AprilTag library, so detect_markers() subtracts 0.5 px in u and v;
//   what remains is a bias of ≈ −0.04 px (rendered; the library's edge refinement: apriltag
//   issues #334, #345). Its drawbacks: it misses markers under ~25 px a side, and it is the
//   slowest (≈ 70 ms vs ≈ 11 ms for contour on the 640×480 photo, 2 shared cores): when it finds
//   nothing, a contour pass follows (MarkerOptions::contour_fallback), and Marker::refinement
//   says which method gave a marker. none and contour sit ≈ 0.5 px inside the border (they trace
//   the dark pixels' contour); subpix (cv::cornerSubPix on a fixed window) is pulled by the code
//   cells when the window is larger than a cell (4 px off on the photo).
//
// Errors: a MarkerDetection's status, never an exception or a crash: unknown_dictionary for a
// dictionary name OpenCV does not have, marker_not_found when no marker is in the frame (and for
// find() of an absent id, which returns nullptr), non_finite_input for an empty frame, a frame
// that is not CV_8UC1/CV_8UC3, or options out of range; `message` says what, in words.
// Cost: detection allocates (OpenCV's candidate lists); it is not for every frame of a flight
// program: detect once, then track the corners (tracker.hpp), re-detect every N frames.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "relalt/frames.hpp"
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
  /// finds markers down to ~14 px); Marker::refinement says which gave each marker.
  bool contour_fallback = true;
  int subpix_window = 5;        ///< subpix: half-size of the window [px], [1, 64]
  double min_side = 10.0;       ///< smallest marker side looked for [px], [4, 100000]
  bool detect_inverted = false; ///< also find markers printed white-on-black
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

}  // namespace relalt
