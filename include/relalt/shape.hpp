// relalt/shape.hpp — h from N ≥ 2 image points of a target of known shape (a marker's corners, a
// car's corners, a landing pad): every known distance is one more measurement of h (paper §IV,
// Eq. 15, once per pair) and a check on the others.
//
// Frames (docs/design.md, Conventions): NED local; camera OpenCV axes; C_cv maps NED components to camera ones.
// The target's points lie in the plane of normal n (NED); its rotation in that plane is unknown.
//
// Model: x_i the undistorted normalized coordinates of pixel i, s_i = (x_i, y_i, 1), d = C_cv·n̂,
//   a_i = s_i/(s_i·d)           (the ray to point i scaled to unit depth along n, altitude.hpp)
//   P_i = p_c + h·C_vc·a_i       (localization.hpp, paper Eq. 2)
// and each known distance l_k between points i_k and j_k measures h through
//   e_k(h) = h·q_k − l_k,   q_k = ‖a_i − a_j‖                          (= 0 without noise)
// h is the generalized least-squares fit of the M pairs:
//   h = qᵀ W l / qᵀ W q,   W = Σ_e⁺,   Σ_e = h² J_q Σ_px,θ J_qᵀ + Σ_l
// (Σ_l = diag(σ_l²) + σ_s² l lᵀ: independent length errors and a common scale error, e.g. a
// marker printed at the wrong size). With no noise model W = I: the closed form
// h = Σ l_k q_k / Σ q_k². Σ_e grows with h², so the fit runs twice (W at the first h, then at the
// second). Two points, one pair: h = l/q exactly, which is estimate()'s number (taken from it).
//
// Consistency: χ² = êᵀ W ê at the fitted h, χ²-distributed under the noise model with
// dof = rank − 1, the rank of Σ_e on the residuals' span U. Explicit distances are independent
// measurements: U = all M, dof = M − 1 with length noise. A shape given by its points is planar,
// and so is what the pixels make of it: both obey the plane's Cayley–Menger relations (4 corners:
// 6 distances, 5 degrees of freedom), so U is the span of the pixels' effect (rank 2N − 3) and
// dof = 2N − 4 (4 corners: 4; W = U (Uᵀ Σ_e U)⁺ Uᵀ). A wrong length, a wrong correspondence
// (swapped corners) or a bad attitude make χ² large; a scale error common to every length cannot
// be seen (it is a change of h). dof = 0 (two points, or no noise model) means no test. The test is
// first order: points only a few σ apart bias ‖Δ‖ by σ²/(2‖Δ‖) and inflate it.
// p_value = P(χ²_dof ≥ χ²); ShapeOptions::min_p_value > 0 turns it into a gate.
//
// Covariance (first order, like uncertainty.hpp; same small-angle attitude convention δθ in NED):
//   J_h_z = −qᵀW (h J_q_z − J_l_z) / qᵀWq over z = (pixels, δθ, lengths, p_c), and
//   J_Pi_z = C_vc a_i J_h_z + h C_vc J_ai_z − h [C_vc a_i]× J_θ_z + J_pc_z.
// Output layout of output_cov: [h | P_0 … P_{N−1} | centroid], 1 + 3N + 3 rows.
//
// Per-frame: noexcept and allocation-free (fixed maximum sizes: kMaxShapePoints points).
#pragma once

#include <array>
#include <limits>

#include "relalt/localization.hpp"
#include "relalt/uncertainty_types.hpp"

namespace relalt {

constexpr int kMaxShapePoints = 8;
constexpr int kMaxShapePairs = kMaxShapePoints * (kMaxShapePoints - 1) / 2;  // 28
constexpr int kMaxShapeOutputs = 1 + 3 * kMaxShapePoints + 3;                // 28

/// One known distance: between points i and j (indices into the pixels), `length` [m].
struct ShapePair {
  int i = 0, j = 0;
  double length = 0.0;
};

/// What is known of the target: its points in its own plane (every pairwise distance follows), or
/// a list of distances. A value type; estimate_shape() validates it (bad_shape, degenerate_shape).
struct KnownShape {
  int n_points = 0;  ///< N
  int n_pairs = 0;   ///< M
  std::array<ShapePair, kMaxShapePairs> pairs{};
  bool has_points = false;  ///< made by from_points(): points_2d holds the shape
  std::array<Vec2, kMaxShapePoints> points_2d{};

  /// The target's points in its plane [m] (any origin and rotation); all N(N−1)/2 distances.
  /// n > kMaxShapePoints or n < 2 is kept as given (estimate_shape() reports too_few_points).
  static KnownShape from_points(const Vec2* xy, int n) noexcept;
  /// Explicit distances (pairs i < j or i > j, each unordered pair at most once) over n points.
  static KnownShape from_pairs(const ShapePair* pairs, int n_pairs, int n) noexcept;
  /// A square marker of side `side` [m], corners in OpenCV ArUco's order (top-left, top-right,
  /// bottom-right, bottom-left of the marker as printed: clockwise in the image seen from above).
  static KnownShape square(double side) noexcept;
  /// A rectangle length × width [m] (corners in order around it: sides l, w, l, w).
  static KnownShape rectangle(double length, double width) noexcept;
};

/// Noise of the inputs (first-order covariance and the χ² test). Defaults: none (exact).
struct ShapeNoise {
  std::array<Mat2, kMaxShapePoints> pixel_cov = filled(Mat2::Zero());  ///< per point [px²]
  Mat3 attitude_cov = Mat3::Zero();  ///< δθ, NED axes (uncertainty.hpp) [rad²]
  double length_sigma = 0.0;         ///< σ of each known distance, independent [m]
  double scale_sigma = 0.0;          ///< σ of a scale error common to all lengths (relative)
  Mat3 camera_cov = Mat3::Zero();    ///< camera centre p_c, NED [m²]

  /// Every point with independent σ_u, σ_v [px] (σ_v defaults to σ_u).
  static ShapeNoise pixels(double sigma_u, double sigma_v = -1.0) noexcept {
    ShapeNoise m;
    if (sigma_v < 0.0) sigma_v = sigma_u;
    m.pixel_cov = filled(Eigen::Vector2d(sigma_u * sigma_u, sigma_v * sigma_v).asDiagonal());
    return m;
  }
  static std::array<Mat2, kMaxShapePoints> filled(const Mat2& c) noexcept {
    std::array<Mat2, kMaxShapePoints> a;
    a.fill(c);
    return a;
  }
};

struct ShapeOptions {
  EstimateOptions estimate{};  ///< thresholds of the per-point checks (horizon, rotation)
  ShapeNoise noise{};
  /// > 0: a fit with p_value below it gets Status::inconsistent_shape (a gate at this false-alarm
  /// rate). 0: report only.
  double min_p_value = 0.0;
};

using ShapePoints = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor, kMaxShapePoints, 3>;
using ShapeResiduals = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxShapePairs, 1>;
using ShapeOutputCov =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxShapeOutputs, kMaxShapeOutputs>;

/// status ok ⇒ every number finite. status != ok ⇒ NaN everywhere, except that
/// inconsistent_shape keeps the diagnosis (residuals, rms_relative_residual, chi2, dof, p_value).
struct ShapeEstimate {
  Status status = Status::ok;
  int n_points = 0, n_pairs = 0;
  double altitude = std::numeric_limits<double>::quiet_NaN();        ///< h [m]
  double altitude_sigma = std::numeric_limits<double>::quiet_NaN();  ///< σ_h [m]
  ShapePoints points_ned;  ///< (N, 3) [m]
  Vec3 centroid_ned = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  Mat3 centroid_cov = Mat3::Constant(std::numeric_limits<double>::quiet_NaN());
  ShapeOutputCov output_cov;  ///< [h | P_0 … P_{N−1} | centroid] (1 + 3N + 3 square)
  ShapeResiduals residuals;   ///< e_k = h·q_k − l_k per pair [m]
  double rms_relative_residual = std::numeric_limits<double>::quiet_NaN();  ///< √mean((e_k/l_k)²)
  double chi2 = std::numeric_limits<double>::quiet_NaN();
  int dof = 0;
  double p_value = std::numeric_limits<double>::quiet_NaN();  ///< P(χ²_dof ≥ chi2); 1 when dof = 0
};

/// h, the target points and centroid in NED, their covariance and the consistency statistic
/// from N pixels of a target of known shape. Statuses: too_few_points (N < 2 or > kMaxShapePoints),
/// bad_shape, degenerate_shape, bad_length, bad_covariance (options.noise), inconsistent_shape
/// (the gate), and estimate()'s per-point ones (behind_camera, ray_above_horizon, ...);
/// coincident_points when two points of a pair are the same ray.
ShapeEstimate estimate_shape(const Vec2* pixels, int n, const Intrinsics& K, const Mat3& C_cv,
                             const KnownShape& shape, const Vec3& p_c_ned = Vec3::Zero(),
                             const Vec3& n_ned = Vec3::UnitZ(),
                             const ShapeOptions& options = {}) noexcept;

/// P(χ²_k ≥ x), the upper tail of the χ² distribution with k ≥ 1 degrees of freedom (closed
/// forms for integer k: Poisson sums for even k, erfc plus a series for odd k). 1 for k <= 0.
double chi2_upper_tail(double x, int k) noexcept;

}  // namespace relalt
