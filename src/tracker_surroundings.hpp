// Internal to the tracker: a point's surroundings, a window three times the tracking window's
// side sampled at pyramid level 1, which says whether the point moved with them
// (Impl::slid). See include/relalt/tracker.hpp, step 6.
//
// Coordinates: level-0 pixel centres at integers (OpenCV's convention); pyrDown puts level-1
// pixel (i, j) at level-0 (2i, 2j), so a level-0 position c is c / 2 on level 1.
#pragma once

#include <opencv2/core.hpp>

namespace relalt::detail {

/// Samples per side of the surroundings of a tracking window of side `window`: 3·window level-0
/// px at a 2 px spacing (31 for the default 21).
constexpr int surroundings_side(int window) noexcept { return 2 * ((3 * window) / 4) + 1; }

/// Bilinear samples of `img` (CV_8U) on the (2h+1)² grid c + M·(i, j), i, j ∈ [−h, h], row by
/// row, NaN where a sample lies outside [lo, hi] (both inclusive: the frame's part of img).
/// Returns the number of samples inside it, −1 (out unspecified) when the grid leaves img.
int sample_grid(const cv::Mat& img, const cv::Point2d& c, const cv::Matx22d& M, int h, const cv::Point2d& lo,
                const cv::Point2d& hi, float* out) noexcept;

/// Bilinear samples of `level1` (pyramid level 1, CV_8U) on the side² grid around level-0
/// position c, the grid's offsets (level-0 px, spacing 2) mapped through M, NaN where a sample
/// lies outside `valid` (level-0 coordinates: the frame's part of the image). False (out
/// unspecified) when a sample falls outside `level1`.
bool sample_surroundings(const cv::Mat& level1, const cv::Point2d& c, const cv::Matx22d& M, int side,
                         const cv::Rect2d& valid, float* out) noexcept;

/// Normalized cross-correlation of the n sample pairs where neither is NaN; NaN when fewer
/// than half of them are, or either set is flat.
double correlation(const float* a, const float* b, int n) noexcept;

}  // namespace relalt::detail
