// Simulator::Impl: one clean frame, the ground and then the target (simulator_impl.hpp).
// This file alone is built -fno-trapping-math (src/CMakeLists.txt): ground_row() is written
// branch-free to vectorize, and GCC if-converts its float compares only without trapping math
// (floating-point exceptions are never enabled here; the results are the same).
#include "simulator_impl.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

namespace relalt::sim {

namespace {

/// One row of the ground map: undistorted rays (x, y interleaved) → fixed-point (1/32 texel)
/// texture coordinates wrapped into the N × M tile and offset by `pad`; -512 marks the sky.
/// Branch-free single precision, so that it vectorizes (this file is built -fno-trapping-math).
/// Pinhole rays are computed (x = x0 + u·dx, y fixed), not read: the ray map is 16 MB at 1080p.
template <bool kPinhole>
void ground_row(const float* __restrict r, float x0, float dx, float y0, int* __restrict xs, int* __restrict ys,
                int W, const float* g, const float* d, float z2, float pad, float fN, float fM) {
  const float invN = 1.f / fN, invM = 1.f / fM;
  for (int u = 0; u < W; ++u) {
    const float x = kPinhole ? x0 + float(u) * dx : r[2 * u];
    const float y = kPinhole ? y0 : r[2 * u + 1];
    const float cz = g[6] * x + g[7] * y + g[8];
    const float dz = d[0] * x + d[1] * y + d[2];
    const float hz = dz * dz - z2 * (x * x + y * y + 1.f);
    const float iz = 1.f / cz;
    float cc = (g[0] * x + g[1] * y + g[2]) * iz, rr = (g[3] * x + g[4] * y + g[5]) * iz;
    float q = cc * invN;
    float fk = float(int(q));
    fk = q < fk ? fk - 1.f : fk;
    cc -= fk * fN;
    q = rr * invM;
    fk = float(int(q));
    fk = q < fk ? fk - 1.f : fk;
    rr -= fk * fM;
    const int X = int((cc + pad) * 32.f + 0.5f), Y = int((rr + pad) * 32.f + 0.5f);
    const int ok = (cz > 0.f) & (dz > 0.f) & (hz > 0.f) & (cc > -1.f) & (rr > -1.f) & (cc < fN + 1.f) & (rr < fM + 1.f);
    xs[u] = ok ? X : -512;
    ys[u] = ok ? Y : -512;
  }
}

}  // namespace

const Simulator::Impl::TargetLevel& Simulator::Impl::target_level(const Truth& tr) const {
  Vec2 mid = 0.5 * (tr.pixels.row(0) + tr.pixels.row(1)).transpose();
  double fp = mid.allFinite() ? footprint_at(tr, mid) : std::numeric_limits<double>::quiet_NaN();
  if (!std::isfinite(fp)) fp = footprint;
  for (const TargetLevel& l : tgt_levels)
    if (l.texel >= fp) return l;
  return tgt_levels.back();
}

/// Texture → camera-ray homography pieces. Ground: X − p_c = A · (col, row, 1).
Mat3 Simulator::Impl::ground_A(const Truth& tr, double col0, double row0) const {
  Mat3 A;
  // north = −row·texel, east = col·texel, with the tile origin shifted by (col0, row0) texels.
  A << 0, -texel, -row0 * texel - tr.camera_ned.x(),
       texel, 0, col0 * texel - tr.camera_ned.y(),
       0, 0, s.plane_down() - tr.camera_ned.z();
  return A;
}

Mat3 Simulator::Impl::target_B(const Truth& tr, const TargetLevel& lv) const {
  const Vec3 f(std::cos(tr.target_heading), std::sin(tr.target_heading), 0.0);
  const Vec3 r(-f.y(), f.x(), 0.0);
  const Vec3 base = tr.centroid_ned - tr.camera_ned - lv.col_mid * lv.texel * f - lv.row_mid * lv.texel * r;
  Mat3 B;
  B.col(0) = lv.texel * f;
  B.col(1) = lv.texel * r;
  B.col(2) = base;
  return B;
}

void Simulator::Impl::render_ground(const Truth& tr, cv::Mat& out) const {
  const int W = s.camera.width, H = s.camera.height;
  const double N = ground.cols, M = ground.rows;
  const Intrinsics& K = s.camera.intrinsics;
  const Mat3 C_vc = tr.C_cv.transpose();
  Mat3 A = ground_A(tr, 0, 0);
  Mat3 G = (tr.C_cv * A).inverse();  // normalized ray → texture (homogeneous)
  // Texture coordinates of the image corners (undistorted pinhole); below the horizon?
  bool below = true;
  Vec2 cs[4];
  {
    int i = 0;
    for (const Vec2& uv : {Vec2(-0.5, -0.5), Vec2(W - 0.5, -0.5), Vec2(-0.5, H - 0.5), Vec2(W - 0.5, H - 0.5)}) {
      const Vec3 x((uv.x() - K.cx) / K.fx, (uv.y() - K.cy) / K.fy, 1.0);
      const Vec3 c = G * x;
      if (!((C_vc * x).normalized().z() > kZmin) || !(c.z() > 0)) below = false;
      cs[i++] = Vec2(c.x() / c.z(), c.y() / c.z());
    }
  }
  // Fast path (no distortion, no sky): one homography, shifted by whole tiles so the view's
  // footprint centre lies in the tile; used when the whole footprint fits in the padded tile.
  if (!K.has_distortion() && below) {
    const Vec2 mid = 0.25 * (cs[0] + cs[1] + cs[2] + cs[3]);
    const double col0 = N * std::floor(mid.x() / N), row0 = M * std::floor(mid.y() / M);
    bool fits = true;
    for (const Vec2& c : cs) {
      const double x = c.x() - col0, y = c.y() - row0;
      if (!(x > 1 - pad && x < N + pad - 2 && y > 1 - pad && y < M + pad - 2)) fits = false;
    }
    if (fits) {
      Mat3 Kc;
      Kc << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1;
      Mat3 T;  // padded-texture coordinates → tile coordinates shifted by (col0, row0)
      T << 1, 0, col0 - pad, 0, 1, row0 - pad, 0, 0, 1;
      const Mat3 Hm = Kc * tr.C_cv * A * T;  // padded texture → pixel
      cv::Mat Hcv(3, 3, CV_64F);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) Hcv.at<double>(i, j) = Hm(i, j);
      cv::warpPerspective(ground_pad, out, Hcv, cv::Size(W, H), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                          cv::Scalar(kSky));
      return;
    }
  }
  // General path: per-pixel rays (undistorted) → plane → texture coordinates wrapped into
  // the tile, written directly in cv::remap's fixed-point format (1/32 texel). Single
  // precision and branch-free so that the compiler vectorizes it; the tile is re-centred on
  // the view first so the coordinates stay small.
  {
    const Vec3 c = G * Vec3(0, 0, 1);
    if (c.z() > 1e-12) {
      A = ground_A(tr, N * std::floor(c.x() / c.z() / N), M * std::floor(c.y() / c.z() / M));
      G = (tr.C_cv * A).inverse();
    }
  }
  cv::Mat m1(H, W, CV_16SC2), m2(H, W, CV_16UC1);
  float g[9], d[3];
  for (int i = 0; i < 9; ++i) g[i] = float(G(i / 3, i % 3));
  for (int i = 0; i < 3; ++i) d[i] = float(C_vc(2, i));
  std::vector<int> Xs(W), Ys(W);
  for (int v = 0; v < H; ++v) {
    const int* xs = Xs.data();
    const int* ys = Ys.data();
    if (K.has_distortion())
      ground_row<false>(rays.ptr<float>(v), 0.f, 0.f, 0.f, Xs.data(), Ys.data(), W, g, d, float(kZmin * kZmin),
                        float(pad), float(N), float(M));
    else
      ground_row<true>(nullptr, float(-K.cx / K.fx), float(1.0 / K.fx), float((v - K.cy) / K.fy), Xs.data(),
                       Ys.data(), W, g, d, float(kZmin * kZmin), float(pad), float(N), float(M));
    short* o1 = m1.ptr<short>(v);
    std::uint16_t* o2 = m2.ptr<std::uint16_t>(v);
    for (int u = 0; u < W; ++u) {
      o1[2 * u] = short(xs[u] >> 5);
      o1[2 * u + 1] = short(ys[u] >> 5);
      o2[u] = std::uint16_t(((ys[u] & 31) << 5) | (xs[u] & 31));
    }
  }
  cv::remap(ground_pad, out, m1, m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(kSky));
}

void Simulator::Impl::render_target(const Truth& tr, cv::Mat& out) const {
  const int W = s.camera.width, H = s.camera.height;
  const TargetLevel& lv = target_level(tr);
  const Mat3 B = target_B(tr, lv);
  const Mat3 CB = tr.C_cv * B;
  // Bounding box: the texture outline (and edge midpoints, for distortion) projected.
  int u0 = W, v0 = H, u1 = -1, v1 = -1;
  bool whole = false;
  const double cw = lv.gray.cols - 0.5, rh = lv.gray.rows - 0.5;
  for (int i = 0; i <= 4 && !whole; ++i)
    for (int j = 0; j <= 4; ++j) {
      if (i > 0 && i < 4 && j > 0 && j < 4) continue;
      const Vec3 Xc = CB * Vec3(-0.5 + (cw + 0.5) * i / 4.0, -0.5 + (rh + 0.5) * j / 4.0, 1.0);
      Vec2 uv;
      if (project(s.camera.intrinsics, Xc, &uv) != Status::ok) {
        whole = true;
        break;
      }
      u0 = std::min(u0, int(std::floor(uv.x())) - 3);
      v0 = std::min(v0, int(std::floor(uv.y())) - 3);
      u1 = std::max(u1, int(std::ceil(uv.x())) + 3);
      v1 = std::max(v1, int(std::ceil(uv.y())) + 3);
    }
  if (whole) {
    u0 = 0; v0 = 0; u1 = W - 1; v1 = H - 1;
  }
  u0 = std::max(u0, 0); v0 = std::max(v0, 0);
  u1 = std::min(u1, W - 1); v1 = std::min(v1, H - 1);
  if (u1 < u0 || v1 < v0) return;
  const Mat3 G = CB.inverse();
  // Each pixel is the mean of kSs × kSs samples over its area (a sensor integrates over the
  // pixel; point samples of the texel grid alias, moving a mark's intensity centroid by up to
  // ~0.04 px), each a bilinear texture sample in double precision (cv::remap rounds positions
  // to 1/32 texel). Sub-pixel rays: the pixel's ray plus central differences of the ray map,
  // so a sample's homogeneous texture coordinates are c + ox·cu + oy·cv.
  constexpr int kSs = 3;
  const int tw = lv.gray.cols, th = lv.gray.rows;
  auto ray = [&](int v, int u) { return rays.at<cv::Vec2f>(std::clamp(v, 0, H - 1), std::clamp(u, 0, W - 1)); };
  for (int v = v0; v <= v1; ++v) {
    auto* d = out.ptr<std::uint8_t>(v);
    for (int u = u0; u <= u1; ++u) {
      const cv::Vec2f r = ray(v, u);
      const cv::Vec2f du = 0.5f * (ray(v, u + 1) - ray(v, u - 1)), dv = 0.5f * (ray(v + 1, u) - ray(v - 1, u));
      const Vec3 c = G * Vec3(r[0], r[1], 1.0), cu = G * Vec3(du[0], du[1], 0.0), cv = G * Vec3(dv[0], dv[1], 0.0);
      if (!c.allFinite() || !cu.allFinite() || !cv.allFinite()) continue;  // no ray (NaN) here
      // The bounding box's corners: no sample of a pixel whose centre maps 2 texels beyond the
      // texture falls on it (samples are within a third of a pixel, about a texel, of the centre).
      if (c.z() > 0) {
        const double x = c.x() / c.z(), y = c.y() / c.z();
        if (x < -2.0 || y < -2.0 || x > tw + 1.0 || y > th + 1.0) continue;
      }
      double g = 0.0, a = 0.0;
      for (int sy = 0; sy < kSs; ++sy)
        for (int sx = 0; sx < kSs; ++sx) {
          const double ox = (sx + 0.5) / kSs - 0.5, oy = (sy + 0.5) / kSs - 0.5;
          const Vec3 q = c + ox * cu + oy * cv;
          if (!(q.z() > 0)) continue;  // behind the camera
          const double iz = 1.0 / q.z(), tx = q.x() * iz, ty = q.y() * iz;
          // The texture's outer texels are transparent (zero), so samples outside
          // [0, tw − 1) × [0, th − 1) add nothing and all four taps of the others are inside.
          if (!(tx >= 0.0 && ty >= 0.0 && tx < tw - 1 && ty < th - 1)) continue;
          const int j = int(tx), i = int(ty);
          const double ax = tx - j, ay = ty - i;
          const std::uint8_t* g0 = lv.gray.ptr<std::uint8_t>(i) + j;
          const std::uint8_t* g1 = lv.gray.ptr<std::uint8_t>(i + 1) + j;
          const std::uint8_t* a0 = lv.alpha.ptr<std::uint8_t>(i) + j;
          const std::uint8_t* a1 = lv.alpha.ptr<std::uint8_t>(i + 1) + j;
          g += (1.0 - ay) * ((1.0 - ax) * g0[0] + ax * g0[1]) + ay * ((1.0 - ax) * g1[0] + ax * g1[1]);
          a += (1.0 - ay) * ((1.0 - ax) * a0[0] + ax * a0[1]) + ay * ((1.0 - ax) * a1[0] + ax * a1[1]);
        }
      g /= kSs * kSs;
      a /= kSs * kSs;
      // lv.gray is premultiplied by alpha: over-compositing is d·(1 − α) + g.
      if (a > 0.0) d[u] = cv::saturate_cast<std::uint8_t>(d[u] * (1.0 - a / 255.0) + g);
    }
  }
}

void Simulator::Impl::render_clean(const Truth& tr, cv::Mat& out) const {
  render_ground(tr, out);
  render_target(tr, out);
}

}  // namespace relalt::sim
