// pad.hpp and markers.hpp's pad search: the pad's corners, the planar fit of every corner against
// cv::projectPoints (exact poses, seeded noise) and against cv::solvePnP (the same corners, no
// attitude), one marker against estimate_shape(), its statuses; find_pad() and PadTracker on the
// simulator's pad target (several markers on one cell grid) against the sim's truth; the
// Pipeline's pad mode (pipeline.hpp) on corners from cv::projectPoints and on the sim's frames.
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "cv_oracle.hpp"
#include "eigen_gtest.hpp"
#include "relalt/markers.hpp"
#include "relalt/pad.hpp"
#include "relalt/pipeline.hpp"
#include "relalt/shape.hpp"
#include "relalt/sim.hpp"
#include "sim_telemetry.hpp"

using namespace relalt;

namespace {

const double kPi = 3.14159265358979323846;

/// A big marker for far away and two small ones beside it, turned.
MarkerPad test_pad() {
  MarkerPad p;
  p.n_markers = 3;
  p.markers[0] = {0, 0.8, 0.0, 0.7, 0.0};
  p.markers[1] = {5, 0.15, 0.15, -0.2, 0.5 * kPi};
  p.markers[2] = {9, 0.15, -0.2, -0.1, 0.3};
  return p;
}

struct Pose {
  Mat3 C_cv;
  Vec3 p_c;
  double pad_yaw;
  Vec3 pad_origin;
};

/// A camera within `tilt` of nadir, any heading, h above a pad turned by pad_yaw at a random place.
Pose random_pose(std::mt19937_64& rng, double h, double tilt) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double t = tilt * std::abs(u(rng)), az = kPi * u(rng), heading = kPi * u(rng);
  const Vec3 z(std::sin(t) * std::cos(az), std::sin(t) * std::sin(az), std::cos(t));
  Vec3 x = z.cross(Vec3(std::cos(heading), std::sin(heading), 0.3)).normalized();
  Pose p;
  p.C_cv.row(0) = x.transpose();
  p.C_cv.row(1) = z.cross(x).transpose();
  p.C_cv.row(2) = z.transpose();
  p.pad_yaw = kPi * u(rng);
  p.pad_origin = Vec3(3.0 * u(rng), 3.0 * u(rng), 0.5);
  // The camera looks at the pad's origin: along the axis, h above the plane.
  p.p_c = p.pad_origin - (h / z.z()) * z;
  return p;
}

Vec3 pad_to_ned(const Pose& p, const Vec2& xy) {
  const double c = std::cos(p.pad_yaw), s = std::sin(p.pad_yaw);
  return p.pad_origin + Vec3(c * xy.x() - s * xy.y(), s * xy.x() + c * xy.y(), 0.0);
}

Intrinsics camera() {
  Intrinsics K;
  K.fx = 900.0, K.fy = 905.0, K.cx = 639.5, K.cy = 359.5;
  K.distortion = {-0.12, 0.05, 0.0005, -0.0003, 0.0};
  return K;
}

}  // namespace

TEST(Pad, CornersFollowThePadFrame) {
  MarkerPad p;
  p.n_markers = 1;
  p.markers[0] = {3, 0.4, 1.0, 2.0, 0.0};
  // yaw 0: the print's top towards +x, its right towards +y; clockwise from the top-left seen from above.
  EXPECT_EIGEN_NEAR(p.corner(0, 0), Vec2(1.2, 1.8), 1e-15);
  EXPECT_EIGEN_NEAR(p.corner(0, 1), Vec2(1.2, 2.2), 1e-15);
  EXPECT_EIGEN_NEAR(p.corner(0, 2), Vec2(0.8, 2.2), 1e-15);
  EXPECT_EIGEN_NEAR(p.corner(0, 3), Vec2(0.8, 1.8), 1e-15);
  // A quarter turn (x towards y): the top-left corner goes to where the top-right was... about the centre.
  p.markers[0].yaw = 0.5 * kPi;
  EXPECT_EIGEN_NEAR(p.corner(0, 0), Vec2(1.2, 2.2), 1e-12);
  EXPECT_EIGEN_NEAR(p.corner(0, 3), Vec2(1.2, 1.8), 1e-12);
  EXPECT_FALSE(p.corner(1, 0).allFinite());
  EXPECT_EQ(p.index_of(3), 0);
  EXPECT_EQ(p.index_of(4), -1);
  EXPECT_EQ(check_pad(p), Status::ok);
  MarkerPad bad = test_pad();
  bad.markers[2].id = 5;
  EXPECT_EQ(check_pad(bad), Status::bad_shape);
  bad = test_pad();
  bad.markers[1].side = 0.0;
  EXPECT_EQ(check_pad(bad), Status::bad_length);
  bad.n_markers = 0;
  EXPECT_EQ(check_pad(bad), Status::too_few_points);
  bad = test_pad();
  bad.markers[0].x = std::nan("");
  EXPECT_EQ(check_pad(bad), Status::non_finite_input);
}

TEST(Pad, ExactCornersGiveTheExactPose) {
  // cv::projectPoints of the pad's corners (with distortion) at seeded poses: h, the pad's yaw and
  // origin come back exactly, with any subset of the markers.
  const MarkerPad pad = test_pad();
  const Intrinsics K = camera();
  std::mt19937_64 rng(23);
  int checked = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const double h = 2.0 + 25.0 * trial / 60.0;
    const Pose p = random_pose(rng, h, 0.6);
    PadCorners c;
    for (int m = 0; m < pad.n_markers; ++m) {
      c.found[std::size_t(m)] = (trial + m) % 3 != 0 || m == 0;
      for (int k = 0; k < 4; ++k)
        c.corners[std::size_t(m)][std::size_t(k)] = test::cv_project(K, p.C_cv, p.p_c, pad_to_ned(p, pad.corner(m, k)));
    }
    const PadEstimate e = estimate_pad(pad, c, K, p.C_cv, p.p_c);
    ASSERT_EQ(e.fit.status, Status::ok) << trial;
    const double h_true = p.pad_origin.z() - p.p_c.z();
    EXPECT_NEAR(e.fit.altitude, h_true, 1e-9 * h_true) << trial;
    EXPECT_NEAR(std::remainder(e.fit.yaw - p.pad_yaw, 2 * kPi), 0.0, 1e-9) << trial;
    EXPECT_EIGEN_NEAR(e.fit.origin_ned, p.pad_origin, 1e-8 * h_true);
    EXPECT_LT(e.fit.rms_residual, 1e-9 * h_true);
    int used = 0;
    for (int m = 0; m < pad.n_markers; ++m) used += c.found[std::size_t(m)];
    EXPECT_EQ(e.n_markers_used, used);
    EXPECT_EQ(e.fit.n_points, 4 * used);
    ++checked;
  }
  EXPECT_EQ(checked, 60);
}

TEST(Pad, NoisyCornersAgreeWithTheirSigmaAndBeatPnP) {
  // 1 px... 0.3 px noise on every corner, 0.2° attitude noise: the error of h over seeded trials
  // matches σ_h (the fit's first-order σ), χ² averages its dof, and the fit (exact attitude but
  // for its noise) is closer to the truth than cv::solvePnP on the same corners (no attitude).
  const MarkerPad pad = test_pad();
  Intrinsics K = camera();
  K.distortion = {0, 0, 0, 0, 0};
  std::mt19937_64 rng(5);
  std::normal_distribution<double> px(0.0, 0.3), att(0.0, 0.2 * kPi / 180.0);
  PlanarFitOptions o;
  o.pixel_sigma = 0.3;
  o.attitude_cov = Mat3::Identity() * std::pow(0.2 * kPi / 180.0, 2);
  double z2 = 0.0, chi2 = 0.0, e_fit = 0.0, e_pnp = 0.0;
  const int n = 400;
  for (int trial = 0; trial < n; ++trial) {
    const Pose p = random_pose(rng, 8.0, 0.5);
    PadCorners c;
    std::vector<cv::Point3f> obj;
    std::vector<cv::Point2f> img;
    for (int m = 0; m < pad.n_markers; ++m) {
      c.found[std::size_t(m)] = true;
      for (int k = 0; k < 4; ++k) {
        const Vec2 uv = test::cv_project(K, p.C_cv, p.p_c, pad_to_ned(p, pad.corner(m, k))) + Vec2(px(rng), px(rng));
        c.corners[std::size_t(m)][std::size_t(k)] = uv;
        const Vec2 xy = pad.corner(m, k);
        obj.emplace_back(float(xy.x()), float(xy.y()), 0.0f);
        img.emplace_back(float(uv.x()), float(uv.y()));
      }
    }
    // The telemetry's attitude: the truth turned by a small random rotation.
    const Vec3 d(att(rng), att(rng), att(rng));
    const Mat3 C_told = p.C_cv * Eigen::AngleAxisd(d.norm(), d.norm() > 0 ? Vec3(d.normalized()) : Vec3::UnitX()).toRotationMatrix();
    const PadEstimate e = estimate_pad(pad, c, K, C_told, p.p_c, Vec3::UnitZ(), o);
    ASSERT_EQ(e.fit.status, Status::ok);
    const double h = p.pad_origin.z() - p.p_c.z();
    z2 += std::pow((e.fit.altitude - h) / e.fit.altitude_sigma, 2);
    chi2 += e.fit.chi2;
    EXPECT_EQ(e.fit.dof, 2 * 12 - 4);
    e_fit += std::abs(e.fit.altitude - h);
    // PnP: the pad's pose in the camera; h = the camera's distance to the pad's plane.
    const cv::Matx33d A(K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
    cv::Vec3d rvec, tvec;
    ASSERT_TRUE(cv::solvePnP(obj, img, A, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE));
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    const cv::Vec3d normal(R(0, 2), R(1, 2), R(2, 2));  // pad z in camera axes
    e_pnp += std::abs(std::abs(normal.dot(tvec)) - h);
  }
  const double rms_z = std::sqrt(z2 / n);
  std::printf("[pad] h 8 m, 3 markers (12 corners), 0.3 px, 0.2 deg: |err| fit %.4f m, PnP %.4f m; "
              "rms(err/sigma) %.2f; mean chi2 %.1f (dof 20)\n", e_fit / n, e_pnp / n, rms_z, chi2 / n);
  EXPECT_GT(rms_z, 0.8);
  EXPECT_LT(rms_z, 1.25);
  EXPECT_NEAR(chi2 / n, 20.0, 2.0);
  EXPECT_LT(e_fit, e_pnp);
}

TEST(Pad, OneMarkerIsTheKnownShapeFit) {
  // A pad of one square marker: the same h as estimate_shape() on its corners, within a small
  // fraction of σ_h (both are least squares of the same model; exact without noise).
  MarkerPad pad;
  pad.n_markers = 1;
  pad.markers[0] = {1, 0.5, 0.0, 0.0, 0.0};
  const Intrinsics K = camera();
  std::mt19937_64 rng(8);
  std::normal_distribution<double> px(0.0, 0.2);
  const KnownShape square = KnownShape::square(0.5);
  for (int trial = 0; trial < 40; ++trial) {
    const Pose p = random_pose(rng, 3.0 + trial * 0.5, 0.5);
    PadCorners c;
    c.found[0] = true;
    std::array<Vec2, 4> uv;
    for (int k = 0; k < 4; ++k) {
      uv[std::size_t(k)] = test::cv_project(K, p.C_cv, p.p_c, pad_to_ned(p, pad.corner(0, k))) +
                           (trial % 2 ? Vec2(px(rng), px(rng)) : Vec2::Zero());
      c.corners[0][std::size_t(k)] = uv[std::size_t(k)];
    }
    PlanarFitOptions o;
    o.pixel_sigma = 0.2;
    const PadEstimate e = estimate_pad(pad, c, K, p.C_cv, p.p_c, Vec3::UnitZ(), o);
    const ShapeEstimate s = estimate_shape(uv.data(), 4, K, p.C_cv, square, p.p_c);
    ASSERT_EQ(e.fit.status, Status::ok);
    ASSERT_EQ(s.status, Status::ok);
    if (trial % 2 == 0) {
      EXPECT_NEAR(e.fit.altitude, s.altitude, 1e-9 * s.altitude);
    } else {
      EXPECT_NEAR(e.fit.altitude, s.altitude, 0.5 * e.fit.altitude_sigma) << trial;
    }
  }
}

TEST(Pad, AMirroredOrMisnumberedPadFailsTheTest) {
  // Corners of a marker fed in the wrong order (its corner 0 ↔ 1: a mirror) or a marker placed
  // elsewhere than the pad says: χ² far beyond its dof, and the gate says so.
  const MarkerPad pad = test_pad();
  const Intrinsics K = camera();
  std::mt19937_64 rng(3);
  const Pose p = random_pose(rng, 6.0, 0.3);
  PadCorners c;
  for (int m = 0; m < pad.n_markers; ++m) {
    c.found[std::size_t(m)] = true;
    for (int k = 0; k < 4; ++k)
      c.corners[std::size_t(m)][std::size_t(k)] = test::cv_project(K, p.C_cv, p.p_c, pad_to_ned(p, pad.corner(m, k)));
  }
  PlanarFitOptions o;
  o.pixel_sigma = 0.3;
  o.min_p_value = 1e-3;
  EXPECT_EQ(estimate_pad(pad, c, K, p.C_cv, p.p_c, Vec3::UnitZ(), o).fit.status, Status::ok);
  PadCorners swapped = c;
  std::swap(swapped.corners[1][0], swapped.corners[1][1]);
  const PadEstimate bad = estimate_pad(pad, swapped, K, p.C_cv, p.p_c, Vec3::UnitZ(), o);
  EXPECT_EQ(bad.fit.status, Status::inconsistent_shape);
  EXPECT_GT(bad.fit.chi2, 100.0);
  MarkerPad moved = pad;
  moved.markers[2].x += 0.05;
  EXPECT_EQ(estimate_pad(moved, c, K, p.C_cv, p.p_c, Vec3::UnitZ(), o).fit.status, Status::inconsistent_shape);
}

TEST(Pad, StatusesNameTheCause) {
  const MarkerPad pad = test_pad();
  const Intrinsics K = camera();
  std::mt19937_64 rng(4);
  const Pose p = random_pose(rng, 5.0, 0.2);
  PadCorners none;
  EXPECT_EQ(estimate_pad(pad, none, K, p.C_cv, p.p_c).fit.status, Status::too_few_points);
  std::array<Vec2, 2> uv{Vec2(600, 300), Vec2(700, 320)}, xy{Vec2(0, 0), Vec2(0, 0)};
  EXPECT_EQ(estimate_planar(uv.data(), xy.data(), 2, K, p.C_cv).status, Status::degenerate_shape);
  EXPECT_EQ(estimate_planar(uv.data(), xy.data(), 1, K, p.C_cv).status, Status::too_few_points);
  EXPECT_EQ(estimate_planar(uv.data(), xy.data(), kMaxPadPoints + 1, K, p.C_cv).status, Status::too_few_points);
  xy[1] = Vec2(1, 0);
  PlanarFitOptions o;
  o.pixel_sigma = -1.0;
  EXPECT_EQ(estimate_planar(uv.data(), xy.data(), 2, K, p.C_cv, Vec3::Zero(), Vec3::UnitZ(), o).status,
            Status::bad_covariance);
  // A camera looking at the horizon: its rays do not meet the ground.
  Mat3 horizon;
  horizon << 0, 1, 0, 0, 0, 1, 1, 0, 0;  // optical axis north, level
  EXPECT_EQ(estimate_planar(uv.data(), xy.data(), 2, K, horizon).status, Status::ray_above_horizon);
  uv[0].x() = std::nan("");
  EXPECT_EQ(estimate_planar(uv.data(), xy.data(), 2, K, p.C_cv).status, Status::non_finite_input);
  uv[0].x() = 600;
  EXPECT_EQ(estimate_planar(uv.data(), xy.data(), 2, K, 2.0 * p.C_cv).status, Status::bad_rotation);
  // Two points: exact (4 equations, 4 unknowns), no test.
  const PlanarFit two = estimate_planar(uv.data(), xy.data(), 2, K, p.C_cv);
  EXPECT_EQ(two.status, Status::ok);
  EXPECT_EQ(two.dof, 0);
  EXPECT_EQ(two.p_value, 1.0);
}

namespace {

/// A pad on one grid of `n` cells a side (the simulator's marker target takes any bitmap): a big
/// apriltag_36h11 marker (id 0) of 4 cells per bit and three small ones (ids 5, 9, 11) of 1 cell
/// per bit, on white. The MarkerPad of the same layout, with the pad's origin at the grid's
/// centre: bitmap point (column u, row v) [cells] is pad (x, y) = ((n/2 − v)·c, (u − n/2)·c).
struct SimPad {
  cv::Mat bits;
  MarkerPad pad;
  int n = 50;
};

SimPad sim_pad(double side) {
  SimPad s;
  s.bits = cv::Mat(s.n, s.n, CV_8U, cv::Scalar(1));
  const double c = side / s.n;
  struct Place { int id, scale, row, col; };
  const Place places[] = {{0, 4, 4, 4}, {5, 1, 40, 6}, {9, 1, 40, 22}, {11, 1, 14, 40}};
  for (const Place& p : places) {
    cv::Mat m, big;
    EXPECT_EQ(marker_bitmap("apriltag_36h11", p.id, m), Status::ok);
    cv::resize(m, big, cv::Size(), p.scale, p.scale, cv::INTER_NEAREST);
    big.copyTo(s.bits(cv::Rect(p.col, p.row, big.cols, big.rows)));
    const double k = big.rows;
    s.pad.markers[std::size_t(s.pad.n_markers++)] =
        PadMarker{p.id, k * c, (0.5 * s.n - (p.row + 0.5 * k)) * c, ((p.col + 0.5 * k) - 0.5 * s.n) * c, 0.0};
  }
  return s;
}

/// paper-stationary (`frames`, `seed`) over the pad, a small procedural ground (it builds in
/// milliseconds).
sim::Scenario sim_pad_scenario(const SimPad& sp, double side, int frames, int seed) {
  sim::Scenario sc = sim::scenario("paper-stationary", frames, seed);
  sc.ground.tile = 512;
  sim::set_marker_target(sc, sp.bits, side);
  return sc;
}

/// The sim's truth pixels of every pad corner: the bitmap's corners (Truth::corners_ned) give the
/// plane's affine map of cells; cv::projectPoints of each corner.
std::array<std::array<Vec2, 4>, kMaxPadMarkers> truth_corners(const sim::Scenario& sc, const sim::Truth& t,
                                                              const SimPad& s, double side) {
  std::array<std::array<Vec2, 4>, kMaxPadMarkers> out{};
  const Vec3 tl = t.corners_ned.row(0).transpose(), tr = t.corners_ned.row(1).transpose(),
             bl = t.corners_ned.row(3).transpose();
  const double c = side / s.n;
  for (int m = 0; m < s.pad.n_markers; ++m)
    for (int k = 0; k < 4; ++k) {
      const Vec2 xy = s.pad.corner(m, k);
      const double u = xy.y() / c + 0.5 * s.n, v = 0.5 * s.n - xy.x() / c;
      const Vec3 X = tl + (u / s.n) * (tr - tl) + (v / s.n) * (bl - tl);
      out[std::size_t(m)][std::size_t(k)] = test::cv_project(sc.camera.intrinsics, t.C_cv, t.camera_ned, X);
    }
  return out;
}

}  // namespace

TEST(PadSim, TheSimsPadIsFoundAtItsTruthCornersAndGivesItsAltitude) {
  // paper-stationary (hand-held 1.0–1.6 m, blur 0.7 px, noise σ 2) over a 0.6 m pad of four
  // markers (0.38 m and three of 0.096 m: ~150 and ~40 px): every marker found, its corners at
  // the sim's truth, h from all 16 corners at the truth within its σ.
  const double side = 0.6;
  const SimPad sp = sim_pad(side);
  const sim::Scenario sc = sim_pad_scenario(sp, side, 12, 2);
  const sim::Simulator s(sc);
  PadTracker tracker("apriltag_36h11", sp.pad);
  double sum = 0.0, worst = 0.0, z2 = 0.0;
  int n = 0, frames = 0;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Frame f = s.render(k);
    if (!f.truth.corners_visible) continue;
    const PadFind found = tracker.find(f.image);
    ASSERT_EQ(found.status, Status::ok) << k << ": " << found.message;
    const auto truth = truth_corners(sc, f.truth, sp, side);
    for (int m = 0; m < sp.pad.n_markers; ++m) {
      ASSERT_TRUE(found.corners.found[std::size_t(m)]) << "frame " << k << " marker " << m;
      for (int c = 0; c < 4; ++c) {
        const double e = (found.corners.corners[std::size_t(m)][std::size_t(c)] - truth[std::size_t(m)][std::size_t(c)]).norm();
        sum += e, worst = std::max(worst, e), ++n;
      }
    }
    if (k > 0) {
      for (int m = 0; m < sp.pad.n_markers; ++m) EXPECT_EQ(found.search[std::size_t(m)], MarkerSearch::window) << k;
    }
    PlanarFitOptions o;
    o.pixel_sigma = 0.15;
    const PadEstimate e = estimate_pad(sp.pad, found.corners, sc.camera.intrinsics, f.truth.C_cv, f.truth.camera_ned,
                                       Vec3::UnitZ(), o);
    ASSERT_EQ(e.fit.status, Status::ok);
    EXPECT_EQ(e.n_markers_used, 4);
    z2 += std::pow((e.fit.altitude - f.truth.altitude) / e.fit.altitude_sigma, 2);
    ++frames;
  }
  std::printf("[pad] sim paper-stationary, 4-marker pad: %d frames, corner error mean %.3f max %.3f px; "
              "rms(h error / sigma_h) %.2f\n", frames, sum / n, worst, std::sqrt(z2 / frames));
  EXPECT_GE(frames, 8);
  EXPECT_LT(sum / n, 0.2);
  EXPECT_LT(worst, 0.6);
  EXPECT_LT(std::sqrt(z2 / frames), 3.0);
}

TEST(PadSim, AMarkerEnteringTheViewIsFoundInThatFrame) {
  // The pad's homography from the markers in view predicts one that enters: a frame where only
  // the big marker is predicted (the others' prediction withheld) still finds every marker.
  const double side = 0.6;
  const SimPad sp = sim_pad(side);
  const sim::Scenario sc = sim_pad_scenario(sp, side, 2, 2);
  const sim::Simulator s(sc);
  const sim::Frame f = s.render(0);
  const auto truth = truth_corners(sc, f.truth, sp, side);
  std::array<Vec2, kMaxPadPoints> pred;
  pred.fill(Vec2::Constant(std::nan("")));
  for (int c = 0; c < 4; ++c) pred[std::size_t(c)] = truth[0][std::size_t(c)] + Vec2(1.5, -1.0);
  const PadFind found = find_pad(f.image, "apriltag_36h11", sp.pad, pred.data());
  ASSERT_EQ(found.status, Status::ok) << found.message;
  EXPECT_EQ(found.n_found, 4);
  for (int m = 0; m < 4; ++m) {
    EXPECT_EQ(found.search[std::size_t(m)], MarkerSearch::window) << m;
    for (int c = 0; c < 4; ++c)
      EXPECT_LT((found.projected[std::size_t(m)][std::size_t(c)] - truth[std::size_t(m)][std::size_t(c)]).norm(), 1.0);
  }
  // Nothing in the frame: marker_not_found, and the message says so.
  const PadFind empty = find_pad(cv::Mat(480, 640, CV_8U, cv::Scalar(128)), "apriltag_36h11", sp.pad, nullptr);
  EXPECT_EQ(empty.status, Status::marker_not_found);
  EXPECT_FALSE(empty.message.empty());
  EXPECT_EQ(find_pad(f.image, "no_such_dictionary", sp.pad, nullptr).status, Status::unknown_dictionary);
  EXPECT_THROW(PadTracker("apriltag_36h11", MarkerPad{}), std::invalid_argument);
}

namespace {

/// 10 s of a still camera's telemetry (4 samples a second, within the buffer's max_gap).
void add_still_telemetry(Pipeline& pipe, double h_cam) {
  for (int i = 0; i <= 40; ++i)
    EXPECT_EQ(pipe.add_telemetry(TelemetrySample::from_euler(0.25 * i, 0.05, -0.035, 0.4, 0.0, kPi / 2,
                                                               Vec3(1.0, -2.0, -h_cam), 80.0 + h_cam)),
              Status::ok);
}

/// A pad pipeline on a still camera (telemetry constant, so exact at any time): roll 3°, pitch
/// −2°, yaw 0.4, nadir gimbal, at (1, −2) m, h_cam m above the datum's NED origin.
struct StillPad {
  MarkerPad pad = test_pad();
  Intrinsics K = camera();
  Pose pose;
  Pipeline pipe;
  PipelineResult first;  ///< a frame without a marker: the pipeline's own pose of the camera
  explicit StillPad(double h_cam, PipelineOptions o = {})
      : pipe(K, pad, o) {
    add_still_telemetry(pipe, h_cam);
    first = pipe.process_pad(0.0, PadCorners{});
    pose.C_cv = first.C_cv;
    pose.p_c = first.camera_ned;
    pose.pad_yaw = 0.7;
    pose.pad_origin = Vec3(1.3, -1.8, 0.0);
  }
  /// cv::projectPoints of the markers in `found` (bit m: marker m), exact.
  PadCorners corners(std::uint32_t found) const {
    PadCorners c;
    for (int m = 0; m < pad.n_markers; ++m) {
      c.found[std::size_t(m)] = (found >> m) & 1U;
      for (int k = 0; c.found[std::size_t(m)] && k < 4; ++k)
        c.corners[std::size_t(m)][std::size_t(k)] = test::cv_project(K, pose.C_cv, pose.p_c, pad_to_ned(pose, pad.corner(m, k)));
    }
    return c;
  }
};

}  // namespace

TEST(PadPipeline, ExactCornersGiveTheTruthWhateverMarkersAreFound) {
  // The pad's corners projected by cv::projectPoints from the camera the telemetry gives: h, the
  // origin (the filter's target) and the pad's heading exact with any subset of the markers, the
  // frames' marker sets as given; a frame with none is not_detected and only predicts the filter.
  PipelineOptions o;
  o.noise.pixel = 0.3;
  o.noise.position = 0.2;
  StillPad sp(12.0, o);
  EXPECT_EQ(sp.first.status, PipelineStatus::not_detected);
  EXPECT_TRUE(std::isnan(sp.first.altitude));
  const double h_true = sp.pose.pad_origin.z() - sp.pose.p_c.z();
  ASSERT_NEAR(h_true, 12.0, 1e-12);
  const std::uint32_t sets[] = {0b111, 0b001, 0b110, 0b010, 0b100, 0b011, 0b000, 0b101};
  for (int k = 0; k < 16; ++k) {
    const std::uint32_t set = sets[k % 8];
    const PipelineResult r = sp.pipe.process_pad(0.1 * (k + 1), sp.corners(set));
    EXPECT_EQ(r.n_pad_markers, 3);
    EXPECT_EQ(r.markers_found, set) << k;
    if (set == 0) {
      EXPECT_EQ(r.status, PipelineStatus::not_detected) << k;
      EXPECT_TRUE(std::isnan(r.altitude));
      EXPECT_TRUE(r.filter_valid);  // predicted
      continue;
    }
    ASSERT_EQ(r.status, PipelineStatus::ok) << k << " " << describe(r.estimate_status);
    EXPECT_EQ(r.markers_used, set);
    EXPECT_EQ(r.n_points, 4 * r.n_markers_used);
    EXPECT_NEAR(r.altitude, h_true, 1e-9 * h_true) << k;
    EXPECT_EIGEN_NEAR(r.centroid_ned, sp.pose.pad_origin, 1e-8 * h_true);
    EXPECT_NEAR(std::remainder(r.pad_yaw - sp.pose.pad_yaw, 2 * kPi), 0.0, 1e-9);
    EXPECT_NEAR(r.ground_raw, 80.0, 1e-8);
    EXPECT_GT(r.altitude_sigma, 0.0);
    // The origin's covariance holds the camera's position error at least.
    EXPECT_GE(r.centroid_cov(0, 0), 0.04 - 1e-12);
    EXPECT_EIGEN_NEAR(r.position_ned, sp.pose.pad_origin, 1e-6);
    // The first corners as the known-shape points (what an overlay draws), in pad order.
    const int m0 = set & 1U ? 0 : set & 2U ? 1 : 2;
    EXPECT_EQ(r.shape_points[0].position.x, r.pad_corners.corners[std::size_t(m0)][0].x());
  }
}

TEST(PadPipeline, NoisyCornersAgreeWithSigmaAndTheGate) {
  // Seeded pixel noise at the σ the pipeline is told: (h − h_true)/σ_h has rms ≈ 1 (the attitude
  // is exact here), the p-values pass the 1e-3 gate on about all frames; the same corners of a
  // pad whose small marker is misplaced by 5 cm are inconsistent and feed nothing.
  PipelineOptions o;
  o.noise.pixel = 0.3;
  StillPad sp(6.0, o);
  const double h_true = sp.pose.pad_origin.z() - sp.pose.p_c.z();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> px(0.0, 0.3);
  double z2 = 0.0;
  int ok = 0, n = 200;
  for (int k = 0; k < n; ++k) {
    PadCorners c = sp.corners(0b111);
    for (auto& m : c.corners)
      for (auto& q : m) q += Vec2(px(rng), px(rng));
    const PipelineResult r = sp.pipe.process_pad(0.01 * (k + 1), c);
    if (r.status != PipelineStatus::ok) continue;
    ++ok;
    z2 += std::pow((r.altitude - h_true) / r.altitude_sigma, 2);
  }
  std::printf("[pad pipeline] %d/%d frames ok, rms(err/sigma_h) %.2f\n", ok, n, std::sqrt(z2 / ok));
  EXPECT_GE(ok, n - 3);
  EXPECT_GT(std::sqrt(z2 / ok), 0.7);
  EXPECT_LT(std::sqrt(z2 / ok), 1.4);
  MarkerPad moved = sp.pad;
  moved.markers[2].x += 0.05;
  Pipeline wrong(sp.K, moved, o);
  add_still_telemetry(wrong, 6.0);
  const PipelineResult bad = wrong.process_pad(1.0, sp.corners(0b111));
  EXPECT_EQ(bad.status, PipelineStatus::inconsistent);
  EXPECT_LT(bad.p_value, 1e-3);
  EXPECT_TRUE(std::isnan(bad.altitude));
  EXPECT_FALSE(bad.filter_valid);
}

TEST(PadPipeline, BadInputIsAStatusNotACrash) {
  EXPECT_THROW(Pipeline(camera(), MarkerPad{}, PipelineOptions{}), std::invalid_argument);
  MarkerPad dup = test_pad();
  dup.markers[1].id = dup.markers[0].id;
  EXPECT_THROW(Pipeline(camera(), dup, PipelineOptions{}), std::invalid_argument);
  StillPad sp(8.0);
  const cv::Mat grey(480, 640, CV_8U, cv::Scalar(128));
  // No detector yet: start_detect cannot; process before a start; seeds are not for a pad.
  EXPECT_EQ(sp.pipe.start_detect(1.0, grey).status, PipelineStatus::bad_input);
  Pipeline fresh(sp.K, sp.pad);
  EXPECT_EQ(fresh.process(1.0, grey).status, PipelineStatus::not_started);
  EXPECT_EQ(fresh.start(1.0, grey, cv::Point2d(1, 1), cv::Point2d(5, 5)).status, PipelineStatus::bad_input);
  EXPECT_EQ(fresh.process_points(1.0, Vec2(1, 1), Vec2(5, 5)).status, PipelineStatus::bad_input);
  // Corners: a found marker with a NaN corner, a NaN time, a time going back.
  PadCorners c = sp.corners(0b011);
  c.corners[1][2].x() = std::nan("");
  EXPECT_EQ(sp.pipe.process_pad(1.0, c).status, PipelineStatus::bad_input);
  EXPECT_EQ(sp.pipe.process_pad(std::nan(""), sp.corners(0b001)).status, PipelineStatus::bad_input);
  ASSERT_EQ(sp.pipe.process_pad(2.0, sp.corners(0b001)).status, PipelineStatus::ok);
  EXPECT_EQ(sp.pipe.process_pad(1.5, sp.corners(0b001)).status, PipelineStatus::bad_input);
  // The detector: an empty frame is bad input, a frame without the pad not_detected (not started:
  // it stays so; started: the filter predicts).
  sp.pipe.set_pad_detector(pad_detector("apriltag_36h11", sp.pad));
  EXPECT_EQ(sp.pipe.start_detect(3.0, cv::Mat()).status, PipelineStatus::bad_input);
  const PipelineResult none = sp.pipe.start_detect(3.0, grey);
  EXPECT_EQ(none.status, PipelineStatus::not_detected);
  EXPECT_EQ(none.detect_status, Status::marker_not_found);
  EXPECT_FALSE(sp.pipe.started());
  EXPECT_THROW(pad_detector("no_such_dictionary", sp.pad), std::invalid_argument);
  // A detector that throws: not found.
  Pipeline throws(sp.K, sp.pad);
  throws.set_pad_detector([](const cv::Mat&, PadCorners&) -> Status { throw std::runtime_error("x"); });
  EXPECT_EQ(throws.start_detect(1.0, grey).status, PipelineStatus::not_detected);
}

TEST(PadPipeline, TheSimsPadFoundInEveryFrameGivesItsAltitude) {
  // paper-stationary over the sim's 0.6 m pad of four markers, found by pad_detector() in every
  // frame, the sim's noisy telemetry: every frame with the pad in view ok with all four markers,
  // h within 3 % (and 4 σ_h) of the truth, the origin (the grid's centre) within 4 σ.
  const double side = 0.6;
  const SimPad sp = sim_pad(side);
  const sim::Scenario sc = sim_pad_scenario(sp, side, 12, 2);
  const sim::Simulator s(sc);
  Pipeline pipe(sc.camera.intrinsics, sp.pad, test::sim_pipeline_options(sc, 0.3, 1e-3));
  pipe.set_pad_detector(pad_detector("apriltag_36h11", sp.pad));
  int ok = 0, visible = 0;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Frame f = s.render(k);
    for (const auto& ts : f.telemetry) ASSERT_EQ(pipe.add_telemetry(test::to_sample(ts)), Status::ok);
    const PipelineResult r = pipe.started() ? pipe.process(f.stamp, f.image) : pipe.start_detect(f.stamp, f.image);
    if (!f.truth.corners_visible) continue;
    ++visible;
    if (r.status != PipelineStatus::ok) {
      ADD_FAILURE() << k << ": " << to_string(r.status) << " " << describe(r.estimate_status);
      continue;
    }
    ++ok;
    EXPECT_EQ(r.markers_used, 0b1111U) << k;
    EXPECT_EQ(r.n_points, 16);
    const double err = r.altitude - f.truth.altitude;
    EXPECT_LT(std::abs(err), 0.03 * f.truth.altitude) << k;
    EXPECT_LT(std::abs(err), 4 * r.altitude_sigma) << k;
    const Vec3 origin = 0.5 * (f.truth.corners_ned.row(1) + f.truth.corners_ned.row(3)).transpose();
    for (int j = 0; j < 2; ++j)
      EXPECT_LT(std::abs(r.centroid_ned(j) - origin(j)), 4 * std::sqrt(r.centroid_cov(j, j)) + 1e-3) << k;
  }
  EXPECT_GE(visible, 8);
  EXPECT_EQ(ok, visible);
}
