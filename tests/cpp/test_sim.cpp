// sim.hpp: the rendering agrees with the truth, the truth with the estimator's geometry, the
// telemetry with the truth; determinism, latency, velocity, validation.
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <cstdio>

#include "eigen_gtest.hpp"
#include "relalt/localization.hpp"
#include "relalt/sim.hpp"

using namespace relalt;
using relalt::test::deg;

namespace {

/// For tests of geometry and timing: a 1024² procedural ground builds in a sixteenth of the
/// presets' 4096² (0.43 s per Simulator), and nothing they check depends on it.
sim::Scenario small_ground(sim::Scenario s) {
  s.ground.tile = 1024;
  return s;
}

sim::Scenario quiet(sim::Scenario s) {
  s.noise = sim::NoiseSpec{};
  s.timing.frame_jitter = 0.0;
  return s;
}

/// Sub-pixel saddle near `guess` (cornerSubPix, as the paper's tracker refines its points).
Vec2 refine(const cv::Mat& img, const Vec2& guess, int win) {
  std::vector<cv::Point2f> pts{cv::Point2f(float(guess.x()), float(guess.y()))};
  cv::cornerSubPix(img, pts, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 100, 1e-4));
  return Vec2(pts[0].x, pts[0].y);
}

/// Max corner error [px] over the visible frames of `sim` (starting cornerSubPix 1.4 px off).
double corner_error(const sim::Simulator& s, int win, int* checked) {
  double worst = 0.0;
  *checked = 0;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Frame f = s.render(k);
    if (!f.truth.visible) continue;
    for (int i = 0; i < 2; ++i) {
      const Vec2 t = f.truth.pixels.row(i).transpose();
      if (t.x() < 2 * win || t.y() < 2 * win || t.x() > f.image.cols - 2 * win || t.y() > f.image.rows - 2 * win)
        continue;
      const Vec2 d = refine(f.image, t + Vec2(1.0, -0.9), win);
      worst = std::max(worst, (d - t).norm());
      ++*checked;
    }
  }
  return worst;
}

}  // namespace

TEST(Sim, PresetsExistAndValidate) {
  for (const auto& n : sim::scenario_names()) {
    const sim::Scenario s = sim::scenario(n);
    EXPECT_EQ(s.name, n);
    EXPECT_NO_THROW(sim::validate(s));
    EXPECT_EQ(sim::scenario(n, 7).timing.frames, 7);
  }
  EXPECT_THROW(sim::scenario("nope"), std::invalid_argument);
}

TEST(Sim, ValidationNamesTheField) {
  sim::Scenario s = sim::scenario("paper-stationary", 3);
  s.target.length = -1;
  try {
    sim::Simulator bad(s);
    FAIL() << "accepted a negative length";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("target.length"), std::string::npos) << e.what();
  }
  s = sim::scenario("paper-stationary", 3);
  s.trajectory.offset_ned.z() = 0.5;  // camera below the floor
  EXPECT_THROW(sim::Simulator{s}, std::invalid_argument);
  s = sim::scenario("paper-stationary", 3);
  s.ground.tile = 1000;
  EXPECT_THROW(sim::Simulator{s}, std::invalid_argument);
}

TEST(Sim, PaperPresetMatchesThePaper) {
  const sim::Simulator s(sim::scenario("paper-stationary", 60));
  const auto& sc = s.scenario();
  EXPECT_EQ(sc.camera.width, 640);
  EXPECT_EQ(sc.camera.height, 480);
  EXPECT_NEAR(2 * std::atan(320.0 / sc.camera.intrinsics.fx), deg(60), 1e-12);
  EXPECT_DOUBLE_EQ(sc.target.length, 0.125);
  for (int k = 0; k < s.size(); ++k) {
    const sim::Truth t = s.truth(k);
    EXPECT_GE(t.altitude, 0.95);
    EXPECT_LE(t.altitude, 1.65);
    EXPECT_TRUE(t.visible) << "frame " << k;
  }
  EXPECT_NEAR(s.capture_time(10) - s.capture_time(9), 0.1, 0.02);
}

TEST(Sim, UavPresetGeometry) {
  const sim::Scenario sc = sim::scenario("uav");
  sim::Scenario light = sc;
  light.ground.tile = 1024;  // geometry only: no need for the full texture
  light.ground.shape_coverage = 0.05;
  const sim::Simulator s(light);
  double vmin = 1e9, vmax = 0;
  for (int k = 0; k < s.size(); k += 5) {
    const sim::Truth t = s.truth(k);
    EXPECT_NEAR(t.altitude, 50.0, 2.5);
    EXPECT_DOUBLE_EQ(t.ground_elevation, 37.0);
    EXPECT_NEAR(t.camera_altitude - t.altitude, 37.0, 1e-9);
    EXPECT_GE(t.gimbal_elevation, deg(60) - 1e-12);
    EXPECT_LE(t.gimbal_elevation, deg(90) + 1e-12);
    EXPECT_TRUE(t.visible) << "frame " << k;
    vmin = std::min(vmin, t.velocity_ned.norm());
    vmax = std::max(vmax, t.velocity_ned.norm());
  }
  EXPECT_GT(vmin, 8.0);
  EXPECT_LT(vmax, 12.0);
}

TEST(Sim, RenderedCornersAreWhereTheTruthSays) {
  int n = 0;
  const sim::Simulator clean(quiet(sim::scenario("paper-stationary", 30)));
  EXPECT_LE(corner_error(clean, 4, &n), 0.3);
  EXPECT_GT(n, 40);
  const sim::Simulator noisy(sim::scenario("paper-moving", 30, 3));
  EXPECT_LE(corner_error(noisy, 4, &n), 0.3);
  EXPECT_GT(n, 40);
}

TEST(Sim, RenderedCornersWithDistortion) {
  sim::Scenario sc = sim::scenario("paper-moving", 20, 5);
  sc.camera.intrinsics.distortion = {-0.28, 0.09, 0.001, -0.0015, 0.0};
  sc.camera.intrinsics.fy *= 1.01;
  sc.camera.intrinsics.cx += 4.3;
  int n = 0;
  const sim::Simulator s(sc);
  EXPECT_LE(corner_error(s, 4, &n), 0.3);
  EXPECT_GT(n, 25);
}

TEST(Sim, RenderedCornersUav) {
  sim::Scenario sc = sim::scenario("uav", 6, 2);
  sc.target.style = sim::TargetStyle::checker;  // the preset's car has no corners at its points
  sc.target.plate_gray = 60;
  sc.ground.tile = 4096;  // faster to build; the corners do not care
  int n = 0;
  const sim::Simulator s(sc);
  EXPECT_LE(corner_error(s, 4, &n), 0.3);
  EXPECT_GE(n, 10);
}

TEST(Sim, CornerTestCanFail) {
  // A deliberately wrong truth (shifted 1 px) must be caught by the same check.
  const sim::Simulator s(quiet(sim::scenario("paper-stationary", 3)));
  const sim::Frame f = s.render(1);
  const Vec2 t = f.truth.pixels.row(0).transpose() + Vec2(1.0, 0.0);
  EXPECT_GT((refine(f.image, t, 5) - t).norm(), 0.5);
}

TEST(Sim, TrueAltitudeIsTheCameraToPlaneDistance) {
  for (const char* name : {"paper-stationary", "paper-moving"}) {
    sim::Scenario sc = small_ground(sim::scenario(name, 40, 11));
    sc.target.height = 0.02;  // a plate above the floor: h is measured to the plate's plane
    const sim::Simulator s(sc);
    for (int k = 0; k < s.size(); ++k) {
      const sim::Truth t = s.truth(k);
      const Vec3 P = t.points_ned.row(0).transpose(), Q = t.points_ned.row(1).transpose();
      EXPECT_NEAR((P - Q).norm(), sc.target.length, 1e-12);
      EXPECT_NEAR(P.z(), sc.plane_down() - 0.02, 1e-12);
      EXPECT_NEAR(Q.z(), sc.plane_down() - 0.02, 1e-12);
      // Distance from the camera centre to the plane through P, Q with normal e3.
      EXPECT_NEAR(t.altitude, Vec3::UnitZ().dot(P - t.camera_ned), 1e-12);
      EXPECT_NEAR(t.camera_altitude - t.altitude, sc.ground.elevation + 0.02, 1e-12);
      EXPECT_EIGEN_NEAR(t.centroid_ned, 0.5 * (P + Q), 1e-12);
    }
  }
}

TEST(Sim, EstimatorRecoversTheTruthFromTruePixels) {
  for (const auto& name : sim::scenario_names()) {
    for (bool distort : {false, true}) {
      sim::Scenario sc = sim::scenario(name, 25, 4);
      sc.ground.tile = 1024;
      sc.ground.shape_coverage = 0.05;
      if (distort) sc.camera.intrinsics.distortion = {-0.2, 0.05, 0.0005, -0.0007, 0.0};
      const sim::Simulator s(sc);
      for (int k = 0; k < s.size(); ++k) {
        const sim::Truth t = s.truth(k);
        ASSERT_TRUE(t.pixels.allFinite());
        const Estimate e = estimate(t.pixels.row(0).transpose(), t.pixels.row(1).transpose(),
                                    sc.camera.intrinsics, t.C_cv, sc.target.length, t.camera_ned);
        ASSERT_EQ(e.status, Status::ok) << name << " frame " << k;
        EXPECT_NEAR(e.altitude, t.altitude, 1e-9 * std::max(1.0, t.altitude)) << name << " frame " << k;
        EXPECT_EIGEN_NEAR(e.points_ned, t.points_ned, 1e-8 * std::max(1.0, t.altitude));
        // The camera attitude is the library's C_cv of the true Euler and gimbal angles.
        EXPECT_EIGEN_NEAR(t.C_cv, camera_from_ned(t.euler[0], t.euler[1], t.euler[2], t.gimbal_azimuth,
                                                  t.gimbal_elevation), 1e-12);
        EXPECT_EIGEN_NEAR(body_from_ned_quaternion(t.q_vb[0], t.q_vb[1], t.q_vb[2], t.q_vb[3]), t.C_bv, 1e-12);
      }
    }
  }
}

TEST(Sim, TelemetryWithoutNoiseEqualsTheTruth) {
  sim::Scenario sc = quiet(sim::scenario("uav", 20, 9));
  sc.ground.tile = 1024;
  const sim::Simulator s(sc);
  const auto tel = s.telemetry(-1.0, 1.0);
  ASSERT_GT(tel.size(), 50u);
  for (const auto& m : tel) {
    const sim::Truth t = s.truth_at(m.stamp);
    EXPECT_EIGEN_NEAR(m.q_vb, t.q_vb, 1e-15);
    EXPECT_EIGEN_NEAR(m.euler, t.euler, 1e-15);
    EXPECT_EQ(m.gimbal_azimuth, t.gimbal_azimuth);
    EXPECT_EQ(m.gimbal_elevation, t.gimbal_elevation);
    EXPECT_EIGEN_NEAR(m.uav_ned, t.uav_ned, 0.0);
    EXPECT_EIGEN_NEAR(m.camera_ned, t.camera_ned, 1e-12);
    EXPECT_EQ(m.camera_altitude, t.camera_altitude);
  }
}

TEST(Sim, TelemetryNoiseHasTheStatedSize) {
  sim::Scenario sc = small_ground(quiet(sim::scenario("paper-stationary", 10, 1)));
  sc.noise.attitude = deg(0.5);
  sc.noise.position = 0.01;
  sc.noise.altitude = 0.2;
  sc.noise.altitude_bias = 1.0;
  sc.noise.gimbal = deg(0.3);
  sc.timing.telemetry_lead = 100.0;
  const sim::Simulator s(sc);
  const auto tel = s.telemetry(-100.0, 0.0);
  ASSERT_GE(tel.size(), 9999u);
  double se = 0, sp = 0, sa = 0, ma = 0, sg = 0;
  for (const auto& m : tel) {
    const sim::Truth t = s.truth_at(m.stamp);
    const Mat3 C = body_from_ned_quaternion(m.q_vb[0], m.q_vb[1], m.q_vb[2], m.q_vb[3]);
    se += Eigen::AngleAxisd(C * t.C_bv.transpose()).angle() * Eigen::AngleAxisd(C * t.C_bv.transpose()).angle();
    sp += (m.uav_ned - t.uav_ned).squaredNorm();
    ma += m.camera_altitude - t.camera_altitude;
    sa += std::pow(m.camera_altitude - t.camera_altitude - 1.0, 2);
    sg += std::pow(m.gimbal_elevation - t.gimbal_elevation, 2);
  }
  const double n = double(tel.size());
  EXPECT_NEAR(std::sqrt(se / n / 3), deg(0.5), deg(0.5) * 0.05);
  EXPECT_NEAR(std::sqrt(sp / n / 3), 0.01, 0.0005);
  EXPECT_NEAR(ma / n, 1.0, 0.01);
  EXPECT_NEAR(std::sqrt(sa / n), 0.2, 0.01);
  EXPECT_NEAR(std::sqrt(sg / n), deg(0.3), deg(0.3) * 0.05);
}

TEST(Sim, Determinism) {
  const sim::Scenario sc = small_ground(sim::scenario("paper-moving", 12, 42));
  const sim::Simulator a(sc), b(sc);
  for (int k : {11, 0, 5}) {
    const sim::Frame fa = a.render(k), fb = b.render(k), fa2 = a.render(k);
    EXPECT_EQ(cv::norm(fa.image, fb.image, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(fa.image, fa2.image, cv::NORM_INF), 0.0);
    ASSERT_EQ(fa.telemetry.size(), fb.telemetry.size());
    for (std::size_t i = 0; i < fa.telemetry.size(); ++i) {
      EXPECT_EQ(fa.telemetry[i].stamp, fb.telemetry[i].stamp);
      EXPECT_EQ(fa.telemetry[i].q_vb, fb.telemetry[i].q_vb);
      EXPECT_EQ(fa.telemetry[i].uav_ned, fb.telemetry[i].uav_ned);
    }
    EXPECT_EQ(fa.truth.pixels, fb.truth.pixels);
  }
  const sim::Simulator c(small_ground(sim::scenario("paper-moving", 12, 43)));
  const sim::Frame fa = a.render(5), fc = c.render(5);
  EXPECT_GT(cv::norm(fa.image, fc.image, cv::NORM_L1) / double(fa.image.total()), 5.0);
  EXPECT_NE(fa.truth.camera_ned, fc.truth.camera_ned);
  EXPECT_NE(fa.telemetry[0].q_vb, fc.telemetry[0].q_vb);
  // Consecutive frames differ in their noise even for a still camera.
  sim::Scenario still = small_ground(sim::scenario("paper-stationary", 3, 1));
  still.trajectory.wander.setZero();
  still.trajectory.yaw_wander = still.trajectory.roll_wander = still.trajectory.pitch_wander = 0;
  const sim::Simulator d(still);
  EXPECT_GT(cv::norm(d.render(0).image, d.render(1).image, cv::NORM_INF), 0.0);
}

TEST(Sim, LatencyShiftsTheStamps) {
  sim::Scenario sc = small_ground(sim::scenario("paper-stationary", 30, 2));
  sc.timing.camera_latency = 0.137;
  sc.timing.frame_jitter = 0.01;
  const sim::Simulator s(sc);
  double prev_stamp = -1e9;
  double last_tel = -1e9;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Frame f = s.render(k);
    EXPECT_NEAR(f.stamp - f.truth.time, 0.137, 1e-12);
    EXPECT_GT(f.truth.time, k == 0 ? -1.0 : s.capture_time(k - 1));
    // The telemetry that arrived with the frame: (previous stamp, this stamp], contiguous.
    ASSERT_FALSE(f.telemetry.empty());
    for (const auto& m : f.telemetry) {
      EXPECT_GT(m.stamp, prev_stamp);
      EXPECT_LE(m.stamp, f.stamp);
      if (last_tel > -1e9) {
        EXPECT_NEAR(m.stamp - last_tel, 1.0 / sc.timing.telemetry_rate, 1e-9);
      }
      last_tel = m.stamp;
    }
    prev_stamp = f.stamp;
  }
  EXPECT_NEAR(s.render(0).telemetry.front().stamp, -sc.timing.telemetry_lead, 1e-12);
}

TEST(Sim, TelemetryDelayHoldsSamplesBack) {
  sim::Scenario sc = small_ground(sim::scenario("paper-stationary", 20, 2));
  sc.timing.camera_latency = 0.02;
  sc.timing.telemetry_delay = 0.25;
  const sim::Simulator s(sc);
  std::vector<double> all;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Frame f = s.render(k);
    for (const auto& m : f.telemetry) {
      EXPECT_LE(m.stamp + 0.25, f.stamp + 1e-12);
      if (k > 0) {
        EXPECT_GT(m.stamp + 0.25, s.stamp(k - 1) - 1e-12);
      }
      all.push_back(m.stamp);
    }
    // The newest sample a consumer holds is about `delay` older than the frame's stamp.
    if (!f.telemetry.empty()) {
      EXPECT_NEAR(f.telemetry.back().stamp, f.stamp - 0.25, 0.011);
    }
  }
  for (std::size_t i = 1; i < all.size(); ++i) EXPECT_NEAR(all[i] - all[i - 1], 0.01, 1e-9);
}

TEST(Sim, VelocityIsTheDerivativeOfPosition) {
  for (const char* name : {"paper-moving", "uav"}) {
    sim::Scenario sc = sim::scenario(name, 10, 8);
    sc.ground.tile = 1024;
    const sim::Simulator s(sc);
    double vmax = 0;
    for (double t = 0.0; t < 20.0; t += 0.37) {
      const double e = 1e-5;
      const Vec3 fd = (s.truth_at(t + e).centroid_ned - s.truth_at(t - e).centroid_ned) / (2 * e);
      EXPECT_EIGEN_NEAR(s.truth_at(t).velocity_ned, fd, 1e-6 * std::max(1.0, fd.norm()));
      vmax = std::max(vmax, fd.norm());
    }
    EXPECT_GT(vmax, 0.01);
  }
  const sim::Simulator st(small_ground(sim::scenario("paper-stationary", 5)));
  EXPECT_EIGEN_NEAR(st.truth_at(1.0).velocity_ned, Vec3::Zero(), 0.0);
  EXPECT_EIGEN_NEAR(st.truth_at(1.0).centroid_ned, st.truth_at(7.0).centroid_ned, 0.0);
}

TEST(Sim, MovingTargetFollowsARoughCircle) {
  const sim::Simulator s(small_ground(sim::scenario("paper-moving")));
  double rmin = 1e9, rmax = 0, vmean = 0;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Truth t = s.truth(k);
    const double r = t.centroid_ned.head<2>().norm();
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
    vmean += t.velocity_ned.norm() / s.size();
    EXPECT_TRUE(t.visible) << "frame " << k;
  }
  EXPECT_GT(rmin, 0.2);
  EXPECT_LT(rmax, 0.4);
  EXPECT_NEAR(vmean, 0.04, 0.01);
}

TEST(Sim, GroundTextureIsGeoreferenced) {
  // A user image with one bright dot: it must appear where relalt::project puts its NED point.
  sim::Scenario sc = quiet(sim::scenario("paper-stationary", 5, 3));
  cv::Mat img(1024, 1024, CV_8U, cv::Scalar(60));
  const int row = 300, col = 700;
  cv::circle(img, cv::Point(col, row), 3, cv::Scalar(250), cv::FILLED);
  sc.ground.image = img;
  sc.ground.image_gsd = 0.0015;
  sc.target.center_ne = Vec2(5.0, 5.0);  // out of the way (and out of view)
  sc.trajectory.offset_ned = Vec3(-row * 0.0015 + 0.05, col * 0.0015 - 0.03, -1.2);
  for (bool distort : {false, true}) {
    if (distort) sc.camera.intrinsics.distortion = {-0.2, 0.05, 0, 0, 0};
    const sim::Simulator s(sc);
    for (int k = 0; k < s.size(); ++k) {
      const sim::Frame f = s.render(k);
      const Vec3 X(-row * 0.0015, col * 0.0015, sc.plane_down());
      Vec2 uv;
      ASSERT_EQ(project(sc.camera.intrinsics, f.truth.C_cv * (X - f.truth.camera_ned), &uv), Status::ok);
      const cv::Moments mo = cv::moments(f.image > 150, true);
      ASSERT_GT(mo.m00, 3.0);
      EXPECT_NEAR(mo.m10 / mo.m00, uv.x(), 0.5) << "frame " << k << " distort " << distort;
      EXPECT_NEAR(mo.m01 / mo.m00, uv.y(), 0.5) << "frame " << k << " distort " << distort;
    }
  }
}

TEST(Sim, NorthIsUpEastIsRightForANadirCamera) {
  sim::Scenario sc = quiet(sim::scenario("paper-stationary", 1));
  sc.trajectory.yaw_wander = sc.trajectory.roll_wander = sc.trajectory.pitch_wander = 0;
  sc.trajectory.wander.setZero();
  sc.target.center_ne = Vec2(0.2, 0.1);  // north-east of the camera
  const sim::Truth t = sim::Simulator(sc).truth(0);
  EXPECT_LT(t.pixels(0, 1), sc.camera.intrinsics.cy);
  EXPECT_GT(t.pixels(0, 0), sc.camera.intrinsics.cx);
  EXPECT_LT(t.pixels(0, 1), t.pixels(1, 1));  // front (north) point above the rear one
}

TEST(Sim, WarpAndRemapPathsAgree) {
  // No distortion uses cv::warpPerspective; a negligible distortion forces the per-pixel remap.
  sim::Scenario sc = small_ground(quiet(sim::scenario("paper-moving", 4, 6)));
  const sim::Simulator a(sc);
  sc.camera.intrinsics.distortion[0] = 1e-12;
  const sim::Simulator b(sc);
  for (int k = 0; k < 4; ++k) {
    const cv::Mat ia = a.render(k).image, ib = b.render(k).image;
    cv::Mat d;
    cv::absdiff(ia, ib, d);
    EXPECT_LT(cv::mean(d)[0], 0.6) << "frame " << k;
  }
}

TEST(Sim, TextureHasCornersEverywhere) {
  const sim::Simulator s(quiet(sim::scenario("paper-stationary", 2)));
  const cv::Mat img = s.render(0).image;
  std::vector<cv::Point2f> c;
  cv::goodFeaturesToTrack(img, c, 2000, 0.01, 8);
  EXPECT_GT(c.size(), 300u);
  // In every cell of a 4 × 4 grid.
  int cells[16] = {};
  for (const auto& p : c) cells[int(p.y * 4 / img.rows) * 4 + int(p.x * 4 / img.cols)]++;
  for (int n : cells) EXPECT_GT(n, 5);
}

TEST(Sim, MarkersAreTrackableThroughTheFlight) {
  // Pyramidal LK from the true first-frame points, refined by cornerSubPix each frame (the
  // paper's tracker): it must stay on the saddles. Catches rendering that is inconsistent
  // between frames (popping textures, misplaced target) and makes the sim useful to trackers.
  const sim::Simulator s(sim::scenario("paper-moving", 80, 1));
  cv::Mat prev;
  std::vector<cv::Point2f> pts;
  double worst = 0;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Frame f = s.render(k);
    if (k == 0) {
      for (int i = 0; i < 2; ++i) pts.emplace_back(float(f.truth.pixels(i, 0)), float(f.truth.pixels(i, 1)));
    } else {
      std::vector<cv::Point2f> next;
      std::vector<unsigned char> ok;
      std::vector<float> err;
      cv::calcOpticalFlowPyrLK(prev, f.image, pts, next, ok, err, cv::Size(21, 21), 3);
      ASSERT_TRUE(ok[0] && ok[1]) << "frame " << k;
      cv::cornerSubPix(f.image, next, cv::Size(4, 4), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 30, 1e-3));
      pts = next;
    }
    for (int i = 0; i < 2; ++i)
      worst = std::max(worst, std::hypot(pts[i].x - f.truth.pixels(i, 0), pts[i].y - f.truth.pixels(i, 1)));
    prev = f.image;
  }
  EXPECT_LT(worst, 0.3);
}
