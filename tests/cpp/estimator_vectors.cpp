// estimator_vectors: the estimator's outputs at 300 seeded poses, printed as hex floats (%a), one
// value per line "name index value". Run on x86-64 and, cross-built, under qemu on aarch64 and
// armhf; tests/cmake/compare_vectors.py compares the files value by value and reports the largest
// difference in ULPs and in the tests' relative terms (docs/onboard.md). Poses and noise come
// from a xorshift generator and plain arithmetic, so every architecture sees the same inputs.
#include <cmath>
#include <cstdio>

#include "relalt/estimator.hpp"

namespace {

using namespace relalt;

struct Rng {
  unsigned long long s = 0x2545F4914F6CDD1Dull;
  double uniform(double lo, double hi) {
    s ^= s << 13; s ^= s >> 7; s ^= s << 17;
    return lo + (hi - lo) * (static_cast<double>(s >> 11) * (1.0 / 9007199254740992.0));
  }
};

void put(const char* name, int i, double v) { std::printf("%s %d %a\n", name, i, v); }
template <typename M>
void put(const char* name, int i, const M& m) {
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) put(name, i, m(r, c));
}

}  // namespace

int main() {
  Rng rng;
  const Intrinsics K{1400.0, 1402.0, 959.5, 539.5, {-0.08, 0.012, 2e-4, -3e-4, 0.0}};
  NoiseModel noise = NoiseModel::pixels(1.0);
  noise.length_sigma = 0.05;
  noise.camera_cov = Mat3::Identity() * 0.25;
  TargetFilter filter;
  const Vec2 square[4] = {{-0.5, 0.5}, {0.5, 0.5}, {0.5, -0.5}, {-0.5, -0.5}};
  const KnownShape shape = KnownShape::from_points(square, 4);
  for (int i = 0; i < 300; ++i) {
    const double roll = rng.uniform(-0.5, 0.5), pitch = rng.uniform(-0.5, 0.5), yaw = rng.uniform(-3.1, 3.1);
    const double el = rng.uniform(0.6, 1.57);
    const Mat3 C_cv = camera_from_ned(roll, pitch, yaw, rng.uniform(-3.1, 3.1), el);
    noise.attitude_cov = attitude_cov_from_angles(roll, pitch, yaw, 0.0, el,
                                                  Eigen::Matrix<double, 5, 1>::Constant(0.003));
    // One draw per statement: the order in which a call's arguments are evaluated is
    // unspecified (GCC differs between x86-64 and aarch64), and every target must see the same inputs.
    const double pn = rng.uniform(-100, 100), pe = rng.uniform(-100, 100), pd = -rng.uniform(5, 300);
    const Vec3 p_c(pn, pe, pd);
    // Pixels near the principal point (the camera looks down: C_cv(2, 2) large enough).
    const double du = rng.uniform(-600, 600), dv = rng.uniform(-400, 400), len = rng.uniform(20, 300);
    const double a = rng.uniform(-3.1, 3.1);
    const Vec2 uv1(959.5 + du, 539.5 + dv), uv2(959.5 + du + len * std::cos(a), 539.5 + dv + len * std::sin(a));
    const double l = rng.uniform(0.5, 10.0);
    const Estimate e = estimate(uv1, uv2, K, C_cv, l, p_c);
    put("status", i, static_cast<double>(e.status));
    put("h", i, e.altitude);
    put("centroid", i, e.centroid_ned);
    const EstimateWithCovariance u = estimate_with_uncertainty(uv1, uv2, K, C_cv, l, noise, p_c);
    put("sigma_h", i, u.altitude_sigma);
    put("centroid_cov", i, u.centroid_cov);
    // The filter follows a smooth track (so it fuses rather than gates), with this pose's R.
    const double t = 0.1 * i;
    const Mat3 R = u.status == Status::ok ? Mat3(u.centroid_cov) : Mat3(Mat3::Identity());
    const double zn = 3.0 * t + 0.1 * rng.uniform(-1, 1);
    const double ze = -2.0 * t + 0.1 * rng.uniform(-1, 1);
    const double zd = 0.05 * rng.uniform(-1, 1);
    const Vec3 z(zn, ze, zd);
    const FilterUpdate f = filter.update(t, z, R);
    put("filter_status", i, static_cast<double>(f.status));
    put("filter_x", i, filter.state());
    put("filter_P", i, filter.covariance());
    Vec2 px[4];
    const double s = rng.uniform(30, 200);
    for (int k = 0; k < 4; ++k) px[k] = uv1 + s * Vec2(square[k].x() + 0.01 * k, -square[k].y());
    const ShapeEstimate se = estimate_shape(px, 4, K, C_cv, shape, p_c);
    put("shape_status", i, static_cast<double>(se.status));
    put("shape_h", i, se.altitude);
    put("shape_sigma_h", i, se.altitude_sigma);
  }
  return 0;
}
