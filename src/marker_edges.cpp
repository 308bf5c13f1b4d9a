// The marker's edges refined at full resolution (marker_edges.hpp has the model).
#include "marker_edges.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace relalt::detail {

namespace {

constexpr double kStep = 0.25;  // profile sampling [px]
constexpr double kModelStep = 0.5;  // the model's: two samples a pixel carry what the pixels say

/// The grey level at (u, v) by bilinear interpolation (pixel centres at integers); −1 outside.
double sample(const cv::Mat& g, double u, double v) noexcept {
  const int x = int(std::floor(u)), y = int(std::floor(v));
  if (x < 0 || y < 0 || x + 1 >= g.cols || y + 1 >= g.rows) return -1.0;
  const double a = u - x, b = v - y;
  const std::uint8_t* r0 = g.ptr<std::uint8_t>(y) + x;
  const std::uint8_t* r1 = g.ptr<std::uint8_t>(y + 1) + x;
  return (1 - b) * ((1 - a) * r0[0] + a * r0[1]) + b * ((1 - a) * r1[0] + a * r1[1]);
}

/// The profile at p + t·n for t = t0 + k·step, k < n; false when a sample is outside the frame.
bool profile(const cv::Mat& g, const Vec2& p, const Vec2& n, double t0, double step, int count, double* out) noexcept {
  for (int k = 0; k < count; ++k) {
    const Vec2 q = p + n * (t0 + k * step);
    out[k] = sample(g, q.x(), q.y());
    if (out[k] < 0.0) return false;
  }
  return true;
}

constexpr int kMaxModelSamples = int(2.0 * (kModelCell + 1.0) / kModelStep) + 2;

/// The model's edge x0 near x_start over samples y at t_k = t0 + k·kModelStep: Gauss–Newton on x0 with
/// the levels solved linearly at each step (variable projection, Kaufman's step); NaN when it
/// leaves `limit` of x_start or the profile does not constrain it.
double fit_edge(const double* y, int count, double t0, double x_start, double c, double sigma,
                double limit) noexcept {
  constexpr double kInvSqrt2 = 0.70710678118654752440, kInvSqrt2Pi = 0.39894228040143267794;
  if (count > kMaxModelSamples) return std::numeric_limits<double>::quiet_NaN();
  std::array<Eigen::Vector4d, kMaxModelSamples> A;  // the model's columns at each sample
  std::array<Eigen::Vector3d, kMaxModelSamples> dA;  // their derivatives by x0 (the steps')
  double x0 = x_start;
  for (int it = 0; it < 4; ++it) {
    Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
    Eigen::Vector4d Aty = Eigen::Vector4d::Zero();
    for (int k = 0; k < count; ++k) {
      const double t = t0 + k * kModelStep;
      A[std::size_t(k)](0) = 1.0;
      for (int j = 0; j < 3; ++j) {
        const double z = (t - x0 + (1 - j) * c) / sigma;
        // Beyond 6σ the step is flat to double precision.
        A[std::size_t(k)](j + 1) = z > 6.0 ? 1.0 : z < -6.0 ? 0.0 : 0.5 * std::erfc(-z * kInvSqrt2);
        dA[std::size_t(k)](j) = std::abs(z) > 6.0 ? 0.0 : -kInvSqrt2Pi * std::exp(-0.5 * z * z) / sigma;
      }
      AtA.noalias() += A[std::size_t(k)] * A[std::size_t(k)].transpose();
      Aty += A[std::size_t(k)] * y[k];
    }
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(AtA);
    if (ldlt.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
    const Eigen::Vector4d L = ldlt.solve(Aty);
    // v = ∂(A L)/∂x0; the step along v's part outside A's columns, against the residual.
    Eigen::Vector4d Atv = Eigen::Vector4d::Zero();
    double vr = 0.0, vv = 0.0;
    for (int k = 0; k < count; ++k) {
      const double v = dA[std::size_t(k)].dot(L.tail<3>());
      const double r = y[k] - A[std::size_t(k)].dot(L);
      Atv += A[std::size_t(k)] * v;
      vr += v * r;
      vv += v * v;
    }
    const double vpv = vv - Atv.dot(ldlt.solve(Atv));
    if (!(vpv > 1e-12 * vv)) return std::numeric_limits<double>::quiet_NaN();
    const double step = std::clamp(vr / vpv, -0.5, 0.5);
    x0 += step;
    if (!(std::abs(x0 - x_start) <= limit)) return std::numeric_limits<double>::quiet_NaN();
    if (std::abs(step) < 5e-3) break;
  }
  return x0;
}

/// One profile's edge by the halfway crossing: its offset along n, and the σ its steepest slope
/// implies. False when the profile shows no clear edge within the reach.
bool crossing(const double* prof, int half, double& offset, double& sigma) noexcept {
  // The steepest rise from dark to bright marks the edge; its position is where the profile
  // crosses halfway between the dark and the bright levels around it, which a clipped
  // (saturated) quiet zone or an asymmetric blur does not move as they move the steepest point.
  const int size = 2 * half + 3;
  int best = -1;
  double peak = 0.0, dark = 255.0, bright = 0.0;
  for (int k = -half; k <= half; ++k) {
    const int j = k + half + 1;
    const double d = prof[j + 1] - prof[j - 1];
    if (d > peak) peak = d, best = k;
  }
  if (best <= -half || best >= half) return false;  // at the reach's end: not this edge
  if (peak < 2 * kStep * 8.0) return false;  // under ~8 grey levels per px: no edge here
  const int jp = best + half + 1;
  for (int j = 0; j <= jp; ++j) dark = std::min(dark, prof[j]);
  for (int j = jp; j < size; ++j) bright = std::max(bright, prof[j]);
  const double mid = 0.5 * (dark + bright);
  int j = jp;
  while (j > 0 && prof[j] >= mid) --j;
  while (j + 1 < size && prof[j + 1] < mid) ++j;
  if (j + 1 >= size || !(prof[j] < mid && prof[j + 1] >= mid)) return false;
  const double x = double(j) + (mid - prof[j]) / (prof[j + 1] - prof[j]);
  offset = (x - (half + 1)) * kStep;
  // A step of height A blurred by a Gaussian σ rises at most A/(σ√(2π)) per px.
  sigma = (bright - dark) / (peak / (2 * kStep) * 2.5066282746310002);
  return true;
}

}  // namespace

bool refine_edges(const cv::Mat& grey, std::array<Vec2, 4>& corners, double reach, EdgeLocation how, double cell) {
  const int half = int(std::ceil(reach / kStep));
  const bool model = how == EdgeLocation::model && cell > 0.0 && cell < kModelCell;
  std::array<Vec3, 4> lines;  // a·u + b·v = c, (a, b) the outward unit normal
  Vec2 centre = Vec2::Zero();
  for (const Vec2& c : corners) centre += 0.25 * c;
  std::vector<double> prof(std::size_t(2 * half + 3));
  // The model's profile: a cell and a px either side of the edge.
  const int model_count = model ? int(std::ceil(2.0 * (cell + 1.0) / kModelStep)) + 1 : 0;
  std::vector<double> wide(std::size_t(std::max(model_count, 1)));
  struct Hit {
    Vec2 p;
    double offset, sigma;
  };
  std::vector<Hit> hits;
  std::vector<double> sigmas;
  std::vector<Vec2> pts;
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec2 a = corners[i], b = corners[(i + 1) % 4];
    const double len = (b - a).norm();
    if (!(len > 4.0)) return false;
    const Vec2 t = (b - a) / len;
    Vec2 n(-t.y(), t.x());
    if (n.dot(0.5 * (a + b) - centre) < 0) n = -n;  // outward: dark inside, bright outside
    const int m = std::clamp(int(len / 1.5), 4, 64);
    hits.clear();
    for (int s = 0; s < m; ++s) {
      // The middle 80 % of the side: near a corner the other edge is within reach.
      const Vec2 p = a + t * (len * (0.1 + 0.8 * (s + 0.5) / m));
      Hit h{p, 0.0, 0.0};
      if (profile(grey, p, n, -(half + 1) * kStep, kStep, 2 * half + 3, prof.data()) &&
          crossing(prof.data(), half, h.offset, h.sigma))
        hits.push_back(h);
    }
    pts.clear();
    if (model && !hits.empty()) {
      sigmas.clear();
      for (const Hit& h : hits) sigmas.push_back(h.sigma);
      std::nth_element(sigmas.begin(), sigmas.begin() + std::ptrdiff_t(sigmas.size() / 2), sigmas.end());
      const double sigma = std::clamp(sigmas[sigmas.size() / 2], 0.3, cell);
      for (const Hit& h : hits) {
        const double t0 = h.offset - (cell + 1.0);
        if (!profile(grey, h.p, n, t0, kModelStep, model_count, wide.data())) continue;
        const double x0 = fit_edge(wide.data(), model_count, t0, h.offset, cell, sigma, 0.5 * cell);
        if (std::isfinite(x0)) pts.push_back(h.p + n * x0);
      }
    } else {
      for (const Hit& h : hits) pts.push_back(h.p + n * h.offset);
    }
    if (int(pts.size()) < std::max(3, m / 2)) return false;
    // Total least squares: the line through the points' mean along their principal direction.
    Vec2 mean = Vec2::Zero();
    for (const Vec2& q : pts) mean += q / double(pts.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const Vec2& q : pts) cov += (q - mean) * (q - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    Vec2 nn = es.eigenvectors().col(0);  // the smallest eigenvalue's: the normal
    if (nn.dot(n) < 0) nn = -nn;
    lines[i] = Vec3(nn.x(), nn.y(), nn.dot(mean));
  }
  std::array<Vec2, 4> out;
  for (std::size_t k = 0; k < 4; ++k) {
    // Corner k is where side k − 1 (from corner k − 1 to k) meets side k.
    const Vec3& l1 = lines[(k + 3) % 4];
    const Vec3& l2 = lines[k];
    const double det = l1.x() * l2.y() - l1.y() * l2.x();
    if (std::abs(det) < 1e-3) return false;
    out[k] = Vec2((l1.z() * l2.y() - l1.y() * l2.z()) / det, (l1.x() * l2.z() - l1.z() * l2.x()) / det);
    if (!((out[k] - corners[k]).norm() <= reach + 1.0)) return false;  // a refinement, not a new corner
  }
  corners = out;
  return true;
}

}  // namespace relalt::detail
