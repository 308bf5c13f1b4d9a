// No heap allocation per frame (docs/design.md, Interfaces), the estimator half: estimate() with
// and without distortion, on good and failing frames; estimate_batch(); the frame builders; built
// against relalt::estimator_full alone with PX4's flags. test_no_alloc_library.cpp is the other
// half (uncertainty, filter, telemetry in the whole library's build). Other per-frame calls add
// their TESTs to one of the two, or include alloc_counter.hpp in their own test (once per
// executable).
#include "alloc_counter.hpp"  // first: replaces operator new/delete for this executable

#include <cmath>
#include <random>
#include <vector>

#include "eigen_gtest.hpp"
#include "relalt/batch.hpp"
#include "relalt/localization.hpp"
#include "relalt/pad.hpp"

using namespace relalt;
using relalt::test::AllocationScope;

namespace {

const Intrinsics kPlain{1400, 1402, 959.5, 539.5, {}};
const Intrinsics kBarrel{1400, 1402, 959.5, 539.5, {-0.08, 0.012, 2e-4, -3e-4, 0.0}};

struct Frame {
  Vec2 uv1, uv2;
  Mat3 C_cv;
  double length;
  Vec3 p_c;
};

/// Seeded frames whose two target points the camera sees (projected with K's distortion).
std::vector<Frame> frames(const Intrinsics& K, std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  auto U = [&](double a, double b) { return test::uniform(rng, a, b); };
  std::vector<Frame> out;
  while (out.size() < n) {
    Frame f;
    f.C_cv = camera_from_ned(U(-0.5, 0.5), U(-0.5, 0.5), U(-3.1, 3.1), U(-3.1, 3.1), U(0.6, 1.57));
    f.length = U(0.5, 20);
    f.p_c = Vec3(U(-100, 100), U(-100, 100), -U(5, 500));
    const Vec3 ray = f.C_cv.transpose() * Vec3(U(-0.5, 0.5), U(-0.3, 0.3), 1.0);
    if (ray.z() < 0.1) continue;
    const Vec3 P = f.p_c + ray * (-f.p_c.z() / ray.z());
    const double th = U(-3.1, 3.1);
    const Vec3 Q = P + f.length * Vec3(std::cos(th), std::sin(th), 0);
    if (project(K, f.C_cv * (P - f.p_c), &f.uv1) != Status::ok ||
        project(K, f.C_cv * (Q - f.p_c), &f.uv2) != Status::ok)
      continue;
    out.push_back(f);
  }
  return out;
}

volatile double g_sink = 0;  // results go here, so the calls are not optimized away

}  // namespace

TEST(Alloc, CounterSeesAllocations) {  // the counter itself works (else every test below is vacuous)
  AllocationScope s;
  int* volatile p = new int(3);
  delete p;
  std::vector<double> v(10);
  g_sink = v[0];
  EXPECT_EQ(s.allocations(), 2);
  EXPECT_EQ(s.deallocations(), 1);
}

TEST(Alloc, EstimateWithoutDistortion) {
  const auto fs = frames(kPlain, 200, 1);
  EXPECT_NO_ALLOCATION({
    for (const Frame& f : fs) {
      const Estimate e = estimate(f.uv1, f.uv2, kPlain, f.C_cv, f.length, f.p_c);
      g_sink = e.altitude + e.centroid_ned.x();
    }
  });
}

TEST(Alloc, EstimateWithDistortion) {
  const auto fs = frames(kBarrel, 200, 2);
  EXPECT_NO_ALLOCATION({
    for (const Frame& f : fs) {
      const Estimate e = estimate(f.uv1, f.uv2, kBarrel, f.C_cv, f.length, f.p_c);
      g_sink = e.altitude + e.points_ned(1, 2);
    }
  });
}

TEST(Alloc, EstimateFailingFrames) {  // the reference path, taken by every failing frame
  const Frame f = frames(kBarrel, 1, 3)[0];
  EXPECT_NO_ALLOCATION({
    g_sink = estimate(Vec2(NAN, 1), f.uv2, kBarrel, f.C_cv, f.length).altitude;
    g_sink = estimate(f.uv1, f.uv1, kBarrel, f.C_cv, f.length).altitude;       // coincident
    g_sink = estimate(f.uv1, f.uv2, kBarrel, Mat3(2 * f.C_cv), 1.0).altitude;  // not a rotation
    g_sink = estimate(Vec2(1e6, 1e6), f.uv2, kBarrel, f.C_cv, 1.0).altitude;   // undistort fails
    g_sink = estimate(f.uv1, f.uv2, kBarrel, f.C_cv, -1.0).altitude;           // bad length
    g_sink = estimate(f.uv1, f.uv2, kBarrel, f.C_cv, 1.0, Vec3::Zero(), -Vec3::UnitZ()).altitude;
  });
}

TEST(Alloc, OtherPerFrameCalls) {
  const Frame f = frames(kBarrel, 1, 4)[0];
  EXPECT_NO_ALLOCATION({
    Vec3 s = Vec3::UnitZ(), t = Vec3::UnitZ();
    g_sink = static_cast<double>(unproject(kBarrel, f.uv1, &s)) + static_cast<double>(unproject(kBarrel, f.uv2, &t));
    Vec2 uv = Vec2::Zero();
    g_sink = static_cast<double>(project(kBarrel, s, &uv)) + uv.x();
    g_sink = altitude_from_bearings(s, t, vertical_in_camera(f.C_cv), f.length).altitude;
    g_sink = estimate_from_bearings(s, t, f.C_cv, f.length, f.p_c).altitude;
    g_sink = localize_flat(f.uv1, kBarrel, f.C_cv, 50.0, f.p_c).p_ned.x();
    g_sink = velocity_from_fixes(Vec3::Zero(), 0.0, Vec3::Ones(), 1.0).v_ned.x();
  });
}

TEST(Alloc, LandingPadFit) {  // estimate_pad over 12 corners, with noise weights and attitude
  MarkerPad pad;
  pad.n_markers = 3;
  pad.markers[0] = {0, 0.8, 0.0, 0.7, 0.0};
  pad.markers[1] = {1, 0.15, 0.2, -0.2, 0.3};
  pad.markers[2] = {2, 0.15, -0.2, -0.2, 0.0};
  const Mat3 C_cv = camera_from_ned(0.02, -0.03, 0.4, 0.0, 1.5707963267948966);
  const Vec3 p_c(0.1, -0.2, -6.0);
  PadCorners c;
  for (int m = 0; m < 3; ++m) {
    c.found[std::size_t(m)] = true;
    for (int k = 0; k < 4; ++k) {
      const Vec2 xy = pad.corner(m, k);
      ASSERT_EQ(project(kBarrel, C_cv * (Vec3(xy.x(), xy.y(), 0.0) - p_c), &c.corners[std::size_t(m)][std::size_t(k)]),
                Status::ok);
    }
  }
  PlanarFitOptions o;
  o.pixel_sigma = 0.2;
  o.attitude_cov = Mat3::Identity() * 1e-5;
  EXPECT_NO_ALLOCATION({
    const PadEstimate e = estimate_pad(pad, c, kBarrel, C_cv, p_c, Vec3::UnitZ(), o);
    g_sink = e.fit.altitude + e.fit.altitude_sigma;
  });
  EXPECT_NEAR(g_sink, 6.0, 0.01);
}

TEST(Alloc, FrameBuilders) {
  std::mt19937_64 rng(5);
  EXPECT_NO_ALLOCATION({
    for (int i = 0; i < 100; ++i) {
      const double r = test::uniform(rng, -1, 1), p = test::uniform(rng, -1, 1), y = test::uniform(rng, -3, 3);
      const Mat3 C_bv = body_from_ned(r, p, y);
      const Mat3 C_bq = body_from_ned_quaternion(0.9, r, p, y);
      const Mat3 C_gb = gimbal_from_body(y, p);
      const Mat3 C_cg = camera_from_gimbal(i % 2 ? Mount::paper : Mount::opencv);
      const Mat3 C_cv = camera_from_ned(r, p, y, -y, 1.2, Mount::opencv);
      const Vec3 p1 = camera_position(Vec3(1, 2, 3), C_bv, Vec3(0.1, 0, 0.2), C_gb, Vec3(0, 0.05, 0));
      const Vec3 p2 = camera_position(Vec3(1, 2, 3), C_bv, Vec3(0.1, 0, 0.2));
      g_sink = C_bq(0, 1) + C_cg(2, 0) + C_cv(1, 1) + p1.x() + p2.y() + is_rotation(C_cv);
    }
  });
}

TEST(Alloc, EstimateBatch) {
  for (const Intrinsics* K : {&kPlain, &kBarrel}) {
    const auto fs = frames(*K, 1000, 6);
    const std::size_t n = fs.size();
    std::vector<double> px, C, len, cam;
    for (const Frame& f : fs) {
      px.insert(px.end(), {f.uv1.x(), f.uv1.y(), f.uv2.x(), f.uv2.y()});
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) C.push_back(f.C_cv(r, c));
      len.push_back(f.length);
      cam.insert(cam.end(), {f.p_c.x(), f.p_c.y(), f.p_c.z()});
    }
    px[4 * 10] = NAN;  // a failing frame
    std::vector<Status> st(n);
    std::vector<double> alt(n), dep(2 * n), pts(6 * n), cen(3 * n);
    BatchInput in;
    in.n = n; in.pixels = px.data(); in.C_cv = C.data(); in.length = len.data(); in.camera_ned = cam.data();
    EXPECT_NO_ALLOCATION(estimate_batch(*K, in, BatchOutput{st.data(), alt.data(), dep.data(), pts.data(), cen.data()}));
    EXPECT_NO_ALLOCATION(estimate_batch(*K, in, BatchOutput{st.data(), alt.data(), nullptr, nullptr, nullptr}));
    in.C_cv_stride = in.length_stride = 0;
    in.camera_ned = nullptr;
    EXPECT_NO_ALLOCATION(estimate_batch(*K, in, BatchOutput{st.data(), alt.data(), dep.data(), pts.data(), cen.data()}));
    EXPECT_EQ(st[10], Status::non_finite_input);
  }
}
