// The AprilTag 3 library (Debian's libapriltag) as the markers' full-frame search.
//
// Measured beside OpenCV 4.6's detectors (docs/markers.md, "The detector chosen by measurement"):
// on a whole frame it finds small markers OpenCV misses (16 of 18 markers of 16–24 px at 640×480,
// OpenCV 8) and locates a marker at 1080p in about half the CPU time. The corners it gives are
// converted to the header's convention (markers.hpp: pixel centres at integer coordinates, the
// marker's own top-left first, clockwise); the window search then refines them.
//
// Built without the library (RELALT_WITH_APRILTAG off, or libapriltag-dev not found), every call
// says it is not available and the callers use OpenCV's search.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "relalt/frames.hpp"

namespace relalt::detail {

/// True when relalt was built with the AprilTag 3 library.
bool apriltag_library_available() noexcept;

/// The library's version ("3.3.0"), or empty when not built with it.
const char* apriltag_library_version() noexcept;

/// True when the library decodes `dictionary` (relalt's names: apriltag_16h5, apriltag_25h9,
/// apriltag_36h11) and relalt was built with it.
bool apriltag_library_decodes(const std::string& dictionary) noexcept;

/// Marker `id` of `dictionary` searched in the whole of `grey` (CV_8UC1) at the library's quad
/// decimation `decimate` (≥ 1; the quads are found at 1/decimate resolution, their edges refined
/// at full resolution) and local contrast `min_contrast` (grey levels between the white and the
/// black around a pixel for it to be segmented: the library's min_white_black_diff). False when
/// not found, not decodable or not available. Thread-safe: each thread keeps its own detector per
/// family (building one takes tens of ms: the decode table).
bool apriltag_library_find(const cv::Mat& grey, const std::string& dictionary, int id, double decimate,
                           int min_contrast, std::array<Vec2, 4>* corners);

/// Every marker of `dictionary` found so, as (id, corners), one per id (the most confident), sorted
/// by id; empty when none, not decodable or not available.
std::vector<std::pair<int, std::array<Vec2, 4>>> apriltag_library_find_all(const cv::Mat& grey,
                                                                           const std::string& dictionary,
                                                                           double decimate, int min_contrast);

}  // namespace relalt::detail
