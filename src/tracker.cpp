// Two-point tracker: see include/relalt/tracker.hpp for the method and the conventions.
#include "relalt/tracker.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "tracker_seed.hpp"
#include "tracker_surroundings.hpp"

namespace relalt {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kLkEigenFloor = 1e-5;  // passed to OpenCV's LK (see Impl::lk)
// px: the affine alignment may correct LK's result by this much. LK assumes constant brightness
// and is off by 1–2 px after an exposure change, which the gain-invariant alignment is not;
// beyond this the alignment is taken to have found another optimum.
constexpr double kMaxAlignMove = 3.0;
// px: a key alignment that stops at the iteration cap with a last step below this has settled
// (Impl::align_key): it dithers about its optimum on a blurred, noisy or JPEG'd frame. A failed
// one instead cuts a new key at LK's position, up to ~0.15 px off, which every later frame keeps.
constexpr double kSettledStep = 0.03;
// Consecutive key-alignment failures after which the key is replaced (see Impl::track).
constexpr int kRekeyAfterFailures = 3;
// A frame whose energy (see Look) is below its key's / this factor in some direction counts as
// blurrier than the key (Impl::refine: it is aligned to the blurred key; its failures keep the key).
constexpr double kBlurMismatch = 1.15;
// Re-acquisition gate near a measured partner (Impl::gate): px, plus this fraction of the two
// points' offset per frame since the lost point was last confident.
constexpr double kGateFloor = 3.0;
constexpr double kGateRate = 0.02;
// A re-acquired point's patch keeps at least this fraction of its seed's isotropy.
constexpr double kIsotropyKept = 0.5;
// The blur-matched key (Impl::match_blur): motion blur modelled as a box along a centred segment
// of one of these lengths [px in the frame], in kBlurAngles directions; the key keeps a patch
// kBlurMargin px wider than its window to blur. Longer smears are left to the key update: a key
// smeared itself is no model of a frame smeared another way.
constexpr double kBlurLengths[] = {2, 3, 4, 5, 6, 7, 8, 9, 10};
constexpr int kBlurAngles = 16;
constexpr int kBlurMargin = 9;  // ≥ the longest half-length + 1 (gradient) + 1 (bilinear), up to a key scale of 1.4
// Motion of the camera or the target smears both points alike, while an occluder's edge or the
// point's own change of look, which a smear can mimic, is one point's: a smear longer than this
// [px] is used only where the partner's window in the same frame is best matched by one of about
// the same length (kSmearLengthTol) and direction (kSmearAngleTol); a shorter one only where it
// fits the partner's window too (kBlurGain), or the partner has no LK step in this frame (lost:
// no evidence either way).
constexpr double kSoloBlurLength = 6;
constexpr double kSmearLengthTol = 2;            // px
constexpr double kSmearAngleTol = M_PI / 8;      // rad, modulo π
constexpr int kLongSmearBins = 2;  // directions (of kBlurAngles) either side of the best short smear's
// A blur is used only when it lowers the key's residual against the frame to this fraction of
// the unblurred key's: a poorer fit (noise, a key smeared itself) is no model of the frame.
constexpr double kBlurGain = 0.5;
// A new key is cut only from a frame no blurrier than the key by this factor in any direction.
constexpr double kRekeySharpness = 1.1;
// Weight of the key alignment's deformation prior (Impl::set_hessian).
constexpr double kAffinePrior = 0.01;
// Weight of the pull of the deformation towards what the two points' baseline shows of it
// (Impl::align_key, Baseline), per unit of the window's mean deformation curvature.
constexpr double kBaselinePrior = 0.3;
// Of that weight, what pulls the deformation of the baseline's perpendicular towards the
// similarity's (the baseline's rotation and scale): two points do not show it, and a plane seen
// more obliquely than in the key's frame shrinks only along one direction.
constexpr double kPerpendicularPrior = 0.1;
// px: a shorter baseline shows its turn and scale too coarsely to pull the deformation.
constexpr double kMinBaseline = 8.0;
// Impl::slid: a point that moved by more than kSlideStep px against where its partner's motion
// puts it, to where its surroundings correlate worse by kSlideMargin than at that prediction,
// slid off its physical point. On opencv-doc's vtest.avi a corner sliding along a car with a
// passer-by's edge scores 0.73 → 0.35 against 0.83–0.80 at the prediction from its first
// 2.2 px on; no correct point-frame of 66 pairs of the plaza's corners met both.
constexpr double kSlideStep = 1.0;
constexpr double kSlideMargin = 0.05;
// Impl::slid, the second rule: a point that moved so (by more than kSlideStep) while its window's
// mean level changed by more than kCoverLevel (natural log) since its key was cut, and by as
// much against its partner's change over the same frames, slid with something covering it. An
// occluder is one point's, a change of exposure both points'; the surroundings can miss it where
// the occluder covers them too. On vtest.avi a paper's tip followed along a dark coat's edge:
// window 0.64–0.68 of its key's level, its partner 0.97–1.01, the surroundings 0.02–0.05 better
// at the point than at the prediction; where the point was right the smaller change stays
// within 0.12 there, 0.18 on ViSP's rotating cubes.
constexpr double kCoverLevel = 0.3;
// Half-side of the key window's centre whose own translation is checked against the whole
// window's (Impl::centre_disagreement): 7×7 px; also the largest lag of the residual's products
// its noise is estimated from.
constexpr int kCentreRadius = 3;

bool finite(const cv::Point2d& p) noexcept { return std::isfinite(p.x) && std::isfinite(p.y); }

/// out = in (side × side samples of two values, row-major) smoothed along x (or y) by the
/// Bartlett weights 1 − |d|/(r + 1), |d| ≤ r, nothing beyond the edge.
template <size_t N>
void bartlett_pass(const std::array<double, N>& in, std::array<double, N>& out, int side, int r,
                   bool along_x) noexcept {
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const int c = along_x ? x : y;
      double o0 = 0, o1 = 0;
      for (int q = std::max(0, c - r); q <= std::min(side - 1, c + r); ++q) {
        const double* iq = &in[static_cast<size_t>(2 * (along_x ? y * side + q : q * side + x))];
        const double w = 1.0 - std::abs(q - c) / (r + 1.0);
        o0 += w * iq[0], o1 += w * iq[1];
      }
      out[static_cast<size_t>(2 * (y * side + x))] = o0, out[static_cast<size_t>(2 * (y * side + x) + 1)] = o1;
    }
}

bool inside(const cv::Point2d& p, const cv::Size& sz) noexcept {
  return p.x >= 0.0 && p.y >= 0.0 && p.x <= sz.width - 1.0 && p.y <= sz.height - 1.0;
}

/// Grey pixels of `rect` (inside the frame) written into `dst` (a Mat of rect's size, possibly a
/// sub-matrix of a larger buffer: it is filled in place, never reallocated).
void to_grey(const cv::Mat& frame, const cv::Rect& rect, cv::Mat& dst) {
  if (frame.channels() == 1)
    frame(rect).copyTo(dst);
  else
    cv::cvtColor(frame(rect), dst, cv::COLOR_BGR2GRAY);
}

/// One point's region of interest: an S×S grey crop (`core`) inside a buffer with `pad` pixels
/// of margin, and its pyramid. The margin is where buildOpticalFlowPyramid would pad level 0:
/// with it, level 0 is the core itself, not a copy. Nothing reads the margin (windows stay in
/// the core by construction of S), so it is zeroed once and never written.
struct Roi {
  cv::Mat buffer;               // (S + 2 pad)², CV_8U
  cv::Mat core;                 // S×S view into buffer: full-frame pixels origin + (0..S−1)²
  std::vector<cv::Mat> pyramid; // image, derivatives, image, derivatives, ...
  cv::Point origin;             // full-frame pixel of core(0, 0)
  int levels = 0;               // levels above 0 actually built
};

/// Fills the square `crop` (a view) with the frame's grey pixels from `origin` on, the part
/// outside the frame replicating its edge. Returns false when it does not meet the frame.
bool crop_replicate(const cv::Mat& frame, const cv::Point& origin, cv::Mat& crop) {
  const int B = crop.rows;
  const cv::Rect want(origin.x, origin.y, B, B);
  const cv::Rect in = want & cv::Rect(0, 0, frame.cols, frame.rows);
  if (in.empty()) return false;
  const int x0 = in.x - want.x, x1 = x0 + in.width, y0 = in.y - want.y, y1 = y0 + in.height;
  cv::Mat dst = crop(cv::Rect(x0, y0, in.width, in.height));
  to_grey(frame, in, dst);
  if (x0 > 0 || x1 < B)
    for (int y = y0; y < y1; ++y) {
      uchar* row = crop.ptr<uchar>(y);
      if (x0 > 0) std::memset(row, row[x0], static_cast<size_t>(x0));
      if (x1 < B) std::memset(row + x1, row[x1 - 1], static_cast<size_t>(B - x1));
    }
  for (int y = 0; y < y0; ++y) std::memcpy(crop.ptr<uchar>(y), crop.ptr<uchar>(y0), static_cast<size_t>(B));
  for (int y = y1; y < B; ++y) std::memcpy(crop.ptr<uchar>(y), crop.ptr<uchar>(y1 - 1), static_cast<size_t>(B));
  return true;
}

/// Zero the derivatives of pyramid pixels whose centre lies outside the frame, so that the
/// replicated edge carries no weight in LK (what OpenCV's full-frame pyramid does with its
/// BORDER_CONSTANT derivative padding).
void zero_outside(Roi& roi, const cv::Size& frame) {
  for (int l = 0; l <= roi.levels; ++l) {
    cv::Mat& d = roi.pyramid[static_cast<size_t>(2 * l + 1)];
    const double s = static_cast<double>(1 << l);
    auto first = [&](int o) { return std::clamp(static_cast<int>(std::ceil(-o / s)), 0, 1 << 30); };
    auto last = [&](int o, int n) {  // one past the last inside
      return std::max(0, static_cast<int>(std::floor((n - 1 - o) / s)) + 1);
    };
    const int jx0 = std::min(first(roi.origin.x), d.cols),
              jx1 = std::clamp(last(roi.origin.x, frame.width), jx0, d.cols);
    const int jy0 = std::min(first(roi.origin.y), d.rows),
              jy1 = std::clamp(last(roi.origin.y, frame.height), jy0, d.rows);
    if (jy0 > 0) d.rowRange(0, jy0).setTo(0);
    if (jy1 < d.rows) d.rowRange(jy1, d.rows).setTo(0);
    if (jx0 > 0) d.rowRange(jy0, jy1).colRange(0, jx0).setTo(0);
    if (jx1 < d.cols) d.rowRange(jy0, jy1).colRange(jx1, d.cols).setTo(0);
  }
}

/// NCC of the template (point at templ_pt inside it) with the grey crop sampled bilinearly so
/// that the point falls on `at` (crop coordinates); only samples whose full-frame position
/// (crop coordinates + buffer_origin) is inside the frame count. NaN when fewer than half of
/// the template's pixels are inside, 0 when either side has no variance.
double ncc_at(const cv::Mat& buffer, const cv::Point& buffer_origin, const cv::Size& frame,
              const cv::Mat& templ, const cv::Point2d& templ_pt, const cv::Point2d& at) {
  const cv::Point2d tl = at - templ_pt;
  const int ix = static_cast<int>(std::floor(tl.x)), iy = static_cast<int>(std::floor(tl.y));
  const double fx = tl.x - ix, fy = tl.y - iy;
  const double w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
  const int n = templ.rows;
  if (ix < 0 || iy < 0 || ix + n + 1 > buffer.cols || iy + n + 1 > buffer.rows) return kNaN;
  // Frame rows/columns (buffer coordinates) whose samples lie inside the frame.
  const double ux0 = -buffer_origin.x, ux1 = frame.width - 1.0 - buffer_origin.x;
  const double vy0 = -buffer_origin.y, vy1 = frame.height - 1.0 - buffer_origin.y;
  double st = 0, ss = 0, stt = 0, sss = 0, sts = 0;
  int count = 0;
  for (int b = 0; b < n; ++b) {
    const double y = iy + b + fy;
    if (y < vy0 || y > vy1) continue;
    const uchar* r0 = buffer.ptr<uchar>(iy + b) + ix;
    const uchar* r1 = buffer.ptr<uchar>(iy + b + 1) + ix;
    const uchar* t = templ.ptr<uchar>(b);
    for (int a = 0; a < n; ++a) {
      const double x = ix + a + fx;
      if (x < ux0 || x > ux1) continue;
      const double s = w00 * r0[a] + w01 * r0[a + 1] + w10 * r1[a] + w11 * r1[a + 1];
      const double tv = t[a];
      st += tv; ss += s; stt += tv * tv; sss += s * s; sts += tv * s;
      ++count;
    }
  }
  if (2 * count < n * n) return kNaN;
  const double c = count;
  const double vt = c * stt - st * st, vs = c * sss - ss * ss;
  if (!(vt > 1e-6 * c * c) || !(vs > 1e-6 * c * c)) return 0.0;
  return (c * sts - st * ss) / std::sqrt(vt * vs);
}

/// How sharp a window² patch looks, direction by direction: its structure tensor over its grey
/// variance (so an exposure change — gain, offset — leaves it unchanged), at integer pixel
/// (ix, iy) of a pyramid level 0 (image and Scharr derivatives). Motion blur along u lowers the
/// energy along u, uᵀ·T·u; defocus lowers it in every direction.
struct Look {
  double xx = 0, xy = 0, yy = 0;  // normalized tensor; all 0: not measured
  double along(double ux, double uy) const { return xx * ux * ux + 2 * xy * ux * uy + yy * uy * uy; }
  /// The tensor the same patch would have in a frame where it appears deformed by M (gradients
  /// map by M⁻ᵀ): what a key's look is compared with in that frame.
  Look mapped(const cv::Matx22d& M) const {
    const cv::Matx22d Mi = M.inv(), T(xx, xy, xy, yy), R = Mi.t() * T * Mi;
    Look l;
    l.xx = R(0, 0), l.xy = 0.5 * (R(0, 1) + R(1, 0)), l.yy = R(1, 1);
    return l;
  }
};

Look look(const cv::Mat& I, const cv::Mat& D, int ix, int iy, int window) {
  Look l;
  const int hw = window / 2;
  if (ix - hw < 0 || iy - hw < 0 || ix + hw >= I.cols || iy + hw >= I.rows) return l;
  double s = 0, ss = 0;
  for (int y = iy - hw; y <= iy + hw; ++y) {
    const uchar* r = I.ptr<uchar>(y);
    const short* d = D.ptr<short>(y);
    for (int x = ix - hw; x <= ix + hw; ++x) {
      const double gx = d[2 * x], gy = d[2 * x + 1];
      l.xx += gx * gx, l.xy += gx * gy, l.yy += gy * gy;
      s += r[x];
      ss += static_cast<double>(r[x]) * r[x];
    }
  }
  const double n = static_cast<double>(window) * window, var = ss / n - (s / n) * (s / n);
  const double k = var > 1e-9 ? 1.0 / (32.0 * 32.0 * n * var) : 0.0;
  l.xx *= k, l.xy *= k, l.yy *= k;
  return l;
}

/// The same for the window (side − 2)² at the centre of a float patch side² (Scharr derivatives,
/// as the pyramid's).
Look look(const float* B, int side) {
  Look l;
  const int hw = side / 2 - 1;
  double s = 0, ss = 0;
  for (int y = -hw; y <= hw; ++y)
    for (int x = -hw; x <= hw; ++x) {
      const float* c = B + (y + hw + 1) * side + (x + hw + 1);
      const double gx = 3.0 * (c[-side + 1] - c[-side - 1] + c[side + 1] - c[side - 1]) + 10.0 * (c[1] - c[-1]);
      const double gy = 3.0 * (c[side - 1] - c[-side - 1] + c[side + 1] - c[-side + 1]) + 10.0 * (c[side] - c[-side]);
      l.xx += gx * gx, l.xy += gx * gy, l.yy += gy * gy;
      s += *c, ss += static_cast<double>(*c) * *c;
    }
  const double n = static_cast<double>(2 * hw + 1) * (2 * hw + 1), var = ss / n - (s / n) * (s / n);
  const double k = var > 1e-9 ? 1.0 / (32.0 * 32.0 * n * var) : 0.0;
  l.xx *= k, l.xy *= k, l.yy *= k;
  return l;
}

/// The affine steepest-descent row of template pixel (xx, yy) with gradient (gx, gy) into sd[6],
/// and its outer product into the upper triangle of the Gauss–Newton Hessian H.
inline void add_steepest_descent(float gx, float gy, int xx, int yy, float* sd, cv::Matx66d& H) {
  sd[0] = gx * xx; sd[1] = gx * yy; sd[2] = gy * xx; sd[3] = gy * yy; sd[4] = gx; sd[5] = gy;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) H(i, j) += static_cast<double>(sd[i]) * sd[j];
}

/// H's lower triangle from its upper one.
inline void symmetrize(cv::Matx66d& H) {
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < i; ++j) H(i, j) = H(j, i);
}

/// w·PᵀP added to H, P the 2×4 map from the deformation parameters (A00, A01, A10, A11) to A·u:
/// the pull of what the deformation does to the unit vector u (the baseline's direction).
inline void add_direction(cv::Matx66d& H, double w, const cv::Vec2d& u) {
  const double xx = w * u[0] * u[0], xy = w * u[0] * u[1], yy = w * u[1] * u[1];
  H(0, 0) += xx, H(0, 1) += xy, H(1, 0) += xy, H(1, 1) += yy;
  H(2, 2) += xx, H(2, 3) += xy, H(3, 2) += xy, H(3, 3) += yy;
}

/// The gradient side of add_direction's pull, w·Pᵀ(u − m) into rhs[0..3]: dp·u = u − m takes M·u
/// to M·m under the update's composition M ← M(I + dp)⁻¹ (first order), so m = M⁻¹·(the target).
inline void add_pull(cv::Vec6d& rhs, double w, const cv::Vec2d& u, const cv::Vec2d& m) {
  const cv::Vec2d r = u - m;
  rhs[0] += w * r[0] * u[0], rhs[1] += w * r[0] * u[1], rhs[2] += w * r[1] * u[0], rhs[3] += w * r[1] * u[1];
}

/// `a` is blurrier than `b`: its energy is below b's / factor in one of eight directions (false
/// when either is unmeasured).
bool blurrier_than(const Look& a, const Look& b, double factor) {
  for (int k = 0; k < 8; ++k) {
    const double t = k * M_PI / 8, ux = std::cos(t), uy = std::sin(t);
    const double ea = a.along(ux, uy), eb = b.along(ux, uy);
    if (eb > 0 && ea * factor < eb) return true;
  }
  return false;
}

/// Key window for the affine alignment (see Tracker::Impl::align_key).
struct Key {
  bool valid = false;
  std::vector<float> T;   // window² grey values around the point, row-major
  std::vector<float> SD;  // 6 steepest-descent values per pixel
  cv::Matx66d Hinv;        // inverse Hessian (the position's covariance, up to the residual)
  cv::Matx66d Hprior_inv;  // inverse of the Hessian with the deformation prior (the update)
  double prior = 0;        // weight of the deformation prior (see set_hessian)
  cv::Matx66d Hprior;      // the Hessian with the deformation prior (for the baseline's pull)
  double base_prior = 0;   // weight of the baseline's pull (see align_key)
  // The partner's position minus the point's in the frame the key was cut from (NaN: unknown,
  // e.g. the partner not measured there): what the baseline's pull is taken from.
  cv::Point2d base{kNaN, kNaN};
  cv::Point2d at{kNaN, kNaN};  // full-frame position it was cut at ...
  long frame = -1;             // ... and the frame (Impl::frame_no)
  cv::Matx22d M = cv::Matx22d::eye();  // deformation key → current frame
  Look look;              // of the frame it was cut from
  cv::Matx22d cov = cv::Matx22d::zeros();  // px², of the point's position in the key (unscaled)
  std::vector<float> wide;  // (window + 2·kBlurMargin)² grey values around the point (to blur)
  bool wide_ok = false;
  std::vector<float> around;  // its surroundings (detail::sample_surroundings; Impl::slid) ...
  bool around_ok = false;     // ... sampled (NaN beyond the frame's edge)
  // log of the mean grey of the partner's window in the frame the key was cut from (NaN: not
  // measured there): what Impl::covered compares the partner's change of level with.
  double partner_level = kNaN;
};

/// The two points' baseline (partner − point) in a point's key frame, and the partner's position
/// in this one: what the baseline did from the key frame to this one pulls what the key
/// alignment's deformation does to the baseline's direction (Impl::align_key). Both points lie on
/// one target, whose view deforms alike at both to first order; a corner's own window barely
/// constrains its scale (two straight edges look alike at any scale), and left to itself the
/// key's deformation wanders off the truth there.
struct Baseline {
  cv::Point2d at_key;   // partner − point in the key frame
  cv::Point2d partner;  // the partner's position in this frame (full frame)
  /// For the point at full-frame `x`: the baseline's direction in the key frame, u (unit), and
  /// what the deformation maps it to if the target's view deforms alike at both points, v =
  /// (partner − x) / |at_key|; false when the baseline there is too short to say (the key
  /// frame's is checked by Impl::baseline).
  bool direction(const cv::Point2d& x, cv::Vec2d* u, cv::Vec2d* v) const {
    const cv::Point2d z = partner - x;
    if (!(z.dot(z) >= kMinBaseline * kMinBaseline)) return false;
    const double n = std::sqrt(at_key.dot(at_key));
    *u = cv::Vec2d(at_key.x / n, at_key.y / n);
    *v = cv::Vec2d(z.x / n, z.y / n);
    return true;
  }
};

/// A motion blur: a box along a centred segment (Impl::find_smear).
struct Smear {
  bool found = false;  // it lowers the key's residual to kBlurGain of the unblurred key's
  double length = 0;   // px in the frame ...
  double angle = 0;    // ... along this direction in the frame (rad, [0, π))
  double key_length = 0, key_angle = 0;  // the same in key pixels
};

struct SmearFit {
  Smear best;  // of any length
  Smear solo;  // of kSoloBlurLength at most
};

/// A point's LK result in one frame, before its key alignment (Impl::track_lk).
struct LkStep {
  cv::Point2d x{kNaN, kNaN};     // LK's position
  cv::Point2d pred{kNaN, kNaN};  // the prediction it started from
  double fb = kNaN;              // forward–backward error
  long frame = -1;               // Impl::frame_no it belongs to
  SmearFit smear;                // the best smears of the key onto the window at x ...
  bool smear_done = false;       // ... once looked for (Impl::smear_of)
};

struct PointTrack {
  PointState state = PointState::lost;
  LossCause cause = LossCause::not_initialized;
  cv::Point2d pos{kNaN, kNaN};  // measured position, or the prediction while lost
  cv::Point2d vel{0, 0};        // last frame-to-frame motion (px/frame)
  cv::Point2d measured{kNaN, kNaN};  // last measured position ...
  long measured_frame = 0;           // ... and the frame number it was measured in
  int frames_lost = 0;
  Roi roi[2];                   // ping-pong: roi[prev] holds the previous frame
  int prev = 0;
  cv::Mat templ;                // template_size², CV_8U
  cv::Point2d templ_pt;         // the point inside the template (template pixel coordinates)
  cv::Mat search_grey, match;   // re-acquisition scratch
  cv::Mat anchor;               // the template cut at init(), never refreshed ...
  cv::Point2d anchor_pt;        // ... and the point inside it
  // Last frame the point was tracked confidently (NCC ≥ template_update_quality): what a loss
  // rolls back to, since the frames just before a loss may already have slid onto the occluder.
  cv::Point2d good{kNaN, kNaN};
  cv::Point2d good_vel{0, 0};
  long good_frame = 0;
  Key key;
  Key blurred;                  // the key blurred as this frame (Impl::match_blur), scratch
  detail::Blob blob;            // refine = blob: the blob re-centred on every frame
  int align_failures = 0;       // consecutive frames whose key alignment failed
  // The point and its partner in the last frame the point's motion against its partner was its
  // surroundings' too (Impl::slid); NaN: none yet, set in the next frame both are measured.
  cv::Point2d held{kNaN, kNaN}, held_partner{kNaN, kNaN};
  LkStep lk;                    // this frame's LK result (Impl::track_lk)
  TrackedPoint out;             // last reported
};

}  // namespace

struct Tracker::Impl {
  TrackerOptions opt;
  bool options_ok = false;
  bool initialized = false;
  long frame_no = 0;  // frames since init
  cv::Size frame_size;
  int S = 0;    // ROI core side
  int pad = 0;  // buffer margin = window side
  std::array<PointTrack, 2> pts;
  // pts[1] − pts[0] at the last frame both were tracked confidently: where a lost point is
  // looked for, relative to its measured partner (the two points are one rigid target).
  cv::Point2d rel{kNaN, kNaN};
  TrackResult last;
  // LK scratch (one point per call)
  std::vector<cv::Point2f> p_in{1}, p_out{1};
  std::vector<uchar> lk_status{1};
  std::vector<float> lk_err{1};
  std::vector<float> sample;  // align_key scratch: window² samples
  std::vector<float> frame_sample, blur_patch;  // match_blur scratch
  std::vector<float> around_at, around_pred;    // slid scratch
  std::vector<float> level_sample;              // log_level scratch: window² samples
  const SmearFit no_smear{};
  detail::BlobScratch blob_scratch;
  // Fixed per track from init(): refine offset, trackability and isotropy of each point.
  std::array<TrackedPoint, 2> seed_info;

  cv::TermCriteria criteria() const {
    return cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opt.lk_iterations,
                            opt.lk_epsilon);
  }
  cv::Size win() const { return cv::Size(opt.window, opt.window); }

  void allocate() {
    const size_t n = static_cast<size_t>(opt.window * opt.window), n2 = static_cast<size_t>((opt.window + 2) * (opt.window + 2));
    sample.resize(n);
    frame_sample.resize(n);
    blur_patch.resize(n2);
    const int side = detail::surroundings_side(opt.window);
    around_at.resize(static_cast<size_t>(side * side));
    around_pred.resize(static_cast<size_t>(side * side));
    level_sample.resize(n);
    const int B = S + 2 * pad;
    for (PointTrack& p : pts) {
      for (Roi& r : p.roi) {
        if (r.buffer.rows != B) r.buffer = cv::Mat::zeros(B, B, CV_8U);
        r.core = r.buffer(cv::Rect(pad, pad, S, S));
      }
      if (p.templ.rows != opt.template_size) p.templ.create(opt.template_size, opt.template_size, CV_8U);
      p.blurred.T.resize(n);
      p.blurred.SD.resize(6 * n);
    }
  }

  /// Crop the ROI centred (to the pixel) on `centre` and build its pyramid.
  bool build(const cv::Mat& frame, const cv::Point2d& centre, Roi& roi) {
    roi.origin = cv::Point(static_cast<int>(std::lround(centre.x)) - S / 2,
                           static_cast<int>(std::lround(centre.y)) - S / 2);
    if (!crop_replicate(frame, roi.origin, roi.core)) return false;
    roi.levels = cv::buildOpticalFlowPyramid(roi.core, roi.pyramid, win(), opt.max_level, true,
                                             cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT, true);
    const cv::Rect core_rect(roi.origin.x, roi.origin.y, S, S);
    if ((core_rect & cv::Rect(0, 0, frame_size.width, frame_size.height)) != core_rect)
      zero_outside(roi, frame_size);
    return true;
  }

  /// One LK call from `from` (point a, full frame) to `to` seeded at b; returns the full-frame
  /// result, `ok` = LK status, `eig` = min eigenvalue when asked for.
  cv::Point2d lk(const Roi& from, const Roi& to, const cv::Point2d& a, const cv::Point2d& b,
                 bool want_eig, bool* ok, double* eig) {
    p_in[0] = cv::Point2f(static_cast<float>(a.x - from.origin.x), static_cast<float>(a.y - from.origin.y));
    p_out[0] = cv::Point2f(static_cast<float>(b.x - to.origin.x), static_cast<float>(b.y - to.origin.y));
    int flags = cv::OPTFLOW_USE_INITIAL_FLOW;
    if (want_eig) flags |= cv::OPTFLOW_LK_GET_MIN_EIGENVALS;
    // OpenCV applies minEigThreshold at every level and silently skips a coarse level below
    // it, which breaks large motions; so it gets a permissive floor here and min_eigen is
    // tested by the caller on the full-resolution value.
    cv::calcOpticalFlowPyrLK(from.pyramid, to.pyramid, p_in, p_out, lk_status, lk_err, win(),
                             opt.max_level, criteria(), flags, kLkEigenFloor);
    *ok = lk_status[0] != 0;
    if (eig) *eig = want_eig ? static_cast<double>(lk_err[0]) : kNaN;
    // In double: float + int would round at full-frame magnitude (2.4e-4 px at u = 3840).
    return cv::Point2d(static_cast<double>(p_out[0].x) + to.origin.x, static_cast<double>(p_out[0].y) + to.origin.y);
  }

  /// Minimum eigenvalue of the LK window at `a` in `roi` (a zero-motion LK onto itself).
  double self_eigen(const Roi& roi, const cv::Point2d& a) {
    bool ok = false;
    double eig = kNaN;
    lk(roi, roi, a, a, true, &ok, &eig);
    return eig;
  }

  /// The key's inverse Hessians from its affine Hessian H (symmetric). The update uses a prior
  /// holding the deformation where the last frame left it, kAffinePrior × the mean curvature of
  /// the deformation's entries: a corner's window does not constrain every entry (two straight
  /// edges leave the scale along each edge free), and an unconstrained entry random-walks with
  /// the noise until the window is stretched off its content.
  static bool set_hessian(Key& key, const cv::Matx66d& H) {
    if (cv::invert(H, key.Hinv, cv::DECOMP_CHOLESKY) == 0.0) return false;
    const double curvature = 0.25 * (H(0, 0) + H(1, 1) + H(2, 2) + H(3, 3));
    key.prior = kAffinePrior * curvature;
    cv::Matx66d Hp = H;
    for (int i = 0; i < 4; ++i) Hp(i, i) += key.prior;
    key.Hprior = Hp;
    key.base_prior = kBaselinePrior * curvature;
    return cv::invert(Hp, key.Hprior_inv, cv::DECOMP_CHOLESKY) != 0.0;
  }

  /// Key window of point p at full-frame `a` in `roi` (level 0): grey values and steepest-
  /// descent images for the inverse-compositional affine alignment, and the inverse Hessian.
  /// Returns false (no key) when the window's affine Hessian is singular.
  bool make_key(PointTrack& p, const Roi& roi, const cv::Point2d& a) {
    Key& key = p.key;
    key.valid = false;
    key.cov = cv::Matx22d::zeros();  // the caller sets what a key cut from a later frame carries
    key.base = cv::Point2d(kNaN, kNaN);  // Tracker::update sets it once the partner is measured
    key.partner_level = kNaN;            // ... and this
    key.at = a;
    key.frame = frame_no;
    const int hw = opt.window / 2, n = opt.window * opt.window;
    const cv::Mat& I0 = roi.pyramid[0];
    const cv::Mat& D0 = roi.pyramid[1];
    const double ax = a.x - roi.origin.x, ay = a.y - roi.origin.y;
    const int iax = static_cast<int>(std::floor(ax)), iay = static_cast<int>(std::floor(ay));
    if (iax - hw < 0 || iay - hw < 0 || iax + hw + 1 >= I0.cols || iay + hw + 1 >= I0.rows) return false;
    const float fx = static_cast<float>(ax - iax), fy = static_cast<float>(ay - iay);
    const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
    key.T.resize(static_cast<size_t>(n));
    key.SD.resize(static_cast<size_t>(6 * n));
    cv::Matx66d H = cv::Matx66d::zeros();
    int k = 0;
    for (int yy = -hw; yy <= hw; ++yy) {
      const uchar* r0 = I0.ptr<uchar>(iay + yy) + iax;
      const uchar* r1 = I0.ptr<uchar>(iay + yy + 1) + iax;
      const short* d0 = D0.ptr<short>(iay + yy) + 2 * iax;
      const short* d1 = D0.ptr<short>(iay + yy + 1) + 2 * iax;
      for (int xx = -hw; xx <= hw; ++xx, ++k) {
        const int c = xx, c2 = 2 * xx;
        key.T[static_cast<size_t>(k)] = w00 * r0[c] + w01 * r0[c + 1] + w10 * r1[c] + w11 * r1[c + 1];
        // Scharr derivatives are 32× the gradient.
        const float gx = (w00 * d0[c2] + w01 * d0[c2 + 2] + w10 * d1[c2] + w11 * d1[c2 + 2]) * (1.f / 32);
        const float gy = (w00 * d0[c2 + 1] + w01 * d0[c2 + 3] + w10 * d1[c2 + 1] + w11 * d1[c2 + 3]) * (1.f / 32);
        add_steepest_descent(gx, gy, xx, yy, &key.SD[static_cast<size_t>(6 * k)], H);
      }
    }
    symmetrize(H);
    if (!set_hessian(key, H)) return false;
    key.M = cv::Matx22d::eye();
    key.look = look(I0, D0, static_cast<int>(std::lround(ax)), static_cast<int>(std::lround(ay)), opt.window);
    key.valid = true;
    const int hb = hw + kBlurMargin, nb = 2 * hb + 1;
    key.wide.resize(static_cast<size_t>(nb * nb));
    key.wide_ok = iax - hb >= 0 && iay - hb >= 0 && iax + hb + 1 < I0.cols && iay + hb + 1 < I0.rows;
    if (key.wide_ok)
      for (int yy = -hb, j = 0; yy <= hb; ++yy) {
        const uchar* r0 = I0.ptr<uchar>(iay + yy) + iax;
        const uchar* r1 = I0.ptr<uchar>(iay + yy + 1) + iax;
        for (int xx = -hb; xx <= hb; ++xx, ++j)
          key.wide[static_cast<size_t>(j)] = w00 * r0[xx] + w01 * r0[xx + 1] + w10 * r1[xx] + w11 * r1[xx + 1];
      }
    const int side = detail::surroundings_side(opt.window);
    key.around.resize(static_cast<size_t>(side * side));
    key.around_ok = sample_around(roi, a, cv::Matx22d::eye(), key.around.data());
    return true;
  }

  /// The surroundings at full-frame x through deformation M, from roi's level 1 (NaN outside
  /// the frame): false when there is no level 1 or they reach outside it.
  bool sample_around(const Roi& roi, const cv::Point2d& x, const cv::Matx22d& M, float* out) const {
    if (roi.levels < 1 || !finite(x)) return false;
    const cv::Point2d o(roi.origin);
    const cv::Rect2d frame(-o.x, -o.y, frame_size.width - 1.0, frame_size.height - 1.0);
    return detail::sample_surroundings(roi.pyramid[2], x - o, M, detail::surroundings_side(opt.window), frame, out);
  }

  /// Whether p, measured at x in this frame (its partner at z), slid off its physical point: it
  /// moved against where its partner's motion since p.held puts it, pred, by more than
  /// kSlideStep, and its key's surroundings, through the key's deformation, match at pred better
  /// than at x by kSlideMargin. An occluder's edge passing over a corner makes a corner of the
  /// same look that moves with the occluder, and the tracking window follows it; the
  /// surroundings, three times as wide, stay on the scene that holds the point. Where the two
  /// points move apart for real (rotation, scale, perspective, parallax), the surroundings move
  /// with the point and match best at x. It slid too where its window's level changed as its
  /// partner's did not (covered), however the surroundings match. p.held moves to x unless the
  /// prediction matches better; false when it cannot tell (no surroundings in the key or in
  /// this frame, either of them flat).
  bool slid(PointTrack& p, const Roi& cur, const cv::Point2d& x, const cv::Point2d& z) {
    const cv::Point2d pred = p.held + (z - p.held_partner);
    const bool moved = finite(pred) && cv::norm(x - pred) > kSlideStep;
    if (moved && covered(p, cur, x, z)) return true;
    if (moved && p.key.around_ok) {
      const int n = static_cast<int>(around_at.size());
      if (sample_around(cur, x, p.key.M, around_at.data()) && sample_around(cur, pred, p.key.M, around_pred.data())) {
        const double at_x = detail::correlation(p.key.around.data(), around_at.data(), n);
        const double at_pred = detail::correlation(p.key.around.data(), around_pred.data(), n);
        if (at_pred > at_x + kSlideMargin) return true;
        // Better at the prediction, within the margin: p.held stays, so that a slow slide adds
        // up against it.
        if (at_pred > at_x) return false;
      }
    }
    p.held = x, p.held_partner = z;
    return false;
  }

  /// Whether p's window at x changed its mean level since its key was cut by more than
  /// kCoverLevel, and by as much against its partner's change (at z, measured in this frame)
  /// over the same frames: a change of exposure, the same at both, cancels.
  bool covered(const PointTrack& p, const Roi& cur, const cv::Point2d& x, const cv::Point2d& z) {
    const PointTrack& q = partner_of(p);
    if (q.state == PointState::lost || !p.key.valid || !q.key.valid) return false;
    const double dp = log_level(cur, x, p.key.M, p.key.T.data());
    const double dq = log_level(frame_roi(q), z, q.key.M, nullptr) - p.key.partner_level;
    return std::abs(dp) > kCoverLevel && std::abs(dp - dq) > kCoverLevel;  // false on NaN
  }

  /// log of the mean grey of the window at full-frame x in roi through deformation M, over
  /// ref's mean on the same samples (window² values; nullptr: over 1); NaN when the window
  /// does not fit or either mean is 0.
  double log_level(const Roi& roi, const cv::Point2d& x, const cv::Matx22d& M, const float* ref) {
    if (!finite(x)) return kNaN;
    float* V = level_sample.data();
    if (sample_window(roi, x, M, V) == 0) return kNaN;
    double now = 0, then = 0;
    for (size_t k = 0; k < level_sample.size(); ++k)
      if (!std::isnan(V[k])) now += V[k], then += ref ? ref[k] : 1.0;
    return now > 0 && then > 0 ? std::log(now / then) : kNaN;
  }

  /// The other point of the pair.
  PointTrack& partner_of(const PointTrack& p) { return pts[&p == &pts[0] ? 1 : 0]; }
  const PointTrack& partner_of(const PointTrack& p) const { return pts[&p == &pts[0] ? 1 : 0]; }

  /// The partner's position in this frame: aligned, or LK's before its alignment; NaN when it
  /// has none. With `predicted`, also a partner lost in this very frame: its prediction (the
  /// surroundings' test needs only its motion, and is conservative where that is off).
  cv::Point2d partner_now(const PointTrack& p, bool predicted = false) const {
    const PointTrack& q = partner_of(p);
    if (q.state == PointState::lost)
      return predicted && q.frames_lost == 1 && q.measured_frame == frame_no - 1 ? q.pos : cv::Point2d(kNaN, kNaN);
    if (q.measured_frame == frame_no) return q.pos;
    if (q.lk.frame == frame_no) return q.lk.x;
    return cv::Point2d(kNaN, kNaN);
  }

  /// `key`'s wide patch blurred along a centred segment of length L in direction (dx, dy) (key
  /// pixels), at the (2r+1)² pixels around the point (r ≤ window/2 + 1), into out.
  void blur_wide(const Key& key, double L, double dx, double dy, int r, float* out) const {
    const int hb = opt.window / 2 + kBlurMargin, nb = 2 * hb + 1;
    const int ns = 2 * static_cast<int>(std::ceil(L)) + 1;
    const float* W = key.wide.data();
    for (int i = 0; i < (2 * r + 1) * (2 * r + 1); ++i) out[i] = 0.f;
    for (int k = 0; k < ns; ++k) {
      const double t = ns > 1 ? L * (static_cast<double>(k) / (ns - 1) - 0.5) : 0.0;
      const double sx = t * dx + hb, sy = t * dy + hb;  // the sample's offset, wide-patch pixels
      const int ix = static_cast<int>(std::floor(sx)), iy = static_cast<int>(std::floor(sy));
      const float fx = static_cast<float>(sx - ix), fy = static_cast<float>(sy - iy);
      const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
      float* o = out;
      for (int yy = -r; yy <= r; ++yy) {
        const float* q0 = W + (iy + yy) * nb + ix - r;
        const float* q1 = q0 + nb;
        for (int xx = 0; xx <= 2 * r; ++xx, ++o) *o += w00 * q0[xx] + w01 * q0[xx + 1] + w10 * q1[xx] + w11 * q1[xx + 1];
      }
    }
    const float inv = 1.f / static_cast<float>(ns);
    for (int i = 0; i < (2 * r + 1) * (2 * r + 1); ++i) out[i] *= inv;
  }

  /// Samples of the window around full-frame x deformed by M in roi (level 0) into V (NaN outside
  /// the frame); the number inside, 0 when the window leaves the core.
  int sample_window(const Roi& roi, const cv::Point2d& x, const cv::Matx22d& M, float* V) const {
    const cv::Point2d o(roi.origin);
    const cv::Point2d hi(frame_size.width - 1.0, frame_size.height - 1.0);
    return std::max(0, detail::sample_grid(roi.pyramid[0], x - o, M, opt.window / 2, -o, hi - o, V));
  }

  /// V matched to T in mean and standard deviation (V's NaN skipped): the residual is
  /// gain·(V − mv) + mt − T. False when either side is flat.
  struct GainMatch {
    double gain = 0, mv = 0, mt = 0;
    double residual(float v, float t) const { return gain * (v - mv) + mt - t; }
  };
  static bool match_gain(const float* T, const float* V, int n, GainMatch* m) {
    double sv = 0, svv = 0, st = 0, stt = 0;
    int used = 0;
    for (int k = 0; k < n; ++k) {
      if (std::isnan(V[k])) continue;
      sv += V[k], svv += static_cast<double>(V[k]) * V[k], st += T[k], stt += static_cast<double>(T[k]) * T[k];
      ++used;
    }
    if (used == 0) return false;
    const double mv = sv / used, mt = st / used;
    const double dv = std::sqrt(std::max(0.0, svv / used - mv * mv)), dt = std::sqrt(std::max(0.0, stt / used - mt * mt));
    if (!(dv > 0.5 && dt > 0.5)) return false;
    m->gain = dt / dv, m->mv = mv, m->mt = mt;
    return true;
  }

  /// Sum of squared residuals of T against V matched in mean and standard deviation (V's NaN
  /// skipped); NaN when either side is flat.
  static double matched_ssr(const float* T, const float* V, int n) {
    GainMatch m;
    return match_gain(T, V, n, &m) ? residual_ssr(T, V, n, m) : kNaN;
  }
  /// The same with the match already made.
  static double residual_ssr(const float* T, const float* V, int n, const GainMatch& m) {
    double ssr = 0;
    for (int k = 0; k < n; ++k)
      if (!std::isnan(V[k])) {
        const double e = m.residual(V[k], T[k]);
        ssr += e * e;
      }
    return ssr;
  }

  /// The window's centre against the whole window (key coordinates): the translation t that
  /// the residual over the centre (2·kCentreRadius + 1)² samples asks for, at the whole window's
  /// alignment. Where the affine model holds, t is noise, of covariance Hc⁻¹ S Hc⁻¹ − f·H⁻¹ (Hc
  /// the centre's translation Hessian; the difference of two nested least-squares estimates),
  /// where S sums the centre's gradient products weighted by the residuals' products at lags up
  /// to the centre's radius (a Bartlett product kernel, positive semi-definite): a residual
  /// smooth across neighbouring samples — a dot's change of shape under perspective, JPEG's
  /// blocks — moves t more than white noise of the same variance (f·Hc⁻¹) would; the larger of
  /// the two is taken. Where the model does not hold — the
  /// window straddles a fold or an occluding edge, or sees a perspective the affine warp cannot
  /// follow — the outer samples pull the alignment off the point and the centre says so.
  /// Returns |t|² beyond the noise's expectation as a covariance along t (zero when the centre
  /// agrees, or cannot tell).
  cv::Matx22d centre_disagreement(const Key& key, const float* V, const GainMatch& m, double f) const {
    const cv::Matx22d none = cv::Matx22d::zeros();
    const int hw = opt.window / 2;
    const int r = std::min(kCentreRadius, hw - 1);  // a centre smaller than the window
    const int side = 2 * r + 1;
    // The centre's samples: u = gradient × residual (0 outside the frame), and v = u smoothed
    // by the kernel, which is separable: S = Σ u vᵀ.
    constexpr int kSide = 2 * kCentreRadius + 1;
    std::array<double, 2 * kSide * kSide> u{}, ux{}, v{};
    double h00 = 0, h01 = 0, h11 = 0, g0 = 0, g1 = 0;
    for (int yy = -r; yy <= r; ++yy)
      for (int xx = -r; xx <= r; ++xx) {
        const int k = (yy + hw) * opt.window + xx + hw;
        if (std::isnan(V[k])) continue;
        const double e = m.residual(V[k], key.T[static_cast<size_t>(k)]);
        const float* sd = &key.SD[static_cast<size_t>(6 * k)];
        const double d0 = sd[4], d1 = sd[5];
        h00 += d0 * d0, h01 += d0 * d1, h11 += d1 * d1;
        g0 += d0 * e, g1 += d1 * e;
        double* uk = &u[static_cast<size_t>(2 * ((yy + r) * side + xx + r))];
        uk[0] = d0 * e, uk[1] = d1 * e;
      }
    const double det = h00 * h11 - h01 * h01;
    if (!(det > 1e-12 * (h00 + h11) * (h00 + h11))) return none;  // no texture at the centre
    const double i00 = h11 / det, i01 = -h01 / det, i11 = h00 / det;
    const double t0 = i00 * g0 + i01 * g1, t1 = i01 * g0 + i11 * g1;
    const double t2 = t0 * t0 + t1 * t1;
    bartlett_pass(u, ux, side, r, true);
    bartlett_pass(ux, v, side, r, false);
    double s00 = 0, s01 = 0, s11 = 0;
    for (int k = 0; k < side * side; ++k) {
      const double* uk = &u[static_cast<size_t>(2 * k)];
      const double* vk = &v[static_cast<size_t>(2 * k)];
      s00 += uk[0] * vk[0], s11 += uk[1] * vk[1], s01 += 0.5 * (uk[0] * vk[1] + uk[1] * vk[0]);
    }
    // tr(Hc⁻¹ S Hc⁻¹), Hc⁻¹ = [i00 i01; i01 i11].
    const double q00 = i00 * s00 + i01 * s01, q01 = i00 * s01 + i01 * s11;
    const double q10 = i01 * s00 + i11 * s01, q11 = i01 * s01 + i11 * s11;
    const double centre_var = std::max(f * (i00 + i11), q00 * i00 + q01 * i01 + q10 * i01 + q11 * i11);
    const double noise = centre_var - f * (key.Hinv(4, 4) + key.Hinv(5, 5));
    if (!(t2 > noise && t2 > 0)) return none;
    const double w = (t2 - std::max(0.0, noise)) / t2;
    return cv::Matx22d(w * t0 * t0, w * t0 * t1, w * t0 * t1, w * t1 * t1);
  }

  /// The blur-matched key: a frame smeared by motion is aligned not to the sharp key (whose
  /// content is not symmetric about the point, so the smear biases the match by ~0.2 px) but to
  /// the key blurred the same way. The blur is the centred segment (kBlurLengths, kBlurAngles
  /// directions) whose blurred key best matches p's window at x (its LK position in this frame),
  /// smeared alike in the partner's window (motion smears both points; an occluder's edge or a
  /// change of the point's own look, which a smear can mimic, is one point's): longer than
  /// kSoloBlurLength only where the partner's best smear is alike, shorter only where it fits the
  /// partner's window too (or the partner has no LK step in this frame).
  /// Fills p.blurred (with the key's deformation and covariance) and returns true when a blur
  /// beats the sharp key by kBlurGain; false otherwise (no blur found, or the key has no wide
  /// patch).
  bool match_blur(PointTrack& p, const Look& now) {
    PointTrack& q = partner_of(p);
    const SmearFit& fit = smear_of(p);
    // A long smear must be the partner's too, and the frame must have lost, along it, the share
    // of the key's gradient energy that the smear takes (within kBlurMismatch): a key cut from a
    // smeared frame, smeared again, fits a frame smeared another way better than the key alone,
    // with a bias, while the frame keeps more of that energy than the smear would leave.
    const Smear& sm = fit.best;
    if (sm.found && sm.length > kSoloBlurLength && alike(sm, smear_of(q).best) && deep_enough(p.key, sm, now))
      return set_blurred(p, p.key);  // deep_enough left the key blurred by sm in blur_patch
    // A short one must fit the partner's window too where the partner was tracked in this frame.
    const Smear& solo = fit.solo;
    return solo.found && (q.lk.frame != frame_no || fits(q, solo)) && blur_key(p, p.key, solo);
  }

  /// The smear sm (frame coordinates) lowers the residual of q's key against q's window at its
  /// LK position in this frame to kBlurGain of the unblurred key's (one trial of find_smear's).
  bool fits(PointTrack& q, const Smear& sm) {
    if (q.state == PointState::lost || !q.key.valid || !q.key.wide_ok) return false;
    const int n = opt.window * opt.window;
    float* V = frame_sample.data();
    if (3 * sample_window(frame_roi(q), q.lk.x, q.key.M, V) < n) return false;
    const double ssr0 = matched_ssr(q.key.T.data(), V, n);
    Smear t;
    return std::isfinite(ssr0) && smeared_ssr(q.key, q.key.M.inv(), V, sm.length, sm.angle, &t) < kBlurGain * ssr0;
  }

  /// The best smears of `key` onto roi's window at x, of any length and up to kSoloBlurLength
  /// (see match_blur); found is false where none beats the unblurred key by kBlurGain.
  SmearFit find_smear(const Key& key, const Roi& roi, const cv::Point2d& x) {
    SmearFit fit;
    Smear& sm = fit.best;
    if (!key.valid || !key.wide_ok) return fit;
    const int n = opt.window * opt.window;
    float* V = frame_sample.data();
    if (3 * sample_window(roi, x, key.M, V) < n) return fit;
    const double ssr0 = matched_ssr(key.T.data(), V, n);
    if (!std::isfinite(ssr0)) return fit;
    // Directions and lengths of the smear in the frame; in key pixels it is M⁻¹ of it. Every
    // direction up to kSoloBlurLength; longer ones only near a best direction whose best length
    // is (nearly) that long already (a longer smear's residual falls towards it).
    const cv::Matx22d Mi = key.M.inv();
    double best = ssr0;
    int best_da = 0;
    const auto trial = [&](int da, double L) {
      Smear t;
      const double ssr = smeared_ssr(key, Mi, V, L, da * M_PI / kBlurAngles, &t);
      if (ssr < best) best = ssr, best_da = da, sm = t;
    };
    for (int da = 0; da < kBlurAngles; ++da)
      for (double L : kBlurLengths)
        if (L <= kSoloBlurLength) trial(da, L);
    sm.found = sm.length > 0 && best < kBlurGain * ssr0;
    fit.solo = sm;
    if (sm.length >= kSoloBlurLength - 1) {
      const int centre = best_da;
      for (int k = -kLongSmearBins; k <= kLongSmearBins; ++k)
        for (double L : kBlurLengths)
          if (L > kSoloBlurLength) trial((centre + k + kBlurAngles) % kBlurAngles, L);
      sm.found = sm.length > 0 && best < kBlurGain * ssr0;
    }
    return fit;
  }

  /// The residual (matched_ssr) of `key` smeared L px along direction t in the frame against the
  /// window samples V, the smear in *sm (found left false); infinite where the smear leaves the
  /// key's wide patch (the half-length, the bilinear neighbour, the gradient's). Mi = key.M⁻¹.
  double smeared_ssr(const Key& key, const cv::Matx22d& Mi, const float* V, double L, double t, Smear* sm) {
    const cv::Vec2d d = Mi * cv::Vec2d(std::cos(t), std::sin(t));
    const double scale = std::hypot(d[0], d[1]), kt = std::atan2(d[1], d[0]);
    if (0.5 * L * scale + 2 > kBlurMargin) return std::numeric_limits<double>::infinity();
    float* B = blur_patch.data();
    blur_wide(key, L * scale, std::cos(kt), std::sin(kt), opt.window / 2, B);
    sm->length = L, sm->angle = t, sm->key_length = L * scale, sm->key_angle = kt;
    return matched_ssr(B, V, opt.window * opt.window);
  }

  /// The ROI holding this frame around p: roi[prev] once p has been measured in it (track_align
  /// swaps them), roi[1 − prev] before.
  const Roi& frame_roi(const PointTrack& p) const {
    return p.measured_frame == frame_no ? p.roi[p.prev] : p.roi[1 - p.prev];
  }

  /// p's best smears at its LK position in this frame, looked for once (by p or by its partner,
  /// whichever is aligned first: the same either way); none without an LK step in this frame or
  /// once p is lost in it.
  const SmearFit& smear_of(PointTrack& p) {
    if (p.lk.frame != frame_no) return no_smear;
    if (!p.lk.smear_done && p.state != PointState::lost) p.lk.smear = find_smear(p.key, frame_roi(p), p.lk.x);
    p.lk.smear_done = true;
    return p.lk.smear;
  }

  /// The frame's loss of gradient energy along sm against the key (its look `now` against the
  /// key's, see Look) is within kBlurMismatch of the loss sm takes from the key (the key's wide
  /// patch's look, blurred and not).
  bool deep_enough(const Key& key, const Smear& sm, const Look& now) {
    const int r = opt.window / 2 + 1, side = 2 * r + 1;
    float* B = blur_patch.data();
    blur_wide(key, 0, 1, 0, r, B);
    const Look sharp = look(B, side).mapped(key.M);
    blur_wide(key, sm.key_length, std::cos(sm.key_angle), std::sin(sm.key_angle), r, B);
    const Look smeared = look(B, side).mapped(key.M);
    const Look key_look = key.look.mapped(key.M);
    const double ux = std::cos(sm.angle), uy = std::sin(sm.angle);
    const double lost = now.along(ux, uy) * sharp.along(ux, uy), taken = key_look.along(ux, uy) * smeared.along(ux, uy);
    return taken > 0 && lost <= kBlurMismatch * taken;
  }

  /// Two points' smears of about the same length and direction.
  static bool alike(const Smear& a, const Smear& b) {
    if (!(a.found && b.found) || std::abs(a.length - b.length) > kSmearLengthTol) return false;
    const double d = std::abs(a.angle - b.angle);
    return std::min(d, M_PI - d) <= kSmearAngleTol + 1e-9;
  }

  /// Fills p.blurred: `key` blurred by sm (grey values, gradients, steepest descent, Hessian).
  bool blur_key(PointTrack& p, const Key& key, const Smear& sm) {
    blur_wide(key, sm.key_length, std::cos(sm.key_angle), std::sin(sm.key_angle), opt.window / 2 + 1, blur_patch.data());
    return set_blurred(p, key);
  }

  /// p.blurred from `key` and the blurred patch (window + 2)² in blur_patch.
  bool set_blurred(PointTrack& p, const Key& key) {
    const int hw = opt.window / 2;
    const float* B = blur_patch.data();
    const int r = hw + 1, side = 2 * r + 1;
    Key& b = p.blurred;
    cv::Matx66d H = cv::Matx66d::zeros();
    for (int yy = -hw, k = 0; yy <= hw; ++yy)
      for (int xx = -hw; xx <= hw; ++xx, ++k) {
        const float* c = B + (yy + r) * side + (xx + r);
        b.T[static_cast<size_t>(k)] = *c;
        const float gx = 0.5f * (c[1] - c[-1]), gy = 0.5f * (c[side] - c[-side]);
        add_steepest_descent(gx, gy, xx, yy, &b.SD[static_cast<size_t>(6 * k)], H);
      }
    symmetrize(H);
    b.valid = set_hessian(b, H);
    b.M = key.M;
    b.cov = key.cov;
    b.look = key.look;
    return b.valid;
  }

  /// Inverse-compositional affine Lucas–Kanade of p's key window onto `roi` (level 0), started
  /// at `b` (full frame) with the key's last deformation. Translational LK follows a window's
  /// texture, not its centre, when the window rotates or changes scale — a bias proportional
  /// to the rotation that accumulates frame after frame; aligning the key window with an
  /// affine model removes it, and aligning to a key (not the previous frame) keeps the
  /// alignment noise from adding up. Gain and offset are compensated (exposure changes).
  /// Returns false (leaving *x) when it does not converge within kMaxAlignMove of b. *settled
  /// (if given) says, for a false return, that it stopped at the iteration cap with a last step
  /// under kSettledStep: on a blurred, noisy or JPEG'd frame Gauss–Newton settles to
  /// that and dithers; *x is then set to where it settled, but the key keeps its deformation.
  bool align_key(Key& key, const Roi& roi, const cv::Point2d& b, cv::Point2d* x, bool* settled = nullptr,
                 const Baseline* base = nullptr) {
    if (settled) *settled = false;
    if (!key.valid) return false;
    const int hw = opt.window / 2;
    const cv::Mat& I1 = roi.pyramid[0];
    // Warp: y = c + M·u (u: offset from the point in the key window, y: level-0 coordinates).
    cv::Matx22d M = key.M;
    const cv::Matx22d M0inv = key.M.inv();
    double cx = b.x - roi.origin.x, cy = b.y - roi.origin.y;
    const double c0x = cx, c0y = cy;
    bool converged = false;
    double last_step2 = std::numeric_limits<double>::infinity();
    const float* T = key.T.data();
    const float* SD = key.SD.data();
    // The frame in core coordinates: samples outside it are the replicated edge, not the scene.
    const double fx0 = -roi.origin.x, fy0 = -roi.origin.y;
    const double fx1 = frame_size.width - 1.0 - roi.origin.x, fy1 = frame_size.height - 1.0 - roi.origin.y;
    for (int it = 0; it < opt.affine_iterations; ++it) {
      // The warped window must stay inside the core (its corners bound it: the warp is affine);
      // when part of it is outside the frame, those samples are masked out and the Hessian is
      // that of the rest (the key's precomputed one holds for the whole window only).
      bool whole = true;
      for (int sy = -1; sy <= 1; sy += 2)
        for (int sx = -1; sx <= 1; sx += 2) {
          const double px = cx + hw * (sx * M(0, 0) + sy * M(0, 1)), py = cy + hw * (sx * M(1, 0) + sy * M(1, 1));
          if (!(px >= 0 && py >= 0 && px < I1.cols - 1 && py < I1.rows - 1)) return false;
          whole = whole && px >= fx0 && py >= fy0 && px <= fx1 && py <= fy1;
        }
      // Pass 1: sample the warped window (NaN where masked), and the statistics of both sides.
      const float m00 = static_cast<float>(M(0, 0)), m10 = static_cast<float>(M(1, 0));
      float* V = sample.data();
      double sv = 0, svv = 0, st = 0, stt = 0;
      int used = 0;
      for (int yy = -hw; yy <= hw; ++yy) {
        float px = static_cast<float>(cx - hw * M(0, 0) + yy * M(0, 1));
        float py = static_cast<float>(cy - hw * M(1, 0) + yy * M(1, 1));
        for (int xx = -hw; xx <= hw; ++xx, px += m00, py += m10, ++T, ++V) {
          if (!whole && !(px >= fx0 && py >= fy0 && px <= fx1 && py <= fy1)) {
            *V = std::numeric_limits<float>::quiet_NaN();
            continue;
          }
          const int ix = static_cast<int>(px), iy = static_cast<int>(py);  // px, py ≥ 0
          const float ex = px - ix, ey = py - iy;
          const uchar* q0 = I1.ptr<uchar>(iy) + ix;
          const uchar* q1 = q0 + I1.step;
          const float top = q0[0] + ex * (q0[1] - q0[0]), bottom = q1[0] + ex * (q1[1] - q1[0]);
          const float v = top + ey * (bottom - top);
          *V = v;
          sv += v; svv += static_cast<double>(v) * v; st += *T; stt += static_cast<double>(*T) * *T;
          ++used;
        }
      }
      T = key.T.data();
      if (3 * used < opt.window * opt.window) return false;  // too little of the window left
      // Gain and offset: the window is matched to the key in mean and standard deviation, so a
      // change of exposure (brightness constancy broken) does not bias the alignment.
      const double mv = sv / used, mt = st / used;
      const double dv = std::sqrt(std::max(0.0, svv / used - mv * mv)), dt = std::sqrt(std::max(0.0, stt / used - mt * mt));
      if (!(dv > 0.5 && dt > 0.5)) return false;  // flat: no alignment possible
      const float gain = static_cast<float>(dt / dv), off = static_cast<float>(mt - gain * mv);
      // Pass 2: residuals, gradient (and the Hessian of the unmasked part when masked).
      float g[6] = {0, 0, 0, 0, 0, 0};
      cv::Matx66d H = cv::Matx66d::zeros();
      V = sample.data();
      for (int k = 0; k < opt.window * opt.window; ++k, ++T, ++V, SD += 6) {
        if (!whole && std::isnan(*V)) continue;
        const float e = gain * *V + off - *T;
        for (int i = 0; i < 6; ++i) g[i] += SD[i] * e;
        if (!whole)
          for (int i = 0; i < 6; ++i)
            for (int j = i; j < 6; ++j) H(i, j) += static_cast<double>(SD[i]) * SD[j];
      }
      T = key.T.data();
      SD = key.SD.data();
      // The prior's pull back to the deformation the alignment started from (A = M₀⁻¹M − I).
      const cv::Matx22d Ap = M0inv * M - cv::Matx22d::eye();
      cv::Vec6d rhs(g[0] + key.prior * Ap(0, 0), g[1] + key.prior * Ap(0, 1), g[2] + key.prior * Ap(1, 0),
                    g[3] + key.prior * Ap(1, 1), g[4], g[5]);
      // The baseline's pull (from the point where this iteration has it): M·u towards v
      // (Baseline::direction), and, weakly, M·u⊥ towards v⊥ (both turned by 90°, as a similarity
      // would map them).
      cv::Vec2d u, v;
      const bool pull = base && base->direction(cv::Point2d(cx + roi.origin.x, cy + roi.origin.y), &u, &v);
      const cv::Vec2d up(-u[1], u[0]), vp(-v[1], v[0]);
      const double wp = kPerpendicularPrior * key.base_prior;
      if (pull) {
        const cv::Matx22d Mi = M.inv();
        add_pull(rhs, key.base_prior, u, Mi * v);
        add_pull(rhs, wp, up, Mi * vp);
      }
      cv::Vec6d dp;
      if (whole && !pull) {
        dp = key.Hprior_inv * rhs;
      } else {
        if (whole) {
          H = key.Hprior;
        } else {
          symmetrize(H);
          for (int i = 0; i < 4; ++i) H(i, i) += key.prior;
        }
        if (pull) add_direction(H, key.base_prior, u), add_direction(H, wp, up);
        cv::Matx<double, 6, 1> sol;
        if (!cv::solve(H, cv::Matx<double, 6, 1>(rhs.val), sol, cv::DECOMP_CHOLESKY))
          return false;
        dp = cv::Vec6d(sol.val);
      }
      // W ← W ∘ W(dp)⁻¹ with W(dp): u ↦ (I + [dp0 dp1; dp2 dp3])·u + (dp4, dp5).
      const cv::Matx22d A(1 + dp[0], dp[1], dp[2], 1 + dp[3]);
      const double det = cv::determinant(A);
      if (!(std::abs(det) > 1e-6)) return false;
      const cv::Matx22d Ai = A.inv();
      const cv::Vec2d t = -(Ai * cv::Vec2d(dp[4], dp[5]));
      const cv::Vec2d dc = M * t;
      cx += dc[0];
      cy += dc[1];
      M = M * Ai;
      last_step2 = dc[0] * dc[0] + dc[1] * dc[1];
      if (last_step2 < 1e-6) {
        converged = true;
        break;
      }
    }
    if (!(std::isfinite(cx) && std::isfinite(cy)) || std::hypot(cx - c0x, cy - c0y) > kMaxAlignMove) return false;
    if (!converged) {
      if (settled && last_step2 < kSettledStep * kSettledStep) {
        *settled = true;
        *x = cv::Point2d(cx + roi.origin.x, cy + roi.origin.y);
      }
      return false;
    }
    key.M = M;
    *x = cv::Point2d(cx + roi.origin.x, cy + roi.origin.y);
    return true;
  }

  /// Covariance (px², unscaled) of point p at full-frame x in roi from this frame's evidence
  /// (header comment, step 9): s²·H⁻¹ of the key window at x with the key's deformation and
  /// the centre's disagreement with the whole window, mapped to the frame, + (fb/2)² per axis,
  /// + the key's own covariance. NaN without a key or when the
  /// window does not fit.
  cv::Matx22d evidence_cov(const Key& key, const Roi& roi, const cv::Point2d& x, double fb) {
    const cv::Matx22d none = cv::Matx22d::all(kNaN);
    if (!key.valid) return none;
    const int n = opt.window * opt.window;
    float* V = sample.data();
    const int used = sample_window(roi, x, key.M, V);
    if (used <= 6 || 3 * used < n) return none;
    // Residual of the key against the window matched in mean and standard deviation (as the
    // alignment matches them), over the samples inside the frame.
    GainMatch m;
    if (!match_gain(key.T.data(), V, n, &m)) return none;
    const double s2 = residual_ssr(key.T.data(), V, n, m) / (used - 6);
    if (!std::isfinite(s2)) return none;
    // The key's Hessian holds for the whole window; a partly masked one has fewer samples.
    const double f = s2 * static_cast<double>(n) / used;
    const cv::Matx22d Ct(f * key.Hinv(4, 4), f * key.Hinv(4, 5), f * key.Hinv(5, 4), f * key.Hinv(5, 5));
    cv::Matx22d C = key.M * (Ct + centre_disagreement(key, V, m, f)) * key.M.t() + key.cov;
    if (std::isfinite(fb)) C(0, 0) += 0.25 * fb * fb, C(1, 1) += 0.25 * fb * fb;
    C(0, 1) = C(1, 0) = 0.5 * (C(0, 1) + C(1, 0));
    return C;
  }

  /// The covariance as reported: scaled by pixel_sigma_scale², pixel_sigma_floor² added per axis.
  cv::Matx22d reported(const cv::Matx22d& C) const {
    const double f2 = opt.pixel_sigma_floor * opt.pixel_sigma_floor;
    return C * (opt.pixel_sigma_scale * opt.pixel_sigma_scale) + cv::Matx22d(f2, 0.0, 0.0, f2);
  }

  /// Deformation of the key window so far (largest entry of M − I).
  static double deformation(const Key& key) {
    return std::max({std::abs(key.M(0, 0) - 1), std::abs(key.M(0, 1)), std::abs(key.M(1, 0)),
                     std::abs(key.M(1, 1) - 1)});
  }

  /// NCC of point p's template at full-frame position x, sampled from roi.
  double quality(const PointTrack& p, const Roi& roi, const cv::Point2d& x) const {
    return ncc_at(roi.core, roi.origin, frame_size, p.templ, p.templ_pt,
                  cv::Point2d(x.x - roi.origin.x, x.y - roi.origin.y));
  }

  /// Template of point p around full-frame position x, cut from roi. Only when it lies fully
  /// inside the frame; returns whether it was stored.
  bool store_template(PointTrack& p, const Roi& roi, const cv::Point2d& x) {
    const int h = opt.template_size / 2;
    const cv::Point c(static_cast<int>(std::lround(x.x)), static_cast<int>(std::lround(x.y)));
    const cv::Rect r(c.x - h, c.y - h, opt.template_size, opt.template_size);
    if ((r & cv::Rect(0, 0, frame_size.width, frame_size.height)) != r) return false;
    const cv::Rect rb(r.x - roi.origin.x, r.y - roi.origin.y, r.width, r.height);
    if ((rb & cv::Rect(0, 0, roi.core.cols, roi.core.rows)) != rb) return false;
    roi.core(rb).copyTo(p.templ);
    p.templ_pt = cv::Point2d(x.x - r.x, x.y - r.y);
    return true;
  }

  /// NCC search for `templ` (the point at templ_pt in it) within ±gate px of `centre` (the
  /// score map covers ±search_radius). On success returns true and sets *x.
  bool search(const cv::Mat& frame, PointTrack& p, const cv::Mat& templ, const cv::Point2d& templ_pt,
              const cv::Point2d& centre, double gate, cv::Point2d* x, double* peak) {
    *peak = kNaN;
    if (!finite(centre)) return false;
    const int n = opt.template_size;
    const int sr = static_cast<int>(std::ceil(opt.search_radius));
    // Template placements (top-left) whose point lands within ±sr of the centre.
    const cv::Point c(static_cast<int>(std::lround(centre.x - templ_pt.x)),
                      static_cast<int>(std::lround(centre.y - templ_pt.y)));
    const cv::Rect want(c.x - sr, c.y - sr, 2 * sr + n, 2 * sr + n);
    const cv::Rect r = want & cv::Rect(0, 0, frame.cols, frame.rows);
    if (r.width < n || r.height < n) return false;
    cv::Mat src;
    if (frame.channels() == 1) {
      src = frame(r);
    } else {
      cv::cvtColor(frame(r), p.search_grey, cv::COLOR_BGR2GRAY);
      src = p.search_grey;
    }
    cv::matchTemplate(src, templ, p.match, cv::TM_CCOEFF_NORMED);
    // The gate: placements whose point lies within ±gate of the centre.
    const int g = static_cast<int>(std::ceil(gate));
    const cv::Point cm(c.x - r.x, c.y - r.y);
    const cv::Rect gated = cv::Rect(cm.x - g, cm.y - g, 2 * g + 1, 2 * g + 1) & cv::Rect(0, 0, p.match.cols, p.match.rows);
    if (gated.width < 3 || gated.height < 3) return false;
    double best = 0;
    cv::Point loc;
    cv::minMaxLoc(p.match(gated), nullptr, &best, nullptr, &loc);
    *peak = best;
    if (!(best >= opt.reacquire_threshold)) return false;
    // A maximum on the border of the gated score map is not a peak: the true one may lie beyond
    // it (outside the gate or, near the frame edge, where the template does not fit).
    if (loc.x == 0 || loc.y == 0 || loc.x == gated.width - 1 || loc.y == gated.height - 1) return false;
    loc += gated.tl();
    // Parabolic sub-pixel peak, per axis.
    auto sub = [](float m, float c0, float pl) {
      const double den = static_cast<double>(m) - 2.0 * c0 + pl;
      if (!(den < 0)) return 0.0;
      return std::clamp(0.5 * (static_cast<double>(m) - pl) / den, -0.5, 0.5);
    };
    const cv::Mat& M = p.match;
    const double dx = sub(M.at<float>(loc.y, loc.x - 1), M.at<float>(loc.y, loc.x), M.at<float>(loc.y, loc.x + 1));
    const double dy = sub(M.at<float>(loc.y - 1, loc.x), M.at<float>(loc.y, loc.x), M.at<float>(loc.y + 1, loc.x));
    *x = cv::Point2d(r.x + loc.x + dx + templ_pt.x, r.y + loc.y + dy + templ_pt.y);
    return true;
  }

  void publish(PointTrack& p) {
    const TrackedPoint& si = seed_info[static_cast<size_t>(&p - pts.data())];
    p.out.refine_offset = si.refine_offset;
    p.out.trackability = si.trackability;
    p.out.isotropy = si.isotropy;
    p.out.state = p.state;
    p.out.cause = p.state == PointState::lost ? p.cause : LossCause::none;
    p.out.position = p.pos;
    p.out.frames_lost = p.frames_lost;
  }

  void lose(PointTrack& p, LossCause cause, const cv::Point2d& predicted) {
    p.state = PointState::lost;
    p.cause = cause;
    p.pos = predicted;
    ++p.frames_lost;
  }

  /// What the key alignment of a tracked point did (Impl::refine).
  struct Alignment {
    bool aligned = false, settled = false;  // see align_key
    bool blurrier = false;  // the frame is blurrier than the key (kBlurMismatch), or a blur matched
    bool sharp = false;     // no blurrier than the key by kRekeySharpness in any direction
    const Key* to = nullptr;  // the key it was aligned to (key or p.blurred)
  };

  /// A key cut in this frame gets its baseline (the partner's position here minus the key's)
  /// and the partner's level, when the partner was measured here; otherwise it keeps none.
  void set_bases() {
    for (int i = 0; i < 2; ++i) {
      Key& key = pts[static_cast<size_t>(i)].key;
      const PointTrack& partner = pts[static_cast<size_t>(1 - i)];
      if (key.valid && key.frame == frame_no && partner.state != PointState::lost &&
          partner.measured_frame == frame_no) {
        key.base = partner.pos - key.at;
        if (partner.key.valid) key.partner_level = log_level(frame_roi(partner), partner.pos, partner.key.M, nullptr);
      }
    }
  }

  /// The baseline p's key alignment is pulled towards (see Baseline): its key's, and the
  /// partner's position in this frame — aligned, or LK's before its alignment. False without a
  /// partner measured here or a key baseline (of kMinBaseline at least).
  bool baseline(const PointTrack& p, Baseline* out) const {
    if (!(p.key.base.dot(p.key.base) >= kMinBaseline * kMinBaseline)) return false;  // also NaN: none
    out->partner = partner_now(p);
    out->at_key = p.key.base;
    return finite(out->partner);
  }

  /// Aligns `key` (p.key) onto cur from LK's result at_lk, setting *x when it
  /// converges or settles. A frame blurrier than the key (by kBlurMismatch in some direction, the
  /// key's look mapped through its deformation; see Look), or one where the sharp key fails, is
  /// aligned to the key blurred as the frame is (match_blur).
  Alignment refine(PointTrack& p, Key& key, const Roi& cur, const cv::Point2d& at_lk, cv::Point2d* x) {
    Alignment a;
    a.to = &key;
    const Look now = look(cur.pyramid[0], cur.pyramid[1], static_cast<int>(std::lround(at_lk.x - cur.origin.x)),
                          static_cast<int>(std::lround(at_lk.y - cur.origin.y)), opt.window);
    const Look key_look = key.look.mapped(key.M);
    a.blurrier = blurrier_than(now, key_look, kBlurMismatch);
    a.sharp = !blurrier_than(now, key_look, kRekeySharpness);
    Baseline bl;
    const Baseline* base = baseline(p, &bl) ? &bl : nullptr;
    if (!a.blurrier) a.aligned = align_key(key, cur, at_lk, x, &a.settled, base);
    if (!a.aligned && !a.settled && match_blur(p, now)) {
      a.aligned = align_key(p.blurred, cur, at_lk, x, &a.settled, base);
      if (a.aligned || a.settled) {
        a.to = &p.blurred, a.blurrier = true, a.sharp = false;
        if (a.aligned) key.M = p.blurred.M;
        return a;
      }
    }
    if (a.blurrier) a.aligned = align_key(key, cur, at_lk, x, &a.settled, base);
    return a;
  }

  /// LK step for a point that was measured in the previous frame, forward and backward: false
  /// when that loses it; otherwise its result waits in p.lk for track_align, which runs once
  /// both points have theirs (the key alignment uses the baseline between them).
  bool track_lk(const cv::Mat& frame, PointTrack& p) {
    p.out = TrackedPoint{};
    const cv::Point2d motion = opt.predict ? p.vel : cv::Point2d(0, 0);
    const cv::Point2d pred = p.pos + motion;
    Roi& prev = p.roi[p.prev];
    Roi& cur = p.roi[1 - p.prev];
    if (!build(frame, pred, cur)) return lose(p, LossCause::left_frame, pred), false;
    bool ok = false;
    double eig = kNaN;
    const cv::Point2d x = lk(prev, cur, p.pos, pred, true, &ok, &eig);
    p.out.min_eigen = eig;
    if (!(eig >= opt.min_eigen)) return lose(p, LossCause::low_texture, pred), false;
    if (!ok || !finite(x)) return lose(p, LossCause::lk_failed, pred), false;
    if (cv::norm(x - pred) > opt.max_motion) return lose(p, LossCause::too_far, pred), false;
    // Backward pass, seeded at the forward pass's start: a wrong forward result moves the
    // backward optimum away from it (by the forward error, for a shifted or periodic match),
    // while an unseeded backward pass fails on its own on weakly textured points that the
    // forward pass got right (the first frame, before any velocity is known, is the hard one).
    bool ok_back = false;
    const cv::Point2d back = lk(cur, prev, x, p.pos, false, &ok_back, nullptr);
    const double fb = ok_back ? cv::norm(back - p.pos) : kNaN;
    p.out.fb_error = fb;
    if (!(fb <= opt.fb_threshold)) return lose(p, LossCause::fb_error, pred), false;
    p.lk = LkStep{x, pred, fb, frame_no, SmearFit{}, false};
    return true;
  }

  /// The rest of a tracked point's frame after track_lk: the key alignment from LK's result,
  /// the quality check, the covariance, the key and template updates.
  void track_align(PointTrack& p) {
    Roi& cur = p.roi[1 - p.prev];
    const cv::Point2d pred = p.lk.pred;
    const double fb = p.lk.fb;
    cv::Point2d x = p.lk.x;
    // The key alignment (affine, gain- and bias-invariant, blur-matched on a smeared frame).
    Alignment al;
    if (opt.affine_refine && p.key.valid) al = refine(p, p.key, cur, x, &x);
    const bool aligned = al.aligned, settled = al.settled, blurrier = al.blurrier;
    recentre_blob(p, cur, &x);
    // After the refinement, which may move the point by up to a pixel.
    if (!inside(x, frame_size)) return lose(p, LossCause::left_frame, pred);
    const double q = quality(p, cur, x);
    p.out.quality = q;
    // A position the key alignment did not converge at (LK's, or where the alignment stopped
    // short) rests on LK and the template alone: it must match as well as a confident frame. An
    // occluder arriving pushes LK a few px off the point, onto the occluder, with an NCC just
    // above min_quality.
    const bool unconfirmed = opt.affine_refine && p.key.valid && !aligned;
    if (q < (unconfirmed ? std::max(opt.template_update_quality, opt.min_quality) : opt.min_quality))
      return lose(p, LossCause::low_quality, pred);  // NaN passes: unmeasurable
    const cv::Point2d z = partner_now(p, true);
    if (!finite(z)) {
      p.held = cv::Point2d(kNaN, kNaN);
    } else if (slid(p, cur, x, z)) {
      return lose(p, LossCause::slid, pred);  // p.held stays: what re-acquisition is checked against
    }
    const cv::Matx22d cov = evidence_cov(al.to ? *al.to : p.key, cur, x, fb);
    p.out.position_cov = reported(cov);
    p.vel = x - p.pos;
    p.pos = x;
    p.measured = x;
    p.measured_frame = frame_no;
    p.state = PointState::tracking;
    p.cause = LossCause::none;
    p.frames_lost = 0;
    p.prev = 1 - p.prev;
    const bool confident = q >= opt.template_update_quality;
    if (confident && fb <= opt.template_update_fb) store_template(p, cur, x);
    if (confident) p.good = x, p.good_vel = p.vel, p.good_frame = frame_no;
    // A new key where this frame's alignment converged on a frame as sharp as the key (a key cut
    // from a smeared frame would carry the smear's bias into every later one) and the key's
    // appearance has changed by more than rekey_deformation, or where the alignment failed on a frame as sharp as the key
    // (the point's appearance changed). Every new key carries that frame's error into all later
    // frames, so there are as few as possible: a settled alignment (see align_key) gives the
    // position and is no reason to re-key, and a failure on a blurrier frame — motion blur, the
    // commonest cause — keeps the key (re-keying there would bake the blur and LK's error in),
    // unless kRekeyAfterFailures come in a row.
    if (!settled) p.align_failures = aligned ? 0 : p.align_failures + 1;
    // A failure on a frame whose NCC has dropped is an occluder arriving, not a change of the
    // point's appearance: that frame would make the occluder the key.
    if (opt.affine_refine && ((aligned && al.sharp && deformation(p.key) > opt.rekey_deformation) ||
                              (confident && ((!aligned && !settled && !blurrier) ||
                                             p.align_failures >= kRekeyAfterFailures)) ||
                              !p.key.valid)) {
      // The new key's position carries this frame's error (none known: the old key's).
      const cv::Matx22d carried = std::isfinite(cov(0, 0)) ? cov : p.key.cov;
      if (make_key(p, cur, x)) p.key.cov = carried;
      p.align_failures = 0;
    }
  }

  /// How far from its prediction a lost point may be found: near its measured partner's
  /// prediction, the change of their offset since both were confident (scale, rotation: a few
  /// % of the offset per frame at most); on its own prediction, the whole search radius.
  double gate(const PointTrack& p, const PointTrack& partner) const {
    if (partner.state == PointState::lost || !finite(rel)) return opt.search_radius;
    const double frames = static_cast<double>(std::max(1L, frame_no - p.good_frame));
    return std::min(opt.search_radius, kGateFloor + kGateRate * cv::norm(rel) * frames);
  }

  /// Re-acquisition attempt for a lost point whose prediction is p.pos: the best NCC match of
  /// its template or of its first appearance within the gate.
  void reacquire(const cv::Mat& frame, PointTrack& p, const PointTrack& partner) {
    cv::Point2d x, xa;
    double peak = kNaN, peak_a = kNaN;
    const double g = gate(p, partner);
    bool found = search(frame, p, p.templ, p.templ_pt, p.pos, g, &x, &peak);
    if (search(frame, p, p.anchor, p.anchor_pt, p.pos, g, &xa, &peak_a) && !(peak >= peak_a) ) {
      found = true;
      x = xa;
      peak = peak_a;
    } else if (!found && !(peak >= peak_a)) {
      peak = peak_a;
    }
    if (std::isnan(p.out.quality)) p.out.quality = peak;  // keep an NCC measured by track()
    if (!found || !inside(x, frame_size)) {
      if (p.cause != LossCause::none && p.frames_lost > 1) p.cause = LossCause::not_found;
      return;
    }
    Roi& cur = p.roi[1 - p.prev];
    if (!build(frame, x, cur)) return;
    // Refine the NCC match by aligning the key window (the point's appearance when it was last
    // tracked well, with its deformation then); keep that key when it converges.
    cv::Matx22d cov = cv::Matx22d::all(kNaN);
    bool rekey = false;
    if (opt.affine_refine) {
      cv::Point2d y;
      rekey = !(align_key(p.key, cur, x, &y) && inside(y, frame_size));
      if (!rekey) x = y;
      cov = evidence_cov(p.key, cur, x, kNaN);
    }
    // Not where the old key's surroundings say the point is not: where the partner's motion
    // puts its last position they held (else its prediction) must not match them better.
    const cv::Point2d z = partner_now(p, true);
    if (!finite(p.held)) p.held = p.pos, p.held_partner = z;
    if (finite(z) && slid(p, cur, x, z)) return;
    if (rekey) {
      // Re-keyed at the match: its error is the old key's evidence there.
      const cv::Matx22d carried = std::isfinite(cov(0, 0)) ? cov : p.key.cov;
      if (make_key(p, cur, x)) p.key.cov = carried;
    }
    recentre_blob(p, cur, &x);
    const double eig = self_eigen(cur, x);
    if (!(eig >= opt.min_eigen)) return;
    // The same kind of point: a corner found again as a straight edge (an occluder's outline
    // over the point's surroundings) is not it. Measurable only with the window inside the
    // frame (outside, the derivatives are zeroed).
    const TrackedPoint& si = seed_info[static_cast<size_t>(&p - pts.data())];
    const double hw = opt.window / 2 + 1;
    detail::Tensor ten;
    if (inside(x - cv::Point2d(hw, hw), frame_size) && inside(x + cv::Point2d(hw, hw), frame_size) &&
        (!detail::structure_tensor(cur.pyramid[1], cv::Point2d(x.x - cur.origin.x, x.y - cur.origin.y), opt.window, &ten) ||
         ten.isotropy() < kIsotropyKept * si.isotropy))
      return;
    p.out.quality = peak;
    p.out.min_eigen = eig;
    p.out.fb_error = kNaN;
    p.out.position_cov = reported(cov);
    // Velocity: the mean motion since the last measurement (the one that led here was wrong or
    // unknown).
    p.vel = (x - p.measured) * (1.0 / static_cast<double>(std::max(1L, frame_no - p.measured_frame)));
    p.pos = x;
    p.measured = x;
    p.measured_frame = frame_no;
    p.state = PointState::reacquired;
    p.cause = LossCause::none;
    p.frames_lost = 0;
    p.prev = 1 - p.prev;
    p.good = x, p.good_vel = p.vel, p.good_frame = frame_no;
  }

  /// A point lost in this very frame: the frames just before (measured, but no longer
  /// confidently) may have slid onto the occluder, so its motion restarts from the last
  /// confident frame.
  void roll_back(PointTrack& p, const PointTrack& partner) {
    if (!finite(p.good)) return;
    p.measured = p.good;
    p.measured_frame = p.good_frame;
    p.vel = p.good_vel;
    predict_lost(p, partner, static_cast<double>(frame_no - p.good_frame));
  }

  /// A lost point's prediction: its measured partner plus their offset from the last frame both
  /// were confident; without a measured partner, its own last confident position moved on
  /// `frames` times by its (damped) velocity.
  void predict_lost(PointTrack& p, const PointTrack& partner, double frames) {
    if (partner.state != PointState::lost && finite(rel)) {
      p.pos = partner.pos + (&p == &pts[1] ? rel : -rel);
      p.vel = partner.vel;
    } else if (frames > 0) {
      p.pos = p.measured + p.vel * frames;
    }
  }

  /// refine = blob: move *x (full frame) to the blob's weighted centre measured in roi, when
  /// that is within the blob's radius (at least 1.5 px) of it; otherwise leave it — a blob
  /// centre that far from the aligned patch is a neighbour or clutter, not this blob.
  void recentre_blob(const PointTrack& p, const Roi& roi, cv::Point2d* x) {
    if (opt.refine != Refine::blob || p.blob.polarity == 0) return;
    cv::Point2d c;
    const cv::Point2d guess(x->x - roi.origin.x, x->y - roi.origin.y);
    if (!detail::blob_centre(roi.core, guess, p.blob, opt.blob_min_contrast, &blob_scratch, &c)) return;
    c += cv::Point2d(roi.origin.x, roi.origin.y);
    if (cv::norm(c - *x) <= std::max(1.5, p.blob.radius) && inside(c, frame_size)) *x = c;
  }

  /// Prediction for a point that was already lost before this frame.
  void coast(PointTrack& p, const PointTrack& partner) {
    p.out = TrackedPoint{};
    if (partner.state != PointState::lost && finite(rel)) {
      predict_lost(p, partner, 0.0);  // one rigid target: where the partner says
    } else if (partner.state != PointState::lost) {
      p.vel = partner.vel;  // the partner's motion in this frame
      p.pos += p.vel;
    } else {
      p.vel *= opt.coast_damping;
      if (opt.predict) p.pos += p.vel;
    }
    ++p.frames_lost;
  }
};

// --------------------------------------------------------------------------------------------

Tracker::Tracker(const TrackerOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->opt = options;
  impl_->options_ok = validate(options) == TrackStatus::ok;
  if (impl_->options_ok) {
    const int hw = options.window / 2;
    impl_->S = 2 * static_cast<int>(std::ceil(options.max_motion + (hw + 2) * (1 << options.max_level)));
    impl_->pad = options.window;
  }
}
Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

const char* Tracker::describe_options(const TrackerOptions& o) noexcept {
  auto odd = [](int v) { return v % 2 == 1; };
  auto fin = [](double v) { return std::isfinite(v); };
  if (!(o.refine == Refine::none || o.refine == Refine::corner || o.refine == Refine::blob))
    return "refine must be none, corner or blob";
  if (!(fin(o.seed_radius) && o.seed_radius >= 0.0 && o.seed_radius <= 200.0))
    return "seed_radius must be in [0, 200] px";
  if (!(fin(o.corner_quality) && o.corner_quality > 0.0 && o.corner_quality < 1.0))
    return "corner_quality must be in (0, 1)";
  if (!(o.corner_block_size >= 2 && o.corner_block_size <= 31)) return "corner_block_size must be in [2, 31]";
  if (!(o.subpix_half_window >= 1 && o.subpix_half_window <= 30)) return "subpix_half_window must be in [1, 30]";
  if (!(fin(o.corner_ambiguity) && o.corner_ambiguity > 0.0 && o.corner_ambiguity <= 1.0))
    return "corner_ambiguity must be in (0, 1]";
  if (!(fin(o.blob_max_radius) && o.blob_max_radius >= 1.0 && o.blob_max_radius <= 50.0))
    return "blob_max_radius must be in [1, 50] px";
  if (!(fin(o.blob_min_contrast) && o.blob_min_contrast > 0.0 && o.blob_min_contrast <= 255.0))
    return "blob_min_contrast must be in (0, 255]";
  if (!(fin(o.min_isotropy) && o.min_isotropy >= 0.0 && o.min_isotropy <= 1.0))
    return "min_isotropy must be in [0, 1]";
  if (!(fin(o.suggest_radius) && o.suggest_radius >= 0.0 && o.suggest_radius <= 100.0))
    return "suggest_radius must be in [0, 100] px";
  if (!(fin(o.min_separation) && o.min_separation >= 0.0)) return "min_separation must be >= 0";
  if (!(o.window >= 5 && o.window <= 63 && odd(o.window))) return "window must be odd, in [5, 63]";
  if (!(o.max_level >= 0 && o.max_level <= 5)) return "max_level must be in [0, 5]";
  if (!(fin(o.max_motion) && o.max_motion >= 1.0 && o.max_motion <= 500.0))
    return "max_motion must be in [1, 500] px";
  if (!(o.lk_iterations >= 1 && o.lk_iterations <= 100)) return "lk_iterations must be in [1, 100]";
  if (!(fin(o.lk_epsilon) && o.lk_epsilon > 0.0 && o.lk_epsilon <= 1.0)) return "lk_epsilon must be in (0, 1]";
  if (!(fin(o.min_eigen) && o.min_eigen > 0.0)) return "min_eigen must be > 0";
  if (!(fin(o.fb_threshold) && o.fb_threshold > 0.0)) return "fb_threshold must be > 0";
  // (Unbounded, a non-converging alignment ran affine_iterations times: seconds per frame at 2^16.)
  if (!(o.affine_iterations >= 1 && o.affine_iterations <= 100)) return "affine_iterations must be in [1, 100]";
  // NaN never re-keyed and a negative value re-keyed every frame.
  if (!(fin(o.rekey_deformation) && o.rekey_deformation > 0.0)) return "rekey_deformation must be > 0";
  if (!(o.template_size >= 7 && o.template_size <= 101 && odd(o.template_size)))
    return "template_size must be odd, in [7, 101]";
  if (!(fin(o.min_quality) && o.min_quality >= -1.0 && o.min_quality < 1.0))
    return "min_quality must be in [-1, 1)";
  if (!(fin(o.template_update_quality) && o.template_update_quality >= -1.0 && o.template_update_quality <= 1.0))
    return "template_update_quality must be in [-1, 1]";
  if (!(fin(o.template_update_fb) && o.template_update_fb >= 0.0)) return "template_update_fb must be >= 0";
  if (!(fin(o.search_radius) && o.search_radius >= 0.0 && o.search_radius <= 1000.0))
    return "search_radius must be in [0, 1000] px";
  if (!(fin(o.reacquire_threshold) && o.reacquire_threshold > 0.0 && o.reacquire_threshold <= 1.0))
    return "reacquire_threshold must be in (0, 1]";
  if (!(fin(o.coast_damping) && o.coast_damping >= 0.0 && o.coast_damping <= 1.0))
    return "coast_damping must be in [0, 1]";
  if (!(fin(o.pixel_sigma_scale) && o.pixel_sigma_scale > 0.0 && o.pixel_sigma_scale <= 100.0))
    return "pixel_sigma_scale must be in (0, 100]";
  if (!(fin(o.pixel_sigma_floor) && o.pixel_sigma_floor >= 0.0 && o.pixel_sigma_floor <= 10.0))
    return "pixel_sigma_floor must be in [0, 10] px";
  // The template must fit in the ROI margin left around the LK search.
  if (o.template_size / 2 + 1 > (o.window / 2 + 2) * (1 << o.max_level))
    return "template_size must be <= (window/2 + 2)·2^max_level·2 − 3";
  // The blob's window must fit in the ROI margin left around the LK search, like the template.
  if (o.refine == Refine::blob && detail::blob_window_radius(o.blob_max_radius) + 1 > (o.window / 2 + 2) * (1 << o.max_level))
    return "blob_max_radius too large for the ROI: need 1.5·blob_max_radius + 7 <= (window/2 + 2)·2^max_level";
  return "";
}

TrackStatus Tracker::validate(const TrackerOptions& o) noexcept {
  return describe_options(o)[0] == '\0' ? TrackStatus::ok : TrackStatus::bad_options;
}

const TrackerOptions& Tracker::options() const noexcept { return impl_->opt; }
bool Tracker::initialized() const noexcept { return impl_->initialized; }
int Tracker::roi_size() const noexcept { return impl_->S; }

void Tracker::reset() noexcept {
  impl_->initialized = false;
  impl_->frame_no = 0;
  impl_->last = TrackResult{};
  impl_->seed_info = {};
  impl_->rel = cv::Point2d(kNaN, kNaN);
  for (PointTrack& p : impl_->pts) {
    p.state = PointState::lost;
    p.cause = LossCause::not_initialized;
    p.pos = cv::Point2d(kNaN, kNaN);
    p.vel = cv::Point2d(0, 0);
    p.frames_lost = 0;
    p.lk = LkStep{};
    p.out = TrackedPoint{};
    p.held = p.held_partner = cv::Point2d(kNaN, kNaN);
  }
}

namespace {

TrackStatus check_frame(const cv::Mat& frame) noexcept {
  if (frame.empty()) return TrackStatus::empty_frame;
  if (frame.type() != CV_8UC1 && frame.type() != CV_8UC3) return TrackStatus::bad_frame_type;
  if (frame.dims != 2) return TrackStatus::bad_frame_type;
  return TrackStatus::ok;
}

}  // namespace

TrackResult Tracker::init(const cv::Mat& frame, const cv::Point2d& p1, const cv::Point2d& p2) noexcept {
  Impl& m = *impl_;
  TrackResult res;
  if (!m.options_ok) return res.status = TrackStatus::bad_options, res;
  if ((res.status = check_frame(frame)) != TrackStatus::ok) return res;
  const cv::Point2d seeds[2] = {p1, p2};
  for (int i = 0; i < 2; ++i) res.points[i].position = seeds[i];
  for (const cv::Point2d& s : seeds)
    if (!finite(s) || !inside(s, frame.size())) return res.status = TrackStatus::bad_seed, res;
  try {
    reset();
    m.frame_size = frame.size();
    m.allocate();
    const TrackerOptions& o = m.opt;
    cv::Point2d refined[2];
    bool good[2] = {true, true};
    TrackStatus failure = TrackStatus::ok;  // the first seed's failure
    auto refuse = [&](int i, LossCause cause, TrackStatus st) {
      good[i] = false;
      res.points[i].cause = cause;
      if (failure == TrackStatus::ok) failure = st;
    };
    // 1. What each seed becomes: itself, or an explicitly requested refinement.
    for (int i = 0; i < 2; ++i) {
      PointTrack& p = m.pts[static_cast<size_t>(i)];
      p.blob = detail::Blob{};
      p.align_failures = 0;
      refined[i] = seeds[i];
      LossCause cause = LossCause::none;
      if (o.refine == Refine::corner) {
        cv::Point2d cand[2];
        cause = detail::refine_corner(frame, seeds[i], o, &refined[i], cand);
        if (cause == LossCause::ambiguous_corner) res.points[i].corner_candidates = {cand[0], cand[1]};
        if (cause != LossCause::none) refuse(i, cause, TrackStatus::no_corner_near_seed);
      } else if (o.refine == Refine::blob) {
        cause = detail::refine_blob(frame, seeds[i], o, &refined[i], &p.blob, &m.blob_scratch);
        if (cause != LossCause::none) refuse(i, cause, TrackStatus::no_blob_at_seed);
      }
      if (cause != LossCause::none) continue;
      if (!inside(refined[i], frame.size())) {
        refuse(i, o.refine == Refine::blob ? LossCause::no_blob : LossCause::no_corner,
               o.refine == Refine::blob ? TrackStatus::no_blob_at_seed : TrackStatus::no_corner_near_seed);
        continue;
      }
      res.points[i].position = refined[i];
      res.points[i].refine_offset = refined[i] - seeds[i];
    }
    if (good[0] && good[1] && cv::norm(refined[0] - refined[1]) < o.min_separation) {
      res.status = TrackStatus::seeds_coincide;
      reset();
      return res;
    }
    // 2. Each point's patch must be trackable: not flat, not a straight edge. A refused point
    //    stays where it was given; the result suggests the most trackable spot nearby.
    for (int i = 0; i < 2; ++i) {
      if (!good[i]) continue;
      PointTrack& p = m.pts[static_cast<size_t>(i)];
      p.prev = 0;
      m.build(frame, refined[i], p.roi[0]);
      const double eig = m.self_eigen(p.roi[0], refined[i]);
      TrackedPoint& out = res.points[i];
      out.min_eigen = eig;
      detail::Tensor ten;
      const cv::Point2d local(refined[i].x - p.roi[0].origin.x, refined[i].y - p.roi[0].origin.y);
      if (detail::structure_tensor(p.roi[0].pyramid[1], local, o.window, &ten)) {
        out.trackability = ten.lmin;
        out.isotropy = ten.isotropy();
      }
      // Flat: no gradient in any direction; an edge: gradient in one direction only (the
      // smallest eigenvalue too small, or too small against the largest).
      const bool flat = !(ten.lmax >= o.min_eigen);
      const bool edge = !flat && !(eig >= o.min_eigen && out.isotropy >= o.min_isotropy);
      if (flat || edge) {
        refuse(i, flat ? LossCause::low_texture : LossCause::edge, TrackStatus::untrackable_seed);
        const cv::Point2d q = detail::most_trackable(p.roi[0].pyramid[1], local, o.suggest_radius, o.window,
                                                     o.min_eigen, o.min_isotropy);
        if (finite(q)) out.suggestion = q + cv::Point2d(p.roi[0].origin.x, p.roi[0].origin.y);
        continue;
      }
      if (o.affine_refine) m.make_key(p, p.roi[0], refined[i]);
      if (!m.store_template(p, p.roi[0], refined[i])) {
        // A point too close to the edge for a full template: take what the buffer holds.
        const int h = o.template_size / 2;
        const cv::Point bo = p.roi[0].origin;
        const cv::Point cc(static_cast<int>(std::lround(refined[i].x)) - bo.x,
                           static_cast<int>(std::lround(refined[i].y)) - bo.y);
        p.roi[0].core(cv::Rect(cc.x - h, cc.y - h, o.template_size, o.template_size)).copyTo(p.templ);
        p.templ_pt = cv::Point2d(refined[i].x - bo.x - (cc.x - h), refined[i].y - bo.y - (cc.y - h));
      }
    }
    if (!(good[0] && good[1])) {
      for (int i = 0; i < 2; ++i)
        if (good[i]) res.points[i].cause = LossCause::not_initialized;
      res.status = failure;
      reset();
      return res;
    }
    m.seed_info = res.points;
    m.rel = refined[1] - refined[0];
    for (int i = 0; i < 2; ++i) {
      PointTrack& p = m.pts[static_cast<size_t>(i)];
      p.templ.copyTo(p.anchor);
      p.anchor_pt = p.templ_pt;
      p.good = refined[i];
      p.good_vel = cv::Point2d(0, 0);
      p.good_frame = 0;
      p.pos = refined[i];
      p.measured = refined[i];
      p.measured_frame = 0;
      p.vel = cv::Point2d(0, 0);
      p.held = p.held_partner = cv::Point2d(kNaN, kNaN);
      p.state = PointState::tracking;
      p.cause = LossCause::none;
      p.frames_lost = 0;
      p.out = res.points[i];
      m.publish(p);
      res.points[i] = p.out;
    }
    m.initialized = true;
    m.set_bases();
    res.status = TrackStatus::ok;
    m.last = res;
    return res;
  } catch (...) {
    reset();
    res.status = TrackStatus::internal_error;
    return res;
  }
}

TrackResult Tracker::update(const cv::Mat& frame) noexcept {
  Impl& m = *impl_;
  TrackResult res = m.last;
  if (!m.options_ok) return res.status = TrackStatus::bad_options, res;
  if (!m.initialized) return res.status = TrackStatus::not_initialized, res;
  if ((res.status = check_frame(frame)) != TrackStatus::ok) return res;
  if (frame.size() != m.frame_size) return res.status = TrackStatus::frame_size_changed, res;
  try {
    ++m.frame_no;
    bool was_lost[2];
    for (int i = 0; i < 2; ++i) was_lost[i] = m.pts[static_cast<size_t>(i)].state == PointState::lost;
    // Measured points first: a lost point's prediction uses its partner's motion in this frame.
    bool lk_ok[2] = {false, false};
    for (int i = 0; i < 2; ++i)
      if (!was_lost[i]) lk_ok[i] = m.track_lk(frame, m.pts[static_cast<size_t>(i)]);
    for (int i = 0; i < 2; ++i)
      if (lk_ok[i]) m.track_align(m.pts[static_cast<size_t>(i)]);
    for (int i = 0; i < 2; ++i) {
      PointTrack& p = m.pts[static_cast<size_t>(i)];
      const PointTrack& partner = m.pts[static_cast<size_t>(1 - i)];
      if (was_lost[i])
        m.coast(p, partner);
      else if (p.state == PointState::lost)
        m.roll_back(p, partner);
    }
    for (int i = 0; i < 2; ++i) {
      PointTrack& p = m.pts[static_cast<size_t>(i)];
      if (p.state == PointState::lost) m.reacquire(frame, p, m.pts[static_cast<size_t>(1 - i)]);
      m.publish(p);
      res.points[i] = p.out;
    }
    if (m.pts[0].good_frame == m.frame_no && m.pts[1].good_frame == m.frame_no) m.rel = m.pts[1].pos - m.pts[0].pos;
    m.set_bases();
    res.status = TrackStatus::ok;
    m.last = res;
    return res;
  } catch (...) {
    reset();
    res = TrackResult{};
    res.status = TrackStatus::internal_error;
    return res;
  }
}

// --------------------------------------------------------------------------------------------

const char* to_string(TrackStatus s) noexcept {
  switch (s) {
    case TrackStatus::ok: return "ok";
    case TrackStatus::not_initialized: return "not_initialized";
    case TrackStatus::bad_options: return "bad_options";
    case TrackStatus::empty_frame: return "empty_frame";
    case TrackStatus::bad_frame_type: return "bad_frame_type";
    case TrackStatus::frame_size_changed: return "frame_size_changed";
    case TrackStatus::bad_seed: return "bad_seed";
    case TrackStatus::no_corner_near_seed: return "no_corner_near_seed";
    case TrackStatus::seeds_coincide: return "seeds_coincide";
    case TrackStatus::internal_error: return "internal_error";
    case TrackStatus::untrackable_seed: return "untrackable_seed";
    case TrackStatus::no_blob_at_seed: return "no_blob_at_seed";
  }
  return "unknown";
}

const char* to_string(PointState s) noexcept {
  switch (s) {
    case PointState::tracking: return "tracking";
    case PointState::lost: return "lost";
    case PointState::reacquired: return "reacquired";
  }
  return "unknown";
}

const char* to_string(LossCause s) noexcept {
  switch (s) {
    case LossCause::none: return "none";
    case LossCause::not_initialized: return "not_initialized";
    case LossCause::no_corner: return "no_corner";
    case LossCause::low_texture: return "low_texture";
    case LossCause::lk_failed: return "lk_failed";
    case LossCause::left_frame: return "left_frame";
    case LossCause::too_far: return "too_far";
    case LossCause::fb_error: return "fb_error";
    case LossCause::low_quality: return "low_quality";
    case LossCause::not_found: return "not_found";
    case LossCause::edge: return "edge";
    case LossCause::ambiguous_corner: return "ambiguous_corner";
    case LossCause::no_blob: return "no_blob";
    case LossCause::slid: return "slid";
  }
  return "unknown";
}

const char* to_string(Refine s) noexcept {
  switch (s) {
    case Refine::none: return "none";
    case Refine::corner: return "corner";
    case Refine::blob: return "blob";
  }
  return "unknown";
}

const char* describe(TrackStatus s) noexcept {
  switch (s) {
    case TrackStatus::ok: return "success";
    case TrackStatus::not_initialized: return "call init() with two seed points first";
    case TrackStatus::bad_options: return "a tracker option is out of range (see Tracker::describe_options)";
    case TrackStatus::empty_frame: return "the frame is empty";
    case TrackStatus::bad_frame_type: return "frames must be 8-bit grey (CV_8UC1) or BGR (CV_8UC3)";
    case TrackStatus::frame_size_changed: return "the frame size differs from the one given to init(); call init() again";
    case TrackStatus::bad_seed: return "a seed point is not finite or lies outside the frame";
    case TrackStatus::no_corner_near_seed:
      return "refine=corner: no unambiguous corner within seed_radius of a seed point (or two of similar strength)";
    case TrackStatus::seeds_coincide: return "the two points are closer than min_separation";
    case TrackStatus::internal_error: return "an OpenCV call failed (e.g. out of memory); the tracker was reset";
    case TrackStatus::untrackable_seed:
      return "a seed point's patch is flat or a straight edge and cannot be tracked: pick a textured spot (see the suggestion)";
    case TrackStatus::no_blob_at_seed: return "refine=blob: no closed bright or dark blob under a seed point";
  }
  return "unknown status";
}

}  // namespace relalt
