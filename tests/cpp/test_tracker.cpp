// Tracker tests on sequences made by warping REAL photographs (Debian opencv-doc: graf1.png,
// building.jpg, home.jpg, baboon.jpg) with known homographies H_k (photo → frame k), so every
// frame has exact ground truth: a point the tracker starts at p_0 (its own refined seed) is at
// H_k·H_0⁻¹·p_0 in frame k. Frames are rendered with cv::warpPerspective (bilinear), the photo
// mirrored beyond its edges so every frame is textured everywhere.
//
// Bounds: mean position error ≤ 0.1 px and no loss at up to 15 px of motion per
// frame; out of the frame or covered → lost in that very frame, re-acquired within a few frames
// after reappearing; never "tracking" on constant colour; and, over every scenario, a point
// reported as tracking is never more than 1 px off (no silent drift).
// Randomness (seed choice and offsets, noise) is seeded.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "eigen_gtest.hpp"
#include "relalt/tracker.hpp"
#include "tracker_scenes.hpp"

using namespace relalt;
using namespace relalt::test::scenes;

namespace {

/// Pairs of seeds: strong corners of `frame` inside `area` and `sep` apart, in seeded random
/// order (clicked on the corner itself: the default tracks the click as given).
std::vector<std::array<cv::Point2d, 2>> seed_pairs(const cv::Mat& frame, int pairs, const cv::Rect& area,
                                                   std::mt19937_64& rng, double sep = 80.0) {
  std::vector<cv::Point2f> c;
  cv::goodFeaturesToTrack(grey(frame), c, 80, 0.01, 40.0, cv::noArray(), 3);
  std::vector<cv::Point2d> ok;
  for (const auto& p : c)
    if (area.contains(cv::Point(static_cast<int>(p.x), static_cast<int>(p.y)))) ok.emplace_back(p);
  std::shuffle(ok.begin(), ok.end(), rng);
  std::vector<std::array<cv::Point2d, 2>> out;
  std::vector<bool> used(ok.size(), false);
  for (size_t i = 0; i < ok.size() && static_cast<int>(out.size()) < pairs; ++i) {
    if (used[i]) continue;
    for (size_t j = i + 1; j < ok.size(); ++j)
      if (!used[j] && cv::norm(ok[i] - ok[j]) >= sep) {
        used[i] = used[j] = true;
        out.push_back({ok[i], ok[j]});
        break;
      }
  }
  EXPECT_EQ(static_cast<int>(out.size()), pairs) << "not enough corners";
  return out;
}

cv::Rect margins(const cv::Size& s, int mx, int my) { return cv::Rect(mx, my, s.width - 2 * mx, s.height - 2 * my); }

/// A tracker run over a sequence with ground truth.
struct TrackRun {
  TrackResult init;
  std::vector<TrackResult> res;                   // frames 1..n-1
  std::vector<std::array<cv::Point2d, 2>> truth;  // frames 1..n-1
  double max_truth_motion = 0;                    // px/frame, over both points

  double error(size_t f, int i) const { return cv::norm(res[f].points[i].position - truth[f][i]); }
  /// Largest error over frames where the point is reported tracking or reacquired.
  double worst_measured_error() const {
    double w = 0;
    for (size_t f = 0; f < res.size(); ++f)
      for (int i = 0; i < 2; ++i)
        if (res[f].points[i].state != PointState::lost) w = std::max(w, error(f, i));
    return w;
  }
};

TrackRun track_sequence(const Sequence& s, const std::array<cv::Point2d, 2>& seeds, const TrackerOptions& opt = {}) {
  TrackRun r;
  Tracker t(opt);
  r.init = t.init(s.frames[0], seeds[0], seeds[1]);
  EXPECT_EQ(r.init.status, TrackStatus::ok) << to_string(r.init.status);
  if (r.init.status != TrackStatus::ok) return r;
  const cv::Matx33d H0inv = s.H[0].inv();
  cv::Point2d X[2], prev[2];
  for (int i = 0; i < 2; ++i) {
    X[i] = apply(H0inv, r.init.points[i].position);
    prev[i] = r.init.points[i].position;
  }
  for (size_t k = 1; k < s.frames.size(); ++k) {
    r.res.push_back(t.update(s.frames[k]));
    EXPECT_EQ(r.res.back().status, TrackStatus::ok);
    std::array<cv::Point2d, 2> gt;
    for (int i = 0; i < 2; ++i) {
      gt[i] = apply(s.H[k], X[i]);
      r.max_truth_motion = std::max(r.max_truth_motion, cv::norm(gt[i] - prev[i]));
      prev[i] = gt[i];
    }
    r.truth.push_back(gt);
  }
  return r;
}

bool inside(const cv::Point2d& p, const cv::Size& s, double margin = 0) {
  return p.x >= margin && p.y >= margin && p.x <= s.width - 1 - margin && p.y <= s.height - 1 - margin;
}

}  // namespace

// --- accuracy -------------------------------------------------------------------------------

struct PhotoCase {
  const char* file;
  int width, height;
  bool colour;
};

void PrintTo(const PhotoCase& c, std::ostream* os) {
  *os << c.file << " " << c.width << "x" << c.height << (c.colour ? " BGR" : " grey");
}

class TrackerAccuracy : public ::testing::TestWithParam<PhotoCase> {};

// Up to 15 px/frame (the first update, unpredicted, is the fastest), rotation ±2.9°, scale ±5 %,
// perspective: 4 pairs per photo, 60 frames each.
TEST_P(TrackerAccuracy, FollowsBothPointsWithinATenthOfAPixel) {
  const PhotoCase pc = GetParam();
  const cv::Mat photo = load(pc.file);
  ASSERT_FALSE(photo.empty());
  const cv::Size size(pc.width, pc.height);
  const Path path;
  Sequence s = make_sequence(photo, size, 60, [&](int k) { return pose(path, k, size, photo.size()); });
  if (!pc.colour)
    for (cv::Mat& f : s.frames) f = grey(f);
  std::mt19937_64 rng(20240603);
  // The path moves points by up to ±66 px in u and ±40 px in v (plus rotation and scale) from
  // frame 0: these margins keep them inside the frame throughout.
  const auto pairs = seed_pairs(s.frames[0], 4, margins(size, 110, 100), rng);
  double sum = 0, worst = 0, fastest = 0;
  int n = 0;
  for (const auto& seeds : pairs) {
    const TrackRun r = track_sequence(s, seeds);
    ASSERT_EQ(r.res.size(), s.frames.size() - 1);
    fastest = std::max(fastest, r.max_truth_motion);
    for (size_t f = 0; f < r.res.size(); ++f)
      for (int i = 0; i < 2; ++i) {
        ASSERT_EQ(r.res[f].points[i].state, PointState::tracking)
            << pc.file << " frame " << f + 1 << " point " << i << ": "
            << to_string(r.res[f].points[i].cause);
        const double e = r.error(f, i);
        sum += e;
        worst = std::max(worst, e);
        ++n;
        EXPECT_LE(r.res[f].points[i].fb_error, 0.5);
        EXPECT_GE(r.res[f].points[i].quality, 0.6);
      }
  }
  const double mean = sum / n;
  std::printf("  %s %dx%d %s: mean error %.4f px, max %.4f px, fastest point %.2f px/frame\n", pc.file,
              pc.width, pc.height, pc.colour ? "BGR" : "grey", mean, worst, fastest);
  EXPECT_GE(fastest, 13.0) << "the sequence must exercise fast motion";
  EXPECT_LE(fastest, 15.0);
  EXPECT_LE(mean, 0.1);
  EXPECT_LE(worst, 0.5);
}

INSTANTIATE_TEST_SUITE_P(RealPhotos, TrackerAccuracy,
                         ::testing::Values(PhotoCase{"graf1.png", 640, 480, false},
                                           PhotoCase{"graf1.png", 640, 480, true},
                                           PhotoCase{"building.jpg", 640, 480, false},
                                           PhotoCase{"home.jpg", 512, 384, true}),
                         [](const auto& info) {
                           std::string n = info.param.file;
                           n = n.substr(0, n.find('.'));
                           return n + (info.param.colour ? "_bgr" : "_grey");
                         });

// Constant 15 px/frame translation from the very first update (no prediction yet), with and
// without the constant-velocity prediction.
TEST(Tracker, ConstantFifteenPixelsPerFrame) {
  const cv::Mat photo = load("building.jpg");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  const Sequence s = make_sequence(photo, size, 25, [&](int k) {
    return translation(cv::Point2d(-15.0 * k * 0.8 + 150, -15.0 * k * 0.6 + 90), size, photo.size());
  });
  std::mt19937_64 rng(7);
  const auto pairs = seed_pairs(s.frames[0], 2, cv::Rect(350, 280, 250, 160), rng);  // 288 px left, 216 up
  for (bool predict : {true, false}) {
    TrackerOptions o;
    o.predict = predict;
    for (const auto& seeds : pairs) {
      const TrackRun r = track_sequence(s, seeds, o);
      EXPECT_NEAR(r.max_truth_motion, 15.0, 1e-9);
      double sum = 0;
      for (size_t f = 0; f < r.res.size(); ++f)
        for (int i = 0; i < 2; ++i) {
          ASSERT_EQ(r.res[f].points[i].state, PointState::tracking) << "predict " << predict << " frame " << f + 1;
          sum += r.error(f, i);
        }
      EXPECT_LE(sum / (2.0 * r.res.size()), 0.1) << "predict " << predict;
    }
  }
}

// The prediction seeds the search: at 30 px/frame (beyond max_motion = 20) only the first
// update misses; once the velocity is known the points track. Without prediction every frame
// is a miss (LK is never seeded right), i.e. the prediction is what makes the difference.
TEST(Tracker, PredictionCarriesMotionBeyondMaxMotion) {
  const cv::Mat photo = load("graf1.png");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  const Sequence s = make_sequence(photo, size, 12, [&](int k) {
    return translation(cv::Point2d(30.0 * k - 160, 0), size, photo.size());
  });
  std::mt19937_64 rng(11);
  const auto pairs = seed_pairs(s.frames[0], 1, cv::Rect(60, 80, 200, 320), rng);  // they travel 330 px right
  const TrackRun with = track_sequence(s, pairs[0]);
  TrackerOptions o;
  o.predict = false;
  const TrackRun without = track_sequence(s, pairs[0], o);
  int tracked_with = 0, tracked_without = 0;
  for (size_t f = 0; f < with.res.size(); ++f)
    for (int i = 0; i < 2; ++i) {
      tracked_with += with.res[f].points[i].state == PointState::tracking;
      tracked_without += without.res[f].points[i].state == PointState::tracking;
      if (f >= 2) {
        EXPECT_EQ(with.res[f].points[i].state, PointState::tracking) << "frame " << f + 1;
      }
    }
  EXPECT_EQ(tracked_without, 0);
  EXPECT_GE(tracked_with, 2 * static_cast<int>(with.res.size()) - 4);
  EXPECT_LE(with.worst_measured_error(), 1.0);
  EXPECT_LE(without.worst_measured_error(), 1.0);  // re-acquired every frame, but right
}

// --- loss and re-acquisition ------------------------------------------------------------------

// The camera pans so that a point A near the left edge leaves the frame at v px/frame, stays out
// and comes back; B stays well inside. Run for up to 5 such points A (corners of the left strip).
// Each A must be lost in the first frame it is outside and every frame it stays outside, and be
// measured again within 4 frames of being back inside — or, if later, as soon as its template
// neighbourhood (template_size/2 + 1 px, the first place matchTemplate can see a peak) is back
// inside; B is tracked throughout. A measured position is never outside the frame (at 1 px/frame
// LK follows a point a few pixels past the edge with half its window inside: only the frame test
// stops it). Within 10 px of the edge the points are still tracked to 0.25 px on average: the
// alignment's samples that fall outside the frame are masked out.
struct LeaveCase {
  double v;       // px/frame
  double travel;  // px, out and back
  double umax;    // A's u in frame 0 below this: out for ≥ 3 frames
};

void PrintTo(const LeaveCase& c, std::ostream* os) {
  *os << c.v << " px/frame, " << c.travel << " px out and back";
}

class TrackerLeaving : public ::testing::TestWithParam<LeaveCase> {};

TEST_P(TrackerLeaving, PointLeavingTheFrameIsLostAndReacquired) {
  const LeaveCase lc = GetParam();
  const double v = lc.v;
  const cv::Mat photo = load("graf1.png");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  const int turn = static_cast<int>(std::lround(lc.travel / v));
  auto tx = [&](int k) { return k <= turn ? -v * k : -v * turn + v * (k - turn); };
  const Sequence s = make_sequence(photo, size, 2 * turn + 2, [&](int k) {
    return translation(cv::Point2d(tx(k), 0.5 * k), size, photo.size());
  });
  std::vector<cv::Point2f> c;
  cv::goodFeaturesToTrack(grey(s.frames[0]), c, 400, 0.01, 10.0, cv::noArray(), 3);
  std::vector<cv::Point2d> As;
  cv::Point2d B(-1, -1);
  for (const auto& p : c) {
    if (As.size() < 5 && p.x > 20 && p.x < lc.umax && p.y > 60 && p.y < 420) As.emplace_back(p);
    if (B.x < 0 && std::abs(p.x - 400) < 60 && std::abs(p.y - 240) < 80) B = p;
  }
  ASSERT_GE(As.size(), 3u);
  ASSERT_GE(B.x, 0);
  const double th = TrackerOptions{}.template_size / 2 + 1;
  int n_near = 0;
  double near_edge = 0;
  for (const cv::Point2d& A : As) {
    const TrackRun r = track_sequence(s, {A, B});
    int outside = 0, first_back = -1, reacquired_at = -1, visible_again = -1;
    for (size_t f = 0; f < r.res.size(); ++f) {
      const TrackedPoint& a = r.res[f].points[0];
      const cv::Point2d t = r.truth[f][0];
      if (a.state != PointState::lost) {
        EXPECT_TRUE(inside(a.position, size)) << "frame " << f + 1 << ": measured outside the frame " << a.position;
      }
      if (a.state == PointState::tracking && t.x >= 0 && t.x < 10) {
        near_edge += r.error(f, 0);
        ++n_near;
      }
      EXPECT_EQ(r.res[f].points[1].state, PointState::tracking) << "B, frame " << f + 1;
      EXPECT_LE(r.error(f, 1), 0.3) << "B, frame " << f + 1;
      if (std::abs(t.x) < 1.5) continue;  // on the edge: in or out is sub-pixel noise
      if (!inside(t, size)) {
        ++outside;
        EXPECT_EQ(a.state, PointState::lost) << "A " << A << ", frame " << f + 1 << ", truth " << t;
      } else if (outside > 0 && first_back < 0) {
        first_back = static_cast<int>(f);
      }
      if (first_back >= 0 && visible_again < 0 && t.x >= th) visible_again = static_cast<int>(f);
      if (first_back >= 0 && reacquired_at < 0 && a.state != PointState::lost) reacquired_at = static_cast<int>(f);
    }
    EXPECT_GE(outside, 3) << "the test must take A out of the frame";
    ASSERT_GE(first_back, 0);
    ASSERT_GE(visible_again, 0);
    ASSERT_GE(reacquired_at, 0) << "A " << A << " never re-acquired";
    EXPECT_LE(reacquired_at, std::max(first_back + 4, visible_again)) << "A " << A;
    EXPECT_EQ(r.res[static_cast<size_t>(reacquired_at)].points[0].state, PointState::reacquired);
    EXPECT_LE(r.error(static_cast<size_t>(reacquired_at), 0), 0.5) << "A " << A;
    EXPECT_EQ(r.res.back().points[0].state, PointState::tracking) << "A " << A;
    EXPECT_LE(r.error(r.res.size() - 1, 0), 0.5) << "A " << A;
    EXPECT_LE(r.worst_measured_error(), 1.0) << "A " << A;
  }
  std::printf("  %.0f px/frame, %zu points: mean error within 10 px of the edge %.3f px (%d frames)\n", v,
              As.size(), near_edge / std::max(1, n_near), n_near);
  EXPECT_GE(n_near, 5);
  EXPECT_LE(near_edge / std::max(1, n_near), 0.25);
}

INSTANTIATE_TEST_SUITE_P(Speeds, TrackerLeaving,
                         ::testing::Values(LeaveCase{6.0, 96.0, 78.0}, LeaveCase{1.0, 48.0, 45.0}),
                         [](const auto& info) { return "px_per_frame_" + std::to_string(static_cast<int>(info.param.v)); });

namespace {

/// Draws `occluder` (a patch) at `centre` into the frame.
void paste(cv::Mat& frame, const cv::Mat& occluder, const cv::Point& centre) {
  const cv::Rect r(centre.x - occluder.cols / 2, centre.y - occluder.rows / 2, occluder.cols, occluder.rows);
  const cv::Rect in = r & cv::Rect(0, 0, frame.cols, frame.rows);
  occluder(cv::Rect(in.x - r.x, in.y - r.y, in.width, in.height)).copyTo(frame(in));
}

/// Occluder scenario: point A (i = 0) is covered in frames [from, to) by `occluder` following
/// its true position; B is not. Lost in frame `from`, never measured while covered, measured
/// again within 3 frames after `to`, right when measured.
void occlusion_case(const cv::Mat& occluder, const char* what, const TrackerOptions& opt = {}) {
  const cv::Mat photo = load("building.jpg");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  Path path;
  path.speed = 6.0;
  Sequence s = make_sequence(photo, size, 40, [&](int k) { return pose(path, k, size, photo.size()); });
  std::mt19937_64 rng(99);
  const auto pairs = seed_pairs(s.frames[0], 3, margins(size, 80, 80), rng, 150.0);
  const int from = 12, to = 20;
  for (const auto& seeds : pairs) {
    Tracker probe;
    const TrackResult r0 = probe.init(s.frames[0], seeds[0], seeds[1]);
    ASSERT_EQ(r0.status, TrackStatus::ok);
    const cv::Point2d XA = apply(s.H[0].inv(), r0.points[0].position);
    Sequence so = s;
    for (int k = from; k < to; ++k) {
      so.frames[static_cast<size_t>(k)] = s.frames[static_cast<size_t>(k)].clone();
      const cv::Point2d a = apply(s.H[static_cast<size_t>(k)], XA);
      paste(so.frames[static_cast<size_t>(k)], occluder, cv::Point(static_cast<int>(std::lround(a.x)), static_cast<int>(std::lround(a.y))));
    }
    const TrackRun r = track_sequence(so, seeds, opt);
    int back = -1;
    for (size_t f = 0; f < r.res.size(); ++f) {
      const int k = static_cast<int>(f) + 1;
      const TrackedPoint& a = r.res[f].points[0];
      if (k < from) {
        EXPECT_EQ(a.state, PointState::tracking) << what << " frame " << k;
      }
      if (k >= from && k < to) {
        EXPECT_EQ(a.state, PointState::lost) << what << " frame " << k;
      }
      if (k >= to && back < 0 && a.state != PointState::lost) back = k;
      EXPECT_EQ(r.res[f].points[1].state, PointState::tracking) << what << " B frame " << k;
    }
    ASSERT_GE(back, 0) << what << ": A never re-acquired";
    EXPECT_LE(back - to, 3) << what;
    EXPECT_LE(r.error(static_cast<size_t>(back - 1), 0), 0.5) << what;
    EXPECT_LE(r.worst_measured_error(), 1.0) << what;
  }
}

}  // namespace

TEST(Tracker, PointCoveredByUniformOccluderIsLostAndReacquired) {
  occlusion_case(cv::Mat(61, 61, CV_8UC3, cv::Scalar(90, 120, 140)), "uniform");
}

// A textured occluder is caught by the forward–backward check and by the appearance (NCC) check
// each on its own: the case is run with both, and with either one disabled.
TEST(Tracker, PointCoveredByTexturedOccluderIsLostAndReacquired) {
  const cv::Mat baboon = load("baboon.jpg");
  ASSERT_FALSE(baboon.empty());
  const cv::Mat patch = baboon(cv::Rect(200, 150, 61, 61)).clone();
  occlusion_case(patch, "textured");
  TrackerOptions fb_only;
  fb_only.min_quality = -1.0;
  occlusion_case(patch, "textured, forward-backward check only", fb_only);
  TrackerOptions ncc_only;
  ncc_only.fb_threshold = 1e9;
  occlusion_case(patch, "textured, NCC check only", ncc_only);
}

// A static textured occluder the scene slides under (a pole in front of the camera): whenever it
// covers A's whole template neighbourhood A is lost; when partly covered A is either lost or
// right (≤ 1 px): it never follows the occluder.
TEST(Tracker, SceneSlidingUnderStaticOccluderNeverDriftsOntoIt) {
  const cv::Mat photo = load("graf1.png"), baboon = load("baboon.jpg");
  ASSERT_FALSE(photo.empty());
  ASSERT_FALSE(baboon.empty());
  const cv::Size size(640, 480);
  const Sequence clean = make_sequence(photo, size, 40, [&](int k) {
    return translation(cv::Point2d(4.0 * k - 40, 1.0 * k), size, photo.size());
  });
  std::vector<cv::Point2f> c;
  cv::goodFeaturesToTrack(grey(clean.frames[0]), c, 200, 0.01, 20.0, cv::noArray(), 3);
  cv::Point2d A(-1, -1), B(-1, -1);
  for (const auto& p : c) {
    if (A.x < 0 && p.x > 200 && p.x < 260 && p.y > 180 && p.y < 300) A = p;
    if (B.x < 0 && p.x > 420 && p.x < 560 && p.y > 100 && p.y < 380) B = p;
  }
  ASSERT_GE(A.x, 0);
  ASSERT_GE(B.x, 0);
  // Occluder: a 70 px wide vertical band at x ∈ [300, 370), all rows A visits.
  const cv::Rect band(300, 0, 70, size.height);
  cv::Mat tex;
  cv::resize(baboon, tex, cv::Size(band.width, size.height));
  Sequence s = clean;
  for (cv::Mat& f : s.frames) {
    f = f.clone();
    tex.copyTo(f(band));
  }
  const TrackRun r = track_sequence(s, {A, B});
  int covered = 0;
  const double th = TrackerOptions{}.template_size / 2.0;
  for (size_t f = 0; f < r.res.size(); ++f) {
    const cv::Point2d a = r.truth[f][0];
    const bool fully = a.x - th >= band.x && a.x + th <= band.x + band.width - 1;
    if (fully) {
      ++covered;
      EXPECT_EQ(r.res[f].points[0].state, PointState::lost) << "frame " << f + 1 << " truth " << a;
    }
  }
  EXPECT_GE(covered, 5) << "the test must cover A";
  EXPECT_LE(r.worst_measured_error(), 1.0);
}

// --- constant colour ----------------------------------------------------------------------

TEST(Tracker, NeverTracksOnConstantColour) {
  const cv::Mat photo = load("home.jpg");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(400, 300);
  const Sequence s = make_sequence(photo, size, 4, [&](int k) { return pose(Path{}, k, size, photo.size()); });
  std::mt19937_64 rng(5);
  const auto seeds = seed_pairs(s.frames[0], 1, margins(size, 90, 70), rng, 150.0)[0];

  // (a) init on a constant frame: nothing to track, the seed stays where it was given.
  const cv::Mat flat(size, CV_8UC3, cv::Scalar(128, 128, 128));
  Tracker t;
  TrackResult r = t.init(flat, seeds[0], seeds[1]);
  EXPECT_EQ(r.status, TrackStatus::untrackable_seed);
  EXPECT_EQ(r.points[0].cause, LossCause::low_texture);
  EXPECT_EQ(r.points[0].position, seeds[0]);
  EXPECT_TRUE(std::isnan(r.points[0].suggestion.x));
  EXPECT_FALSE(t.initialized());
  for (const auto& p : r.points) EXPECT_EQ(p.state, PointState::lost);

  // (b) the scene turns into constant colour, then into constant colour plus noise (σ = 3,
  // seeded), then (c) only the neighbourhood of point 0 turns constant (a disc of radius 45,
  // more than the LK window's and the template's half-diagonals).
  cv::RNG cvrng(1234);
  for (int variant = 0; variant < 3; ++variant) {
    ASSERT_EQ(t.init(s.frames[0], seeds[0], seeds[1]).status, TrackStatus::ok);
    const TrackResult r1 = t.update(s.frames[1]);
    ASSERT_EQ(r1.points[0].state, PointState::tracking);
    const cv::Point disc(static_cast<int>(r1.points[0].position.x), static_cast<int>(r1.points[0].position.y));
    for (int k = 0; k < 10; ++k) {
      cv::Mat f;
      if (variant == 0) {
        f = flat;
      } else if (variant == 1) {
        cv::Mat noise(size, CV_16SC3);
        cvrng.fill(noise, cv::RNG::NORMAL, 0, 3);
        flat.convertTo(f, CV_16SC3);
        f += noise;
        f.convertTo(f, CV_8UC3);
      } else {
        f = s.frames[1].clone();  // the scene holds still, the disc stays
        cv::circle(f, disc, 45, cv::Scalar(40, 200, 60), cv::FILLED);
      }
      r = t.update(f);
      ASSERT_EQ(r.status, TrackStatus::ok);
      EXPECT_EQ(r.points[0].state, PointState::lost) << "variant " << variant << " frame " << k;
      if (variant < 2) {
        EXPECT_EQ(r.points[1].state, PointState::lost) << "variant " << variant;
      }
      if (variant == 2) {
        EXPECT_EQ(r.points[1].state, PointState::tracking);
      }
      EXPECT_NE(r.points[0].cause, LossCause::none);
    }
  }
}

// A scene fading to nearly flat — the photo's contrast × 0.6 per frame down to 1.7 %, ±2 grey
// levels — while the camera moves: LK keeps tracking while it can (NCC is contrast-invariant)
// until the window's minimum eigenvalue falls below min_eigen (or LK fails on the fading
// contrast, re-acquired by NCC while there is contrast): then the point is lost, and stays lost on the quantization steps of the flat frames, where re-acquisition
// finds NCC matches but refuses them for the same reason. Back at full contrast it is re-acquired.
TEST(Tracker, FadingToFlatIsLowTextureNotTracking) {
  const cv::Mat photo = load("building.jpg");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  Path path;
  path.speed = 3;
  Sequence s = make_sequence(photo, size, 20, [&](int k) { return pose(path, k, size, photo.size()); });
  auto contrast = [](int k) { return k < 3 || k >= 14 ? 1.0 : std::pow(0.6, std::min(k, 10) - 2); };
  for (size_t k = 0; k < s.frames.size(); ++k) {
    const double c = contrast(static_cast<int>(k));
    grey(s.frames[k]).convertTo(s.frames[k], CV_8U, c, 128 * (1 - c));
  }
  std::mt19937_64 rng(31);
  const auto seeds = seed_pairs(s.frames[0], 1, margins(size, 110, 100), rng)[0];
  const TrackRun r = track_sequence(s, seeds);
  for (int i = 0; i < 2; ++i) {
    int first_loss = -1;
    for (size_t f = 0; f < r.res.size(); ++f) {
      const int k = static_cast<int>(f) + 1;
      const TrackedPoint& p = r.res[f].points[i];
      if (first_loss < 0 && p.state == PointState::lost) {
        first_loss = k;
        // Lost by a test of the LK stage (the window going flat, or LK itself failing on a
        // contrast that drops ×0.6 a frame), never by an appearance check on a good match.
        EXPECT_TRUE(p.cause == LossCause::low_texture || p.cause == LossCause::too_far ||
                    p.cause == LossCause::lk_failed || p.cause == LossCause::fb_error)
            << "point " << i << " lost at frame " << k << ": " << to_string(p.cause);
      }
      if (k < 3) {
        EXPECT_EQ(p.state, PointState::tracking) << k;
      }
      if (contrast(k) < 0.03) {
        EXPECT_EQ(p.state, PointState::lost) << "frame " << k << " point " << i;
      }
      if (k >= 15) {
        EXPECT_NE(p.state, PointState::lost) << "frame " << k << " point " << i;
      }
    }
    std::printf("  point %d: lost at frame %d, contrast %.3f\n", i, first_loss, contrast(first_loss));
  }
  EXPECT_LE(r.worst_measured_error(), 1.0);
}

// --- init ---------------------------------------------------------------------------------------

// refine = corner works on a crop around each seed; the oracle runs the paper's recipe on the
// whole frame with a disc mask: goodFeaturesToTrack (1 corner, quality 0.01, blockSize 3) within
// the seed radius, then cornerSubPix (11×11). They must agree to 1e-3 px, for seeds up to 7 px
// from strong corners, grey and BGR (seed_radius 10 as the paper, and the ambiguity test off:
// corner_ambiguity 1 refuses only an exact tie; TrackerSeed tests it).
TEST(TrackerInit, RefinesSeedsToTheStrongestCornerWithinTheRadius) {
  const cv::Mat photo = load("building.jpg");
  ASSERT_FALSE(photo.empty());
  const cv::Mat g = grey(photo);
  std::vector<cv::Point2f> c;
  cv::goodFeaturesToTrack(g, c, 40, 0.01, 25.0, cv::noArray(), 3);
  auto oracle = [&](const cv::Point2d& seed) {
    cv::Mat mask = cv::Mat::zeros(g.size(), CV_8U);
    for (int y = 0; y < g.rows; ++y)
      for (int x = 0; x < g.cols; ++x)
        if (std::hypot(x - seed.x, y - seed.y) <= 10.0) mask.at<uchar>(y, x) = 255;
    std::vector<cv::Point2f> q;
    cv::goodFeaturesToTrack(g, q, 1, 0.01, 1.0, mask, 3);
    if (q.empty()) return cv::Point2d(NAN, NAN);
    cv::cornerSubPix(g, q, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 0.001));
    return cv::Point2d(q[0]);
  };
  std::mt19937_64 rng(3);
  int checked = 0;
  for (size_t i = 0; i + 1 < c.size(); i += 2) {
    if (!inside(c[i], g.size(), 30) || !inside(c[i + 1], g.size(), 30)) continue;
    auto off = [&]() { return cv::Point2d(test::uniform(rng, -4.9, 4.9), test::uniform(rng, -4.9, 4.9)); };
    const cv::Point2d s0 = cv::Point2d(c[i]) + off(), s1 = cv::Point2d(c[i + 1]) + off();
    const cv::Point2d e0 = oracle(s0), e1 = oracle(s1);
    if (!(cv::norm(e0 - s0) <= 10.0 && cv::norm(e1 - s1) <= 10.0)) continue;  // sub-pixel step left the disc
    TrackerOptions o;
    o.refine = Refine::corner;
    o.seed_radius = 10;
    o.corner_ambiguity = 1.0;
    Tracker t(o);
    const TrackResult r = t.init(i % 4 ? photo : g, s0, s1);
    ASSERT_EQ(r.status, TrackStatus::ok);
    EXPECT_LE(cv::norm(r.points[0].position - e0), 1e-3) << i;
    EXPECT_LE(cv::norm(r.points[0].refine_offset - (e0 - s0)), 1e-3) << i;
    EXPECT_LE(cv::norm(r.points[1].position - e1), 1e-3) << i;
    EXPECT_EQ(r.points[0].state, PointState::tracking);
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

// A bright rectangle on a dark ground, blurred: its four corners are the only corners. The
// Shi–Tomasi maximum of the top-left one is the pixel (101, 81), 1.5 px inside the corner
// (99.5, 79.5) that cornerSubPix then finds. A seed 8 px from that maximum finds the corner; 13 px
// away (radius 10) it finds none — the disc holds only the tail of the response, no corner —
// and a radius of 15 finds it again.
TEST(TrackerInit, RespectsTheSeedRadius) {
  cv::Mat img(240, 320, CV_8UC1, cv::Scalar(20));
  cv::rectangle(img, cv::Rect(100, 80, 120, 90), cv::Scalar(230), cv::FILLED);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.0);
  std::vector<cv::Point2f> c;
  cv::goodFeaturesToTrack(img, c, 10, 0.01, 5.0, cv::noArray(), 3);
  ASSERT_EQ(c.size(), 4u);
  const cv::Point2d st(101, 81), tl(99.5, 79.5), br(219.5, 169.5);
  ASSERT_NE(std::find(c.begin(), c.end(), cv::Point2f(101, 81)), c.end());
  const double d = 8 / std::sqrt(2.0);
  TrackerOptions o;
  o.refine = Refine::corner;
  o.seed_radius = 10;
  Tracker t(o);
  TrackResult r = t.init(img, st + cv::Point2d(-d, -d), br + cv::Point2d(3, 4));
  ASSERT_EQ(r.status, TrackStatus::ok);
  EXPECT_LE(cv::norm(r.points[0].position - tl), 0.25);
  EXPECT_LE(cv::norm(r.points[1].position - br), 0.25);
  r = t.init(img, st + cv::Point2d(-13, 0), br);
  EXPECT_EQ(r.status, TrackStatus::no_corner_near_seed);
  EXPECT_EQ(r.points[0].cause, LossCause::no_corner);
  EXPECT_EQ(r.points[1].cause, LossCause::not_initialized);
  EXPECT_FALSE(t.initialized());
  o.seed_radius = 15;
  Tracker wide(o);
  r = wide.init(img, st + cv::Point2d(-13, 0), br);
  ASSERT_EQ(r.status, TrackStatus::ok);
  EXPECT_LE(cv::norm(r.points[0].position - tl), 0.25);
  // The Shi–Tomasi pixel on the disc's rim (10 px) but the corner it refines to 11.6 px away:
  // not within the radius.
  r = t.init(img, st + cv::Point2d(10, 0), br);
  EXPECT_EQ(r.status, TrackStatus::no_corner_near_seed);
  r = t.init(img, st + cv::Point2d(8, 0), br);
  EXPECT_EQ(r.status, TrackStatus::ok);
  // Both seeds at the same corner.
  r = t.init(img, st + cv::Point2d(3, 0), st + cv::Point2d(0, 3));
  EXPECT_EQ(r.status, TrackStatus::seeds_coincide);
}

// --- errors -------------------------------------------------------------------------------------

TEST(TrackerErrors, BadInputIsAStatusNotACrash) {
  const cv::Mat photo = load("graf1.png");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  const Sequence s = make_sequence(photo, size, 8, [&](int k) { return pose(Path{}, k, size, photo.size()); });
  std::mt19937_64 rng(17);
  const auto seeds = seed_pairs(s.frames[0], 1, margins(size, 110, 100), rng)[0];
  Tracker t;
  EXPECT_EQ(t.update(s.frames[1]).status, TrackStatus::not_initialized);
  EXPECT_EQ(t.init(cv::Mat(), seeds[0], seeds[1]).status, TrackStatus::empty_frame);
  EXPECT_EQ(t.init(s.frames[0], cv::Point2d(NAN, 3), seeds[1]).status, TrackStatus::bad_seed);
  EXPECT_EQ(t.init(s.frames[0], seeds[0], cv::Point2d(640, 10)).status, TrackStatus::bad_seed);
  EXPECT_EQ(t.init(s.frames[0], seeds[0], cv::Point2d(-0.5, 10)).status, TrackStatus::bad_seed);
  cv::Mat f16, f32, bgra, two(size, CV_8UC2, cv::Scalar::all(0));
  s.frames[0].convertTo(f16, CV_16UC3);
  s.frames[0].convertTo(f32, CV_32FC3);
  cv::cvtColor(s.frames[0], bgra, cv::COLOR_BGR2BGRA);
  for (const cv::Mat* m : {&f16, &f32, &bgra, &two})
    EXPECT_EQ(t.init(*m, seeds[0], seeds[1]).status, TrackStatus::bad_frame_type);
  EXPECT_FALSE(t.initialized());

  const TrackResult r0 = t.init(s.frames[0], seeds[0], seeds[1]);
  ASSERT_EQ(r0.status, TrackStatus::ok);
  const TrackResult r1 = t.update(s.frames[1]);
  ASSERT_EQ(r1.status, TrackStatus::ok);
  // Errors mid-track leave the track as it was and repeat the last points.
  cv::Mat smaller = s.frames[2](cv::Rect(0, 0, 639, 480)).clone(), bigger;
  cv::copyMakeBorder(s.frames[2], bigger, 0, 1, 0, 0, cv::BORDER_REPLICATE);
  for (const cv::Mat* m : {&smaller, &bigger}) {
    const TrackResult e = t.update(*m);
    EXPECT_EQ(e.status, TrackStatus::frame_size_changed);
    EXPECT_EQ(e.points[0].position, r1.points[0].position);
  }
  EXPECT_EQ(t.update(cv::Mat()).status, TrackStatus::empty_frame);
  EXPECT_EQ(t.update(f16).status, TrackStatus::bad_frame_type);
  EXPECT_EQ(t.update(cv::Mat(size, CV_32FC1, cv::Scalar(0))).status, TrackStatus::bad_frame_type);
  // ... and tracking goes on (frame 2 follows frame 1); grey frames are fine mid-track too.
  const TrackResult r2 = t.update(grey(s.frames[2]));
  ASSERT_EQ(r2.status, TrackStatus::ok);
  const cv::Point2d gt = apply(s.H[2] * s.H[0].inv(), r0.points[0].position);
  EXPECT_EQ(r2.points[0].state, PointState::tracking);
  EXPECT_LE(cv::norm(r2.points[0].position - gt), 0.3);
}

TEST(TrackerErrors, BadOptionsAreReported) {
  EXPECT_EQ(Tracker::validate(TrackerOptions{}), TrackStatus::ok);
  EXPECT_STREQ(Tracker::describe_options(TrackerOptions{}), "");
  std::vector<TrackerOptions> bad(22);
  bad[0].window = 20;
  bad[1].window = 3;
  bad[2].max_level = -1;
  bad[3].fb_threshold = 0;
  bad[4].max_motion = NAN;
  bad[5].template_size = 24;
  bad[6].reacquire_threshold = 1.5;
  bad[7].min_eigen = -1;
  bad[8].seed_radius = -1;
  bad[9].template_size = 61;  // more than the ROI keeps around the LK search at max_level 0:
  bad[9].max_level = 0;       // (21/2 + 2)·2⁰ = 12 < 61/2 + 1
  bad[10].affine_iterations = 0;
  bad[11].affine_iterations = 1 << 16;  // unbounded, this took seconds per frame (fuzz_tracker)
  bad[12].rekey_deformation = NAN;
  bad[13].rekey_deformation = -0.1;
  bad[14].refine = static_cast<Refine>(7);
  bad[15].corner_ambiguity = 0;
  bad[16].blob_max_radius = NAN;
  bad[17].blob_min_contrast = -1;
  bad[18].min_isotropy = 1.5;
  bad[19].suggest_radius = -1;
  bad[20].refine = Refine::blob;  // a blob window larger than the ROI keeps around the LK search
  bad[20].blob_max_radius = 50;
  bad[21].refine = Refine::blob;
  bad[21].max_level = 0;  // (21/2 + 2)·2⁰ = 12 < 1.5·12 + 7
  const cv::Mat img(100, 100, CV_8UC1, cv::Scalar(0));
  for (size_t i = 0; i < bad.size(); ++i) {
    EXPECT_EQ(Tracker::validate(bad[i]), TrackStatus::bad_options) << i;
    EXPECT_STRNE(Tracker::describe_options(bad[i]), "") << i;
    Tracker t(bad[i]);
    EXPECT_EQ(t.init(img, {50, 50}, {60, 60}).status, TrackStatus::bad_options) << i;
    EXPECT_EQ(t.update(img).status, TrackStatus::bad_options) << i;
  }
}

// --- equivalences -------------------------------------------------------------------------------

// BGR frames are converted ROI by ROI: the result equals tracking the grey frames exactly; a
// non-contiguous frame (a view into a larger image) equals its contiguous copy.
TEST(Tracker, BgrGreyAndViewsGiveIdenticalTracks) {
  const cv::Mat photo = load("graf1.png");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  const Sequence s = make_sequence(photo, size, 20, [&](int k) { return pose(Path{}, k, size, photo.size()); });
  std::mt19937_64 rng(23);
  const auto seeds = seed_pairs(s.frames[0], 1, margins(size, 110, 100), rng)[0];
  Tracker a, b, c;
  ASSERT_EQ(a.init(s.frames[0], seeds[0], seeds[1]).status, TrackStatus::ok);
  ASSERT_EQ(b.init(grey(s.frames[0]), seeds[0], seeds[1]).status, TrackStatus::ok);
  cv::Mat canvas(size.height + 20, size.width + 30, CV_8UC3, cv::Scalar::all(7));
  cv::Mat view = canvas(cv::Rect(13, 9, size.width, size.height));
  s.frames[0].copyTo(view);
  ASSERT_FALSE(view.isContinuous());
  ASSERT_EQ(c.init(view, seeds[0], seeds[1]).status, TrackStatus::ok);
  for (size_t k = 1; k < s.frames.size(); ++k) {
    s.frames[k].copyTo(view);
    const TrackResult ra = a.update(s.frames[k]), rb = b.update(grey(s.frames[k])), rc = c.update(view);
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(ra.points[i].state, PointState::tracking);
      EXPECT_EQ(ra.points[i].position, rb.points[i].position) << k;
      EXPECT_EQ(ra.points[i].position, rc.points[i].position) << k;
      EXPECT_EQ(ra.points[i].fb_error, rb.points[i].fb_error) << k;
    }
  }
}

// The same pixels on a 640×480 frame and pasted into a 3840×2160 frame (the rest of the big
// frame is more of the scene): identical tracks, offset — what the tracker does does not depend
// on the frame size (and neither does its cost: see bench/bench_tracker.cpp).
TEST(Tracker, ResultDoesNotDependOnTheFrameSize) {
  const cv::Mat photo = load("graf1.png");
  ASSERT_FALSE(photo.empty());
  const cv::Size small(640, 480), big(3840, 2160);
  const cv::Point off(1600, 900);
  const cv::Matx33d T(1, 0, off.x, 0, 1, off.y, 0, 0, 1);
  Path path;
  path.speed = 3;  // the points' ROIs (±68 px) stay inside the 640×480 pixels pasted into the big frame
  Sequence s = make_sequence(photo, small, 10, [&](int k) { return pose(path, k, small, photo.size()); });
  Sequence l;
  for (size_t k = 0; k < s.frames.size(); ++k) {
    s.frames[k] = grey(s.frames[k]);
    l.H.push_back(T * s.H[k]);
    l.frames.push_back(grey(render(photo, l.H.back(), big)));
    s.frames[k].copyTo(l.frames.back()(cv::Rect(off, small)));
  }
  std::mt19937_64 rng(29);
  const auto seeds = seed_pairs(s.frames[0], 1, margins(small, 130, 120), rng)[0];
  const TrackRun rs = track_sequence(s, seeds);
  const TrackRun rl = track_sequence(l, {seeds[0] + cv::Point2d(off), seeds[1] + cv::Point2d(off)});
  ASSERT_EQ(rs.res.size(), rl.res.size());
  for (size_t f = 0; f < rs.res.size(); ++f)
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(rl.res[f].points[i].state, PointState::tracking);
      EXPECT_NEAR(rl.res[f].points[i].position.x - off.x, rs.res[f].points[i].position.x, 1e-9);
      EXPECT_NEAR(rl.res[f].points[i].position.y - off.y, rs.res[f].points[i].position.y, 1e-9);
      EXPECT_LE(rl.error(f, i), 0.5);
    }
}

namespace {

/// Counts cv::Mat data allocations made through the default allocator while installed.
class CountingAllocator : public cv::MatAllocator {
 public:
  explicit CountingAllocator(cv::MatAllocator* base) : base_(base) {}
  cv::UMatData* allocate(int dims, const int* sizes, int type, void* data, size_t* step, cv::AccessFlag flags,
                         cv::UMatUsageFlags usage) const override {
    ++count;
    return base_->allocate(dims, sizes, type, data, step, flags, usage);
  }
  bool allocate(cv::UMatData* u, cv::AccessFlag flags, cv::UMatUsageFlags usage) const override {
    return base_->allocate(u, flags, usage);
  }
  void deallocate(cv::UMatData* u) const override { base_->deallocate(u); }
  mutable int count = 0;

 private:
  cv::MatAllocator* base_;
};

/// Installs an allocator as OpenCV's default and puts the previous one back (OpenCV 4.6's
/// setDefaultAllocator(nullptr) leaves no default at all).
class DefaultAllocatorScope {
 public:
  explicit DefaultAllocatorScope(cv::MatAllocator* a) : prev_(cv::Mat::getDefaultAllocator()) {
    cv::Mat::setDefaultAllocator(a);
  }
  ~DefaultAllocatorScope() { cv::Mat::setDefaultAllocator(prev_); }
  DefaultAllocatorScope(const DefaultAllocatorScope&) = delete;
  DefaultAllocatorScope& operator=(const DefaultAllocatorScope&) = delete;

 private:
  cv::MatAllocator* prev_;
};

}  // namespace

// Steady state: once the first update has run, update() allocates no cv::Mat memory (ROI
// buffers, pyramids, templates and key windows are reused), grey or BGR, through rotation and
// scale that make the key windows renew.
TEST(Tracker, SteadyStateUpdateAllocatesNoMatMemory) {
  const cv::Mat photo = load("graf1.png");
  ASSERT_FALSE(photo.empty());
  const cv::Size size(640, 480);
  Path path;
  path.rot = 0.15;
  const Sequence s = make_sequence(photo, size, 30, [&](int k) { return pose(path, k, size, photo.size()); });
  std::mt19937_64 rng(37);
  const auto seeds = seed_pairs(s.frames[0], 1, margins(size, 120, 110), rng)[0];
  for (bool colour : {true, false}) {
    Tracker t;
    ASSERT_EQ(t.init(colour ? s.frames[0] : grey(s.frames[0]), seeds[0], seeds[1]).status, TrackStatus::ok);
    ASSERT_TRUE(t.update(colour ? s.frames[1] : grey(s.frames[1])).both_measured());
    std::vector<cv::Mat> frames;
    for (size_t k = 2; k < s.frames.size(); ++k) frames.push_back(colour ? s.frames[k] : grey(s.frames[k]));
    CountingAllocator counting(cv::Mat::getDefaultAllocator());
    int tracked = 0;
    {
      const DefaultAllocatorScope scope(&counting);
      for (const cv::Mat& f : frames) {
        const TrackResult r = t.update(f);
        tracked += r.points[0].state == PointState::tracking && r.points[1].state == PointState::tracking;
      }
    }
    EXPECT_EQ(tracked, static_cast<int>(frames.size())) << (colour ? "BGR" : "grey");
    EXPECT_EQ(counting.count, 0) << (colour ? "BGR" : "grey");
  }
}

TEST(Tracker, NamesAreStable) {
  EXPECT_STREQ(to_string(TrackStatus::frame_size_changed), "frame_size_changed");
  EXPECT_STREQ(to_string(PointState::reacquired), "reacquired");
  EXPECT_STREQ(to_string(LossCause::fb_error), "fb_error");
  EXPECT_STRNE(describe(TrackStatus::no_corner_near_seed), "");
  EXPECT_STREQ(to_string(TrackStatus::untrackable_seed), "untrackable_seed");
  EXPECT_STREQ(to_string(TrackStatus::no_blob_at_seed), "no_blob_at_seed");
  EXPECT_STREQ(to_string(LossCause::edge), "edge");
  EXPECT_STREQ(to_string(LossCause::ambiguous_corner), "ambiguous_corner");
  EXPECT_STREQ(to_string(LossCause::no_blob), "no_blob");
  EXPECT_STREQ(to_string(Refine::blob), "blob");
  EXPECT_STRNE(describe(TrackStatus::untrackable_seed), "");
}
