// Simulator::Impl (simulator_impl.hpp): exposure (motion blur), optical blur, exposure drift,
// pixel noise, JPEG.
#include "simulator_impl.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace relalt::sim {

void Simulator::Impl::build_noise() {
  if (!(s.noise.image > 0)) return;
  const std::size_t n = std::size_t(s.camera.width) * std::size_t(s.camera.height) + noise_table_extra;
  noise_table.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double z = std::clamp(16.0 * s.noise.image * gauss(s.seed, kImageNoise, (1ull << 40) + i), -32000.0, 32000.0);
    noise_table[i] = std::int16_t(std::lround(z));
  }
}

/// Sub-render times of an exposure centred on t (sim.hpp, model: motion blur).
std::vector<double> Simulator::Impl::exposure_times(double t) const {
  const double E = s.noise.exposure;
  if (!(E > 0)) return {t};
  const int n = s.noise.exposure_samples > 0 ? s.noise.exposure_samples : auto_exposure_samples(t, E);
  std::vector<double> ts(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) ts[std::size_t(i)] = t + E * ((i + 0.5) / n - 0.5);
  return ts;
}

/// The fewest sub-renders (1–16) that keep successive ones ≤ 0.5 px apart: the largest image
/// motion over the exposure of the target points and of the ground seen at the image corners
/// (one — the mid-exposure pose — when everything moves less than half a pixel).
int Simulator::Impl::auto_exposure_samples(double t, double E) const {
  const Truth a = truth_at(t - 0.5 * E), b = truth_at(t + 0.5 * E), m = truth_at(t);
  double d = 0.0;
  for (int i = 0; i < 2; ++i)
    if (a.pixels.row(i).allFinite() && b.pixels.row(i).allFinite())
      d = std::max(d, (a.pixels.row(i) - b.pixels.row(i)).norm());
  const Intrinsics& K = s.camera.intrinsics;
  const double W = s.camera.width - 1.0, H = s.camera.height - 1.0;
  for (const Vec2& uv : {Vec2(0, 0), Vec2(W, 0), Vec2(0, H), Vec2(W, H)}) {
    Vec2 xy;
    if (undistort(K, uv, &xy) != Status::ok) continue;
    const Vec3 r = m.C_cv.transpose() * Vec3(xy.x(), xy.y(), 1.0);
    if (!(r.normalized().z() > kZmin)) continue;  // sky: nothing to smear
    const Vec3 X = m.camera_ned + r * ((s.plane_down() - m.camera_ned.z()) / r.z());
    Vec2 pa, pb;
    if (project(K, a.C_cv * (X - a.camera_ned), &pa) == Status::ok &&
        project(K, b.C_cv * (X - b.camera_ned), &pb) == Status::ok)
      d = std::max(d, (pa - pb).norm());
  }
  return std::clamp(int(std::ceil(d / 0.5)), 1, 16);
}

/// The frame at capture time t: the mean of the exposure's sub-renders (float accumulation).
void Simulator::Impl::render_exposure(double t, cv::Mat& out) const {
  const std::vector<double> ts = exposure_times(t);
  if (ts.size() == 1) {
    render_clean(truth_at(ts[0]), out);
    return;
  }
  cv::Mat acc = cv::Mat::zeros(out.size(), CV_32F), sub(out.size(), CV_8U);
  for (double ti : ts) {
    render_clean(truth_at(ti), sub);
    cv::accumulate(sub, acc);
  }
  acc.convertTo(out, CV_8U, 1.0 / double(ts.size()));
}

/// Optical blur, exposure drift, pixel noise, JPEG (sim.hpp, model: image degradations).
void Simulator::Impl::add_effects(int k, const Truth& tr, cv::Mat& out) const {
  if (s.noise.blur > 0) cv::GaussianBlur(out, out, cv::Size(0, 0), s.noise.blur, s.noise.blur, cv::BORDER_REFLECT);
  if (tr.gain != 1.0 || tr.offset != 0.0) out.convertTo(out, CV_8U, tr.gain, tr.offset);
  if (s.noise.image > 0) {
    // A fixed table of Gaussian samples (1/16 gray level) read from a per-frame random offset:
    // one vectorizable add per pixel instead of a random draw per pixel.
    const std::size_t n = out.total();
    const std::size_t off = std::size_t(hash3(s.seed, kImageNoise, std::uint64_t(k)) % noise_table_extra);
    const std::int16_t* z = noise_table.data() + off;
    for (int v = 0; v < out.rows; ++v) {
      std::uint8_t* p = out.ptr<std::uint8_t>(v);
      const std::int16_t* zr = z + std::size_t(v) * std::size_t(out.cols);
      for (int u = 0; u < out.cols; ++u) {
        const int val = ((int(p[u]) << 4) + zr[u] + 8) >> 4;
        p[u] = std::uint8_t(std::clamp(val, 0, 255));
      }
    }
    (void)n;
  }
  if (s.noise.jpeg_quality > 0) {
    std::vector<std::uint8_t> buf;
    cv::imencode(".jpg", out, buf, {cv::IMWRITE_JPEG_QUALITY, s.noise.jpeg_quality});
    cv::imdecode(buf, cv::IMREAD_GRAYSCALE, &out);
  }
}

}  // namespace relalt::sim
