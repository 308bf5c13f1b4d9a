// Internal to the tracker: what init() does with a seed (refinement, trackability) and the
// blob centre that refine = blob re-measures every frame. See include/relalt/tracker.hpp.
//
// Coordinates: every function works in the coordinates of the grey crop (or derivative image)
// it is given, pixel centres at integers (OpenCV's convention); callers add the crop origin.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "relalt/tracker.hpp"

namespace relalt::detail {

/// Eigenvalues of the structure tensor Σ ∇I ∇Iᵀ / n over a window² patch centred (bilinearly)
/// at p, in OpenCV's minEigThreshold units (what TrackerOptions::min_eigen is in).
struct Tensor {
  double lmin = 0.0, lmax = 0.0;
  double isotropy() const noexcept { return lmax > 0.0 ? lmin / lmax : 0.0; }
};

/// `deriv`: Scharr derivatives (CV_16SC2, as buildOpticalFlowPyramid's level 0). False when the
/// window does not fit.
bool structure_tensor(const cv::Mat& deriv, const cv::Point2d& p, int window, Tensor* t);

/// The integer pixel within `radius` of p whose window is the most trackable (largest smallest
/// eigenvalue among those with isotropy ≥ min_isotropy); NaN when there is none.
cv::Point2d most_trackable(const cv::Mat& deriv, const cv::Point2d& p, double radius, int window,
                           double min_eigen, double min_isotropy);

/// Two maxima of the Shi–Tomasi response are separate corners (not one corner's lobe) when the
/// response along the segment between them dips below this fraction of the weaker one. Measured
/// on renders of dark squares on a photograph (bench/corner_refusal.py): one L-corner smeared by a
/// 9–11 px motion blur, whose lobe has two maxima 3–6 px apart, dips to 0.49–1 of them; the two
/// corners at a bar's end, 6–10 px apart (sharp, or blurred by σ ≤ 1 px), to 0–0.46.
constexpr double kCornerSaddle = 0.5;

/// Whether maxima a and b (crop pixels) of grey's Shi–Tomasi response (blockSize block_size) are
/// two corners: the response along the segment ab falls below kCornerSaddle × the weaker of them.
bool separate_corners(const cv::Mat& grey, const cv::Point2f& a, const cv::Point2f& b, int block_size);

/// refine = corner: the strongest Shi–Tomasi corner within seed_radius of `seed` (full-frame
/// pixels of `frame`), sub-pixel, if no other corner of corner_ambiguity × its strength lies in
/// the search disc (seed_radius + 2 px), 3 px away at least and separated from it by a dip of
/// the response (separate_corners). none, or no_corner / ambiguous_corner; for ambiguous_corner,
/// `candidates` (if given, 2 points) receives both corners, sub-pixel, the strongest first.
LossCause refine_corner(const cv::Mat& frame, const cv::Point2d& seed, const TrackerOptions& o,
                        cv::Point2d* out, cv::Point2d* candidates = nullptr);

/// A blob's size and polarity, fixed at init().
struct Blob {
  double radius = 0.0;  ///< px, equivalent radius of the thresholded blob at init
  int polarity = 0;     ///< +1 bright on dark, −1 dark on bright
};

/// Scratch for blob_centre (a ring of background samples), sized once so that the per-frame
/// re-centring allocates nothing.
struct BlobScratch {
  std::vector<float> ring;
};

/// refine = blob: the closed blob under `seed` (full-frame pixels of `frame`) and its weighted
/// centre. none, or no_blob.
LossCause refine_blob(const cv::Mat& frame, const cv::Point2d& seed, const TrackerOptions& o,
                      cv::Point2d* centre, Blob* blob, BlobScratch* scratch);

/// Background-subtracted, intensity-weighted centre of `blob` near `guess` in the grey image
/// `grey`, iterated until it settles. The background is the median of a ring around the blob;
/// weights below a fifth of the peak contrast are cut, so noise outside the blob does not pull
/// it. False when the blob is not there (contrast below min_contrast / 2) or its window does not
/// fit in `grey`.
bool blob_centre(const cv::Mat& grey, const cv::Point2d& guess, const Blob& blob, double min_contrast,
                 BlobScratch* scratch, cv::Point2d* centre);

/// Radius of the window blob_centre reads around its guess, for a blob of `radius`.
int blob_window_radius(double radius) noexcept;

}  // namespace relalt::detail
