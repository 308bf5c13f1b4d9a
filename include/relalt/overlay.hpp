// relalt/overlay.hpp — pictures of what was tracked: one frame's
// annotation, zoomed crops, a contact sheet, and a video writer with a codec fallback chain.
//
// When h looks wrong the first question is "where were the two points?"; these pictures answer
// it. Library target relalt::overlay (it needs OpenCV's imgcodecs and videoio, which the flight
// library relalt::relalt does not); not included by relalt.hpp.
//
// Conventions
//   Pixels (u, v): u right, v down, origin at the CENTRE of the top-left pixel (OpenCV, tracker.hpp).
//   Images: 8-bit, 1 channel (grey) or 3 channels (BGR); every picture made here is BGR.
//   Marks (colours BGR, overlay_colour below):
//     clicked point   a "+" cross, magenta (255, 0, 255) — the user's seed, drawn when given;
//     tracked point   a circle with its centre pixel set, coloured by the point's state:
//                     tracking green (0, 255, 0), reacquired orange (0, 165, 255), lost red (0, 0, 255);
//     the segment     between the two circles (not over the points), cyan (255, 255, 0) when the
//                     frame has an estimate, grey (160, 160, 160) otherwise; a known shape's N
//                     points (a marker's corners) are all drawn, joined by a closed outline of
//                     such segments, and the contact sheet has a crop of each.
//   The pixel nearest to a drawn position (cvRound of u, v) carries the mark's colour: a test
//   that reads it there fails if a mark is drawn in the wrong place.
//   Crops: the (2r+1)² source pixels centred on the pixel nearest to a point, magnified ×zoom by
//   nearest neighbour (each source pixel becomes a zoom×zoom block of its exact value: a pixel
//   is a pixel); pixels outside the frame are overlay_colour::outside. A source position p maps
//   to crop pixel (p − origin)·zoom + (zoom − 1)/2, origin = round(centre) − r (crop_position()).
//   Text is ASCII (OpenCV's Hershey fonts): "+/-" for ±.
//   A position that is not finite (a tracker that never started) is not drawn; that is not an error.
//
// Errors are an OverlayStatus, never an exception (OpenCV exceptions are caught: internal_error).
// These calls allocate (they make pictures); they are not for the per-frame hot path of a flight
// program: drawing one frame took 2.2 ms at 640×480 and 14 ms at 1920×1080 (through Python, on
// a shared 2-core VM), most of it the anti-aliased text.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "relalt/pad.hpp"
#include "relalt/pipeline.hpp"
#include "relalt/tracker.hpp"

namespace relalt {

enum class OverlayStatus : std::uint8_t {
  ok = 0,
  empty_frame,         ///< an image is empty
  bad_frame_type,      ///< an image is not CV_8UC1 or CV_8UC3
  bad_argument,        ///< an option or argument out of range (describe_overlay_options says which)
  frame_size_changed,  ///< OverlayWriter::write() with a size other than open()'s
  not_open,            ///< OverlayWriter::write() before a successful open()
  cannot_write,        ///< no codec opened and no PNG could be written, or a write failed
  internal_error,      ///< an OpenCV call threw (e.g. out of memory)
};

/// Stable snake_case name, e.g. "frame_size_changed".
const char* to_string(OverlayStatus s) noexcept;

/// The marks' colours (BGR). See the header comment.
namespace overlay_colour {
inline const cv::Scalar click{255, 0, 255};
inline const cv::Scalar tracking{0, 255, 0};
inline const cv::Scalar reacquired{0, 165, 255};
inline const cv::Scalar lost{0, 0, 255};
inline const cv::Scalar segment{255, 255, 0};
inline const cv::Scalar segment_no_estimate{160, 160, 160};
inline const cv::Scalar outside{64, 0, 48};  ///< crop pixels beyond the frame
}  // namespace overlay_colour

/// Colour of a tracked point in `state`.
const cv::Scalar& state_colour(PointState state) noexcept;

/// Points an annotation holds: every corner of a landing pad (a contact sheet crops the first
/// kMaxShapePoints of them).
constexpr int kMaxAnnotationPoints = kMaxPadPoints;

/// What is drawn on one frame. NaN fields are not drawn.
struct FrameAnnotation {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  int frame = -1;      ///< "frame k" when ≥ 0
  double time = nan;   ///< "t 1.234 s" when finite
  /// Tracked positions [px] and states: the first n_points are drawn.
  std::array<cv::Point2d, kMaxAnnotationPoints> points{{{nan, nan}, {nan, nan}}};
  std::array<PointState, kMaxAnnotationPoints> states{{PointState::lost, PointState::lost}};
  /// 2, a known shape's N (a marker's four corners) or a pad's found corners (4 a marker): all
  /// drawn, joined in order as a closed outline (numbered when at most kMaxShapePoints).
  int n_points = 2;
  /// Points per closed outline, consecutive (a pad: 4, one outline per marker); 0: one through all.
  int outline = 0;
  double altitude = nan;        ///< h [m]: "h 12.345 +/- 0.050 m" when finite, else "no estimate"
  double altitude_sigma = nan;  ///< σ_h [m]
  bool has_estimate = false;    ///< colours the segment
  std::string status;           ///< "ok", or why there is no estimate (status_text())
  /// The user's clicks (frame 0): crosses, and the offset tracked − click written beside each point.
  std::array<cv::Point2d, 2> clicks{{{nan, nan}, {nan, nan}}};
};

/// "ok", or the pipeline status and why, e.g. "point_lost: point 2 lost (not_found)",
/// "no_telemetry: stale_telemetry", "estimate_failed: ray_above_horizon".
std::string status_text(const PipelineResult& r);

/// The annotation of a pipeline result: frame, time, points, states, h ± σ, status_text().
FrameAnnotation annotation(const PipelineResult& r);

/// `frame` (grey or BGR) as BGR with the annotation drawn: both points, the segment, the clicks
/// and offsets when given, and a text box (frame, time, h ± σ or "no estimate", the status, the
/// two states) in a top or bottom corner away from the points. Marker size and font scale follow
/// the image size.
OverlayStatus draw_frame(const cv::Mat& frame, const FrameAnnotation& a, cv::Mat& out) noexcept;

/// Pixel coordinates in a zoom_crop() picture of a source position p (see the header comment).
cv::Point2d crop_position(const cv::Point2d& p, const cv::Point2d& centre, int radius, int zoom) noexcept;

/// The (2·radius+1)² source pixels around `centre` magnified ×zoom by nearest neighbour, BGR,
/// pixels outside the frame overlay_colour::outside (all of them for a non-finite centre).
/// radius in [1, 512], zoom in [1, 32], else bad_argument.
OverlayStatus zoom_crop(const cv::Mat& frame, const cv::Point2d& centre, int radius, int zoom,
                        cv::Mat& out) noexcept;

struct ContactSheetOptions {
  int columns = 4;              ///< panels per row, [1, 64]
  int crop_radius = 15;         ///< source px each side of a point: (2r+1)² crops, [1, 200]
  int zoom = 4;                 ///< nearest-neighbour magnification of the crops, [1, 16]
  int max_header_width = 1280;  ///< the first frame at 1:1 up to this width, shrunk beyond, [64, 16384]
};

/// Where contact_sheet() put things (for callers that point into the picture, and for tests).
struct ContactSheetLayout {
  cv::Rect header;            ///< the first frame on the sheet
  double header_scale = 1.0;  ///< its scale (< 1 when shrunk to max_header_width)
  std::vector<std::vector<cv::Rect>> crops;  ///< per panel, each point's zoomed crop (inside its border)
};

/// Empty when valid, else the first bad field and its range.
const char* describe_overlay_options(const ContactSheetOptions& o) noexcept;

/// A contact sheet (BGR): at the top the first frame drawn with annotations[0] (give its clicks:
/// the crosses and the click → tracked offsets are the point of it), beside it a legend, the
/// offsets in numbers and `notes` (one line each); below, one panel per frame — both points'
/// zoomed crops centred on the tracked positions (a border in the state's colour; the first
/// frame's crops show the clicks too) and the frame number, status, states, h and σ_h.
/// frames[i] goes with annotations[i]; frames[0] is the first frame (usually frame 0).
/// bad_argument for different lengths, no frames or bad options; empty_frame / bad_frame_type
/// for a bad image.
OverlayStatus contact_sheet(const std::vector<cv::Mat>& frames, const std::vector<FrameAnnotation>& annotations,
                            const std::vector<std::string>& notes, const ContactSheetOptions& options,
                            cv::Mat& out, ContactSheetLayout* layout = nullptr) noexcept;

/// What an OverlayWriter writes to.
enum class OverlayOutput : std::uint8_t { none = 0, video, png_folder };

struct OverlayWriterOptions {
  /// FourCCs tried in order, each with its container: mp4v → <stem>.mp4, anything else → <stem>.avi.
  std::vector<std::string> codecs{"mp4v", "MJPG"};
  bool png_fallback = true;  ///< when no codec opens: <stem>/000000.png, 000001.png, ...
};

/// cv::VideoWriter at the input's frame rate, with a fallback chain: the first codec that
/// opens, else a folder of PNGs. Frames are BGR (grey is converted) of the size given to open().
class OverlayWriter {
 public:
  OverlayWriter() = default;
  ~OverlayWriter();
  OverlayWriter(const OverlayWriter&) = delete;
  OverlayWriter& operator=(const OverlayWriter&) = delete;

  /// Opens the first output that works. bad_argument for a non-finite or non-positive fps, a
  /// non-positive size or a codec name that is not 4 characters; cannot_write when nothing opens.
  OverlayStatus open(const std::string& stem, double fps, cv::Size size,
                     const OverlayWriterOptions& options = {}) noexcept;
  OverlayStatus write(const cv::Mat& frame) noexcept;
  /// Finishes the file (also done by the destructor).
  void close() noexcept;

  OverlayOutput output() const noexcept { return output_; }
  const std::string& path() const noexcept { return path_; }    ///< the file or folder written
  const std::string& codec() const noexcept { return codec_; }  ///< "mp4v", "MJPG", ... or "png"
  long frames() const noexcept { return frames_; }              ///< frames written

 private:
  cv::VideoWriter video_;
  cv::Size size_{};
  OverlayOutput output_ = OverlayOutput::none;
  std::string path_, codec_;
  long frames_ = 0;
  bool open_ = false;
  cv::Mat bgr_;  // grey → BGR buffer
};

}  // namespace relalt
