// estimate()'s fast path and estimate_batch()'s vectorized loop against the reference
// path detail::estimate_reference(): the same status for every frame, the same numbers to 1e-12
// relative; and batch == single bit for bit, on varied frames that include every failure and
// frames near each threshold.
#include <cmath>
#include <random>
#include <vector>

#include "eigen_gtest.hpp"
#include "relalt/batch.hpp"
#include "relalt/localization.hpp"

using namespace relalt;

namespace {

const Intrinsics kPlain{1400, 1402, 959.5, 539.5, {}};
const Intrinsics kBarrel{900, 910, 640.3, 359.6, {-0.1, 0.02, 1e-4, -2e-4, 0.0}};

struct Frame {
  Vec2 uv1, uv2;
  Mat3 C_cv;
  double length;
  Vec3 p_c;
};

/// Mostly good frames; about one in eight broken or pushed near a threshold in some way.
std::vector<Frame> frames(std::size_t n, unsigned seed, const EstimateOptions& opt) {
  std::mt19937_64 rng(seed);
  auto U = [&](double a, double b) { return test::uniform(rng, a, b); };
  std::vector<Frame> out;
  while (out.size() < n) {
    Frame f;
    f.C_cv = camera_from_ned(U(-0.5, 0.5), U(-0.5, 0.5), U(-3.1, 3.1), U(-3.1, 3.1), U(0.2, 1.57));
    f.length = U(0.5, 20);
    f.p_c = Vec3(U(-1000, 1000), U(-1000, 1000), -U(1, 800));
    f.uv1 = Vec2(U(0, 1919), U(0, 1079));
    f.uv2 = f.uv1 + Vec2(U(-300, 300), U(-300, 300));
    switch (static_cast<int>(U(0, 64))) {
      case 0: f.uv1.x() = NAN; break;
      case 1: f.uv2.y() = INFINITY; break;
      case 2: f.length = -f.length; break;
      case 3: f.length = NAN; break;
      case 4: f.C_cv(1, 2) += 0.01; break;                       // not a rotation
      case 5: f.C_cv *= 1.0 + 0.9 * opt.rotation_tolerance; break;  // a rotation, barely
      case 6: f.C_cv(2, 2) = NAN; break;
      case 7: f.p_c.y() = NAN; break;
      case 8: f.uv2 = f.uv1; break;                                     // coincident
      case 9: f.uv2 = f.uv1 + Vec2(1e-9, 0); break;                     // nearly coincident
      case 10: f.uv1 = Vec2(1e12, -1e12); break;                        // far outside the image
      case 11: f.uv1 = Vec2(1e300, 1e300); break;                       // overflow on the way
      case 12: f.p_c.x() = 1e150; break;                                // beyond the fast bounds
      case 13: f.length = 1e120; break;
      case 14: f.C_cv = -f.C_cv; break;                                 // det < 0
      case 15: f.C_cv = camera_from_ned(0, 0, U(-3, 3), 0, U(-0.1, 0.1)); break;  // horizon view
      default: break;
    }
    out.push_back(f);
  }
  return out;
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

/// e equals the reference r: the same status; numbers to 1e-12 relative, or to the rounding of
/// an ill-conditioned frame, 4e-15 × cond (~20 ε) with cond = (‖a‖ + ‖b‖)/‖a − b‖ = (λ1 + λ2)/l
/// (two points a hair apart: the rounding of either path is amplified by cond).
void expect_same(const Estimate& e, const Estimate& r, double length, double h, const char* what,
                 std::size_t i) {
  ASSERT_EQ(e.status, r.status) << what << " frame " << i;
  if (r.status != Status::ok) {
    EXPECT_TRUE(std::isnan(e.altitude) && e.points_ned.array().isNaN().all()) << what << " frame " << i;
    return;
  }
  const double cond = (r.depths.x() + r.depths.y()) / length;
  const double tol = std::max(1e-12, 4e-15 * cond);
  EXPECT_LE(rel(e.altitude, r.altitude), tol) << what << " frame " << i << " cond " << cond;
  EXPECT_LE(rel(e.depths.x(), r.depths.x()), tol) << what << " frame " << i;
  EXPECT_LE(rel(e.depths.y(), r.depths.y()), tol) << what << " frame " << i;
  // Points relative to the scale of the geometry (they can be near 0 in NED).
  const double scale = std::max({h, r.points_ned.cwiseAbs().maxCoeff(), 1e-300});
  EXPECT_LE((e.points_ned - r.points_ned).cwiseAbs().maxCoeff() / scale, tol) << what << " frame " << i;
  EXPECT_LE((e.centroid_ned - r.centroid_ned).cwiseAbs().maxCoeff() / scale, tol) << what << " frame " << i;
}

struct Case {
  const Intrinsics* K;
  Vec3 n_ned;
  EstimateOptions opt;
};

std::vector<Case> cases() {
  EstimateOptions strict;
  strict.altitude.min_cos = 0.3;
  strict.altitude.min_separation = 1e-4;
  EstimateOptions loose;
  loose.rotation_tolerance = 2.0;  // beyond the batch's fast tolerance: every frame one by one
  loose.altitude.min_separation = 0.0;
  return {{&kPlain, Vec3::UnitZ(), {}},
          {&kBarrel, Vec3::UnitZ(), {}},
          {&kPlain, Vec3(0.1, -0.2, 2.0), {}},  // tilted plane, normal not unit length
          {&kPlain, Vec3::UnitZ(), strict},
          {&kBarrel, Vec3(0.0, 0.3, 1.0), strict},
          {&kPlain, Vec3::UnitZ(), loose}};
}

}  // namespace

TEST(FastPath, EstimateEqualsReference) {
  int ok = 0, failed = 0;
  std::size_t ci = 0;
  for (const Case& c : cases()) {
    const auto fs = frames(4000, 11, c.opt);
    for (std::size_t i = 0; i < fs.size(); ++i) {
      const Frame& f = fs[i];
      const Estimate e = estimate(f.uv1, f.uv2, *c.K, f.C_cv, f.length, f.p_c, c.n_ned, c.opt);
      const Estimate r = detail::estimate_reference(f.uv1, f.uv2, *c.K, f.C_cv, f.length, f.p_c, c.n_ned, c.opt);
      expect_same(e, r, f.length, std::abs(f.p_c.z()), ci == 0 ? "estimate, case 0" : ci == 1 ? "estimate, case 1" : ci == 2 ? "estimate, case 2" : ci == 3 ? "estimate, case 3" : ci == 4 ? "estimate, case 4" : "estimate, case 5", i);
      (r.status == Status::ok ? ok : failed)++;
    }
    ++ci;
  }
  EXPECT_GT(ok, 5000);
  EXPECT_GT(failed, 1000);
}

TEST(FastPath, NearEachThreshold) {
  // Sweep one pixel so that cos α crosses min_cos, and the separation crosses min_separation:
  // the fast path must hand every frame near the edge to the reference path.
  const Mat3 C = camera_from_ned(0, 0, 0.3, 0, 0.4);  // looking well below the horizon
  EstimateOptions opt;
  opt.altitude.min_cos = 0.2;
  for (int i = 0; i <= 4000; ++i) {
    const Vec2 uv1(700, 539.5 - 1500 + i * 0.5), uv2(900, 800);
    const Estimate e = estimate(uv1, uv2, kPlain, C, 2.0, Vec3::Zero(), Vec3::UnitZ(), opt);
    const Estimate r = detail::estimate_reference(uv1, uv2, kPlain, C, 2.0, Vec3::Zero(), Vec3::UnitZ(), opt);
    expect_same(e, r, 2.0, 1.0, "cos sweep", static_cast<std::size_t>(i));
  }
  opt = {};
  opt.altitude.min_separation = 1e-3;
  for (int i = 0; i <= 4000; ++i) {
    const Vec2 uv1(900, 600), uv2(900 + i * 1e-3, 600);
    const Estimate e = estimate(uv1, uv2, kPlain, C, 2.0, Vec3::Zero(), Vec3::UnitZ(), opt);
    const Estimate r = detail::estimate_reference(uv1, uv2, kPlain, C, 2.0, Vec3::Zero(), Vec3::UnitZ(), opt);
    expect_same(e, r, 2.0, 1.0, "separation sweep", static_cast<std::size_t>(i));
  }
}

TEST(FastPath, BatchEqualsSingleBitForBit) {
  for (const Case& c : cases()) {
    const auto fs = frames(1000 + 37, 12, c.opt);  // not a multiple of the block
    const std::size_t n = fs.size();
    std::vector<double> px, C, len, cam;
    for (const Frame& f : fs) {
      px.insert(px.end(), {f.uv1.x(), f.uv1.y(), f.uv2.x(), f.uv2.y()});
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) C.push_back(f.C_cv(r, k));
      len.push_back(f.length);
      cam.insert(cam.end(), {f.p_c.x(), f.p_c.y(), f.p_c.z()});
    }
    for (int variant = 0; variant < 3; ++variant) {
      BatchInput in;
      in.n = n; in.pixels = px.data(); in.C_cv = C.data(); in.length = len.data();
      in.camera_ned = cam.data();
      in.plane_normal_ned = c.n_ned;
      if (variant == 1) { in.C_cv_stride = 0; in.length_stride = 0; in.camera_stride = 0; }
      if (variant == 2) in.camera_ned = nullptr;
      std::vector<Status> st(n);
      std::vector<double> alt(n), dep(2 * n), pts(6 * n), cen(3 * n);
      estimate_batch(*c.K, in, BatchOutput{st.data(), alt.data(), dep.data(), pts.data(), cen.data()}, c.opt);
      std::vector<double> alt_only(n);
      estimate_batch(*c.K, in, BatchOutput{nullptr, alt_only.data(), nullptr, nullptr, nullptr}, c.opt);
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t ic = variant == 1 ? 0 : i;
        const Mat3 R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&C[9 * ic]);
        const Vec3 p = variant == 2 ? Vec3::Zero() : Vec3(cam[3 * ic], cam[3 * ic + 1], cam[3 * ic + 2]);
        const Vec2 uv1(px[4 * i], px[4 * i + 1]), uv2(px[4 * i + 2], px[4 * i + 3]);
        const Estimate e = estimate(uv1, uv2, *c.K, R, len[ic], p, c.n_ned, c.opt);
        ASSERT_EQ(st[i], e.status) << "variant " << variant << " frame " << i;
        // Bit for bit (NaN where failed): compare as the same double or both NaN.
        auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
        ASSERT_TRUE(same(alt[i], e.altitude)) << "variant " << variant << " frame " << i;
        ASSERT_TRUE(same(alt_only[i], e.altitude)) << "variant " << variant << " frame " << i;
        ASSERT_TRUE(same(dep[2 * i], e.depths.x()) && same(dep[2 * i + 1], e.depths.y())) << i;
        for (int k = 0; k < 6; ++k) ASSERT_TRUE(same(pts[6 * i + k], e.points_ned(k / 3, k % 3))) << i;
        for (int k = 0; k < 3; ++k) ASSERT_TRUE(same(cen[3 * i + k], e.centroid_ned[k])) << i;
        // And the reference path agrees with both.
        expect_same(e, detail::estimate_reference(uv1, uv2, *c.K, R, len[ic], p, c.n_ned, c.opt),
                    len[ic], std::abs(p.z()) + 1.0, "batch", i);
      }
    }
  }
}
