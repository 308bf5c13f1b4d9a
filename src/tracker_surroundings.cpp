#include "tracker_surroundings.hpp"

#include <cmath>
#include <limits>

namespace relalt::detail {

int sample_grid(const cv::Mat& img, const cv::Point2d& c, const cv::Matx22d& M, int h, const cv::Point2d& lo,
                const cv::Point2d& hi, float* out) noexcept {
  // The grid is the image of a square under M: it lies inside when its four corners do.
  for (int sy = -1; sy <= 1; sy += 2)
    for (int sx = -1; sx <= 1; sx += 2) {
      const double px = c.x + h * (sx * M(0, 0) + sy * M(0, 1)), py = c.y + h * (sx * M(1, 0) + sy * M(1, 1));
      if (!(px >= 0 && py >= 0 && px < img.cols - 1 && py < img.rows - 1)) return -1;
    }
  int used = 0;
  for (int yy = -h, k = 0; yy <= h; ++yy)
    for (int xx = -h; xx <= h; ++xx, ++k) {
      const double px = c.x + xx * M(0, 0) + yy * M(0, 1), py = c.y + xx * M(1, 0) + yy * M(1, 1);
      if (!(px >= lo.x && py >= lo.y && px <= hi.x && py <= hi.y)) {
        out[k] = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      const int ix = static_cast<int>(px), iy = static_cast<int>(py);
      const double ex = px - ix, ey = py - iy;
      const uchar* q0 = img.ptr<uchar>(iy) + ix;
      const uchar* q1 = q0 + img.step;
      const double top = q0[0] + ex * (q0[1] - q0[0]), bottom = q1[0] + ex * (q1[1] - q1[0]);
      out[k] = static_cast<float>(top + ey * (bottom - top));
      ++used;
    }
  return used;
}

bool sample_surroundings(const cv::Mat& level1, const cv::Point2d& c, const cv::Matx22d& M, int side,
                         const cv::Rect2d& valid, float* out) noexcept {
  // Level 1 halves level-0 coordinates exactly (a power of two), so the tests are unchanged.
  return sample_grid(level1, 0.5 * c, M, side / 2, 0.5 * valid.tl(), 0.5 * valid.br(), out) >= 0;
}

double correlation(const float* a, const float* b, int n) noexcept {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double sa = 0, sb = 0;
  int used = 0;
  for (int k = 0; k < n; ++k)
    if (!std::isnan(a[k]) && !std::isnan(b[k])) sa += a[k], sb += b[k], ++used;
  if (2 * used < n) return nan;
  const double ma = sa / used, mb = sb / used;
  double saa = 0, sbb = 0, sab = 0;
  for (int k = 0; k < n; ++k) {
    if (std::isnan(a[k]) || std::isnan(b[k])) continue;
    const double da = a[k] - ma, db = b[k] - mb;
    saa += da * da, sbb += db * db, sab += da * db;
  }
  if (!(saa > 0 && sbb > 0)) return nan;
  return sab / std::sqrt(saa * sbb);
}

}  // namespace relalt::detail
