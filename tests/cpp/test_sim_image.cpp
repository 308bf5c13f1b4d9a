// sim.hpp, what the image shows: the target styles put their marks exactly on the truth pixels
// (oracle: cv::projectPoints), the degradations are what the header says (oracles: explicitly
// rendered sub-frames, the stated gain/offset, cv::imencode/imdecode), and the uav ground is the
// photograph where the stated convention puts it (oracle: cv::warpPerspective).
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>

#include "cv_oracle.hpp"
#include "eigen_gtest.hpp"
#include "relalt/localization.hpp"
#include "relalt/sim.hpp"

using namespace relalt;
using relalt::test::cv_project;

namespace {

/// No telemetry noise, no image degradation, no capture jitter: the image is the pose alone.
sim::Scenario quiet(sim::Scenario s) {
  s.noise = sim::NoiseSpec{};
  s.timing.frame_jitter = 0.0;
  return s;
}

/// A uniform ground of gray `g`: a mark's pixels then stand out alone.
sim::Scenario uniform_ground(sim::Scenario s, int g) {
  s.ground.image = cv::Mat(64, 64, CV_8U, cv::Scalar(g));
  s.ground.image_gsd = 1.0;
  s.ground.image_mirror = false;
  s.ground.road.enabled = false;
  return s;
}

/// The oracle's pixel of target point i at truth t.
Vec2 oracle_pixel(const sim::Scenario& sc, const sim::Truth& t, int i) {
  return cv_project(sc.camera.intrinsics, t.C_cv, t.camera_ned, t.points_ned.row(i).transpose());
}

/// Bilinear sample of an 8-bit image at (u, v) (pixel centres at integers).
double sample(const cv::Mat& img, double u, double v) {
  const int u0 = int(std::floor(u)), v0 = int(std::floor(v));
  const double a = u - u0, b = v - v0;
  auto at = [&](int x, int y) { return double(img.at<std::uint8_t>(y, x)); };
  return (1 - b) * ((1 - a) * at(u0, v0) + a * at(u0 + 1, v0)) + b * ((1 - a) * at(u0, v0 + 1) + a * at(u0 + 1, v0 + 1));
}

/// Intensity-weighted centroid of (I − background)⁺ within radius r of c.
Vec2 weighted_centroid(const cv::Mat& img, const Vec2& c, double r, double background) {
  double sw = 0, su = 0, sv = 0;
  for (int v = int(std::floor(c.y() - r)); v <= int(std::ceil(c.y() + r)); ++v)
    for (int u = int(std::floor(c.x() - r)); u <= int(std::ceil(c.x() + r)); ++u) {
      if (std::hypot(u - c.x(), v - c.y()) > r) continue;
      const double w = std::max(0.0, img.at<std::uint8_t>(v, u) - background);
      sw += w;
      su += w * u;
      sv += w * v;
    }
  return Vec2(su / sw, sv / sw);
}

cv::Mat diff_abs(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  return d;
}

}  // namespace

// ---- target styles -----------------------------------------------------------------------

TEST(SimImage, DotCentroidsAreTheTruthPixels) {
  // Many seeded poses of both geometries; the disc's weighted centroid (background = plate)
  // against cv::projectPoints of the physical point. A projected disc's centroid is off its
  // centre's projection by ~f·(r/Z)²·tan(tilt): < 0.01 px here.
  int checked = 0;
  double worst = 0.0;
  for (const char* name : {"paper-stationary", "paper-moving", "uav"}) {
    for (std::uint64_t seed : {3u, 8u}) {
      sim::Scenario sc = quiet(sim::scenario(name, 40, seed));
      sc.ground.tile = 1024;  // the centroids are measured on the plate: a ground 16x faster to build
      sc.target.style = sim::TargetStyle::dots;
      sc.target.plate_gray = 50;
      sc.target.dot_gray = 230;
      const sim::Simulator s(sc);
      cv::Mat img;
      for (int k = 0; k < s.size(); ++k) {
        const sim::Truth t = s.truth(k);
        s.render_truth(t, img);
        for (int i = 0; i < 2; ++i) {
          const Vec2 want = oracle_pixel(sc, t, i);
          ASSERT_EIGEN_NEAR(t.pixels.row(i).transpose(), want, 1e-6);
          // Disc radius in pixels, from the two points' separation (l in the image).
          const double r_px = 0.5 * sc.target.marker / sc.target.length * (t.pixels.row(0) - t.pixels.row(1)).norm();
          const double win = r_px + 5.0;  // the soft edge within, the plate beyond (marker + margin from the point)
          if (want.x() < win + 1 || want.y() < win + 1 || want.x() > img.cols - win - 2 || want.y() > img.rows - win - 2)
            continue;
          const Vec2 got = weighted_centroid(img, want, win, sc.target.plate_gray);
          worst = std::max(worst, (got - want).norm());
          ++checked;
        }
      }
    }
  }
  std::printf("[sim] dots: worst centroid error %.4f px over %d points\n", worst, checked);
  // 0.006 px measured; point-sampling the texel grid instead of the pixel area gave 0.043.
  EXPECT_LE(worst, 0.02);
  EXPECT_GT(checked, 400);
}

TEST(SimImage, DotCentroidTestCanFail) {
  // The same measurement detects a truth 0.2 px off.
  sim::Scenario sc = quiet(sim::scenario("paper-stationary", 2, 1));
  sc.target.style = sim::TargetStyle::dots;
  const sim::Simulator s(sc);
  cv::Mat img;
  const sim::Truth t = s.truth(1);
  s.render_truth(t, img);
  const Vec2 off = t.pixels.row(0).transpose() + Vec2(0.2, 0.0);
  EXPECT_GT((weighted_centroid(img, off, 8.0, sc.target.plate_gray) - off).norm(), 0.1);
}

TEST(SimImage, CarBumperEndsAreTheTruthPixels) {
  // Along the car's axis in the image (through the oracle's two pixels), the body's outline is
  // where the gray crosses halfway between the body and the ground: each bumper end must be
  // there. (Across the axis a bumper is an edge along the image line: no such check.)
  constexpr int kGround = 80;
  sim::Scenario sc = quiet(uniform_ground(sim::scenario("uav", 30, 4), kGround));
  ASSERT_EQ(sc.target.style, sim::TargetStyle::car);
  const double level = 0.5 * (kGround + sc.target.plate_gray);
  const sim::Simulator s(sc);
  cv::Mat img;
  double worst = 0.0;
  for (int k = 0; k < s.size(); ++k) {
    const sim::Truth t = s.truth(k);
    s.render_truth(t, img);
    const Vec2 p0 = oracle_pixel(sc, t, 0), p1 = oracle_pixel(sc, t, 1);
    ASSERT_EIGEN_NEAR(t.pixels.row(0).transpose(), p0, 1e-6);
    const Vec2 d = (p0 - p1).normalized();  // rear → front
    for (int i = 0; i < 2; ++i) {
      const Vec2 p = i == 0 ? p0 : p1, out = i == 0 ? d : Vec2(-d);
      // The profile from 1.5 px inside (short of the badge) to 3 px outside: one falling crossing.
      double prev = sample(img, p.x() - 1.5 * out.x(), p.y() - 1.5 * out.y()), s_cross = 1e9;
      ASSERT_GT(prev, level) << "frame " << k;
      for (double x = -1.5 + 0.01; x <= 3.0; x += 0.01) {
        const double g = sample(img, p.x() + x * out.x(), p.y() + x * out.y());
        if (prev > level && g <= level) s_cross = x - 0.01 * (level - g) / (prev - g);
        prev = g;
      }
      ASSERT_LT(prev, level) << "frame " << k;
      worst = std::max(worst, std::abs(s_cross));
    }
  }
  std::printf("[sim] car: worst bumper-end error along the axis %.4f px\n", worst);
  EXPECT_LE(worst, 0.1);
}

// ---- degradations --------------------------------------------------------------------------

TEST(SimImage, MotionBlurIsTheMeanOfTheSubRenders) {
  sim::Scenario sc = quiet(sim::scenario("paper-moving", 12, 5));
  sc.noise.exposure = 0.04;
  sc.noise.exposure_samples = 5;
  const sim::Simulator s(sc);
  cv::Mat img, sub, mid;
  for (int k : {0, 7, 11}) {
    // The sub-render times the header states, centred on the capture time.
    const double tk = s.capture_time(k);
    const std::vector<double> ts = s.exposure_times(k);
    ASSERT_EQ(ts.size(), 5u);
    cv::Mat acc = cv::Mat::zeros(sc.camera.height, sc.camera.width, CV_64F);
    for (int i = 0; i < 5; ++i) {
      const double ti = tk + 0.04 * ((i + 0.5) / 5 - 0.5);
      EXPECT_NEAR(ts[std::size_t(i)], ti, 1e-12);
      s.render_truth(s.truth_at(ti), sub);
      cv::Mat d;
      sub.convertTo(d, CV_64F);
      acc += d / 5.0;
    }
    s.render_image(k, img);
    cv::Mat got;
    img.convertTo(got, CV_64F);
    EXPECT_LE(cv::norm(got, acc, cv::NORM_INF), 0.5 + 1e-6) << "frame " << k;
    // ... and it is a blur: it differs from the mid-exposure pose alone (the truth's).
    EXPECT_EQ(s.render(k).truth.time, tk);
    s.render_truth(s.truth(k), mid);
    EXPECT_GT(cv::mean(diff_abs(img, mid))[0], 0.5) << "frame " << k;
  }
}

TEST(SimImage, AutomaticExposureSamplesKeepSubRendersHalfAPixelApart) {
  sim::Scenario sc = quiet(sim::scenario("paper-stationary", 30, 2));
  sc.noise.exposure = 0.05;
  const sim::Simulator s(sc);
  int most = 0;
  for (int k = 0; k < s.size(); ++k) {
    const std::vector<double> ts = s.exposure_times(k);
    ASSERT_GE(ts.size(), 1u);
    ASSERT_LE(ts.size(), 16u);
    most = std::max(most, int(ts.size()));
    if (ts.size() == 16) continue;  // capped: the step may exceed half a pixel
    for (std::size_t i = 1; i < ts.size(); ++i) {
      const sim::Truth a = s.truth_at(ts[i - 1]), b = s.truth_at(ts[i]);
      for (int j = 0; j < 2; ++j) EXPECT_LE((a.pixels.row(j) - b.pixels.row(j)).norm(), 0.5 + 0.05) << "frame " << k;
    }
  }
  EXPECT_GT(most, 2);  // the hand-held camera moves enough in 50 ms to need several
  sc.noise.exposure = 0.0;
  EXPECT_EQ(sim::Simulator(sc).exposure_times(3), std::vector<double>{s.capture_time(3)});
}

TEST(SimImage, ExposureDriftIsTheStatedGainAndOffset) {
  sim::Scenario plain = quiet(sim::scenario("paper-stationary", 300, 6));
  sim::Scenario drift = plain;
  drift.noise.gain_drift = 0.3;
  drift.noise.offset_drift = 12.0;
  drift.noise.drift_hz = 0.2;
  const sim::Simulator a(plain), b(drift);
  // The gain and offset: within the stated bounds, spanning much of them, smooth in time.
  double gmin = 9, gmax = -9, omin = 99, omax = -99;
  for (int k = 0; k < b.size(); ++k) {
    const sim::Truth t = b.truth(k);
    gmin = std::min(gmin, t.gain), gmax = std::max(gmax, t.gain);
    omin = std::min(omin, t.offset), omax = std::max(omax, t.offset);
    EXPECT_EQ(a.truth(k).gain, 1.0);
    if (k > 0) {
      const double dt = t.time - b.truth(k - 1).time;
      EXPECT_LE(std::abs(t.gain - b.truth(k - 1).gain), 0.3 * 2 * M_PI * 0.2 * dt + 1e-12);
    }
  }
  EXPECT_GE(gmin, 0.7);
  EXPECT_LE(gmax, 1.3);
  EXPECT_GE(omin, -12.0);
  EXPECT_LE(omax, 12.0);
  EXPECT_GT(gmax - gmin, 0.3);
  EXPECT_GT(omax - omin, 12.0);
  // The image: g·I + o of the undrifted one, rounded and clipped.
  cv::Mat ia, ib;
  for (int k : {0, 150, 299}) {
    a.render_image(k, ia);
    b.render_image(k, ib);
    const sim::Truth t = b.truth(k);
    cv::Mat want;
    ia.convertTo(want, CV_64F, t.gain, t.offset);
    cv::min(cv::max(want, 0.0), 255.0, want);
    cv::Mat got;
    ib.convertTo(got, CV_64F);
    EXPECT_LE(cv::norm(got, want, cv::NORM_INF), 0.5 + 1e-6) << "frame " << k;
    EXPECT_GT(cv::norm(ia, ib, cv::NORM_INF), 1.0);
  }
}

TEST(SimImage, JpegIsTheCodecRoundTripOfTheImage) {
  sim::Scenario raw = sim::scenario("paper-moving", 6, 2);  // with its blur and pixel noise
  sim::Scenario jpeg = raw;
  jpeg.noise.jpeg_quality = 75;
  const sim::Simulator a(raw), b(jpeg);
  cv::Mat ia, ib, want;
  for (int k : {0, 5}) {
    a.render_image(k, ia);
    b.render_image(k, ib);
    std::vector<std::uint8_t> buf;
    ASSERT_TRUE(cv::imencode(".jpg", ia, buf, {cv::IMWRITE_JPEG_QUALITY, 75}));
    want = cv::imdecode(buf, cv::IMREAD_GRAYSCALE);
    EXPECT_EQ(cv::norm(ib, want, cv::NORM_INF), 0.0) << "frame " << k;
    EXPECT_GT(cv::norm(ia, ib, cv::NORM_L1) / double(ia.total()), 0.3);  // it did compress
  }
  // Lower quality, larger error.
  jpeg.noise.jpeg_quality = 20;
  cv::Mat ic;
  sim::Simulator(jpeg).render_image(5, ic);
  EXPECT_GT(cv::norm(ia, ic, cv::NORM_L1), 1.5 * cv::norm(ia, ib, cv::NORM_L1));
}

TEST(SimImage, DegradedFramesAreDeterministic) {
  sim::Scenario sc = sim::scenario("uav", 20, 9);
  sc.noise.exposure = 1.0 / 60;  // several sub-renders
  const sim::Simulator a(sc), b(sc);
  cv::Mat x, y, z;
  for (int k : {17, 3}) {
    a.render_image(k, x);
    b.render_image(k, y);
    a.render_image(k, z);
    EXPECT_EQ(cv::norm(x, y, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(x, z, cv::NORM_INF), 0.0);
    EXPECT_GT(a.exposure_times(k).size(), 1u);
  }
}

TEST(SimImage, ValidationNamesTheNewFields) {
  using Edit = void (*)(sim::Scenario&);
  const std::pair<Edit, const char*> cases[] = {
      {[](sim::Scenario& s) { s.noise.exposure = -0.001; }, "noise.exposure"},
      {[](sim::Scenario& s) { s.noise.exposure = 0.2; }, "noise.exposure"},  // > 1/fps at 10 fps
      {[](sim::Scenario& s) { s.noise.exposure = std::nan(""); }, "noise.exposure"},
      {[](sim::Scenario& s) { s.noise.exposure_samples = 65; }, "noise.exposure_samples"},
      {[](sim::Scenario& s) { s.noise.exposure_samples = -1; }, "noise.exposure_samples"},
      {[](sim::Scenario& s) { s.noise.gain_drift = 1.0; }, "noise.gain_drift"},
      {[](sim::Scenario& s) { s.noise.offset_drift = -1.0; }, "noise.offset_drift"},
      {[](sim::Scenario& s) { s.noise.drift_hz = 0.0; }, "noise.drift_hz"},
      {[](sim::Scenario& s) { s.noise.jpeg_quality = 101; }, "noise.jpeg_quality"},
      {[](sim::Scenario& s) { s.noise.jpeg_quality = -1; }, "noise.jpeg_quality"},
      {[](sim::Scenario& s) { s.target.dot_gray = 256; }, "target.dot_gray"},
      {[](sim::Scenario& s) { s.target.style = sim::TargetStyle::dots; s.target.dot_gray = s.target.plate_gray; },
       "target.dot_gray"},
      {[](sim::Scenario& s) { s.target.style = sim::TargetStyle(7); }, "target.style"},
      {[](sim::Scenario& s) { s.ground.image = cv::Mat(8200, 16, CV_8U, cv::Scalar(9)); s.ground.image_gsd = 1; },
       "ground.image"},
  };
  for (const auto& [edit, field] : cases) {
    sim::Scenario s = sim::scenario("paper-stationary", 3);
    edit(s);
    try {
      sim::validate(s);
      ADD_FAILURE() << "accepted a bad " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  sim::Scenario ok = sim::scenario("paper-stationary", 3);
  ok.noise.exposure = 0.1;  // exactly one frame interval at 10 fps
  ok.noise.jpeg_quality = 100;
  EXPECT_NO_THROW(sim::validate(ok));
}

// ---- the uav ground photograph -----------------------------------------------------------

namespace {

/// aero1.jpg as the simulator sees it: gray, mirror-tiled (the image, flipped left-right to its
/// east, up-down to its south), built here from the file with cv::flip.
cv::Mat aero1_mosaic() {
  const cv::Mat bgr = cv::imread(std::string(RELALT_OPENCV_DATA_DIR) + "/aero1.jpg", cv::IMREAD_COLOR);
  if (bgr.empty()) return {};
  cv::Mat g, lr, ud, both, top, bottom, m;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  cv::flip(g, lr, 1);
  cv::flip(g, ud, 0);
  cv::flip(g, both, -1);
  cv::hconcat(g, lr, top);
  cv::hconcat(ud, both, bottom);
  cv::vconcat(top, bottom, m);
  return m;
}

/// Photo pixel (col, row, 1) → image pixel, from the header's convention alone: pixel (col, row)
/// at (north, east) = (−row·gsd, col·gsd) on the plane z = plane_down (`shift`: the photo moved
/// that many pixels east, a wrong placement for the test's control).
cv::Matx33d photo_to_image(const sim::Scenario& sc, const sim::Truth& t, double gsd, double shift) {
  Mat3 A;
  A << 0, -gsd, -t.camera_ned.x(), gsd, 0, shift * gsd - t.camera_ned.y(), 0, 0, sc.plane_down() - t.camera_ned.z();
  const Intrinsics& K = sc.camera.intrinsics;
  Mat3 Km;
  Km << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1;
  const Mat3 H = Km * t.C_cv * A;
  cv::Matx33d h;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) h(i, j) = H(i, j) / H(2, 2);
  return h;
}

/// Mean |rendered − warped photo| over the frame, away from the road and the car.
double ground_mismatch(const sim::Scenario& sc, const sim::Truth& t, const cv::Mat& img, const cv::Mat& mosaic,
                       double gsd, double shift, int* used) {
  const cv::Matx33d H = photo_to_image(sc, t, gsd, shift);
  cv::Mat want;
  cv::warpPerspective(mosaic, want, H, img.size(), cv::INTER_LINEAR, cv::BORDER_WRAP);
  const cv::Matx33d Hi = H.inv();
  const Vec2 car = 0.5 * (t.pixels.row(0) + t.pixels.row(1)).transpose();
  const double car_r = (t.pixels.row(0) - t.pixels.row(1)).norm() + 30.0;
  const double period_e = mosaic.cols * gsd;
  double sum = 0;
  *used = 0;
  for (int v = 0; v < img.rows; v += 2)
    for (int u = 0; u < img.cols; u += 2) {
      if (std::hypot(u - car.x(), v - car.y()) < car_r) continue;
      const cv::Vec3d q = Hi * cv::Vec3d(u, v, 1);
      const double east = q[0] / q[2] * gsd;
      const double off = std::remainder(east - sc.ground.road.east, period_e);
      if (std::abs(off) < 0.5 * sc.ground.road.width + 0.5) continue;
      sum += std::abs(double(img.at<std::uint8_t>(v, u)) - want.at<std::uint8_t>(v, u));
      ++*used;
    }
  return sum / std::max(*used, 1);
}

}  // namespace

TEST(SimImage, UavGroundIsThePhotographWhereTheConventionPutsIt) {
  const cv::Mat mosaic = aero1_mosaic();
  ASSERT_FALSE(mosaic.empty()) << "install Debian's opencv-doc: " << RELALT_OPENCV_DATA_DIR << "/aero1.jpg";
  const sim::Scenario sc = quiet(sim::scenario("uav", 600, 1));
  ASSERT_FALSE(sc.ground.image.empty()) << sc.note;
  EXPECT_NE(sc.note.find("aero1.jpg"), std::string::npos) << sc.note;
  const double gsd = sc.ground.image_gsd;
  EXPECT_EQ(gsd, 0.1);
  EXPECT_TRUE(sc.ground.image_mirror);
  const sim::Simulator s(sc);
  EXPECT_EQ(s.ground_texel(), gsd);
  cv::Mat img;
  for (int k : {0, 200, 599}) {
    const sim::Truth t = s.truth(k);
    s.render_truth(t, img);
    int used = 0;
    const double e = ground_mismatch(sc, t, img, mosaic, gsd, 0.0, &used);
    std::printf("[sim] uav frame %d: mean |render - warped photo| %.3f gray levels (%d px)\n", k, e, used);
    EXPECT_LT(e, 1.0) << "frame " << k;
    EXPECT_GT(used, int(img.total() / 4 / 2)) << "frame " << k;
    // The check can fail: the photo 2 px east, transposed (rows east), or at 1.02× the scale
    // is far off. (Flipped north-south it is not: the mirror tiling makes that a half-period
    // shift, indistinguishable.)
    cv::Mat transposed;
    cv::transpose(mosaic, transposed);
    EXPECT_GT(ground_mismatch(sc, t, img, mosaic, gsd, 2.0, &used), 4.0) << "frame " << k;
    EXPECT_GT(ground_mismatch(sc, t, img, transposed, gsd, 0.0, &used), 8.0) << "frame " << k;
    EXPECT_GT(ground_mismatch(sc, t, img, mosaic, 1.02 * gsd, 0.0, &used), 8.0) << "frame " << k;
  }
}

TEST(SimImage, UavFallsBackToTheProceduralGroundAndSaysSo) {
  ASSERT_EQ(setenv("RELALT_SIM_DATA", "/nonexistent/relalt-sim-data", 1), 0);
  const sim::Scenario missing = sim::scenario("uav", 5, 1);
  ASSERT_EQ(setenv("RELALT_SIM_DATA", RELALT_OPENCV_DATA_DIR, 1), 0);
  const sim::Scenario found = sim::scenario("uav", 5, 1);
  ASSERT_EQ(unsetenv("RELALT_SIM_DATA"), 0);
  EXPECT_TRUE(missing.ground.image.empty());
  EXPECT_NE(missing.note.find("procedural"), std::string::npos) << missing.note;
  EXPECT_NE(missing.note.find("/nonexistent/relalt-sim-data"), std::string::npos) << missing.note;
  EXPECT_EQ(missing.note.find('\n'), std::string::npos);
  EXPECT_EQ(found.ground.image.cols, 640);
  EXPECT_NE(found.note.find("aerial photograph"), std::string::npos) << found.note;
  // The fallback still renders the same flight.
  sim::Scenario light = missing;
  light.ground.tile = 1024;
  EXPECT_EIGEN_NEAR(sim::Simulator(light).truth(4).pixels, sim::Simulator(found).truth(4).pixels, 0.0);
  // The paper presets do not look for a photograph.
  EXPECT_TRUE(sim::scenario("paper-stationary").note.empty());
}
