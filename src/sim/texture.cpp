// The procedural ground texture (texture.hpp).
#include "texture.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "random.hpp"

namespace relalt::sim::detail {

namespace {

/// Fraction of the texel [j − 0.5, j + 0.5] covered by the interval [a, b].
double coverage(double j, double a, double b) {
  const double lo = std::max(j - 0.5, a), hi = std::min(j + 0.5, b);
  return std::clamp(hi - lo, 0.0, 1.0);
}

/// Wrap-pad, resize ×2 (cubic), crop: periodic upsampling of a periodic float tile.
cv::Mat upsample_periodic(const cv::Mat& src) {
  const int p = 2;
  cv::Mat pad, up;
  cv::copyMakeBorder(src, pad, p, p, p, p, cv::BORDER_WRAP);
  cv::resize(pad, up, cv::Size(pad.cols * 2, pad.rows * 2), 0, 0, cv::INTER_CUBIC);
  return up(cv::Rect(2 * p, 2 * p, src.cols * 2, src.rows * 2)).clone();
}


/// Multi-octave periodic value noise, n × n, zero mean, unit standard deviation.
cv::Mat value_noise(int n, std::uint64_t seed) {
  Rng rng(hash3(seed, kTexture, 0));
  int s = 8;
  cv::Mat acc(s, s, CV_32F);
  for (int i = 0; i < s * s; ++i) acc.at<float>(i) = float(rng.uniform(-1, 1));
  double amp = 1.0;
  while (s < n) {
    acc = upsample_periodic(acc);
    s *= 2;
    amp *= 0.85;
    // The finest octave is left out: features of >= 4 texels (~4 px at the automatic texel).
    if (s <= n / 4) {
      for (int i = 0; i < s * s; ++i) acc.at<float>(i) += float(amp * rng.uniform(-1, 1));
    }
  }
  cv::Scalar mean, sd;
  cv::meanStdDev(acc, mean, sd);
  acc = (acc - mean[0]) / std::max(sd[0], 1e-9);
  return acc;
}


/// Draws a filled convex polygon (texel coordinates) on a periodic tile: wrapped copies too.
void fill_wrapped(cv::Mat& tile, const std::vector<cv::Point2d>& poly, int gray) {
  const int n = tile.cols;
  double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300;
  for (const auto& p : poly) {
    lo_x = std::min(lo_x, p.x); hi_x = std::max(hi_x, p.x);
    lo_y = std::min(lo_y, p.y); hi_y = std::max(hi_y, p.y);
  }
  constexpr int shift = 4;  // sub-texel vertex precision for cv::fillConvexPoly
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      if (hi_x + dx * n < -1 || lo_x + dx * n > n + 1 || hi_y + dy * n < -1 || lo_y + dy * n > n + 1) continue;
      std::vector<cv::Point> pts;
      for (const auto& p : poly)
        pts.emplace_back(int(std::lround((p.x + dx * n) * (1 << shift))),
                         int(std::lround((p.y + dy * n) * (1 << shift))));
      cv::fillConvexPoly(tile, pts, cv::Scalar(gray), cv::LINE_AA, shift);
    }
}

}  // namespace


cv::Mat downsample_periodic(const cv::Mat& src) {
  const int p = 4;
  cv::Mat pad, dn;
  cv::copyMakeBorder(src, pad, p, p, p, p, cv::BORDER_WRAP);
  cv::pyrDown(pad, dn);
  return dn(cv::Rect(p / 2, p / 2, src.cols / 2, src.rows / 2)).clone();
}


void paint_road(cv::Mat& tile, const cv::Mat& base, double texel, const RoadSpec& r) {
  // col = east / texel (mod N); rows run south.
  const int n = tile.cols, rows = tile.rows;
  const double period = n * texel;
  double e0 = std::fmod(r.east, period);
  if (e0 < 0) e0 += period;
  const double c0 = e0 / texel, hw = 0.5 * r.width / texel, lw = r.line_width / texel;
  const double dash = r.dash / texel;
  for (int shiftk = -1; shiftk <= 1; ++shiftk) {
    const double c = c0 + shiftk * n;
    const int j0 = std::max(0, int(std::floor(c - hw - 1))), j1 = std::min(n - 1, int(std::ceil(c + hw + 1)));
    for (int j = j0; j <= j1; ++j) {
      const double road = coverage(j, c - hw, c + hw);
      const double edge = coverage(j, c - hw + 0.3 * lw, c - hw + 1.3 * lw) +
                          coverage(j, c + hw - 1.3 * lw, c + hw - 0.3 * lw);
      const double centre = coverage(j, c - 0.5 * lw, c + 0.5 * lw);
      if (road <= 0) continue;
      for (int i = 0; i < rows; ++i) {
        std::uint8_t& px = tile.at<std::uint8_t>(i, j);
        const double asphalt = 80.0 + 0.12 * (double(base.at<std::uint8_t>(i, j)) - 128.0);
        double v = asphalt;
        if (edge > 0) v = v + edge * (215.0 - v);
        if (centre > 0) {
          const double ph = std::fmod(double(i), 2.0 * dash);
          const double on = coverage(ph, 0.0, dash) + coverage(ph, 2.0 * dash, 3.0 * dash);
          v = v + centre * std::min(on, 1.0) * (215.0 - v);
        }
        px = cv::saturate_cast<std::uint8_t>(double(px) + road * (v - double(px)));
      }
    }
  }
}


cv::Mat procedural_ground(const GroundSpec& g, double texel, std::uint64_t seed) {
  const int n = g.tile;
  const cv::Mat noise = value_noise(n, seed);
  cv::Mat base;
  noise.convertTo(base, CV_8U, 38.0, 128.0);
  // Sharp-edged patches (stones, tufts, debris): rectangles and ellipses of log-uniform sizes
  // from 3 to 40 texels, as many as cover `shape_coverage` of the tile (with overlaps).
  cv::Mat shapes = base.clone();
  Rng rng(hash3(seed, kShapes, 0));
  const double smin = 3.0, smax = 40.0;
  // E[a·b] for a log-uniform a and b = a·U(0.3, 1): E[a²]·0.65.
  const double ea2 = (smax * smax - smin * smin) / (2.0 * std::log(smax / smin));
  const long count = long(g.shape_coverage * double(n) * double(n) / (0.65 * 0.9 * ea2));
  for (long i = 0; i < count; ++i) {
    const double cx = rng.uniform(0, n), cy = rng.uniform(0, n);
    const double a = smin * std::pow(smax / smin, rng.uniform());
    const double b = a * rng.uniform(0.3, 1.0);
    const double ang = rng.uniform(0, kPi);
    const int gray = int(rng.uniform(15, 245));
    const bool ellipse = rng.uniform() < 0.4;
    std::vector<cv::Point2d> poly;
    const int m = ellipse ? 24 : 4;
    for (int k = 0; k < m; ++k) {
      double x, y;
      if (ellipse) {
        const double t = 2 * kPi * k / m;
        x = 0.5 * a * std::cos(t); y = 0.5 * b * std::sin(t);
      } else {
        x = (k == 0 || k == 3 ? -0.5 : 0.5) * a; y = (k < 2 ? -0.5 : 0.5) * b;
      }
      poly.emplace_back(cx + x * std::cos(ang) - y * std::sin(ang), cy + x * std::sin(ang) + y * std::cos(ang));
    }
    fill_wrapped(shapes, poly, gray);
  }
  cv::Mat tile;
  cv::addWeighted(shapes, 0.65, base, 0.35, 0.0, tile);

  if (g.road.enabled) paint_road(tile, base, texel, g.road);
  return tile;
}

}  // namespace relalt::sim::detail
