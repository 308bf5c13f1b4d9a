// selftest.cpp — relalt's estimator on a Cortex-M7 (QEMU mps2-an500), bare metal.
//
// Runs relalt::estimate, relalt::estimate_with_uncertainty (through the out-of-line forwarders
// of entries.hpp) and relalt::TargetFilter::update on cases whose truth is built here,
// independently of the library: a camera posed by a hand-written look-at (not frames.hpp) over
// known ground points, projected by the suite's pinhole oracle (tests/cpp/pinhole_oracle.hpp:
// OpenCV's model written out, not camera.hpp), the pixels fed back in. Then bad inputs and their statuses. Prints one PASS/FAIL line per
// check through semihosting and returns 0 only if every check passed (startup.c turns that into
// QEMU's exit status).
//
// Also checked here, because only the target can tell:
//   - no heap: malloc & co. are wrapped (-Wl,--wrap=...); while the estimator runs the guard is
//     armed and any call counts as a failure (the guard itself is tested to fire);
//   - stack: the free stack is painted before each entry point and the high-water mark read
//     back, a measured figure to set beside stack_report.py's static bound.
//
// RELALT_M7_INJECT_FAULT=1 flips the sign of the expected h of the first case: the self-test
// must then FAIL (scripts/cortex-m7.sh builds and runs that variant to prove it can).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>

#include "entries.hpp"
#include "pinhole_oracle.hpp"
#include "semihost.h"

#ifndef RELALT_M7_INJECT_FAULT
#define RELALT_M7_INJECT_FAULT 0
#endif

constexpr double kPi = 3.14159265358979323846;

using relalt::Intrinsics;
using relalt::Mat3;
using relalt::Status;
using relalt::Vec2;
using relalt::Vec3;

// ---------------------------------------------------------------------------------------------
// Heap guard: the estimator path must not allocate. newlib's malloc family is wrapped at link
// time; armed, every call is counted (and still served, so the test goes on and reports it).
extern "C" {
void* __real_malloc(size_t);
void* __real__malloc_r(void*, size_t);
void* __real_calloc(size_t, size_t);
void* __real__calloc_r(void*, size_t, size_t);
void* __real_realloc(void*, size_t);
void* __real__realloc_r(void*, void*, size_t);
}
static volatile bool g_heap_armed = false;
static volatile int g_heap_calls = 0;
static void heap_hit() {
  if (g_heap_armed) g_heap_calls = g_heap_calls + 1;
}
extern "C" {
void* __wrap_malloc(size_t n) { heap_hit(); return __real_malloc(n); }
void* __wrap__malloc_r(void* r, size_t n) { heap_hit(); return __real__malloc_r(r, n); }
void* __wrap_calloc(size_t a, size_t b) { heap_hit(); return __real_calloc(a, b); }
void* __wrap__calloc_r(void* r, size_t a, size_t b) { heap_hit(); return __real__calloc_r(r, a, b); }
void* __wrap_realloc(void* p, size_t n) { heap_hit(); return __real_realloc(p, n); }
void* __wrap__realloc_r(void* r, void* p, size_t n) { heap_hit(); return __real__realloc_r(r, p, n); }
}

// ---------------------------------------------------------------------------------------------
// Output: semihosting strings only, numbers formatted here (newlib's printf of a double
// allocates, and pulls ~20 KB of code that has nothing to do with the estimator).
static void put(const char* s) { sh_write0(s); }

static void put_int(long long v) {
  char buf[24];
  int i = 23;
  buf[i] = '\0';
  const bool neg = v < 0;
  unsigned long long u = neg ? 0ULL - static_cast<unsigned long long>(v) : static_cast<unsigned long long>(v);
  do {
    buf[--i] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u != 0);
  if (neg) buf[--i] = '-';
  put(buf + i);
}

/// x with 9 significant digits in scientific form (enough to see a 1e-9 relative error).
static void put_num(double x) {
  if (std::isnan(x)) return put("nan");
  if (std::isinf(x)) return put(x > 0 ? "inf" : "-inf");
  if (x == 0.0) return put("0");
  if (x < 0) {
    put("-");
    x = -x;
  }
  int e = 0;
  while (x >= 10.0) x /= 10.0, ++e;
  while (x < 1.0) x *= 10.0, --e;
  long long m = std::llround(x * 1e8);
  if (m >= 1000000000LL) m /= 10, ++e;
  char buf[16];
  buf[0] = static_cast<char>('0' + m / 100000000LL);
  buf[1] = '.';
  long long rest = m % 100000000LL;
  for (int k = 9; k >= 2; --k) buf[k] = static_cast<char>('0' + rest % 10), rest /= 10;
  buf[10] = '\0';
  put(buf);
  put("e");
  put_int(e);
}

static int g_pass = 0, g_fail = 0;

static bool check(bool ok, const char* what) {
  put(ok ? "PASS " : "FAIL ");
  put(what);
  put("\n");
  (ok ? g_pass : g_fail)++;
  return ok;
}

/// |got − want| <= tol, with both numbers printed on failure.
static bool check_near(double got, double want, double tol, const char* what) {
  const bool ok = std::abs(got - want) <= tol;  // false for NaN
  put(ok ? "PASS " : "FAIL ");
  put(what);
  if (!ok) {
    put(": got ");
    put_num(got);
    put(", want ");
    put_num(want);
    put(" +- ");
    put_num(tol);
  }
  put("\n");
  (ok ? g_pass : g_fail)++;
  return ok;
}

static bool check_status(Status got, Status want, const char* what) {
  const bool ok = got == want;
  put(ok ? "PASS " : "FAIL ");
  put(what);
  if (!ok) {
    put(": got ");
    put(relalt::to_string(got));
    put(", want ");
    put(relalt::to_string(want));
  }
  put("\n");
  (ok ? g_pass : g_fail)++;
  return ok;
}

// ---------------------------------------------------------------------------------------------
// Stack high-water: paint the free stack below the caller's frame, run f, find the deepest word
// that changed. The figure includes run_measured's own small frame and the call into f.
extern "C" uint32_t __stack_limit;
static constexpr uint32_t kPaint = 0xA5C3E1F0u;

template <class F>
__attribute__((noinline)) static uint32_t stack_high_water(F&& f) {
  uint32_t* const lo = &__stack_limit;
  uint32_t* sp;
  __asm volatile("mov %0, sp" : "=r"(sp));
  uint32_t* const top = sp - 16;  // leave this frame's red zone alone
  for (uint32_t* w = lo; w < top; ++w) *w = kPaint;
  f();
  uint32_t* w = lo;
  while (w < top && *w == kPaint) ++w;
  return static_cast<uint32_t>(reinterpret_cast<uintptr_t>(sp) - reinterpret_cast<uintptr_t>(w));
}

// ---------------------------------------------------------------------------------------------
// Independent truth: the camera pose and the projection, written from the conventions
// (docs/design.md, Conventions: NED; camera x right = u, y down = v, z along the optical axis) only.

struct V3 {
  double x, y, z;
};
static V3 sub(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
static V3 add(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
static V3 mul(double k, V3 a) { return {k * a.x, k * a.y, k * a.z}; }
static double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
static V3 normalize(V3 a) { return mul(1.0 / std::sqrt(dot(a, a)), a); }

/// Camera at p looking at `target`, image "up" (−y) toward the horizontal heading `heading`
/// (rad from north), then rolled by `roll` about the optical axis. Rows of C_cv = the camera
/// axes in NED components.
struct Camera {
  V3 p, x, y, z;
  Mat3 C_cv() const {
    Mat3 C;
    C << x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z;
    return C;
  }
  Vec3 p_ned() const { return Vec3(p.x, p.y, p.z); }
};

static Camera look_at(V3 p, V3 target, double heading, double roll) {
  Camera c;
  c.p = p;
  c.z = normalize(sub(target, p));
  const V3 fwd{std::cos(heading), std::sin(heading), 0.0};
  const V3 up = normalize(sub(fwd, mul(dot(fwd, c.z), c.z)));  // image up, ⟂ optical axis
  const V3 y0 = mul(-1.0, up), x0 = cross(y0, c.z);          // x = y × z (right-handed)
  c.x = add(mul(std::cos(roll), x0), mul(std::sin(roll), y0));
  c.y = add(mul(-std::sin(roll), x0), mul(std::cos(roll), y0));
  return c;
}

/// Pinhole + OpenCV's distortion (k1, k2, p1, p2, k3): the suite's oracle (tests/cpp/
/// pinhole_oracle.hpp, written out from OpenCV's documentation and checked against
/// cv::projectPoints on the host), through this file's own camera pose.
static Vec2 project(const Camera& c, const Intrinsics& K, V3 P) {
  return relalt::test::project(K, c.C_cv(), c.p_ned(), Vec3(P.x, P.y, P.z));
}

static Intrinsics pinhole() {
  Intrinsics K;
  K.fx = 1400.0, K.fy = 1400.0, K.cx = 959.5, K.cy = 539.5;
  return K;
}

static double dist(const Vec3& a, V3 b) { return std::sqrt(dot(sub({a.x(), a.y(), a.z()}, b), sub({a.x(), a.y(), a.z()}, b))); }

static bool all_nan(const relalt::Estimate& e) {
  return std::isnan(e.altitude) && e.depths.array().isNaN().all() &&
         e.points_ned.array().isNaN().all() && e.centroid_ned.array().isNaN().all();
}

/// Hand-written Cholesky: true iff the symmetric N×N matrix is positive definite.
template <int N>
static bool positive_definite(const Eigen::Matrix<double, N, N>& A) {
  double L[N][N] = {};
  for (int j = 0; j < N; ++j) {
    double d = A(j, j);
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
    if (!(d > 0.0)) return false;
    L[j][j] = std::sqrt(d);
    for (int i = j + 1; i < N; ++i) {
      double s = A(i, j);
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
      L[i][j] = s / L[j][j];
    }
  }
  return true;
}

template <int N>
static bool symmetric_finite(const Eigen::Matrix<double, N, N>& A) {
  if (!A.allFinite()) return false;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < i; ++j)
      if (std::abs(A(i, j) - A(j, i)) > 1e-12 * (std::abs(A(i, i)) + std::abs(A(j, j)))) return false;
  return true;
}

// ---------------------------------------------------------------------------------------------
// A scene: camera, intrinsics, two ground points, the plane normal, the true h.
struct Scene {
  const char* name;
  Camera cam;
  Intrinsics K;
  V3 P, Q;
  V3 n;      ///< unit plane normal, NED
  double h;  ///< true distance from the camera to the plane along n
  double tol_rel;
};

static Scene scene_nadir() {
  // Nadir, heading north, 50 m over level ground; a 4.5 m target, north end to the east.
  Scene s{"nadir", look_at({0, 0, -50}, {0, 0, 0}, 0.0, 0.0), pinhole(), {3.0, -2.0, 0.0},
          {3.0, 2.5, 0.0}, {0, 0, 1}, 50.0, 1e-12};
  return s;
}

static Scene scene_oblique() {
  // Heading 135° (tr C_cv < 1: the paper's Eq. 14 returns −h here), 120 m up, looking at a
  // point 60 m ahead, rolled 0.1 rad; a 4.5 m target across the line of sight.
  const double psi = 135.0 * kPi / 180.0;
  const V3 p{10, -20, -120};
  const V3 c{10 + 60 * std::cos(psi), -20 + 60 * std::sin(psi), 0};
  const V3 half{2.25 * std::cos(0.5), 2.25 * std::sin(0.5), 0};
  Scene s{"oblique", look_at(p, c, psi, 0.1), pinhole(), sub(c, half), add(c, half), {0, 0, 1},
          120.0, 1e-12};
  return s;
}

static Scene scene_distorted() {
  // Distorted lens, heading −60°, ground 3 m below the datum (down = +3): h = 83.5.
  Intrinsics K = pinhole();
  K.distortion = {-0.08, 0.03, 1e-4, -2e-4, 0.0};
  const double psi = -60.0 * kPi / 180.0;
  const V3 p{100, 50, -80.5};
  const V3 c{100 + 40 * std::cos(psi), 50 + 40 * std::sin(psi), 3.0};
  const V3 half{3.0 * std::cos(1.2), 3.0 * std::sin(1.2), 0};
  Scene s{"distorted", look_at(p, c, psi, -0.05), K, sub(c, half), add(c, half), {0, 0, 1},
          83.5, 1e-9};
  return s;
}

static Scene scene_slope() {
  // A known slope: plane through (0, 0, 2) with normal ∝ (0.1, −0.05, 1); the target lies in it.
  const V3 n = normalize({0.1, -0.05, 1.0});
  const V3 o{0, 0, 2};
  const V3 u = normalize(cross(n, {0, 0, 1})), w = cross(n, u);  // in-plane axes
  const V3 c = add(o, add(mul(30.0, u), mul(-12.0, w)));
  const V3 p{-20, 15, -70};
  Scene s{"slope", look_at(p, c, 0.7, 0.0), pinhole(), sub(c, mul(2.0, add(u, w))),
          add(c, mul(2.0, add(u, w))), n, dot(n, sub(o, p)), 1e-12};
  return s;
}

static double length_of(const Scene& s) { return std::sqrt(dot(sub(s.P, s.Q), sub(s.P, s.Q))); }

static void test_scene(const Scene& s, bool inject_fault) {
  const Vec2 uv1 = project(s.cam, s.K, s.P), uv2 = project(s.cam, s.K, s.Q);
  const double l = length_of(s);
  g_heap_armed = true;
  const relalt::Estimate e = relalt_m7::estimate(uv1, uv2, s.K, s.cam.C_cv(), l, s.cam.p_ned(),
                                                 Vec3(s.n.x, s.n.y, s.n.z));
  g_heap_armed = false;
  put("# ");
  put(s.name);
  put(": h = ");
  put_num(e.altitude);
  put(" m (truth ");
  put_num(s.h);
  put(")\n");
  check_status(e.status, Status::ok, "estimate status ok");
  const double want_h = inject_fault ? -s.h : s.h;
  check_near(e.altitude, want_h, s.tol_rel * s.h, "estimate h = truth");
  const double range = std::sqrt(dot(sub(s.P, s.cam.p), sub(s.P, s.cam.p)));
  check_near(dist(e.points_ned.row(0).transpose(), s.P), 0.0, 10 * s.tol_rel * range, "estimate point 1 = truth");
  check_near(dist(e.points_ned.row(1).transpose(), s.Q), 0.0, 10 * s.tol_rel * range, "estimate point 2 = truth");
  check_near(dist(e.centroid_ned, mul(0.5, add(s.P, s.Q))), 0.0, 10 * s.tol_rel * range, "estimate centroid = truth");
  check_near(e.depths.x(), range, 10 * s.tol_rel * range, "estimate range 1 = |P - p_c|");
}

static void test_sanity_nadir() {
  // the sanity fact of docs/design.md, Conventions: nadir, level, yaw 0 → north above the centre, east right of it.
  const Scene s = scene_nadir();
  const Vec2 north = project(s.cam, s.K, {5, 0, 0}), east = project(s.cam, s.K, {0, 5, 0});
  check(north.y() < s.K.cy && std::abs(north.x() - s.K.cx) < 1e-9, "truth model: north point above the image centre");
  check(east.x() > s.K.cx && std::abs(east.y() - s.K.cy) < 1e-9, "truth model: east point right of the image centre");
}

static relalt::NoiseModel full_noise() {
  relalt::NoiseModel m = relalt::NoiseModel::pixels(0.5);
  m.attitude_cov = Vec3(1e-6, 1e-6, 4e-6).asDiagonal();
  m.length_sigma = 0.02;
  m.camera_cov = Vec3(0.25, 0.25, 1.0).asDiagonal();
  return m;
}

static void test_uncertainty() {
  {
    // Nadir with pixel noise only: first order, σ_h = h·√2·σ/ℓ_px exactly (docs/design.md, The math).
    const Scene s = scene_nadir();
    const Vec2 uv1 = project(s.cam, s.K, s.P), uv2 = project(s.cam, s.K, s.Q);
    const double sigma = 0.5, l_px = (uv1 - uv2).norm();
    g_heap_armed = true;
    const relalt::EstimateWithCovariance r = relalt_m7::estimate_with_uncertainty(
        uv1, uv2, s.K, s.cam.C_cv(), length_of(s), relalt::NoiseModel::pixels(sigma),
        s.cam.p_ned(), Vec3::UnitZ());
    g_heap_armed = false;
    check_status(r.status, Status::ok, "uncertainty (nadir) status ok");
    check_near(r.altitude_sigma, s.h * std::sqrt(2.0) * sigma / l_px, 1e-9 * s.h,
               "uncertainty (nadir): sigma_h = h*sqrt(2)*sigma/l_px");
  }
  {
    // Oblique, every noise source: the estimate is estimate()'s, the blocks finite, symmetric
    // and positive definite; J_y_z's dh/du1 agrees with a central difference of estimate().
    const Scene s = scene_oblique();
    const Vec2 uv1 = project(s.cam, s.K, s.P), uv2 = project(s.cam, s.K, s.Q);
    const double l = length_of(s);
    g_heap_armed = true;
    const relalt::EstimateWithCovariance r = relalt_m7::estimate_with_uncertainty(
        uv1, uv2, s.K, s.cam.C_cv(), l, full_noise(), s.cam.p_ned(), Vec3::UnitZ());
    g_heap_armed = false;
    check_status(r.status, Status::ok, "uncertainty (oblique) status ok");
    check_near(r.altitude, s.h, 1e-12 * s.h, "uncertainty (oblique) h = truth");
    check_near(dist(r.centroid_ned, mul(0.5, add(s.P, s.Q))), 0.0, 1e-9, "uncertainty (oblique) centroid = truth");
    check(std::isfinite(r.altitude_sigma) && r.altitude_sigma > 0.0, "uncertainty: sigma_h finite and > 0");
    check(symmetric_finite(r.output_cov), "uncertainty: output covariance finite and symmetric");
    check(positive_definite(r.points_cov), "uncertainty: points covariance (6x6) positive definite");
    check(positive_definite(r.centroid_cov), "uncertainty: centroid covariance positive definite");
    check(positive_definite(r.depths_cov), "uncertainty: depths covariance positive definite");
    const double du = 1e-3;
    const double hp = relalt_m7::estimate(uv1 + Vec2(du, 0), uv2, s.K, s.cam.C_cv(), l, s.cam.p_ned(), Vec3::UnitZ()).altitude;
    const double hm = relalt_m7::estimate(uv1 - Vec2(du, 0), uv2, s.K, s.cam.C_cv(), l, s.cam.p_ned(), Vec3::UnitZ()).altitude;
    const double numeric = (hp - hm) / (2 * du);
    check_near(r.J_y_z(0, 0), numeric, 1e-5 * std::abs(numeric) + 1e-9, "uncertainty: dh/du1 = central difference");
  }
}

static void test_bad_inputs() {
  const Scene s = scene_oblique();
  const Vec2 uv1 = project(s.cam, s.K, s.P), uv2 = project(s.cam, s.K, s.Q);
  const double l = length_of(s), nan = std::numeric_limits<double>::quiet_NaN();
  const Mat3 C = s.cam.C_cv();
  const Vec3 p = s.cam.p_ned(), n = Vec3::UnitZ();
  g_heap_armed = true;
  relalt::Estimate e = relalt_m7::estimate(Vec2(nan, uv1.y()), uv2, s.K, C, l, p, n);
  g_heap_armed = false;
  check_status(e.status, Status::non_finite_input, "bad input: NaN pixel -> non_finite_input");
  check(all_nan(e), "bad input: NaN pixel -> every number NaN");
  check_status(relalt_m7::estimate(uv1, uv2, s.K, C, 0.0, p, n).status, Status::bad_length, "bad input: l = 0 -> bad_length");
  check_status(relalt_m7::estimate(uv1, uv2, s.K, C, -4.5, p, n).status, Status::bad_length, "bad input: l < 0 -> bad_length");
  Intrinsics K0 = s.K;
  K0.fx = 0.0;
  check_status(relalt_m7::estimate(uv1, uv2, K0, C, l, p, n).status, Status::bad_intrinsics, "bad input: fx = 0 -> bad_intrinsics");
  check_status(relalt_m7::estimate(uv1, uv2, s.K, 1.01 * C, l, p, n).status, Status::bad_rotation, "bad input: C_cv scaled 1.01 -> bad_rotation");
  Mat3 Cn = C;
  Cn(1, 2) = nan;
  check_status(relalt_m7::estimate(uv1, uv2, s.K, Cn, l, p, n).status, Status::non_finite_input, "bad input: NaN in C_cv -> non_finite_input");
  check_status(relalt_m7::estimate(uv1, uv1, s.K, C, l, p, n).status, Status::coincident_points, "bad input: same pixel twice -> coincident_points");
  check_status(relalt_m7::estimate(uv1, uv2, s.K, C, l, p, Vec3::Zero()).status, Status::bad_plane_normal, "bad input: zero plane normal -> bad_plane_normal");
  // A camera looking at the horizon (optical axis north, level): a pixel above the centre
  // looks up, one on the centre row grazes the horizon.
  Camera level;  // built by hand: look_at() needs a heading off the optical axis
  level.p = {0, 0, -50};
  level.z = {1, 0, 0};  // north
  level.y = {0, 0, 1};  // image down = down
  level.x = {0, 1, 0};  // image right = east

  const Vec2 below = project(level, s.K, {100, 1, -40}), above(959.5, 300.0);
  check_status(relalt_m7::estimate(below, above, s.K, level.C_cv(), 4.5, level.p_ned(), n).status,
               Status::ray_above_horizon, "bad input: ray above the horizon -> ray_above_horizon");
  g_heap_armed = true;
  const relalt::EstimateWithCovariance r1 = relalt_m7::estimate_with_uncertainty(Vec2(nan, 1.0), uv2, s.K, C, l, full_noise(), p, n);
  relalt::NoiseModel bad = full_noise();
  bad.pixel1_cov(0, 0) = -1.0;
  const relalt::EstimateWithCovariance r2 = relalt_m7::estimate_with_uncertainty(uv1, uv2, s.K, C, l, bad, p, n);
  g_heap_armed = false;
  check_status(r1.status, Status::non_finite_input, "bad input: uncertainty with NaN pixel -> non_finite_input");
  check(std::isnan(r1.altitude_sigma) && r1.centroid_cov.array().isNaN().all(), "bad input: uncertainty failure -> NaN covariance");
  check_status(r2.status, Status::bad_covariance, "bad input: indefinite pixel covariance -> bad_covariance");
}

/// Deterministic noise in [−a, a] (an LCG, so every run sees the same pixels).
static double noise(uint32_t& state, double a) {
  state = state * 1664525u + 1013904223u;
  return a * (2.0 * (static_cast<double>(state >> 8) / 16777216.0) - 1.0);
}

static void test_filter() {
  // A 4.5 m target moving at (1.5, −0.8, 0) m/s on level ground; the camera follows 40 m behind
  // and 60 m above, at 10 Hz for 3 s; pixels with ±0.5 px uniform noise (σ ≈ 0.29 px).
  const V3 c0{20, -10, 0}, vel{1.5, -0.8, 0};
  const V3 half{2.25 * std::cos(0.4), 2.25 * std::sin(0.4), 0};
  const Intrinsics K = pinhole();
  relalt::NoiseModel nm = relalt::NoiseModel::pixels(0.3);
  nm.attitude_cov = Vec3(1e-7, 1e-7, 1e-7).asDiagonal();
  relalt::TargetFilter f;
  uint32_t rng = 12345u;
  int accepted = 0, frames = 0;
  double t = 0.0;
  V3 c = c0;
  for (int k = 0; k < 30; ++k, ++frames) {
    t = 0.1 * k;
    c = add(c0, mul(t, vel));
    const Camera cam = look_at(add(c, {-40, 0, -60}), c, 0.0, 0.0);
    const Vec2 uv1 = project(cam, K, sub(c, half)) + Vec2(noise(rng, 0.5), noise(rng, 0.5));
    const Vec2 uv2 = project(cam, K, add(c, half)) + Vec2(noise(rng, 0.5), noise(rng, 0.5));
    g_heap_armed = true;
    const relalt::EstimateWithCovariance e = relalt_m7::estimate_with_uncertainty(uv1, uv2, K, cam.C_cv(), 4.5, nm, cam.p_ned(), Vec3::UnitZ());
    const relalt::FilterUpdate u = f.update(t, e);
    g_heap_armed = false;
    if (u.status == Status::ok && u.accepted) ++accepted;
  }
  check(accepted == frames, "filter: every in-model measurement accepted");
  const Vec3 p = f.position(), v = f.velocity();
  const double ep = dist(p, c), ev = dist(v, vel);
  put("# filter after 3 s: |p - truth| = ");
  put_num(ep);
  put(" m, |v - truth| = ");
  put_num(ev);
  put(" m/s, sigma_p = ");
  put_num(std::sqrt(f.position_cov().trace()));
  put(", sigma_v = ");
  put_num(std::sqrt(f.velocity_cov().trace()));
  put("\n");
  check(f.valid(), "filter: state valid");
  check(ep < 0.5 && ep < 4.0 * std::sqrt(f.position_cov().trace()), "filter: position near the truth (< 0.5 m and < 4 sigma)");
  check(ev < 0.5 && ev < 4.0 * std::sqrt(f.velocity_cov().trace()), "filter: velocity near the truth (< 0.5 m/s and < 4 sigma)");
  check(positive_definite(f.covariance()), "filter: covariance positive definite");

  // A measurement 50 m off is gated out, and the state keeps tracking the truth.
  const Mat3 R = Vec3(0.04, 0.04, 0.09).asDiagonal();
  g_heap_armed = true;
  const relalt::FilterUpdate out = f.update(t + 0.1, Vec3(c.x + 50, c.y, c.z), R);
  g_heap_armed = false;
  check_status(out.status, Status::rejected_outlier, "filter: 50 m jump -> rejected_outlier");
  check(!out.accepted && dist(f.position(), add(c, mul(0.1, vel))) < 0.5, "filter: rejected measurement left the state on the truth");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  check_status(f.update(t + 0.2, Vec3(nan, 0, 0), R).status, Status::non_finite_input, "filter: NaN measurement -> non_finite_input");
  check_status(f.update(t - 1.0, Vec3(c.x, c.y, c.z), R).status, Status::bad_time, "filter: earlier time -> bad_time");
  check_status(f.update(t + 0.2, Vec3(c.x, c.y, c.z), -R).status, Status::bad_covariance, "filter: negative R -> bad_covariance");
}

static void test_heap_guard() {
  // The guard must be able to fire: an allocation while armed is counted.
  void* (*volatile alloc)(size_t) = std::malloc;
  const int before = g_heap_calls;
  g_heap_armed = true;
  void* q = alloc(16);
  g_heap_armed = false;
  std::free(q);
  // > not ==: newlib's malloc() calls _malloc_r(), and both are wrapped.
  check(g_heap_calls > before, "heap guard: an allocation while armed is caught");
  g_heap_calls = before;
}

static void test_stack() {
  // Measured high-water marks of the three entry points (oblique scene, distorted scene for
  // estimate, whose reference path runs only for distortion or near-threshold frames).
  const Scene s = scene_distorted();
  const Vec2 uv1 = project(s.cam, s.K, s.P), uv2 = project(s.cam, s.K, s.Q);
  const double l = length_of(s);
  relalt::Estimate e;
  relalt::EstimateWithCovariance r;
  const uint32_t s1 = stack_high_water([&] { e = relalt_m7::estimate(uv1, uv2, s.K, s.cam.C_cv(), l, s.cam.p_ned(), Vec3::UnitZ()); });
  const uint32_t s1b = stack_high_water([&] { e = relalt_m7::estimate(uv1, uv1, s.K, s.cam.C_cv(), l, s.cam.p_ned(), Vec3::UnitZ()); });
  // Constructed in place (guaranteed elision), so that no 2.7 KB temporary of this probe lands
  // in the measured stack.
  const uint32_t s2 = stack_high_water([&] {
    ::new (static_cast<void*>(&r)) relalt::EstimateWithCovariance(relalt_m7::estimate_with_uncertainty(
        uv1, uv2, s.K, s.cam.C_cv(), l, full_noise(), s.cam.p_ned(), Vec3::UnitZ()));
  });
  relalt::TargetFilter f;
  f.update(0.0, r);
  relalt::FilterUpdate u;
  const uint32_t s3 = stack_high_water([&] { u = f.update(0.1, r); });
  put("# measured stack high-water [bytes]: estimate ");
  put_int(s1);
  put(" (failing frame ");
  put_int(s1b);
  put("), estimate_with_uncertainty ");
  put_int(s2);
  put(", TargetFilter::update ");
  put_int(s3);
  put("\n");
  check(u.status == Status::ok && r.status == Status::ok, "stack probe: the measured calls succeeded");
  check(s1 <= 4096 && s1b <= 4096, "stack: estimate high-water <= 4096 bytes (the goal)");
  check(s3 <= 4096, "stack: TargetFilter::update high-water <= 4096 bytes (the goal)");
  // Was 8.5 KB while its frame held two 2.7 KB EstimateWithCovariance values; the result is now
  // built in place in the caller's (uncertainty.hpp, detail::estimate_with_uncertainty_into).
  check(s2 <= 4096, "stack: estimate_with_uncertainty high-water <= 4096 bytes (the goal)");
}

int main() {
  put("relalt Cortex-M7 self-test (QEMU mps2-an500)\n");
  test_sanity_nadir();
  test_scene(scene_nadir(), RELALT_M7_INJECT_FAULT != 0);
  test_scene(scene_oblique(), false);
  test_scene(scene_distorted(), false);
  test_scene(scene_slope(), false);
  test_uncertainty();
  test_bad_inputs();
  test_filter();
  test_stack();
  test_heap_guard();
  check(g_heap_calls == 0, "no heap allocation on the estimator path");
  put("SUMMARY: ");
  put_int(g_pass);
  put(" passed, ");
  put_int(g_fail);
  put(" failed\n");
  put(g_fail == 0 ? "RESULT: PASS\n" : "RESULT: FAIL\n");
  return g_fail == 0 ? 0 : 1;
}
