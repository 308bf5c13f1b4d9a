// relalt/tracker.hpp — the two-point target tracker (docs/design.md, Architecture: the tracker).
//
// Conventions
//   Pixels (u, v): u right, v down, origin at the CENTRE of the top-left pixel — OpenCV's
//   convention and the one relalt's camera model uses. Every position in and out of this
//   header is in full-frame pixels of the frame passed in, whatever crops are used inside.
//   Frames: 8-bit, 1 channel (grey) or 3 channels (BGR, OpenCV's order), any size; every frame
//   of a track has the size of the frame given to init(). Only the regions around the two
//   points are read (and, for BGR, converted to grey).
//   The tracker uses nothing of the estimator: it knows pixels, not cameras.
//
// init(): a seed is a PHYSICAL point — the end of a bar, a dot, a lamp, a marking — and the target's
// length is the distance between those points: moving a seed by δ px biases h by ≈ δ/ℓ_px
// (docs/design.md, The math). So the seed is tracked exactly where it was given, unless refinement is asked for
// (TrackerOptions::refine), which is bounded and reported (TrackedPoint::refine_offset):
//   none    (default) the seed is the point, to sub-pixel: the patch centred on it is tracked.
//   corner  the paper's Shi–Tomasi refinement (cv::goodFeaturesToTrack in a disc of seed_radius,
//           default 2 px, then cv::cornerSubPix), only when the corner is unambiguous: no second
//           corner of at least corner_ambiguity × its strength in the search disc (seed_radius
//           + 2 px: a Shi–Tomasi maximum lies up to ~1.5 px inside its corner). A second maximum
//           is a second corner only 3 px away at least and with the response dipping below half
//           the weaker maximum between them: motion blur stretches one corner's response into a
//           ridge with two maxima, which is one corner. A refusal gives both corners
//           (TrackedPoint::corner_candidates).
//   blob    the intensity-weighted centre of the bright or dark blob under the seed (a dot, a
//           light, a circular marker) of radius ≤ blob_max_radius; tracked as a blob centre: each
//           frame the tracked position is re-centred on the blob's weighted centre (background
//           subtracted, iterated), which stays on the blob's centre under scale change, blur and
//           exposure change, where a patch's best correlation may not.
// Then the point's patch (the LK window) must be trackable: the smallest eigenvalue of its
// structure tensor at least min_eigen (not flat), and the ratio of the smallest to the largest
// at least min_isotropy (not a straight edge: the aperture problem, where the point could slide
// along the edge). A point that fails is refused (status untrackable_seed, cause low_texture or
// edge) and never moved: TrackedPoint::suggestion gives the most trackable spot within
// suggest_radius of it, for the user to choose.
//
// What happens per frame, per point (cost independent of the frame size)
//   1. Predict: last position + last frame-to-frame motion (constant velocity). A lost point
//      is predicted at its measured partner plus their offset in the last frame both were
//      CONFIDENT (NCC ≥ template_update_quality): the two points belong to one rigid target.
//      Without a measured partner it coasts on its own velocity, damped, from its last confident
//      position (the frames just before a loss may already have slid onto the occluder).
//   2. Crop a square region of interest (ROI) of side S around the prediction,
//        S = 2·⌈max_motion + (window/2 + 2)·2^max_level⌉,
//      so that the LK window fits inside the crop at every pyramid level wherever the point
//      lands within max_motion of the prediction; build its pyramid (with Scharr derivatives)
//      once. That pyramid is the "previous" one of the next frame: it is never rebuilt.
//      Crop parts outside the frame replicate the edge, and their derivatives are zeroed, as
//      OpenCV's full-frame LK does, so they carry no weight.
//   3. Pyramidal Lucas–Kanade (cv::calcOpticalFlowPyrLK on the ROI pyramids) from the previous
//      ROI to the current one, seeded with the prediction. Minimum-eigenvalue test: the LK
//      window's (OpenCV's minEigThreshold measure) must reach min_eigen; the result must lie
//      within max_motion of the prediction (what the ROI was sized for).
//   4. Forward–backward check: track the result back to the previous frame (seeded at the start
//      point); the distance to the start must not exceed fb_threshold.
//   5. Refinement: inverse-compositional affine alignment of the point's KEY window (window², a
//      grey patch kept from an earlier frame with its steepest-descent images and Hessian) onto
//      the current ROI, started at LK's result with the key's last deformation. Translational
//      LK follows the window's texture rather than its centre when the window rotates or scales
//      (a bias ∝ the rotation that would accumulate frame after frame); the affine model removes
//      it, and aligning to a key rather than to the previous frame keeps the alignment noise
//      from adding up. The window is matched to the key in mean and standard deviation (an
//      exposure change does not bias it) and samples outside the frame are masked out.
//      The deformation is held by a weak prior at the last frame's (1 % of the deformation
//      entries' mean curvature): a corner's window leaves the scale along each of its edges
//      unconstrained, and without it that entry random-walks with the noise until the window is
//      stretched off its content. What it does to the baseline's direction is also pulled (at
//      30 % of that curvature) towards what the baseline did between the key's frame and this
//      one (the partner's position — aligned, or LK's before its own alignment — minus this
//      iteration's): both points lie on one target, whose view deforms alike at both to first
//      order, while a corner's window barely tells its own scale (two straight edges look alike
//      at any scale). Left free, the scale lags the truth (0.95 against 0.80 after a 20 %
//      shrink), the window's content no longer matches, and the alignment stops converging.
//      Across the baseline two points show nothing: a plane turning more oblique shrinks along
//      one direction only. That part is pulled towards a similarity's (the baseline turned by
//      90°) at a tenth of the weight; pulling the whole rotation and scale to the baseline's took
//      a square's corners on a face turning from frontal to oblique up to 2.9 px off (plain LK
//      2.1 px). Both points take their LK step before either is aligned.
//      Motion blur: a frame blurrier than the key (its structure tensor, over its variance, weaker
//      than the key's mapped through the deformation by 1.15× in some direction), or one the
//      sharp key fails on, is aligned to the key BLURRED AS THE FRAME IS: the key keeps a wider
//      patch; the smear, a box along a centred segment of 2–10 px in one of 16 directions, is the
//      one whose blurred key best matches the frame's window, used when it halves the residual of
//      the unblurred key. A sharp key aligned to a smeared window is off by ~0.2 px (the window's
//      content is not symmetric about the point, ~0.4 px at 9 px); the blurred key is not. Motion
//      smears both points alike, while an occluder's edge or the point's own change of look, which
//      a smear mimics, is one point's: a smear over 6 px is used only where the partner's window
//      in the same frame is best matched by one within 2 px and 22.5° of it, one of 6 px at most
//      only where it also halves the residual of the partner's key against the partner's window
//      (or the partner has no LK step in this frame). One over 6 px also needs the frame to have lost,
//      along it, the share of the key's gradient energy the smear takes (within 1.15×): a key cut
//      from a smeared frame, smeared again, fits a frame smeared another way better than the key
//      alone, but with a bias, and the frame keeps more of that energy; otherwise the best smear
//      of 6 px at most. Longer smears, or a key smeared itself in another direction (no segment
//      fits), fall back to the sharp key.
//      Every new key carries its frame's error into all later frames, so keys are replaced
//      rarely, and never from a frame blurrier than the key (by 1.1× in some direction): when
//      the deformation exceeds rekey_deformation (after a converged alignment), or when the
//      alignment fails on a frame as sharp as the key. On a noisy or JPEG'd frame the alignment
//      may settle at the iteration cap (last step < 0.03 px): its position is used, the key kept.
//      A failure on a blurrier frame keeps the key and LK's position, up to 3 such frames in a
//      row. refine = blob has no blur bias on a dot (a smear's weighted centre is its
//      mid-exposure centre).
//   5b. refine = blob: the position is re-centred on the blob's weighted centre (see init()).
//   6. The refined position must lie inside the frame [0, W−1]×[0, H−1] (OpenCV's LK may report
//      status 1 for points outside the image), and the normalized cross-correlation (NCC) of its
//      neighbourhood with the
//      point's template (template_size², grey) must reach min_quality: this catches drift onto
//      an occluder or a look-alike that LK and the backward pass agree on (a passer-by dragging
//      the point scores 0.6–0.7; the point itself, partly covered, 0.85 and more). Where the key
//      alignment did not converge (the position is LK's, or where the alignment stopped short)
//      the NCC must reach template_update_quality instead: an occluder arriving can push LK a
//      few px off the point with an NCC just above min_quality. And the point must have moved
//      with its SURROUNDINGS (a window of three times the side, 61×61 px for the default 21,
//      sampled at pyramid level 1, cut with the key, through the key's deformation): where it
//      moved over 1 px against where its partner's motion since its last such frame puts it,
//      those surroundings may not correlate better (by 0.05) at that prediction than at the
//      point (cause slid). An occluder's edge passing over a corner makes a corner of the same
//      look that moves with the occluder, whose NCC stays high; the window follows it, the
//      wider surroundings stay on the scene. Where the points move apart for real (rotation,
//      scale, perspective), the surroundings move with the point. Where the occluder covers the
//      surroundings too, the window's mean grey says it: a point that so moved while its
//      window's mean changed by more than a third (log 0.3) since its key was cut, and by as
//      much against its partner's over the same frames (a change of exposure is both points'),
//      slid too. A point that is
//      not sure of itself is lost, not measured: a frame gets h only from measured points.
//   Any failing test makes the point LOST in this very frame.
//   7. The template is refreshed from frames where the point tracked well (fb ≤
//      template_update_fb and NCC ≥ template_update_quality, fully inside the frame). The key
//      is never replaced on a frame below template_update_quality: that is an occluder arriving.
//   8. A lost point is searched for, in the frame it was lost and every frame after, by NCC
//      matching (cv::matchTemplate) of its template and of its first appearance (the template
//      of init(), which an occluder that crept in slowly cannot have spoilt) around its
//      prediction: within ±(3 px + 2 % of the two points' offset per frame since it was last
//      confident) of a measured partner's prediction (the same physical point, not a look-alike
//      farther away), ±search_radius without one. A peak ≥ reacquire_threshold that is a true
//      peak (not on the border of that gate: near the frame edge the template must be fully back
//      inside), refined by the key alignment, passing the minimum-eigenvalue test and keeping
//      half its seed's isotropy at least (a corner that became an edge is an occluder's outline),
//      and not contradicted by its surroundings (step 6, against the last position they held,
//      moved by the partner), re-acquires it (state reacquired for that frame, tracking
//      afterwards, velocity from the motion since it was last measured).
//   9. The covariance of each measured position (TrackedPoint::position_cov), from the evidence
//      of this frame: the key alignment's Gauss–Newton covariance s²·H⁻¹ (the translation block
//      of the inverse of the key window's 6×6 affine Hessian — of the blurred key's on a
//      blur-matched frame —, mapped through the key's deformation), with s² the alignment
//      residual's variance at the final position (grey
//      levels², after the gain/offset match: noise, blur, JPEG, an appearance change all raise
//      it), plus the disagreement of the window's centre (7×7) with the whole window — the
//      translation the centre's residual asks for, beyond the noise that the difference of the
//      two nested least-squares covariances predicts (the centre's from the residual's products
//      between samples up to 3 px apart: a misfit smooth across neighbours — a dot changing shape
//      under perspective, JPEG's blocks — moves the centre's estimate more than white noise of
//      the same variance), as a covariance along it: a window that
//      straddles an edge or a fold follows its surroundings, not the point —, plus (fb/2)² per
//      axis from the forward–backward disagreement, plus the covariance of the key's own
//      position (the error a new key carries into every later frame: the total covariance of
//      the frame it was cut from, 0 for init()'s key). Times pixel_sigma_scale²,
//      plus pixel_sigma_floor² per axis: what no alignment knows better (interpolation, JPEG,
//      the affine model), which the evidence alone puts at ~0.003 px on a still frame.
//
// States: a point is TRACKING, LOST or REACQUIRED; lost is never reported as tracking, and a
// measured (tracking or reacquired) position always lies inside the frame. Errors in the input
// (empty frame, wrong type, size change, bad options) are a TrackStatus, never an exception or
// a crash, and leave the tracker as it was.
//
// Allocation: the ROI buffers, pyramids, templates and key windows are allocated at init() and
// reused: in steady state (both points tracked) update() allocates no cv::Mat memory (tested
// with a counting cv::MatAllocator). OpenCV's calcOpticalFlowPyrLK still allocates a few small
// std::vector headers per call; re-acquisition searches allocate.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <memory>

namespace relalt {

/// Outcome of Tracker::init / Tracker::update as a whole.
enum class TrackStatus : std::uint8_t {
  ok = 0,
  not_initialized,      ///< update() before a successful init()
  bad_options,          ///< TrackerOptions out of range (see Tracker::validate)
  empty_frame,          ///< frame.empty()
  bad_frame_type,       ///< not CV_8UC1 or CV_8UC3
  frame_size_changed,   ///< frame size differs from the size given to init()
  bad_seed,             ///< a seed is non-finite or outside the frame
  no_corner_near_seed,  ///< refine = corner: no unambiguous corner within seed_radius (no_corner / ambiguous_corner)
  seeds_coincide,       ///< both points (after refinement) closer than min_separation
  internal_error,       ///< an OpenCV call threw (e.g. out of memory); the tracker is reset
  untrackable_seed,     ///< a seed's patch is flat or a straight edge (cause low_texture / edge)
  no_blob_at_seed,      ///< refine = blob: no closed bright or dark blob under a seed
};

/// What init() does to a seed before tracking it (see the header comment).
enum class Refine : std::uint8_t {
  none = 0,  ///< the seed is the point
  corner,    ///< an unambiguous Shi–Tomasi corner within seed_radius
  blob,      ///< the weighted centre of the blob under the seed, re-centred every frame
};

/// Per-point state.
enum class PointState : std::uint8_t {
  tracking = 0,  ///< followed by LK from the previous frame, all checks passed
  lost,          ///< not measured in this frame; position is the prediction
  reacquired,    ///< lost before (or LK failed in this frame) and found again by NCC matching
};

/// Why a point is lost (none when it is not).
enum class LossCause : std::uint8_t {
  none = 0,
  not_initialized,  ///< init() did not succeed
  no_corner,        ///< init(), refine = corner: no corner within seed_radius of this seed
  low_texture,      ///< minimum eigenvalue of the LK window below min_eigen
  lk_failed,        ///< LK reported failure (window left its pyramid, or no convergence)
  left_frame,       ///< the tracked position is outside the frame
  too_far,          ///< the tracked position is farther than max_motion from the prediction
  fb_error,         ///< forward–backward error above fb_threshold
  low_quality,      ///< NCC with the template below min_quality (below template_update_quality
                    ///< where the key alignment did not converge)
  not_found,        ///< still lost: the re-acquisition search found no match ≥ threshold
  edge,             ///< init(): the seed's patch is a straight edge (aperture problem)
  ambiguous_corner, ///< init(), refine = corner: two corners of similar strength near the seed
  no_blob,          ///< init(), refine = blob: no closed blob of enough contrast under the seed
  slid,             ///< it moved against its partner where its surroundings did not, or as
                    ///< its window's level changed unlike its partner's: an occluder's edge
                    ///< passing over it, which the window followed
};

struct TrackerOptions {
  // --- init(): what a seed becomes (see the header comment) ---
  Refine refine = Refine::none;  ///< none: the seed is the point; corner; blob
  double seed_radius = 2.0;      ///< px, corner: the corner must lie within this radius of the seed
  double corner_quality = 0.01;  ///< corner: goodFeaturesToTrack qualityLevel (relative to the strongest)
  int corner_block_size = 3;     ///< corner: goodFeaturesToTrack blockSize
  int subpix_half_window = 5;    ///< corner: cornerSubPix winSize (half side; the window is 2·this+1)
  double corner_ambiguity = 0.5; ///< corner: a second corner this strong (relative) nearby → ambiguous
  double blob_max_radius = 12.0; ///< px, blob: largest blob radius (the blob must close within it)
  double blob_min_contrast = 12.0; ///< grey levels, blob: blob peak vs its surround
  double min_isotropy = 0.05;    ///< smallest/largest structure-tensor eigenvalue below this → edge
  double suggest_radius = 10.0;  ///< px: where a refused seed's suggestion is looked for
  double min_separation = 2.0;   ///< px: points closer than this → seeds_coincide

  // --- update(): Lucas–Kanade on ROIs ---
  int window = 21;            ///< LK window side (odd)
  int max_level = 2;          ///< pyramid levels above full resolution (OpenCV's maxLevel)
  double max_motion = 20.0;   ///< px: largest distance of the true position from the prediction
  int lk_iterations = 30;     ///< LK iterations per level
  double lk_epsilon = 0.01;   ///< px: LK stops when the update is smaller
  /// OpenCV's minEigThreshold: minimum eigenvalue of the window's gradient matrix divided by
  /// the window area, with Scharr derivatives (≈ 32× the gradient in grey levels per pixel)
  /// and a 2⁻²⁰ scale; 1e-3 ≈ an RMS gradient of 1 grey level/px in the weaker direction.
  double min_eigen = 1e-3;
  double fb_threshold = 0.5;  ///< px: forward–backward error above this → lost
  bool predict = true;        ///< constant-velocity prediction (off: the last position)
  bool affine_refine = true;  ///< refine LK's result by affine alignment to a key window
  int affine_iterations = 10;     ///< iteration cap of that alignment, in [1, 100]
  double rekey_deformation = 0.3; ///< new key window when the key's affine deformation exceeds this

  // --- appearance and re-acquisition ---
  int template_size = 25;                ///< side (odd) of the grey template around each point
  double min_quality = 0.75;             ///< NCC with the template below this → lost (an occluder arriving)
  double template_update_quality = 0.85; ///< refresh the template only when NCC ≥ this ...
  double template_update_fb = 0.25;      ///< ... and the forward–backward error ≤ this (px)
  double search_radius = 32.0;           ///< px: re-acquisition search, ± around the prediction
  double reacquire_threshold = 0.85;     ///< NCC peak needed to re-acquire
  double coast_damping = 0.8;            ///< per-frame factor on a lost point's own velocity

  // --- the position's covariance (TrackedPoint::position_cov) ---
  /// Factor on the σ of the evidence-based covariance (the covariance × its square), (0, 100].
  /// With pixel_sigma_floor, the maximum-likelihood fit of |Δh| to σ_h over the 40 squares
  /// renders of seeds 101–140 (bench/tracker_seeds.py; exact attitude, so σ_h is the pixels'):
  /// |Δh| ≤ 2σ_h then holds in 95.3 % of their frames and 95.4 % of those of seeds 201–240.
  double pixel_sigma_scale = 1.04;
  /// σ [px] added in quadrature on each axis, [0, 10] (fitted with pixel_sigma_scale): what no
  /// alignment knows better (interpolation, JPEG, the affine model).
  double pixel_sigma_floor = 0.0225;
};

struct TrackedPoint {
  PointState state = PointState::lost;
  LossCause cause = LossCause::not_initialized;
  /// Full-frame pixels. Measured when tracking or reacquired; the prediction when lost (NaN if
  /// the tracker never started).
  cv::Point2d position{std::numeric_limits<double>::quiet_NaN(),
                       std::numeric_limits<double>::quiet_NaN()};
  /// px; NaN when not measured in this frame (lost before LK, re-acquired, init).
  double fb_error = std::numeric_limits<double>::quiet_NaN();
  /// NCC of the point's neighbourhood with its template, in [−1, 1]: the LK result's when
  /// tracking, the match peak when reacquired, the best peak found when lost in a search; NaN
  /// when not measured (e.g. too little of the template inside the frame).
  double quality = std::numeric_limits<double>::quiet_NaN();
  /// LK's minimum eigenvalue (min_eigen's units) at the previous position; NaN if not measured.
  double min_eigen = std::numeric_limits<double>::quiet_NaN();
  int frames_lost = 0;  ///< consecutive frames lost, 0 when tracking or reacquired
  /// px: what init()'s refinement moved the seed by (point − seed); (0, 0) with refine = none.
  /// The same in every frame of a track; NaN when init() did not get that far.
  cv::Point2d refine_offset{std::numeric_limits<double>::quiet_NaN(),
                            std::numeric_limits<double>::quiet_NaN()};
  /// Trackability of the point's patch at init(): the smallest eigenvalue of the structure
  /// tensor of the LK window (min_eigen's units) ...
  double trackability = std::numeric_limits<double>::quiet_NaN();
  /// ... and its ratio to the largest, in [0, 1] (≈ 0 on a straight edge, 1 on a dot).
  double isotropy = std::numeric_limits<double>::quiet_NaN();
  /// init() refused this seed (untrackable_seed): the most trackable spot within suggest_radius,
  /// for the user to consider; NaN otherwise. Never used by the tracker itself.
  cv::Point2d suggestion{std::numeric_limits<double>::quiet_NaN(),
                         std::numeric_limits<double>::quiet_NaN()};
  /// px²: covariance of `position` from the tracker's own evidence in this frame (see the header
  /// comment, step 9); NaN when not measured, at init() (the seed is the point) and without a key
  /// window (affine_refine off).
  cv::Matx22d position_cov = cv::Matx22d::all(std::numeric_limits<double>::quiet_NaN());
  /// init() refused this seed as ambiguous_corner: the two corners it could mean (full-frame
  /// pixels, sub-pixel, the strongest first), for the user to pass one of them; NaN otherwise.
  std::array<cv::Point2d, 2> corner_candidates{
      cv::Point2d{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()},
      cv::Point2d{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()}};
};

struct TrackResult {
  TrackStatus status = TrackStatus::not_initialized;
  std::array<TrackedPoint, 2> points{};

  /// Both points measured in this frame (tracking or reacquired) and status ok.
  bool both_measured() const noexcept {
    return status == TrackStatus::ok && points[0].state != PointState::lost &&
           points[1].state != PointState::lost;
  }
};

/// One tracker follows one pair of points. Not thread-safe: use one Tracker per thread (separate
/// trackers share nothing). A moved-from Tracker may only be destroyed or assigned to.
class Tracker {
 public:
  explicit Tracker(const TrackerOptions& options = {});
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  /// ok, or bad_options naming nothing: use describe_options() for the first bad field.
  static TrackStatus validate(const TrackerOptions& options) noexcept;
  /// Name and constraint of the first invalid field ("" when the options are valid).
  static const char* describe_options(const TrackerOptions& options) noexcept;

  /// Starts tracking the two seeds: as given (refine = none) or refined (corner, blob), after
  /// checking that each patch is trackable. On failure the tracker is left uninitialized and the
  /// result says which seed failed and why (state lost; cause low_texture / edge / no_corner /
  /// ambiguous_corner / no_blob; suggestion for an untrackable seed).
  TrackResult init(const cv::Mat& frame, const cv::Point2d& p1, const cv::Point2d& p2) noexcept;

  /// Tracks both points into `frame`. On an error status nothing changes and the points are
  /// those of the last result.
  TrackResult update(const cv::Mat& frame) noexcept;

  /// Forget the track (initialized() becomes false); buffers are kept.
  void reset() noexcept;
  bool initialized() const noexcept;
  const TrackerOptions& options() const noexcept;
  /// Side S of the square ROI each point's pyramid is built on (see the header comment).
  int roi_size() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Stable snake_case names, e.g. "frame_size_changed", "reacquired", "fb_error".
const char* to_string(TrackStatus s) noexcept;
const char* to_string(PointState s) noexcept;
const char* to_string(LossCause s) noexcept;
const char* to_string(Refine s) noexcept;
/// One sentence a user can act on.
const char* describe(TrackStatus s) noexcept;

}  // namespace relalt
