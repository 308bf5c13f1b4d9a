// Seed refinement and trackability for the tracker: see tracker_seed.hpp.
#include "tracker_seed.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace relalt::detail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Grey copy of `rect` of `frame` (inside it).
cv::Mat grey_crop(const cv::Mat& frame, const cv::Rect& rect) {
  cv::Mat g;
  if (frame.channels() == 1)
    frame(rect).copyTo(g);
  else
    cv::cvtColor(frame(rect), g, cv::COLOR_BGR2GRAY);
  return g;
}

/// The square of half-side `half` around `c`, clipped to the frame.
cv::Rect around(const cv::Point2d& c, int half, const cv::Size& frame) {
  const cv::Point ci(static_cast<int>(std::lround(c.x)), static_cast<int>(std::lround(c.y)));
  return cv::Rect(ci.x - half, ci.y - half, 2 * half + 1, 2 * half + 1) & cv::Rect(0, 0, frame.width, frame.height);
}

/// 255 inside the disc of `radius` about `c` (crop coordinates), 0 outside.
cv::Mat disc_mask(const cv::Size& size, const cv::Point2d& c, double radius) {
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      if ((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y) <= radius * radius) mask.at<uchar>(y, x) = 255;
  return mask;
}

/// Bilinear sample of a CV_32F image (inside it).
double at_bilinear(const cv::Mat& m, double x, double y) {
  const int ix = std::clamp(static_cast<int>(std::floor(x)), 0, m.cols - 2);
  const int iy = std::clamp(static_cast<int>(std::floor(y)), 0, m.rows - 2);
  const double fx = x - ix, fy = y - iy;
  const float* r0 = m.ptr<float>(iy);
  const float* r1 = m.ptr<float>(iy + 1);
  return (1 - fy) * ((1 - fx) * r0[ix] + fx * r0[ix + 1]) + fy * ((1 - fx) * r1[ix] + fx * r1[ix + 1]);
}

}  // namespace

bool separate_corners(const cv::Mat& grey, const cv::Point2f& a, const cv::Point2f& b, int block_size) {
  // goodFeaturesToTrack's own measure: the smallest eigenvalue of the gradient matrix.
  cv::Mat response;
  cv::cornerMinEigenVal(grey, response, block_size, 3);
  const double ra = at_bilinear(response, a.x, a.y), rb = at_bilinear(response, b.x, b.y);
  const double weaker = std::min(ra, rb);
  const int steps = std::max(2, static_cast<int>(std::ceil(2.0 * cv::norm(b - a))));  // every half pixel
  double lowest = weaker;
  for (int k = 1; k < steps; ++k) {
    const double t = static_cast<double>(k) / steps;
    lowest = std::min(lowest, at_bilinear(response, a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)));
  }
  return lowest < kCornerSaddle * weaker;
}

bool structure_tensor(const cv::Mat& deriv, const cv::Point2d& p, int window, Tensor* t) {
  const int hw = window / 2;
  const int ix = static_cast<int>(std::floor(p.x)), iy = static_cast<int>(std::floor(p.y));
  if (ix - hw < 0 || iy - hw < 0 || ix + hw + 1 >= deriv.cols || iy + hw + 1 >= deriv.rows) return false;
  const double fx = p.x - ix, fy = p.y - iy;
  const double w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
  double a = 0, b = 0, c = 0;
  for (int yy = -hw; yy <= hw; ++yy) {
    const short* d0 = deriv.ptr<short>(iy + yy) + 2 * ix;
    const short* d1 = deriv.ptr<short>(iy + yy + 1) + 2 * ix;
    for (int xx = -hw; xx <= hw; ++xx) {
      const int k = 2 * xx;
      const double gx = w00 * d0[k] + w01 * d0[k + 2] + w10 * d1[k] + w11 * d1[k + 2];
      const double gy = w00 * d0[k + 1] + w01 * d0[k + 3] + w10 * d1[k + 1] + w11 * d1[k + 3];
      a += gx * gx;
      b += gx * gy;
      c += gy * gy;
    }
  }
  // OpenCV's LK: Scharr derivatives (32× the gradient) squared, times 2⁻²⁰, over the window area.
  const double s = 1.0 / (static_cast<double>(1 << 20) * window * window);
  a *= s, b *= s, c *= s;
  const double m = 0.5 * (a + c), d = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  t->lmin = std::max(0.0, m - d);
  t->lmax = m + d;
  return true;
}

cv::Point2d most_trackable(const cv::Mat& deriv, const cv::Point2d& p, double radius, int window,
                           double min_eigen, double min_isotropy) {
  cv::Point2d best(kNaN, kNaN);
  double best_l = min_eigen;
  const int r = static_cast<int>(std::floor(radius));
  const cv::Point c(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      const cv::Point2d q(c.x + dx, c.y + dy);
      if ((q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y) > radius * radius) continue;
      Tensor t;
      if (!structure_tensor(deriv, q, window, &t)) continue;
      if (t.lmin >= best_l && t.isotropy() >= min_isotropy) best_l = t.lmin, best = q;
    }
  return best;
}

LossCause refine_corner(const cv::Mat& frame, const cv::Point2d& seed, const TrackerOptions& o,
                        cv::Point2d* out, cv::Point2d* candidates) {
  // The crop: the search disc plus the margins goodFeaturesToTrack and cornerSubPix read.
  const double reach = o.seed_radius + 2.0;
  const int margin = o.corner_block_size / 2 + 2 * o.subpix_half_window + 2;
  const cv::Rect r = around(seed, static_cast<int>(std::ceil(reach)) + margin, frame.size());
  const cv::Mat grey = grey_crop(frame, r);
  const cv::Point2d sc(seed.x - r.x, seed.y - r.y);
  std::vector<cv::Point2f> corners;
  // The Shi–Tomasi maximum of a corner lies up to ~1.5 px inside it (blockSize 3, a blurred
  // corner), so it is looked for 2 px beyond the radius; the refined corner must be within it.
  cv::goodFeaturesToTrack(grey, corners, 1, o.corner_quality, 1.0, disc_mask(grey.size(), sc, reach),
                          o.corner_block_size, false);
  if (corners.empty()) return LossCause::no_corner;
  const cv::Point2f integer = corners[0];
  // Ambiguity: the corners in the search disc, the strongest and the next one (after
  // goodFeaturesToTrack's 3×3 non-maximum suppression and 2 px spacing): two corners the click
  // could have meant.
  std::vector<cv::Point2f> near;
  cv::goodFeaturesToTrack(grey, near, 2, o.corner_ambiguity, 2.0, disc_mask(grey.size(), sc, reach),
                          o.corner_block_size, false);
  // Two maxima are two corners when they are 3 px apart at least (a checker's saddle gives two
  // closer ones) and the response dips between them (see separate_corners): a single corner's
  // response lobe, stretched by motion blur, has two maxima on one ridge.
  if (near.size() > 1 && cv::norm(near[1] - near[0]) >= 3.0 &&
      separate_corners(grey, near[0], near[1], o.corner_block_size)) {
    if (candidates) {
      // Each to sub-pixel in a window that does not reach the other.
      const int half = std::clamp(static_cast<int>(std::floor(cv::norm(near[1] - near[0]) / 2.0)) + 1, 2,
                                  o.subpix_half_window);
      if (grey.cols >= 2 * half + 5 && grey.rows >= 2 * half + 5)
        cv::cornerSubPix(grey, near, cv::Size(half, half), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 0.001));
      for (int k = 0; k < 2; ++k)
        candidates[k] = cv::Point2d(static_cast<double>(near[static_cast<size_t>(k)].x) + r.x,
                                    static_cast<double>(near[static_cast<size_t>(k)].y) + r.y);
    }
    return LossCause::ambiguous_corner;
  }
  // cornerSubPix needs a crop of at least 2·subpix_half_window + 5 pixels a side (it throws
  // otherwise); a crop cut that short by a small frame keeps the integer corner.
  const int subpix_min = 2 * o.subpix_half_window + 5;
  if (grey.cols >= subpix_min && grey.rows >= subpix_min)
    cv::cornerSubPix(grey, corners, cv::Size(o.subpix_half_window, o.subpix_half_window), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 0.001));
  // cornerSubPix may wander off a weak corner: keep the integer one then.
  cv::Point2f q = corners[0];
  if (!(std::abs(q.x - integer.x) <= o.subpix_half_window && std::abs(q.y - integer.y) <= o.subpix_half_window))
    q = integer;
  const cv::Point2d x(static_cast<double>(q.x) + r.x, static_cast<double>(q.y) + r.y);
  // The corner itself must lie within the radius (a little slack for the sub-pixel step: the
  // rim of the disc may hold the tail of a corner's response from outside it).
  if (!(cv::norm(x - seed) <= o.seed_radius + 0.5)) return LossCause::no_corner;
  *out = x;
  return LossCause::none;
}

int blob_window_radius(double radius) noexcept { return static_cast<int>(std::ceil(radius + 4.0)) + 1; }

bool blob_centre(const cv::Mat& grey, const cv::Point2d& guess, const Blob& blob, double min_contrast,
                 BlobScratch* scratch, cv::Point2d* centre) {
  // Weights inside the disc of R = r + 1.5 (the blob and its edge), background from its immediate
  // surround, the ring r + 2 … r + 4: the surround is what the blob's contrast is against, and
  // what lies beyond (texture) must not weigh. Blur spreads the blob past R, but symmetrically:
  // the cut tails do not move the centre once the disc is centred on it, which the iteration does.
  const double R = blob.radius + 1.5, R0 = blob.radius + 2.0, R1 = blob.radius + 4.0;
  const int W = blob_window_radius(blob.radius);
  const double s = blob.polarity;
  cv::Point2d c = guess;
  for (int it = 0; it < 6; ++it) {
    const int cx = static_cast<int>(std::lround(c.x)), cy = static_cast<int>(std::lround(c.y));
    if (!(cx - W >= 0 && cy - W >= 0 && cx + W < grey.cols && cy + W < grey.rows)) return false;
    std::vector<float>& ring = scratch->ring;
    ring.clear();  // capacity reserved by the caller: no allocation
    for (int y = -W; y <= W; ++y) {
      const uchar* row = grey.ptr<uchar>(cy + y);
      for (int x = -W; x <= W; ++x) {
        const double dx = cx + x - c.x, dy = cy + y - c.y, d2 = dx * dx + dy * dy;
        if (d2 > R0 * R0 && d2 <= R1 * R1 && ring.size() < ring.capacity())
          ring.push_back(row[cx + x]);
      }
    }
    if (ring.empty()) return false;
    auto mid = ring.begin() + static_cast<std::ptrdiff_t>(ring.size() / 2);
    std::nth_element(ring.begin(), mid, ring.end());
    const double bg = *mid;
    double peak = 0;
    for (int y = -W; y <= W; ++y) {
      const uchar* row = grey.ptr<uchar>(cy + y);
      for (int x = -W; x <= W; ++x) {
        const double dx = cx + x - c.x, dy = cy + y - c.y;
        if (dx * dx + dy * dy <= R * R) peak = std::max(peak, s * (row[cx + x] - bg));
      }
    }
    if (!(peak >= 0.5 * min_contrast)) return false;
    const double cut = 0.2 * peak;
    double sw = 0, sx = 0, sy = 0;
    for (int y = -W; y <= W; ++y) {
      const uchar* row = grey.ptr<uchar>(cy + y);
      for (int x = -W; x <= W; ++x) {
        const double dx = cx + x - c.x, dy = cy + y - c.y;
        if (dx * dx + dy * dy > R * R) continue;
        const double w = s * (row[cx + x] - bg) - cut;
        if (w > 0) sw += w, sx += w * (cx + x), sy += w * (cy + y);
      }
    }
    if (!(sw > 0)) return false;
    const cv::Point2d next(sx / sw, sy / sw);
    const double step = cv::norm(next - c);
    c = next;
    if (step < 1e-3) break;
  }
  *centre = c;
  return true;
}

LossCause refine_blob(const cv::Mat& frame, const cv::Point2d& seed, const TrackerOptions& o,
                      cv::Point2d* centre, Blob* blob, BlobScratch* scratch) {
  // Crop: the largest blob's window around any centre within blob_max_radius of the seed.
  const int half = blob_window_radius(o.blob_max_radius) + static_cast<int>(std::ceil(o.blob_max_radius)) + 2;
  const cv::Rect r = around(seed, half, frame.size());
  if (r.width != 2 * half + 1 || r.height != 2 * half + 1) return LossCause::no_blob;  // too near the edge
  const cv::Mat grey = grey_crop(frame, r);
  const cv::Point2d sc(seed.x - r.x, seed.y - r.y);
  const cv::Point si(static_cast<int>(std::lround(sc.x)), static_cast<int>(std::lround(sc.y)));
  // The seed's grey level (3×3), then the blob's surround: of the rings of radius 2 …
  // blob_max_radius about the seed, the one whose median differs most from it — a dot on a box,
  // a lamp on a car: the blob is against its immediate surround, not against what lies beyond.
  const double rmax = o.blob_max_radius;
  double at = 0;
  for (int y = -1; y <= 1; ++y)
    for (int x = -1; x <= 1; ++x) at += grey.at<uchar>(si.y + y, si.x + x);
  at /= 9.0;
  std::vector<float> ring;
  double bg = at, contrast = 0;
  for (int k = 2; k <= static_cast<int>(o.blob_max_radius); ++k) {
    ring.clear();
    for (int y = -k - 1; y <= k + 1; ++y)
      for (int x = -k - 1; x <= k + 1; ++x) {
        const double d = std::hypot(si.x + x - sc.x, si.y + y - sc.y);
        if (d > k - 0.5 && d <= k + 0.5) ring.push_back(grey.at<uchar>(si.y + y, si.x + x));
      }
    std::nth_element(ring.begin(), ring.begin() + static_cast<std::ptrdiff_t>(ring.size() / 2), ring.end());
    const double m = ring[ring.size() / 2];
    if (std::abs(m - at) > contrast) contrast = std::abs(m - at), bg = m;
  }
  const int s = at >= bg ? 1 : -1;
  double peak = 0;
  for (int y = -2; y <= 2; ++y)
    for (int x = -2; x <= 2; ++x) peak = std::max(peak, s * (grey.at<uchar>(si.y + y, si.x + x) - bg));
  if (!(peak >= o.blob_min_contrast)) return LossCause::no_blob;
  // The blob: pixels above half the peak contrast connected to the seed's brightest neighbour;
  // it must close inside the disc of blob_max_radius.
  cv::Mat bin(grey.size(), CV_8U);
  for (int y = 0; y < grey.rows; ++y)
    for (int x = 0; x < grey.cols; ++x)
      bin.at<uchar>(y, x) = s * (grey.at<uchar>(y, x) - bg) > 0.5 * peak ? 1 : 0;
  cv::Point start(-1, -1);
  double best = -1;
  for (int y = -2; y <= 2; ++y)
    for (int x = -2; x <= 2; ++x) {
      const cv::Point q(si.x + x, si.y + y);
      const double v = s * (grey.at<uchar>(q) - bg);
      if (bin.at<uchar>(q) && v > best) best = v, start = q;
    }
  if (start.x < 0) return LossCause::no_blob;
  cv::Rect box;
  const int area = cv::floodFill(bin, start, cv::Scalar(2), &box, cv::Scalar(0), cv::Scalar(0), 4);
  for (int y = box.y; y < box.y + box.height; ++y)
    for (int x = box.x; x < box.x + box.width; ++x)
      if (bin.at<uchar>(y, x) == 2 && std::hypot(x - sc.x, y - sc.y) > rmax - 1.0) return LossCause::no_blob;
  if (area < 3) return LossCause::no_blob;
  double mx = 0, my = 0;
  for (int y = box.y; y < box.y + box.height; ++y)
    for (int x = box.x; x < box.x + box.width; ++x)
      if (bin.at<uchar>(y, x) == 2) mx += x, my += y;
  blob->radius = std::sqrt(area / M_PI);
  blob->polarity = s;
  scratch->ring.reserve(static_cast<size_t>(2 * blob_window_radius(o.blob_max_radius) + 1) *
                        static_cast<size_t>(2 * blob_window_radius(o.blob_max_radius) + 1));
  // The centre is what the per-frame re-centring measures, so that init and tracking agree.
  cv::Point2d c(mx / area, my / area);
  if (!blob_centre(grey, c, *blob, o.blob_min_contrast, scratch, &c)) return LossCause::no_blob;
  *centre = cv::Point2d(c.x + r.x, c.y + r.y);
  return LossCause::none;
}

}  // namespace relalt::detail
