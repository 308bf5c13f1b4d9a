// What the tracker does with the points it is given: a seed is a physical point, so
// by default it is tracked where it was given; corner and blob refinement are explicit, bounded
// and reported; an untrackable patch (flat, straight edge) is refused, never moved.
//
// Oracles: REAL photographs (opencv-doc) warped by known homographies (cv::warpPerspective), so
// a physical point X of the photo is at H_k·X in frame k; shapes painted on them (dots, bars) by
// exact area coverage (8×8 sub-samples per pixel), so their centres are known to < 0.01 px;
// cv::goodFeaturesToTrack + cv::cornerSubPix on the whole image for the corner refinement.
// Randomness is seeded.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "eigen_gtest.hpp"
#include "relalt/tracker.hpp"
#include "tracker_scenes.hpp"

using namespace relalt;
using namespace relalt::test::scenes;

namespace {

/// Paints, with exact area coverage, the shape `inside(x, y)` (photo coordinates, pixel centres
/// at integers) within `box` of a grey or BGR photo, in grey level `value`.
void paint(cv::Mat& photo, const cv::Rect& box, double value, const std::function<bool(double, double)>& inside) {
  const cv::Rect r = box & cv::Rect(0, 0, photo.cols, photo.rows);
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x) {
      int n = 0;
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) n += inside(x - 0.5 + (i + 0.5) / 8.0, y - 0.5 + (j + 0.5) / 8.0);
      const double a = n / 64.0;
      if (photo.channels() == 1) {
        uchar& p = photo.at<uchar>(y, x);
        p = cv::saturate_cast<uchar>((1 - a) * p + a * value);
      } else {
        cv::Vec3b& p = photo.at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uchar>((1 - a) * p[c] + a * value);
      }
    }
}

void paint_disc(cv::Mat& photo, const cv::Point2d& c, double radius, double value) {
  const int R = static_cast<int>(std::ceil(radius)) + 1;
  paint(photo, cv::Rect(static_cast<int>(c.x) - R, static_cast<int>(c.y) - R, 2 * R + 2, 2 * R + 2), value,
        [&](double x, double y) { return (x - c.x) * (x - c.x) + (y - c.y) * (y - c.y) <= radius * radius; });
}

/// A bar of `width` from a to b (square ends): the physical points are its end centres a and b.
void paint_bar(cv::Mat& photo, const cv::Point2d& a, const cv::Point2d& b, double width, double value) {
  const cv::Point2d d = (b - a) * (1.0 / cv::norm(b - a)), n(-d.y, d.x);
  const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::min(a.x, b.x) - width), static_cast<int>(std::min(a.y, b.y) - width)),
                                cv::Point(static_cast<int>(std::max(a.x, b.x) + width + 2), static_cast<int>(std::max(a.y, b.y) + width + 2)));
  const double len = cv::norm(b - a);
  paint(photo, box, value, [&](double x, double y) {
    const cv::Point2d q = cv::Point2d(x, y) - a;
    const double s = q.dot(d), t = q.dot(n);
    return s >= 0 && s <= len && std::abs(t) <= width / 2;
  });
}

/// Motion blur, sensor noise, exposure drift and JPEG, as a hand-held webcam gives them: frame k
/// is the mean of `sub` renders over the exposure, centred on H(k) (so the truth is H(k)·X), then
/// gain·I + offset (gain 0.75–1.25 drifting), Gaussian noise σ = noise, JPEG at `quality`.
struct Degradation {
  double exposure = 0.6;  // fraction of a frame interval
  int sub = 8;
  double noise = 2.0;
  int quality = 70;       // 0: no JPEG
  bool drift = true;
};

template <typename PoseFn>
Sequence degraded_sequence(const cv::Mat& photo, const cv::Size& size, int n, PoseFn fn, const Degradation& d,
                           std::uint64_t seed) {
  Sequence s;
  cv::RNG rng(seed);
  for (int k = 0; k < n; ++k) {
    s.H.push_back(fn(static_cast<double>(k)));
    cv::Mat acc = cv::Mat::zeros(size, CV_32FC(photo.channels()));
    for (int j = 0; j < d.sub; ++j) {
      const double t = k + d.exposure * ((j + 0.5) / d.sub - 0.5);
      cv::Mat f;
      render(photo, fn(t), size).convertTo(f, CV_32F);
      acc += f;
    }
    acc *= 1.0 / d.sub;
    const double gain = d.drift ? 1.0 + 0.25 * std::sin(0.21 * k) : 1.0, offset = d.drift ? 12.0 * std::sin(0.13 * k + 1) : 0.0;
    acc = acc * gain + offset;
    cv::Mat noise(size, acc.type());
    rng.fill(noise, cv::RNG::NORMAL, 0.0, d.noise);
    acc += noise;
    cv::Mat out;
    acc.convertTo(out, CV_8U);
    if (d.quality > 0) {
      std::vector<uchar> buf;
      cv::imencode(".jpg", out, buf, {cv::IMWRITE_JPEG_QUALITY, d.quality});
      out = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
    }
    s.frames.push_back(out);
  }
  return s;
}

/// Tracks physical points X (photo coordinates) from the seeds H_0·X; errors against H_k·X.
struct Errors {
  double sum = 0, max = 0;
  int n = 0, lost = 0;
  double mean() const { return n ? sum / n : NAN; }
  void add(double e) { sum += e, max = std::max(max, e), ++n; }
};

Errors track_points(const Sequence& s, const std::array<cv::Point2d, 2>& X, const TrackerOptions& o,
                    TrackResult* init = nullptr) {
  Errors err;
  Tracker t(o);
  const cv::Point2d s0 = apply(s.H[0], X[0]), s1 = apply(s.H[0], X[1]);
  const TrackResult r0 = t.init(s.frames[0], s0, s1);
  if (init) *init = r0;
  EXPECT_EQ(r0.status, TrackStatus::ok) << to_string(r0.status) << " " << to_string(r0.points[0].cause) << " "
                                        << to_string(r0.points[1].cause);
  if (r0.status != TrackStatus::ok) return err;
  for (size_t k = 1; k < s.frames.size(); ++k) {
    const TrackResult r = t.update(s.frames[k]);
    for (int i = 0; i < 2; ++i) {
      if (r.points[i].state == PointState::lost) {
        ++err.lost;
        continue;
      }
      err.add(cv::norm(r.points[i].position - apply(s.H[k], X[i])));
      if (std::getenv("RELALT_TEST_VERBOSE"))
        std::printf("    k=%zu i=%d err=%.3f fb=%.3f q=%.3f\n", k, i, cv::norm(r.points[i].position - apply(s.H[k], X[i])),
                    r.points[i].fb_error, r.points[i].quality);
    }
  }
  return err;
}

/// The plain baseline a user tries first: full-frame cv::calcOpticalFlowPyrLK frame to frame
/// from the same seeds (21×21 window, 3 levels), errors against H_k·X.
Errors track_plain_lk(const Sequence& s, const std::array<cv::Point2d, 2>& X) {
  Errors err;
  std::vector<cv::Point2f> p = {cv::Point2f(apply(s.H[0], X[0])), cv::Point2f(apply(s.H[0], X[1]))}, q;
  std::vector<uchar> st;
  std::vector<float> e;
  for (size_t k = 1; k < s.frames.size(); ++k) {
    cv::calcOpticalFlowPyrLK(grey(s.frames[k - 1]), grey(s.frames[k]), p, q, st, e, cv::Size(21, 21), 3);
    for (int i = 0; i < 2; ++i) err.add(cv::norm(cv::Point2d(q[static_cast<size_t>(i)]) - apply(s.H[k], X[i])));
    p = q;
  }
  return err;
}

/// The photo's point at frame-0 pixel p (frame 0's homography inverted).
cv::Point2d photo_point(const Sequence& s, const cv::Point2d& p) { return apply(s.H[0].inv(), p); }

/// A smooth hand-held path as a function of continuous time (for sub-frame renders).
auto smooth_path(const Path& p, const cv::Size& frame, const cv::Size& photo) {
  return [p, frame, photo](double t) {
    const double w = 0.19, A = p.speed / w;
    const double tx = A * std::sin(w * t) + p.offset.x, ty = 0.6 * A * std::sin(0.7 * w * t + 1.0) + p.offset.y;
    const double th = p.rot * std::sin(0.1 * t), sc = 1.0 + p.scale * std::sin(0.13 * t);
    const cv::Matx33d Tc(1, 0, frame.width / 2.0 + tx, 0, 1, frame.height / 2.0 + ty, 0, 0, 1);
    const cv::Matx33d R(sc * std::cos(th), -sc * std::sin(th), 0, sc * std::sin(th), sc * std::cos(th), 0, 0, 0, 1);
    const cv::Matx33d Tp(1, 0, -photo.width / 2.0, 0, 1, -photo.height / 2.0, 0, 0, 1);
    return Tc * R * Tp;
  };
}

}  // namespace

// --- the default: the point as given ------------------------------------------------------------

// The bug users hit: a click on the centre of a white dot was moved ~10 px to the
// strongest corner at the dot's edge. Dots of radius 5 px painted on a real photograph, clicked at
// their centres: the default keeps each click where it is (offset exactly 0) and follows the dot's
// centre through rotation, scale and translation.
TEST(TrackerSeed, DefaultTracksTheClickedDotCentreNotANearbyCorner) {
  cv::Mat photo = load("graf1.png");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  const Path path;
  const cv::Matx33d H0 = pose(path, 0, size, photo.size());
  const cv::Point2d X0 = apply(H0.inv(), {250.3, 200.7}), X1 = apply(H0.inv(), {390.6, 260.2});
  for (const cv::Point2d& X : {X0, X1}) {
    paint_disc(photo, X, 9.0, 20);  // a dark surround, as a dot on a box
    paint_disc(photo, X, 5.0, 235);
  }
  const Sequence s = make_sequence(photo, size, 40, [&](int k) { return pose(path, k, size, photo.size()); });
  TrackResult r0;
  const Errors e = track_points(s, {X0, X1}, TrackerOptions{}, &r0);
  ASSERT_EQ(r0.status, TrackStatus::ok);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(r0.points[i].position, apply(H0, i ? X1 : X0)) << "init moved point " << i;
    EXPECT_EQ(r0.points[i].refine_offset, cv::Point2d(0, 0));
    EXPECT_GT(r0.points[i].isotropy, 0.5) << "a dot is isotropic";
  }
  std::printf("  dot centres, default options: mean %.4f px, max %.4f px over %d\n", e.mean(), e.max, e.n);
  EXPECT_EQ(e.lost, 0);
  EXPECT_LE(e.mean(), 0.15);
  EXPECT_LE(e.max, 0.5);
}

// Points that are not corners — random textured points, the ends of a painted bar, dot centres —
// on four real photographs, warped by homographies (rotation ±2.9°, scale ±5 %, perspective,
// up to 15 px/frame): every point init() accepts stays exactly where it was given and is
// followed within 0.15 px on average.
TEST(TrackerSeed, NonCornerPointsOnRealTextureFollowTheHomography) {
  std::mt19937_64 rng(1010);
  Errors all;
  int accepted = 0, tried = 0;
  for (const char* file : {"graf1.png", "building.jpg", "home.jpg", "aero1.jpg"}) {
    cv::Mat photo = load(file);
    ASSERT_FALSE(photo.empty());
    const cv::Size size(640, 480);
    const Path path;
    const cv::Matx33d H0 = pose(path, 0, size, photo.size());
    // Painted: a bar whose ends are a pair, and a dot pair.
    const cv::Point2d b0 = apply(H0.inv(), {200.4, 150.6}), b1 = apply(H0.inv(), {300.2, 180.9});
    paint_bar(photo, b0, b1, 6.0, 230);
    const cv::Point2d d0 = apply(H0.inv(), {420.7, 300.3}), d1 = apply(H0.inv(), {470.1, 330.8});
    paint_disc(photo, d0, 4.0, 10);
    paint_disc(photo, d1, 4.0, 10);
    const Sequence s = make_sequence(photo, size, 40, [&](int k) { return pose(path, k, size, photo.size()); });
    std::vector<std::array<cv::Point2d, 2>> pairs = {{b0, b1}, {d0, d1}};
    // Random points away from the painted shapes (margins keep them in the frame throughout).
    for (int j = 0; j < 6; ++j) {
      std::array<cv::Point2d, 2> p;
      for (auto& q : p) q = photo_point(s, {test::uniform(rng, 120, 520), test::uniform(rng, 110, 370)});
      pairs.push_back(p);
    }
    for (size_t j = 0; j < pairs.size(); ++j) {
      Tracker t;
      ++tried;
      const TrackResult r = t.init(s.frames[0], apply(H0, pairs[j][0]), apply(H0, pairs[j][1]));
      if (j >= 2 && r.status == TrackStatus::untrackable_seed) continue;  // a flat or edge patch: refused, tested below
      TrackResult r0;
      const Errors e = track_points(s, pairs[j], TrackerOptions{}, &r0);
      ASSERT_EQ(r0.status, TrackStatus::ok) << file << " pair " << j;
      for (int i = 0; i < 2; ++i) EXPECT_EQ(r0.points[i].position, apply(H0, pairs[j][i])) << file << " pair " << j;
      EXPECT_EQ(e.lost, 0) << file << " pair " << j;
      EXPECT_LE(e.max, 0.6) << file << " pair " << j;
      all.sum += e.sum, all.n += e.n, all.max = std::max(all.max, e.max);
      ++accepted;
    }
  }
  std::printf("  non-corner points: %d of %d pairs accepted, mean %.4f px, max %.4f px\n", accepted, tried, all.mean(),
              all.max);
  EXPECT_GE(accepted, tried * 2 / 3) << "most points of a textured photo are trackable";
  EXPECT_LE(all.mean(), 0.15);
}

// --- refusals ------------------------------------------------------------------------------------

// A bright rectangle's long edge: a click in the middle of a straight edge is the aperture
// problem (the point could slide along it) and is refused, not moved; the suggestion is a spot
// the tracker does accept, within suggest_radius. A click on flat grey is refused, with nothing
// to suggest.
TEST(TrackerSeed, RefusesStraightEdgesAndFlatPatchesAndSuggestsASpot) {
  cv::Mat img(240, 320, CV_8UC1, cv::Scalar(40));
  cv::rectangle(img, cv::Rect(100, 0, 220, 130), cv::Scalar(210), cv::FILLED);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.0);
  const cv::Point2d edge(99.5, 60.0), near_corner(99.5, 123.0), flat(40.0, 200.0), good(99.5, 129.5);
  Tracker t;
  TrackResult r = t.init(img, edge, good);
  EXPECT_EQ(r.status, TrackStatus::untrackable_seed);
  EXPECT_EQ(r.points[0].cause, LossCause::edge);
  EXPECT_EQ(r.points[0].position, edge);
  EXPECT_LT(r.points[0].isotropy, 0.05);
  EXPECT_TRUE(std::isnan(r.points[0].suggestion.x)) << "no trackable spot within 10 px of the middle of the edge";
  EXPECT_FALSE(t.initialized());

  r = t.init(img, near_corner + cv::Point2d(0, -10), good);  // 16.5 px above the corner (99.5, 129.5)
  ASSERT_EQ(r.status, TrackStatus::untrackable_seed);
  EXPECT_EQ(r.points[0].cause, LossCause::edge);
  const cv::Point2d sug = r.points[0].suggestion;
  ASSERT_TRUE(std::isfinite(sug.x));
  EXPECT_LE(cv::norm(sug - (near_corner + cv::Point2d(0, -10))), 10.0 + 1e-9);
  EXPECT_GT(sug.y, near_corner.y - 10) << "towards the corner";
  Tracker u;
  EXPECT_EQ(u.init(img, sug, good).status, TrackStatus::ok) << "the suggestion must be trackable";

  r = t.init(img, good, flat);
  EXPECT_EQ(r.status, TrackStatus::untrackable_seed);
  EXPECT_EQ(r.points[1].cause, LossCause::low_texture);
  EXPECT_EQ(r.points[1].position, flat);
  EXPECT_EQ(r.points[0].cause, LossCause::not_initialized);
  EXPECT_TRUE(std::isnan(r.points[1].suggestion.x));
}

// The structure tensor's smallest eigenvalue (trackability) is in min_eigen's units: it agrees
// with OpenCV's own LK minimum eigenvalue at the same points.
TEST(TrackerSeed, TrackabilityIsInMinEigenUnits) {
  const cv::Mat photo = grey(load("building.jpg"));
  ASSERT_FALSE(photo.empty());
  std::mt19937_64 rng(77);
  int n = 0;
  for (int j = 0; j < 20; ++j) {
    const cv::Point2d a(test::uniform(rng, 60, photo.cols - 60), test::uniform(rng, 60, photo.rows - 60));
    const cv::Point2d b = a + cv::Point2d(40, 0);
    TrackerOptions o;
    o.min_isotropy = 0;
    o.min_eigen = 1e-9;
    Tracker t(o);
    const TrackResult r = t.init(photo, a, b);
    if (r.status != TrackStatus::ok) continue;
    for (const TrackedPoint& p : r.points) {
      EXPECT_NEAR(p.trackability, p.min_eigen, 0.05 * p.min_eigen + 1e-6);
      EXPECT_GE(p.isotropy, 0.0);
      EXPECT_LE(p.isotropy, 1.0);
    }
    ++n;
  }
  EXPECT_GE(n, 15);
}

// --- refine = corner ------------------------------------------------------------------------------

// Within seed_radius (2 px): the corner, as cv::cornerSubPix finds it on the whole image, with
// the offset reported. Beyond it: no_corner. Next to another corner of similar strength (the end
// of a 6 px bar: two corners 6 px apart, the seed between them): ambiguous_corner, and the seed is
// not moved.
TEST(TrackerSeed, CornerRefinementIsBoundedAndUnambiguous) {
  cv::Mat img(240, 320, CV_8UC1, cv::Scalar(30));
  cv::rectangle(img, cv::Rect(100, 80, 120, 90), cv::Scalar(220), cv::FILLED);
  cv::rectangle(img, cv::Rect(250, 200, 40, 6), cv::Scalar(220), cv::FILLED);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.0);
  std::vector<cv::Point2f> c = {cv::Point2f(101, 81), cv::Point2f(218, 168)};
  cv::cornerSubPix(img, c, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 0.001));
  TrackerOptions o;
  o.refine = Refine::corner;
  Tracker t(o);
  const cv::Point2d s0 = cv::Point2d(c[0]) + cv::Point2d(1.2, -0.9), s1 = cv::Point2d(c[1]) + cv::Point2d(-1.0, 1.3);
  TrackResult r = t.init(img, s0, s1);
  ASSERT_EQ(r.status, TrackStatus::ok);
  EXPECT_LE(cv::norm(r.points[0].position - cv::Point2d(c[0])), 0.05);
  EXPECT_LE(cv::norm(r.points[1].position - cv::Point2d(c[1])), 0.05);
  for (int i = 0; i < 2; ++i)
    EXPECT_EQ(r.points[i].refine_offset, r.points[i].position - (i ? s1 : s0));

  r = t.init(img, cv::Point2d(c[0]) + cv::Point2d(-3.5, -2.0), s1);
  EXPECT_EQ(r.status, TrackStatus::no_corner_near_seed);
  EXPECT_EQ(r.points[0].cause, LossCause::no_corner);

  const cv::Point2d small(249.5, 202.5);  // the middle of the bar's end
  r = t.init(img, s0, small);
  EXPECT_EQ(r.status, TrackStatus::no_corner_near_seed);
  EXPECT_EQ(r.points[1].cause, LossCause::ambiguous_corner);
  EXPECT_EQ(r.points[1].position, small);
  // Both corners of the bar's end are given, one each (the bar fills pixels x 250..289,
  // y 200..205: its corners are at (249.5, 199.5) and (249.5, 205.5)).
  const auto& cc = r.points[1].corner_candidates;
  const cv::Point2d top(249.5, 199.5), bottom(249.5, 205.5);
  EXPECT_LE(std::min(cv::norm(cc[0] - top), cv::norm(cc[1] - top)), 0.5);
  EXPECT_LE(std::min(cv::norm(cc[0] - bottom), cv::norm(cc[1] - bottom)), 0.5);
  EXPECT_TRUE(std::isnan(r.points[0].corner_candidates[0].x));  // accepted: no candidates
}

namespace {

/// A frame of a real photograph with a white sheet and, on it, a dark square (side `side`,
/// rotated by `angle`, centre c) painted with exact coverage: its corners are known exactly.
/// `blur`: the length of a motion blur along a random direction (0: none); then noise σ 3 and
/// JPEG 80.
cv::Mat square_on_photo(const cv::Mat& photo, const cv::Point2d& c, double side, double angle, double blur,
                        cv::RNG& rng, std::array<cv::Point2d, 4>* corners,
                        const std::function<void(cv::Mat&)>& more = nullptr) {
  cv::Mat img = photo.clone();
  const cv::Rect sheet(static_cast<int>(c.x) - 40, static_cast<int>(c.y) - 40, 80, 80);
  paint(img, sheet, 180, [](double, double) { return true; });
  const cv::Point2d u(std::cos(angle), std::sin(angle)), v(-u.y, u.x);
  const cv::Rect box(static_cast<int>(c.x - side) - 2, static_cast<int>(c.y - side) - 2,
                     static_cast<int>(2 * side) + 5, static_cast<int>(2 * side) + 5);
  paint(img, box, 35, [&](double x, double y) {
    const cv::Point2d q = cv::Point2d(x, y) - c;
    return std::abs(q.dot(u)) <= side / 2 && std::abs(q.dot(v)) <= side / 2;
  });
  for (int k = 0; k < 4; ++k)
    (*corners)[static_cast<std::size_t>(k)] = c + u * ((k == 0 || k == 3 ? -0.5 : 0.5) * side) +
                                               v * ((k < 2 ? -0.5 : 0.5) * side);
  if (more) more(img);
  cv::Mat f;
  img.convertTo(f, CV_32F);
  if (blur > 0) {
    const int n = static_cast<int>(std::ceil(blur)) | 1;
    cv::Mat kernel = cv::Mat::zeros(n, n, CV_32F);
    const double a = rng.uniform(0.0, M_PI);
    for (int i = 0; i < 4 * n; ++i) {  // a centred segment: the mid-exposure corner stays put
      const double t = -blur / 2 + blur * i / (4 * n - 1.0);
      kernel.at<float>(static_cast<int>(std::lround(n / 2 + t * std::sin(a))),
                       static_cast<int>(std::lround(n / 2 + t * std::cos(a)))) += 1.f;
    }
    kernel /= cv::sum(kernel)[0];
    cv::filter2D(f, f, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  }
  cv::Mat noise(f.size(), f.type());
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 3.0);
  f += noise;
  f.convertTo(img, CV_8U);
  std::vector<uchar> buf;
  cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, 80});
  return cv::imdecode(buf, cv::IMREAD_UNCHANGED);
}

}  // namespace

// refine = corner, seed_radius 6, clicks 2 px off in a random direction. A single L-corner (a
// dark square's, on a white sheet on a real photograph) is refined, never refused, also when an
// 11 px motion blur stretches its Shi–Tomasi response into a ridge with two maxima (before the
// dip test, 37 of these 48 starts were refused as ambiguous; now 1 at most, a lobe that does
// split); with no blur its refined corner is within 0.5 px of the truth. A genuine pair of
// corners within the radius (the end of a bar 8 px wide, clicked at its middle) is refused, with
// both corners as candidates.
TEST(TrackerSeed, OneBlurredCornerIsAcceptedTwoCornersAreRefusedWithBoth) {
  cv::Mat photo = grey(load("aero1.jpg"));
  ASSERT_FALSE(photo.empty());
  cv::RNG rng(2024);
  TrackerOptions o;
  o.refine = Refine::corner;
  o.seed_radius = 6.0;
  Tracker t(o);
  auto off = [&](const cv::Point2d& p) {
    const double a = rng.uniform(0.0, 2 * M_PI);
    return p + 2.0 * cv::Point2d(std::cos(a), std::sin(a));
  };
  for (const double blur : {0.0, 11.0}) {
    int refused = 0, starts = 0;
    double worst = 0;
    for (int j = 0; j < 24; ++j) {
      const cv::Point2d c(rng.uniform(80.0, photo.cols - 80.0), rng.uniform(80.0, photo.rows - 80.0));
      std::array<cv::Point2d, 4> q;
      const cv::Mat img = square_on_photo(photo, c, rng.uniform(18.0, 30.0), rng.uniform(0.0, M_PI / 2), blur, rng, &q);
      for (int k = 0; k < 2; ++k) {
        const TrackResult r = t.init(img, off(q[static_cast<std::size_t>(k)]), off(q[static_cast<std::size_t>(k + 2)]));
        ++starts;
        if (r.status != TrackStatus::ok) {
          ++refused;
          continue;
        }
        for (int i = 0; i < 2; ++i)
          worst = std::max(worst, cv::norm(r.points[static_cast<std::size_t>(i)].position -
                                           q[static_cast<std::size_t>(k + 2 * i)]));
      }
    }
    // Blurred: at most a tenth refused (the criterion before this one refused 37 of these 48; the
    // GCC build refuses 0-1, the Clang sanitizer build 3: the ridge's response is that close).
    EXPECT_LE(refused, blur > 0 ? starts / 10 : 0) << "motion blur " << blur << " px: " << refused << " of " << starts
                                                    << " starts refused";
    if (blur == 0.0) {
      EXPECT_LE(worst, 0.5);
    }
  }
  // Two corners: the end of an 8 px bar on the sheet, clicked within 1 px of its middle.
  int refused = 0, both = 0;
  for (int j = 0; j < 16; ++j) {
    const cv::Point2d c(rng.uniform(80.0, photo.cols - 80.0), rng.uniform(80.0, photo.rows - 80.0));
    const double angle = rng.uniform(0.0, 2 * M_PI);
    const cv::Point2d d(std::cos(angle), std::sin(angle)), n(-d.y, d.x);
    const cv::Point2d end = c - 20.0 * d;  // the bar crosses the square (point 1 is the square's corner)
    std::array<cv::Point2d, 4> q;
    const cv::Mat img = square_on_photo(photo, c, 16.0, 0.0, 0.0, rng, &q,
                                        [&](cv::Mat& m) { paint_bar(m, end, end - 15.0 * d, 8.0, 35); });
    const cv::Point2d c1 = end + 4.0 * n, c2 = end - 4.0 * n;  // the bar end's corners
    const TrackResult r = t.init(img, off(q[0]), end + cv::Point2d(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)));
    if (r.points[1].cause != LossCause::ambiguous_corner) continue;
    ++refused;
    const auto& cc = r.points[1].corner_candidates;
    const double e = std::min(std::max(cv::norm(cc[0] - c1), cv::norm(cc[1] - c2)),
                              std::max(cv::norm(cc[0] - c2), cv::norm(cc[1] - c1)));
    both += e <= 1.0;
  }
  EXPECT_EQ(refused, 16);
  EXPECT_EQ(both, 16);
}

// --- refine = blob --------------------------------------------------------------------------------

// Dots painted with exact coverage at random sub-pixel centres (radius 2.5–8 px, bright and dark,
// on a real photograph): a click anywhere on the inner half of the dot gives its centre within
// 0.08 px (the photo's texture at the rim of the dot's surround leaks into the background ring),
// and the offset reported is centre − click.
TEST(TrackerSeed, BlobRefinementFindsTheDotCentre) {
  cv::Mat photo = grey(load("home.jpg"));
  ASSERT_FALSE(photo.empty());
  std::mt19937_64 rng(42);
  TrackerOptions o;
  o.refine = Refine::blob;
  double worst = 0;
  for (int j = 0; j < 24; ++j) {
    cv::Mat img = photo.clone();
    const bool bright = j % 2 == 0;
    const double radius = test::uniform(rng, 2.5, 8.0);
    std::array<cv::Point2d, 2> c, seed;
    for (int i = 0; i < 2; ++i) {
      c[i] = cv::Point2d(test::uniform(rng, 60, img.cols - 60), test::uniform(rng, 60, img.rows - 60));
      paint_disc(img, c[i], radius + 4, bright ? 25 : 230);  // the dot's surround
      paint_disc(img, c[i], radius, bright ? 235 : 15);
      const double a = test::uniform(rng, 0, 2 * M_PI), d = test::uniform(rng, 0, 0.5 * radius);
      seed[i] = c[i] + cv::Point2d(d * std::cos(a), d * std::sin(a));
    }
    if (cv::norm(c[0] - c[1]) < 3 * (radius + 4)) continue;
    Tracker t(o);
    const TrackResult r = t.init(img, seed[0], seed[1]);
    ASSERT_EQ(r.status, TrackStatus::ok) << j << " " << to_string(r.points[0].cause) << " " << to_string(r.points[1].cause);
    for (int i = 0; i < 2; ++i) {
      const double e = cv::norm(r.points[i].position - c[i]);
      worst = std::max(worst, e);
      EXPECT_LE(e, 0.08) << j << " r=" << radius << (bright ? " bright" : " dark");
      EXPECT_LE(cv::norm(r.points[i].refine_offset - (r.points[i].position - seed[i])), 1e-12);
    }
  }
  std::printf("  blob centres: worst %.4f px\n", worst);
}

// No closed blob under the click — a straight edge, a disc larger than blob_max_radius, flat
// grey — is no_blob_at_seed, and the seed is not moved.
TEST(TrackerSeed, NoBlobIsRefused) {
  cv::Mat img(240, 320, CV_8UC1, cv::Scalar(40));
  cv::rectangle(img, cv::Rect(160, 0, 160, 240), cv::Scalar(200), cv::FILLED);
  cv::circle(img, {80, 60}, 30, cv::Scalar(220), cv::FILLED);
  cv::circle(img, {80, 180}, 4, cv::Scalar(220), cv::FILLED);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.0);
  TrackerOptions o;
  o.refine = Refine::blob;
  Tracker t(o);
  const cv::Point2d dot(80, 180);
  for (const cv::Point2d& bad : {cv::Point2d(161, 120), cv::Point2d(80, 60), cv::Point2d(30, 120)}) {
    const TrackResult r = t.init(img, bad, dot);
    EXPECT_EQ(r.status, TrackStatus::no_blob_at_seed) << bad;
    EXPECT_EQ(r.points[0].cause, LossCause::no_blob) << bad;
    EXPECT_EQ(r.points[0].position, bad);
  }
  EXPECT_EQ(t.init(img, dot + cv::Point2d(1, 0), cv::Point2d(80, 60) + cv::Point2d(0, 40)).status,
            TrackStatus::no_blob_at_seed);
}

// A dot tracked as a blob centre through strong scale change (±25 %) and per-frame defocus blur
// (σ up to 2 px) on a real photograph: its centre stays within 0.15 px on average.
TEST(TrackerSeed, BlobCentreSurvivesScaleChangeAndBlur) {
  cv::Mat photo = load("graf1.png");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  Path path;
  path.scale = 0.25;
  path.speed = 6;
  const cv::Matx33d H0 = pose(path, 0, size, photo.size());
  const cv::Point2d X0 = apply(H0.inv(), {260.3, 210.8}), X1 = apply(H0.inv(), {380.6, 250.1});
  for (const cv::Point2d& X : {X0, X1}) {
    paint_disc(photo, X, 10.0, 30);
    paint_disc(photo, X, 5.5, 230);
  }
  Sequence s = make_sequence(photo, size, 60, [&](int k) { return pose(path, k, size, photo.size()); });
  for (size_t k = 1; k < s.frames.size(); ++k) {
    const double sigma = 2.0 * std::abs(std::sin(0.3 * k));
    if (sigma > 0.3) cv::GaussianBlur(s.frames[k], s.frames[k], cv::Size(0, 0), sigma);
  }
  for (Refine mode : {Refine::none, Refine::blob}) {
    TrackerOptions o;
    o.refine = mode;
    const Errors e = track_points(s, {X0, X1}, o);
    std::printf("  dot, scale ±25 %%, blur: refine=%s mean %.4f px, max %.4f px, lost %d\n", to_string(mode), e.mean(),
                e.max, e.lost);
    EXPECT_EQ(e.lost, 0) << to_string(mode);
    EXPECT_LE(e.mean(), 0.15) << to_string(mode);
  }
}

// --- degraded frames --------------------------------------------------------------------------------

// Motion blur (exposure 0.6 of the frame interval: up to 9 px of smear at 15 px/frame), exposure
// drift (gain ±25 %, offset ±12), noise σ = 2 and JPEG at quality 70, on real photographs; the
// truth is the mid-exposure position. Against the plain baseline (full-frame
// cv::calcOpticalFlowPyrLK from the same seeds), with the default options: on dots (painted,
// bright on a dark surround: the kind of physical point a target has) relalt's mean and max
// error are below the baseline's on every photo; on random textured points (poor targets under a
// 9 px smear: both trackers are off by ~1.5 px there) relalt's mean is within 10 % of the
// baseline's. Dots tracked as blobs (refine = blob, whose weighted centre is the smear's centre)
// are within 0.1 px on average. What remains with the default on dots is the bias of aligning a
// key to a frame blurred differently (~0.2 px at a 9 px smear; see Impl::track).
TEST(TrackerSeed, BlurNoiseExposureAndJpegDoNotMoveThePoint) {
  std::mt19937_64 rng(2024);
  Errors ours, plain, blob;  // textured pairs; dots as blobs
  for (const char* file : {"graf1.png", "building.jpg", "aero3.jpg"}) {
    cv::Mat photo = load(file);
    ASSERT_FALSE(photo.empty());
    const cv::Size size(640, 480);
    Path path;
    path.speed = 15;
    auto fn = smooth_path(path, size, photo.size());
    const cv::Matx33d H0 = fn(0.0);
    const cv::Point2d d0 = apply(H0.inv(), {250.2, 220.7}), d1 = apply(H0.inv(), {400.6, 240.3});
    for (const cv::Point2d& d : {d0, d1}) {
      paint_disc(photo, d, 8.0, 20);
      paint_disc(photo, d, 4.0, 235);
    }
    const Sequence s = degraded_sequence(photo, size, 50, fn, Degradation{}, 7);
    std::vector<std::array<cv::Point2d, 2>> pairs = {{d0, d1}};
    for (int j = 0; j < 3; ++j) {
      std::array<cv::Point2d, 2> p;
      for (auto& q : p) q = photo_point(s, {test::uniform(rng, 140, 500), test::uniform(rng, 120, 360)});
      pairs.push_back(p);
    }
    for (size_t j = 0; j < pairs.size(); ++j) {
      Tracker probe;
      if (j > 0 && probe.init(s.frames[0], apply(H0, pairs[j][0]), apply(H0, pairs[j][1])).status != TrackStatus::ok)
        continue;  // an untrackable random point (refused; RefusesStraightEdges… tests that)
      const Errors e = track_points(s, pairs[j], TrackerOptions{}), lk = track_plain_lk(s, pairs[j]);
      std::printf("  %s %s: mean %.4f px, max %.4f px, lost %d (plain LK: mean %.4f, max %.4f)\n", file,
                  j ? "textured pair" : "dots", e.mean(), e.max, e.lost, lk.mean(), lk.max);
      EXPECT_EQ(e.lost, 0) << file << " pair " << j;
      if (j > 0) {
        ours.sum += e.sum, ours.n += e.n, ours.max = std::max(ours.max, e.max);
        plain.sum += lk.sum, plain.n += lk.n, plain.max = std::max(plain.max, lk.max);
      }
      if (j == 0) {
        EXPECT_LT(e.mean(), lk.mean()) << file;
        EXPECT_LT(e.max, lk.max) << file;
        TrackerOptions o;
        o.refine = Refine::blob;
        Tracker t(o);
        if (t.init(s.frames[0], apply(H0, d0), apply(H0, d1)).status != TrackStatus::ok) continue;  // smeared into its surround
        const Errors b = track_points(s, pairs[0], o);
        std::printf("  %s dots, refine=blob: mean %.4f px, max %.4f px, lost %d\n", file, b.mean(), b.max, b.lost);
        blob.sum += b.sum, blob.n += b.n, blob.max = std::max(blob.max, b.max);
      }
    }
  }
  std::printf("  degraded frames, textured pairs: relalt mean %.4f px, max %.4f px; plain LK mean %.4f px, max %.4f px; "
              "dots as blobs mean %.4f px\n", ours.mean(), ours.max, plain.mean(), plain.max, blob.mean());
  ASSERT_GE(ours.n, 98);
  EXPECT_LE(ours.mean(), 1.1 * plain.mean());
  ASSERT_GE(blob.n, 98) << "at least two photos' dots started as blobs";
  EXPECT_LE(blob.mean(), 0.1);
}
