// Simulator::Impl (simulator_impl.hpp): what every frame is rendered from, built once: the ray
// map, the footprint, the ground texture and the target's textures.
#include "simulator_impl.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "texture.hpp"

namespace relalt::sim {

void Simulator::Impl::build_rays() {
  const Intrinsics& K = s.camera.intrinsics;
  rays.create(s.camera.height, s.camera.width, CV_32FC2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < rays.rows; ++v) {
    auto* row = rays.ptr<cv::Vec2f>(v);
    for (int u = 0; u < rays.cols; ++u) {
      Vec2 xy;
      if (undistort(K, Vec2(u, v), &xy) == Status::ok) row[u] = cv::Vec2f(float(xy.x()), float(xy.y()));
      else row[u] = cv::Vec2f(nan, nan);
    }
  }
}

/// Metres per pixel (sqrt of the area) on the target plane at pixel uv, or NaN.
double Simulator::Impl::footprint_at(const Truth& tr, const Vec2& uv) const {
  const Intrinsics& K = s.camera.intrinsics;
  const Mat3 C_vc = tr.C_cv.transpose();
  auto ground = [&](const Vec2& p, Vec3* X) {
    const Vec3 r = C_vc * Vec3((p.x() - K.cx) / K.fx, (p.y() - K.cy) / K.fy, 1.0);
    if (!(r.z() > 1e-6)) return false;
    *X = tr.camera_ned + r * (tr.altitude / r.z());
    return true;
  };
  Vec3 a, b, c;
  if (!ground(uv, &a) || !ground(uv + Vec2(1, 0), &b) || !ground(uv + Vec2(0, 1), &c))
    return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt((b - a).cross(c - a).norm());
}

void Simulator::Impl::build_footprint() {
  const int n = s.timing.frames;
  const int m = std::min(n, 64);
  std::vector<double> fp;
  for (int i = 0; i < m; ++i) {
    const int k = m == 1 ? 0 : int(std::lround(double(i) * (n - 1) / (m - 1)));
    const Truth tr = truth_at(capture_time(k));
    Vec2 uv = Vec2(s.camera.intrinsics.cx, s.camera.intrinsics.cy);
    Vec2 mid = 0.5 * (tr.pixels.row(0) + tr.pixels.row(1)).transpose();
    if (mid.allFinite() && mid.x() >= 0 && mid.y() >= 0 && mid.x() < s.camera.width && mid.y() < s.camera.height)
      uv = mid;
    const double f = footprint_at(tr, uv);
    if (std::isfinite(f)) fp.push_back(f);
  }
  if (fp.empty()) bad("trajectory: the camera never sees the target plane");
  std::sort(fp.begin(), fp.end());
  footprint = fp[fp.size() / 2];
  fp_min = fp.front();
  fp_max = fp.back();
}

void Simulator::Impl::build_ground() {
  const GroundSpec& g = s.ground;
  if (g.image.empty()) {
    texel = g.texel > 0 ? g.texel : footprint;
    ground = procedural_ground(g, texel, s.seed);
  } else {
    cv::Mat gray;
    if (g.image.channels() == 3) cv::cvtColor(g.image, gray, cv::COLOR_BGR2GRAY);
    else gray = g.image.clone();
    if (g.image_mirror) {
      cv::Mat lr, ud, both, top, bottom;
      cv::flip(gray, lr, 1);
      cv::flip(gray, ud, 0);
      cv::flip(gray, both, -1);
      cv::hconcat(gray, lr, top);
      cv::hconcat(ud, both, bottom);
      cv::vconcat(top, bottom, gray);
    }
    texel = g.image_gsd;
    while (texel * 2.0 <= footprint && gray.cols >= 32 && gray.rows >= 32 && gray.cols % 2 == 0 &&
           gray.rows % 2 == 0) {
      gray = downsample_periodic(gray);
      texel *= 2.0;
    }
    if (g.road.enabled) paint_road(gray, gray.clone(), texel, g.road);
    ground = gray;
    // Half a tile of wrapped border (at most 1024 texels): a view smaller than the tile then
    // always fits the padded texture, and renders with one warpPerspective.
    pad = std::clamp(std::min(ground.cols, ground.rows) / 2, kPad, 1024);
  }
  cv::copyMakeBorder(ground, ground_pad, pad, pad, pad, pad, cv::BORDER_WRAP);
  ground = ground_pad(cv::Rect(pad, pad, ground.cols, ground.rows));
}

Simulator::Impl::TargetLevel Simulator::Impl::make_target_level(int nL) const {
  const TargetSpec& T = s.target;
  TargetLevel L;
  L.texel = T.length / nL;
  if (T.style == TargetStyle::car) return make_car_level(nL, L);
  if (T.style == TargetStyle::marker) return make_marker_level(nL, L);
  const int m = std::max(2, int(std::lround(T.marker / L.texel)));
  const int mg = std::max(1, int(std::lround(T.margin / L.texel)));
  int w = std::max(2 * m + 2 * mg, int(std::lround(T.width / L.texel)));
  w += w % 2;
  const int border = 1;  // transparent frame: bilinear sampling fades the plate's edge
  const int cols = nL + 2 * m + 2 * mg + 2 * border, rows = w + 2 * border;
  // Points on texel corners (texel centres are integers, so corners are at half-integers).
  const double c_rear = border + mg + m - 0.5, c_front = c_rear + nL, r_mid = border + w / 2 - 0.5;
  L.col_mid = 0.5 * (c_rear + c_front);
  L.row_mid = r_mid;
  L.gray = cv::Mat::zeros(rows, cols, CV_8U);
  L.alpha = cv::Mat::zeros(rows, cols, CV_8U);
  // Dots: texel coverage of the disc from kSub × kSub samples placed symmetrically about the
  // centre (a texel corner), so the coverage, hence the intensity centroid, is symmetric.
  constexpr int kSub = 8;
  const double rd = 0.5 * T.marker / L.texel;
  for (int i = border; i < rows - border; ++i)
    for (int j = border; j < cols - border; ++j) {
      double v = T.plate_gray;
      for (int k = 0; k < 2; ++k) {
        const double cs = k == 0 ? c_front : c_rear;
        if (T.style == TargetStyle::checker) {
          if (std::abs(j - cs) < m && std::abs(i - r_mid) < m) {
            const bool sx = j > cs, sy = i > r_mid;
            const bool white = (sx == sy) == (k == 0);
            v = white ? 235 : 20;
          }
        } else if (std::abs(j - cs) < rd + 1 && std::abs(i - r_mid) < rd + 1) {
          int in = 0;
          for (int a = 0; a < kSub; ++a)
            for (int b = 0; b < kSub; ++b) {
              const double x = j - cs + (a + 0.5) / kSub - 0.5, y = i - r_mid + (b + 0.5) / kSub - 0.5;
              in += x * x + y * y < rd * rd;
            }
          v += (T.dot_gray - T.plate_gray) * double(in) / (kSub * kSub);
        }
      }
      L.gray.at<std::uint8_t>(i, j) = cv::saturate_cast<std::uint8_t>(v);
      L.alpha.at<std::uint8_t>(i, j) = 255;
    }
  return L;
}

/// Car in plan view (x forward, y right, metres from the centre): body |x/a|^8 + |y/b|^2 <= 1
/// (a = length/2, b = width/2: straight-ish sides, bumpers curved in plan with a radius of
/// 4·b²/a at their ends, rounded corners), so its outline crosses the axis exactly at the two
/// points (±a, 0). Windscreen and rear window dark, the windscreen the larger; a dark badge on
/// the centre line near each end (a maker's badge on the bonnet and boot lid): a bumper alone
/// fixes its end point only along the axis, the badge gives a tracker's window a 2-D feature.
Simulator::Impl::TargetLevel Simulator::Impl::make_car_level(int nL, TargetLevel L) const {
  const TargetSpec& T = s.target;
  const double a = 0.5 * T.length, b = 0.5 * T.width, tx = L.texel;
  const int border = 1;
  int w = int(std::ceil(T.width / tx));
  w += w % 2;
  const int cols = nL + 2 * border, rows = w + 2 * border;
  L.col_mid = border - 0.5 + 0.5 * nL;  // the bumpers at texel corners: cols border − ½ and border − ½ + nL
  L.row_mid = border + w / 2 - 0.5;
  L.gray = cv::Mat::zeros(rows, cols, CV_8U);
  L.alpha = cv::Mat::zeros(rows, cols, CV_8U);
  const double body = T.plate_gray, glass = std::min(45.0, 0.25 * body);
  // A window: |y| below a half-width shrinking from wf (front edge) to wr (rear edge), between
  // x0 > x1 (fractions of a, front to rear).
  auto window = [&](double x, double y, double x0, double x1, double w0, double w1) {
    if (!(x <= x0 * a && x >= x1 * a)) return false;
    const double f = (x0 * a - x) / ((x0 - x1) * a);
    return std::abs(y) <= b * (w0 + f * (w1 - w0));
  };
  constexpr int kSub = 6;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      double cov = 0.0, sum = 0.0;
      for (int p = 0; p < kSub; ++p)
        for (int q = 0; q < kSub; ++q) {
          const double x = (j - L.col_mid + (p + 0.5) / kSub - 0.5) * tx;
          const double y = (i - L.row_mid + (q + 0.5) / kSub - 0.5) * tx;
          const double xa = x / a, yb = y / b;
          if (xa * xa * xa * xa * xa * xa * xa * xa + yb * yb > 1.0) continue;
          cov += 1.0;
          // Windscreen from 0.45a to 0.15a behind the front, rear window from −0.45a to −0.62a.
          const bool dark = window(x, y, 0.45, 0.15, 0.80, 0.72) || window(x, y, -0.45, -0.62, 0.72, 0.78) ||
                            std::hypot(x - (a - 0.035 * T.length), y) < 0.0135 * T.length ||
                            std::hypot(x + (a - 0.03 * T.length), y) < 0.0135 * T.length;
          sum += dark ? glass : body;
        }
      // Premultiplied: gray = coverage × colour, alpha = coverage.
      L.gray.at<std::uint8_t>(i, j) = cv::saturate_cast<std::uint8_t>(sum / (kSub * kSub));
      L.alpha.at<std::uint8_t>(i, j) = cv::saturate_cast<std::uint8_t>(255.0 * cov / (kSub * kSub));
    }
  return L;
}

/// A marker (TargetSpec::marker_bits) of nL texels a side, nL a multiple of the cells, on a
/// white quiet zone: corner 0 (point 0, front) at column c_front, corner 1 (point 1) at c_rear,
/// both on row r_top; the print's x runs towards −column, its y towards −row (a 180° turn of
/// the texture axes, so not mirrored).
Simulator::Impl::TargetLevel Simulator::Impl::make_marker_level(int nL, TargetLevel L) const {
  const TargetSpec& T = s.target;
  const cv::Mat& bits = T.marker_bits;
  const int n = bits.rows, per = nL / n;  // texels per cell
  const int mg = int(std::lround(T.margin / L.texel));
  const int border = 1;  // transparent frame: bilinear sampling fades the plate's edge
  const int side = nL + 2 * mg + 2 * border;
  const double c_rear = border + mg - 0.5, c_front = c_rear + nL, r_top = border + mg - 0.5 + nL;
  L.col_mid = 0.5 * (c_rear + c_front);
  L.row_mid = r_top;
  L.gray = cv::Mat::zeros(side, side, CV_8U);
  L.alpha = cv::Mat::zeros(side, side, CV_8U);
  for (int i = border; i < side - border; ++i)
    for (int j = border; j < side - border; ++j) {
      int v = 235;  // paper
      // Texel centres are integers, cell edges half-integers: a texel lies in one cell.
      const double x = c_front - j, y = r_top - i;
      if (x > 0 && x < nL && y > 0 && y < nL) v = bits.at<std::uint8_t>(int(y) / per, int(x) / per) ? 235 : 20;
      L.gray.at<std::uint8_t>(i, j) = std::uint8_t(v);
      L.alpha.at<std::uint8_t>(i, j) = 255;
    }
  return L;
}

void Simulator::Impl::build_target() {
  const double L = s.target.length;
  const int cells = s.target.style == TargetStyle::marker ? s.target.marker_bits.rows : 1;
  // From texels of fp_min / 1.25 up to beyond fp_max · 1.25; at least 8 texels along l (a
  // marker: a whole number of texels per cell, at least one).
  const int min_nL = cells > 1 ? cells * std::max(1, 8 / cells) : 8;
  int prev = -1;
  for (double tx = fp_min / 1.25;; tx *= 1.25) {
    int nL = std::max(8, int(std::floor(L / tx)));
    if (cells > 1) nL = cells * std::max(1, nL / cells);
    if (nL != prev) tgt_levels.push_back(make_target_level(nL));
    prev = nL;
    if (tx > fp_max * 1.25 || nL == min_nL || tgt_levels.size() > 40) break;
  }
}

}  // namespace relalt::sim
