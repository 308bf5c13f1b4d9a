// The bad-input matrix of docs/robustness.md, C++ side: every case is its own test (its own
// ctest entry), and after every bad call a good call still succeeds (no hidden state).
//
//   NonFinite/Sweep.*   NaN, +Inf and −Inf in every scalar of every argument of estimate,
//                       localize_flat, estimate_from_bearings, altitude_from_bearings, project,
//                       unproject, undistort, velocity_from_fixes, estimate_batch, paper_altitude:
//                       the documented status, and NaN (or untouched) outputs.
//   Cases/Named.*       zero/negative length and focal length, pixels far outside the image,
//                       coincident points, rays at or above the horizon, points behind the camera,
//                       rotations that are not orthonormal (tolerance 1e-6), degenerate normals,
//                       out-of-range magnitudes, time stamps, options, null batch arrays.
#include <cctype>
#include <cfloat>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "eigen_gtest.hpp"
#include "relalt/batch.hpp"
#include "relalt/localization.hpp"
#include "relalt/paper.hpp"

using namespace relalt;
using relalt::test::deg;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

const Intrinsics kK{900, 910, 640.3, 359.6, {-0.1, 0.02, 1e-4, -2e-4, 0.001}};
const Intrinsics kPinhole{1000, 1000, 640, 360, {}};

Mat3 nadir(double yaw = 0.3) { return camera_from_ned(0.02, -0.03, yaw, 0, deg(90)); }
Mat3 level_nadir() { return camera_from_ned(0, 0, 0.3, 0, deg(90)); }
Mat3 forward() { return camera_from_ned(0, 0, 0, 0, 0); }

std::vector<std::pair<std::string, double*>> intrinsics_scalars(Intrinsics& K) {
  return {{"fx", &K.fx},
          {"fy", &K.fy},
          {"cx", &K.cx},
          {"cy", &K.cy},
          {"k1", &K.distortion[0]},
          {"k2", &K.distortion[1]},
          {"p1", &K.distortion[2]},
          {"p2", &K.distortion[3]},
          {"k3", &K.distortion[4]}};
}

template <typename M>
void add_scalars(std::vector<std::pair<std::string, double*>>& out, const std::string& name, M& m) {
  static const char* xyz[] = {"x", "y", "z"};
  static const char* uv[] = {"u", "v"};
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      std::string s = name + "_";
      if (m.cols() > 1) s += std::to_string(i) + std::to_string(j);
      else if (m.rows() == 2) s += uv[i];
      else s += xyz[i];
      out.emplace_back(s, &m(i, j));
    }
}

}  // namespace

namespace relalt {
// Readable gtest messages: statuses by name.
void PrintTo(Status s, std::ostream* os) { *os << to_string(s); }
}  // namespace relalt

namespace {

bool all_nan(const Estimate& e) {
  return std::isnan(e.altitude) && e.depths.array().isNaN().all() && e.points_ned.array().isNaN().all() &&
         e.centroid_ned.array().isNaN().all();
}

// ---- the sweep ------------------------------------------------------------------------------

/// What a call returned: its status, and whether its numeric outputs are all NaN (or, for
/// project/unproject/undistort, left untouched).
struct Outcome {
  Status status;
  bool outputs_failed;
};

/// One function under the sweep: its scalars by name, and a call that sets scalar `idx` (−1:
/// none) to `value`, and the status the library documents for a non-finite scalar `idx`.
struct SweptFunction {
  std::string fn;
  std::vector<std::string> names;
  std::function<Outcome(int idx, double value)> run;
  std::function<Status(const std::string& scalar)> expected;
};

template <typename Args>
std::vector<std::string> names_of() {
  Args a;
  std::vector<std::string> n;
  for (auto& s : a.scalars()) n.push_back(s.first);
  return n;
}

template <typename Args>
SweptFunction make_sweep(const std::string& fn, std::function<Status(const std::string&)> expected) {
  return SweptFunction{fn, names_of<Args>(),
               [](int idx, double v) {
                 Args a;
                 if (idx >= 0) *a.scalars()[static_cast<std::size_t>(idx)].second = v;
                 return a.call();
               },
               std::move(expected)};
}

Status intrinsics_or(const std::string& s, Status other) {
  for (const char* k : {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"})
    if (s == k) return Status::bad_intrinsics;
  return other;
}

struct EstimateArgs {
  Vec2 uv1{600, 300}, uv2{700, 420};
  Intrinsics K = kK;
  Mat3 C = nadir();
  double length = 1.5;
  Vec3 camera{10, -5, -60};
  Vec3 normal = Vec3::UnitZ();
  std::vector<std::pair<std::string, double*>> scalars() {
    std::vector<std::pair<std::string, double*>> s;
    add_scalars(s, "uv1", uv1);
    add_scalars(s, "uv2", uv2);
    for (auto& k : intrinsics_scalars(K)) s.push_back(k);
    add_scalars(s, "C_cv", C);
    s.emplace_back("length", &length);
    add_scalars(s, "camera", camera);
    add_scalars(s, "normal", normal);
    return s;
  }
  Outcome call() {
    const Estimate e = estimate(uv1, uv2, K, C, length, camera, normal);
    return {e.status, all_nan(e)};
  }
};

struct LocalizeFlatArgs {
  Vec2 uv{600, 300};
  Intrinsics K = kK;
  Mat3 C = nadir();
  double altitude = 60;
  Vec3 camera{10, -5, -60};
  Vec3 normal = Vec3::UnitZ();
  std::vector<std::pair<std::string, double*>> scalars() {
    std::vector<std::pair<std::string, double*>> s;
    add_scalars(s, "uv", uv);
    for (auto& k : intrinsics_scalars(K)) s.push_back(k);
    add_scalars(s, "C_cv", C);
    s.emplace_back("altitude", &altitude);
    add_scalars(s, "camera", camera);
    add_scalars(s, "normal", normal);
    return s;
  }
  Outcome call() {
    const Fix f = localize_flat(uv, K, C, altitude, camera, normal);
    return {f.status, f.p_ned.array().isNaN().all()};
  }
};

struct FromBearingsArgs {
  Vec3 s{-0.05, 0.02, 1}, t{0.04, -0.03, 1};
  Mat3 C = nadir();
  double length = 1.5;
  Vec3 camera{10, -5, -60};
  Vec3 normal = Vec3::UnitZ();
  std::vector<std::pair<std::string, double*>> scalars() {
    std::vector<std::pair<std::string, double*>> r;
    add_scalars(r, "s", s);
    add_scalars(r, "t", t);
    add_scalars(r, "C_cv", C);
    r.emplace_back("length", &length);
    add_scalars(r, "camera", camera);
    add_scalars(r, "normal", normal);
    return r;
  }
  Outcome call() {
    const Estimate e = estimate_from_bearings(s, t, C, length, camera, normal);
    return {e.status, all_nan(e)};
  }
};

struct AltitudeArgs {
  Vec3 s{-0.05, 0.02, 1}, t{0.04, -0.03, 1}, d{0.01, 0.02, 1};
  double length = 1.5;
  std::vector<std::pair<std::string, double*>> scalars() {
    std::vector<std::pair<std::string, double*>> r;
    add_scalars(r, "s", s);
    add_scalars(r, "t", t);
    add_scalars(r, "d", d);
    r.emplace_back("length", &length);
    return r;
  }
  Outcome call() {
    const AltitudeResult a = altitude_from_bearings(s, t, d, length);
    return {a.status, std::isnan(a.altitude) && a.depths.array().isNaN().all()};
  }
};

struct ProjectArgs {
  Intrinsics K = kK;
  Vec3 X{0.3, -0.2, 2.0};
  std::vector<std::pair<std::string, double*>> scalars() {
    auto s = intrinsics_scalars(K);
    add_scalars(s, "X", X);
    return s;
  }
  Outcome call() {
    Vec2 uv(7, 7);
    const Status s = project(K, X, &uv);
    return {s, uv == Vec2(7, 7)};
  }
};

struct UnprojectArgs {
  Intrinsics K = kK;
  Vec2 uv{100, 700};
  std::vector<std::pair<std::string, double*>> scalars() {
    auto s = intrinsics_scalars(K);
    add_scalars(s, "uv", uv);
    return s;
  }
  Outcome call() {
    Vec3 b(7, 7, 7);
    const Status s = unproject(K, uv, &b);
    return {s, b == Vec3(7, 7, 7)};
  }
};

struct UndistortArgs : UnprojectArgs {
  Outcome call() {
    Vec2 xy(7, 7);
    const Status s = undistort(K, uv, &xy);
    return {s, xy == Vec2(7, 7)};
  }
};

struct VelocityArgs {
  Vec3 p0{1, 2, 3}, p1{2, 0, 3};
  double t0 = 10.0, t1 = 10.5;
  std::vector<std::pair<std::string, double*>> scalars() {
    std::vector<std::pair<std::string, double*>> s;
    add_scalars(s, "p0", p0);
    s.emplace_back("t0", &t0);
    add_scalars(s, "p1", p1);
    s.emplace_back("t1", &t1);
    return s;
  }
  Outcome call() {
    const Velocity v = velocity_from_fixes(p0, t0, p1, t1);
    return {v.status, v.v_ned.array().isNaN().all()};
  }
};

struct PaperArgs {
  Vec3 s{-40, 16, 800}, t{32, -24, 800};
  Mat3 C = camera_from_ned(0, 0, deg(-120), 0, deg(90));
  double f = 800, length = 1.5;
  std::vector<std::pair<std::string, double*>> scalars() {
    std::vector<std::pair<std::string, double*>> r;
    add_scalars(r, "s", s);
    add_scalars(r, "t", t);
    add_scalars(r, "C_cv", C);
    r.emplace_back("f", &f);
    r.emplace_back("length", &length);
    return r;
  }
  Outcome call() {
    const PaperResult p = paper_altitude(s, t, C, f, length);
    return {p.status, std::isnan(p.altitude)};
  }
};

/// estimate_batch over 3 frames: a per-frame scalar is corrupted in frame 1 only (frames 0 and 2
/// must still succeed); the intrinsics and the plane normal are shared by all frames.
struct BatchArgs {
  static constexpr std::size_t N = 3;
  std::vector<double> px, C, L, cam;
  Intrinsics K = kK;
  Vec3 normal = Vec3::UnitZ();
  BatchArgs() : px(4 * N), C(9 * N), L(N), cam(3 * N) {
    for (std::size_t i = 0; i < N; ++i) {
      const double p[4] = {600.0 + 10 * i, 300, 700, 420.0 - 5 * i};
      std::copy(p, p + 4, &px[4 * i]);
      const Mat3 R = nadir(0.3 + 0.1 * i);
      for (int k = 0; k < 9; ++k) C[9 * i + k] = R(k / 3, k % 3);
      L[i] = 1.5;
      cam[3 * i] = 10.0 * i;
      cam[3 * i + 1] = -5;
      cam[3 * i + 2] = -60;
    }
  }
  std::vector<std::pair<std::string, double*>> scalars() {
    std::vector<std::pair<std::string, double*>> s;
    const char* pxn[] = {"u1", "v1", "u2", "v2"};
    for (int k = 0; k < 4; ++k) s.emplace_back(std::string("frame1_pixels_") + pxn[k], &px[4 + k]);
    for (int k = 0; k < 9; ++k)
      s.emplace_back("frame1_C_cv_" + std::to_string(k / 3) + std::to_string(k % 3), &C[9 + k]);
    s.emplace_back("frame1_length", &L[1]);
    const char* xyz[] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) s.emplace_back(std::string("frame1_camera_") + xyz[k], &cam[3 + k]);
    for (auto& k : intrinsics_scalars(K)) s.push_back(k);
    add_scalars(s, "normal", normal);
    return s;
  }
  Outcome call() {
    BatchInput in;
    in.n = N;
    in.pixels = px.data();
    in.C_cv = C.data();
    in.length = L.data();
    in.camera_ned = cam.data();
    in.plane_normal_ned = normal;
    std::vector<Status> st(N);
    std::vector<double> alt(N), dep(2 * N), pts(6 * N), cen(3 * N);
    estimate_batch(K, in, BatchOutput{st.data(), alt.data(), dep.data(), pts.data(), cen.data()});
    // The status of the frame that failed (or of frame 1), and: failed frames all NaN, the others
    // all finite.
    bool consistent = true;
    Status worst = Status::ok;
    for (std::size_t i = 0; i < N; ++i) {
      const bool ok = st[i] == Status::ok;
      if (!ok && worst == Status::ok) worst = st[i];
      auto check = [&](const double* p, int n) {
        for (int k = 0; k < n; ++k) consistent &= ok ? std::isfinite(p[k]) : std::isnan(p[k]);
      };
      check(&alt[i], 1);
      check(&dep[2 * i], 2);
      check(&pts[6 * i], 6);
      check(&cen[3 * i], 3);
    }
    const bool shared = !K.valid() || !normal.allFinite();
    // A per-frame corruption fails frame 1 only; a shared one fails every frame.
    if (!shared) consistent &= st[0] == Status::ok && st[2] == Status::ok;
    else consistent &= st[0] == st[1] && st[1] == st[2];
    return {worst, consistent && worst != Status::ok};
  }
};

const std::vector<SweptFunction>& sweeps() {
  static const std::vector<SweptFunction> s = {
      make_sweep<EstimateArgs>("estimate", [](const std::string& n) { return intrinsics_or(n, Status::non_finite_input); }),
      make_sweep<LocalizeFlatArgs>("localize_flat",
                                   [](const std::string& n) { return intrinsics_or(n, Status::non_finite_input); }),
      make_sweep<FromBearingsArgs>("estimate_from_bearings", [](const std::string&) { return Status::non_finite_input; }),
      make_sweep<AltitudeArgs>("altitude_from_bearings", [](const std::string&) { return Status::non_finite_input; }),
      make_sweep<ProjectArgs>("project", [](const std::string& n) { return intrinsics_or(n, Status::non_finite_input); }),
      make_sweep<UnprojectArgs>("unproject", [](const std::string& n) { return intrinsics_or(n, Status::non_finite_input); }),
      make_sweep<UndistortArgs>("undistort", [](const std::string& n) { return intrinsics_or(n, Status::non_finite_input); }),
      make_sweep<VelocityArgs>("velocity_from_fixes", [](const std::string&) { return Status::non_finite_input; }),
      make_sweep<BatchArgs>("estimate_batch", [](const std::string& n) { return intrinsics_or(n, Status::non_finite_input); }),
      make_sweep<PaperArgs>("paper_altitude", [](const std::string&) { return Status::non_finite_input; }),
  };
  return s;
}

struct SweepCase {
  std::size_t sweep;
  int scalar;
  double value;
  std::string name;
};

std::vector<SweepCase> sweep_cases() {
  std::vector<SweepCase> c;
  const std::pair<double, const char*> values[] = {{kNaN, "nan"}, {kInf, "inf"}, {-kInf, "neg_inf"}};
  for (std::size_t i = 0; i < sweeps().size(); ++i)
    for (std::size_t k = 0; k < sweeps()[i].names.size(); ++k)
      for (const auto& v : values)
        c.push_back({i, static_cast<int>(k), v.first, sweeps()[i].fn + "_" + sweeps()[i].names[k] + "_" + v.second});
  return c;
}

void PrintTo(const SweepCase& c, std::ostream* os) { *os << c.name; }

class Sweep : public ::testing::TestWithParam<SweepCase> {};  // NonFinite/Sweep.Status/<fn>_<scalar>_<value>

}  // namespace

TEST_P(Sweep, Status) {
  const SweepCase& c = GetParam();
  const SweptFunction& s = sweeps()[c.sweep];
  ASSERT_EQ(s.run(-1, 0.0).status, Status::ok) << "the unmodified call must succeed";
  const Outcome o = s.run(c.scalar, c.value);
  EXPECT_EQ(o.status, s.expected(s.names[static_cast<std::size_t>(c.scalar)]))
      << to_string(o.status) << " for " << s.fn << "(" << s.names[static_cast<std::size_t>(c.scalar)] << " = "
      << c.value << ")";
  EXPECT_TRUE(o.outputs_failed) << "outputs must be NaN (or untouched) when status != ok";
  EXPECT_EQ(s.run(-1, 0.0).status, Status::ok) << "a good call after the bad one";
}

INSTANTIATE_TEST_SUITE_P(NonFinite, Sweep, ::testing::ValuesIn(sweep_cases()),
                         [](const ::testing::TestParamInfo<SweepCase>& i) { return i.param.name; });

// ---- named cases ----------------------------------------------------------------------------

namespace {

struct NamedCase {
  std::string name;
  Status expected;
  std::function<Status()> run;  ///< the call; checks its own outputs (EXPECTs) as it goes
};

Status est(const Vec2& a, const Vec2& b, const Intrinsics& K, const Mat3& C, double l,
           const Vec3& p = Vec3(0, 0, -50), const Vec3& n = Vec3::UnitZ(), const EstimateOptions& opt = {}) {
  const Estimate e = estimate(a, b, K, C, l, p, n, opt);
  if (e.status == Status::ok) {
    EXPECT_TRUE(std::isfinite(e.altitude) && e.altitude > 0 && e.points_ned.allFinite() && e.centroid_ned.allFinite());
  } else {
    EXPECT_TRUE(all_nan(e));
  }
  return e.status;
}

Status flat(const Vec2& uv, const Intrinsics& K, const Mat3& C, double h, const Vec3& p = Vec3(0, 0, -50),
            const Vec3& n = Vec3::UnitZ(), const EstimateOptions& opt = {}) {
  const Fix f = localize_flat(uv, K, C, h, p, n, opt);
  EXPECT_TRUE(f.status == Status::ok ? f.p_ned.allFinite() : f.p_ned.array().isNaN().all());
  return f.status;
}

Status bear(const Vec3& s, const Vec3& t, const Mat3& C, double l = 1.0, const Vec3& n = Vec3::UnitZ(),
            const EstimateOptions& opt = {}) {
  const Estimate e = estimate_from_bearings(s, t, C, l, Vec3(0, 0, -50), n, opt);
  EXPECT_TRUE(e.status == Status::ok ? e.points_ned.allFinite() && e.altitude > 0 : all_nan(e));
  return e.status;
}

Status proj(const Intrinsics& K, const Vec3& X) {
  Vec2 uv;
  return project(K, X, &uv);
}

Status unproj(const Intrinsics& K, const Vec2& uv) {
  Vec3 b(7, 7, 7);
  const Status s = unproject(K, uv, &b);
  if (s == Status::ok) {
    EXPECT_TRUE(b.allFinite() && std::abs(b.norm() - 1) < 1e-12 && b.z() > 0) << b.transpose();
  } else {
    EXPECT_EQ(b, Vec3(7, 7, 7));
  }
  return s;
}

Intrinsics with(Intrinsics K, double fx, double fy) {
  K.fx = fx;
  K.fy = fy;
  return K;
}

const Vec2 kA(600, 300), kB(700, 420);
const Vec3 kS(-0.05, 0.02, 1), kT(0.04, -0.03, 1);

Mat3 scaled(double f) { return nadir() * f; }
Mat3 perturbed(double e) {
  Mat3 C = nadir();
  C(1, 2) += e;
  return C;
}
Mat3 reflected() {
  Mat3 C = nadir();
  C.row(2) *= -1;
  return C;
}
Mat3 transposed_rotation() { return Mat3(nadir().transpose()); }
Mat3 permutation_det_minus_1() {
  Mat3 P;
  P << 0, 1, 0, 1, 0, 0, 0, 0, 1;
  return P;
}
Mat3 shear() {
  Mat3 C = Mat3::Identity();
  C(0, 1) = 1e-3;
  return Mat3(C * nadir());
}

EstimateOptions with_tolerance(double tol) {
  EstimateOptions o;
  o.rotation_tolerance = tol;
  return o;
}
EstimateOptions with_min_cos(double c) {
  EstimateOptions o;
  o.altitude.min_cos = c;
  return o;
}
EstimateOptions with_min_separation(double s) {
  EstimateOptions o;
  o.altitude.min_separation = s;
  return o;
}

Status batch_null(int which) {
  std::vector<double> px{600, 300, 700, 420, 600, 300, 700, 420};
  std::vector<double> C(18), L{1, 1};
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 9; ++k) C[9 * i + k] = nadir()(k / 3, k % 3);
  BatchInput in;
  in.n = 2;
  in.pixels = which == 0 ? nullptr : px.data();
  in.C_cv = which == 1 ? nullptr : C.data();
  in.length = which == 2 ? nullptr : L.data();
  std::vector<Status> st(2, Status::ok);
  std::vector<double> alt(2, 7.0), cen(6, 7.0);
  estimate_batch(kK, in, BatchOutput{st.data(), alt.data(), nullptr, nullptr, cen.data()});
  EXPECT_EQ(st[0], st[1]);
  EXPECT_TRUE(std::isnan(alt[0]) && std::isnan(alt[1]) && std::isnan(cen[5]));
  return st[0];
}

Status batch_empty() {
  BatchInput in;  // n = 0, every pointer null: nothing is read or written
  estimate_batch(kK, in, BatchOutput{});
  return Status::ok;
}

Status batch_outputs_null() {
  std::vector<double> px{600, 300, 700, 420};
  const Mat3 R = nadir();
  std::vector<double> C(R.data(), R.data() + 9), L{1};
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(C.data()) = R;
  BatchInput in;
  in.n = 1;
  in.pixels = px.data();
  in.C_cv = C.data();
  in.length = L.data();
  std::vector<Status> st(1, Status::singular);
  estimate_batch(kK, in, BatchOutput{st.data(), nullptr, nullptr, nullptr, nullptr});
  return st[0];
}

std::vector<NamedCase> named_cases() {
  const double dmax = DBL_MAX, dmin = std::numeric_limits<double>::denorm_min();
  return {
      // Length.
      {"length_zero", Status::bad_length, [] { return est(kA, kB, kK, nadir(), 0.0); }},
      {"length_negative_zero", Status::bad_length, [] { return est(kA, kB, kK, nadir(), -0.0); }},
      {"length_negative", Status::bad_length, [] { return est(kA, kB, kK, nadir(), -1.0); }},
      {"length_most_negative", Status::bad_length, [=] { return est(kA, kB, kK, nadir(), -dmax); }},
      {"length_zero_from_bearings", Status::bad_length, [] { return bear(kS, kT, nadir(), 0.0); }},
      {"length_negative_from_bearings", Status::bad_length, [] { return bear(kS, kT, nadir(), -2.0); }},
      {"length_zero_altitude_from_bearings", Status::bad_length,
       [] { return altitude_from_bearings(kS, kT, Vec3::UnitZ(), 0.0).status; }},
      {"length_huge_but_representable", Status::ok, [] { return est(kA, kB, kK, nadir(), 1e300); }},
      {"length_max_overflows_h", Status::non_finite_input, [=] { return est(kA, kB, kK, nadir(), dmax); }},
      {"length_subnormal_h_out_of_range", Status::non_finite_input, [] { return est(kA, kB, kK, nadir(), 1e-317); }},
      {"length_denorm_min_h_underflows", Status::non_finite_input,
       [=] { return est(Vec2(-1000, 360), Vec2(5000, 360), kPinhole, nadir(), dmin); }},
      {"length_tiny_but_representable", Status::ok, [] { return est(kA, kB, kK, nadir(), 1e-290); }},
      // Focal length and intrinsics.
      {"fx_zero", Status::bad_intrinsics, [] { return est(kA, kB, with(kK, 0, 910), nadir(), 1); }},
      {"fx_negative", Status::bad_intrinsics, [] { return est(kA, kB, with(kK, -900, 910), nadir(), 1); }},
      {"fy_zero", Status::bad_intrinsics, [] { return est(kA, kB, with(kK, 900, 0), nadir(), 1); }},
      {"fy_negative", Status::bad_intrinsics, [] { return est(kA, kB, with(kK, 900, -1), nadir(), 1); }},
      {"fx_negative_zero", Status::bad_intrinsics, [] { return est(kA, kB, with(kK, -0.0, 910), nadir(), 1); }},
      {"fx_zero_localize_flat", Status::bad_intrinsics, [] { return flat(kA, with(kK, 0, 910), nadir(), 50); }},
      {"fy_negative_localize_flat", Status::bad_intrinsics, [] { return flat(kA, with(kK, 900, -5), nadir(), 50); }},
      {"fx_zero_project", Status::bad_intrinsics, [] { return proj(with(kK, 0, 910), Vec3(0.1, 0.1, 1)); }},
      {"fy_negative_project", Status::bad_intrinsics, [] { return proj(with(kK, 900, -910), Vec3(0.1, 0.1, 1)); }},
      {"fx_zero_unproject", Status::bad_intrinsics, [] { return unproj(with(kK, 0, 910), kA); }},
      {"fy_negative_unproject", Status::bad_intrinsics, [] { return unproj(with(kK, 900, -910), kA); }},
      {"fx_zero_pinhole_unproject", Status::bad_intrinsics, [] { return unproj(with(kPinhole, 0, 1000), kA); }},
      {"fx_tiny_pixel_offset_overflows", Status::non_finite_input,
       [] { return unproj(with(kPinhole, 1e-300, 1000), Vec2(1e10, 360)); }},
      // Pixels far outside the image.
      {"pixel_far_outside_pinhole_meets_ground", Status::ok, [] { return est(Vec2(2e4, 300), kB, kPinhole, nadir(), 1); }},
      {"pixel_far_outside_pinhole_grazing", Status::ray_above_horizon,
       [] { return est(Vec2(1e12, 300), kB, kPinhole, level_nadir(), 1); }},
      {"pixel_1e300_pinhole", Status::ray_above_horizon, [] { return est(Vec2(1e300, -1e300), kB, kPinhole, level_nadir(), 1); }},
      {"pixel_most_negative_pinhole", Status::ray_above_horizon,
       [=] { return est(Vec2(-dmax, 300), kB, kPinhole, level_nadir(), 1); }},
      {"pixel_1e300_pinhole_unproject_unit_bearing", Status::ok, [] { return unproj(kPinhole, Vec2(1e300, -1e300)); }},
      {"pixel_most_negative_unproject_unit_bearing", Status::ok, [=] { return unproj(kPinhole, Vec2(-dmax, dmax)); }},
      {"pixel_far_outside_barrel_lens", Status::undistort_failed,
       [] { return est(Vec2(1e5, 1e5), kB, Intrinsics{500, 500, 320, 240, {-0.4, 0, 0, 0, 0}}, nadir(), 1); }},
      {"pixel_1e300_distorted", Status::undistort_failed, [] { return est(Vec2(1e300, 1e300), kB, kK, nadir(), 1); }},
      {"pixel_far_outside_localize_flat", Status::ray_above_horizon,
       [] { return flat(Vec2(1e12, 300), kPinhole, level_nadir(), 50); }},
      {"pixel_beyond_fold_unproject", Status::undistort_failed,
       [] { return unproj(Intrinsics{500, 500, 320, 240, {-0.4, 0, 0, 0, 0}}, Vec2(320 + 500 * 0.62, 240)); }},
      {"radial_fold_with_tiny_k3_detected", Status::undistort_failed,
       [] {
         // k3 = 1e-154 used to make the monotonicity test lose the fold (cancellation).
         const Intrinsics K{1000, 1000, 0, 0, {-0.6, 0.14235294117647063, 0, 0, 1e-154}};
         EXPECT_FALSE(detail::radial_monotone(K.distortion, 2.0));
         EXPECT_TRUE(detail::radial_monotone(K.distortion, 0.5));
         Vec2 uv;
         EXPECT_EQ(project(K, Vec3(1, 1, 1), &uv), Status::ok);  // beyond the fold at r² = 0.82
         Vec3 b;
         const Status s = unproject(K, uv, &b);
         if (s == Status::ok) {
           EXPECT_GT((b - Vec3(1, 1, 1).normalized()).norm(), 0.1);  // the inner root
         }
         return s == Status::ok ? Status::undistort_failed : s;  // the folded root is never returned
       }},
      // Coincident points.
      {"coincident_pixels", Status::coincident_points, [] { return est(kA, kA, kK, nadir(), 1); }},
      {"coincident_pixels_pinhole", Status::coincident_points, [] { return est(kA, kA, kPinhole, nadir(), 1); }},
      {"coincident_within_1e-13_px", Status::coincident_points,
       [] { return est(kA, kA + Vec2(1e-13, 0), kPinhole, nadir(), 1); }},
      {"nearly_coincident_1e-6_px_is_far", Status::ok, [] { return est(kA, kA + Vec2(1e-6, 0), kPinhole, nadir(), 1); }},
      {"coincident_bearings_scaled", Status::coincident_points, [] { return bear(kS, 3.0 * kS, nadir()); }},
      {"coincident_altitude_from_bearings", Status::coincident_points,
       [] { return altitude_from_bearings(kS, kS, Vec3::UnitZ(), 1).status; }},
      // Rays at or above the horizon.
      {"ray_exactly_at_horizon", Status::ray_above_horizon,
       [] { return est(Vec2(640, 360), Vec2(700, 500), kPinhole, forward(), 1); }},
      {"ray_above_horizon", Status::ray_above_horizon,
       [] { return est(Vec2(600, 100), Vec2(700, 500), kPinhole, forward(), 1); }},
      {"both_rays_above_horizon", Status::ray_above_horizon,
       [] { return est(Vec2(600, 100), Vec2(700, 50), kPinhole, forward(), 1); }},
      {"rays_just_below_horizon", Status::ok, [] { return est(Vec2(600, 362), Vec2(700, 500), kPinhole, forward(), 1); }},
      {"ray_at_horizon_localize_flat", Status::ray_above_horizon,
       [] { return flat(Vec2(640, 360), kPinhole, forward(), 10); }},
      {"ray_above_horizon_localize_flat", Status::ray_above_horizon,
       [] { return flat(Vec2(600, 100), kPinhole, forward(), 10); }},
      {"upward_normal_plane_behind", Status::ray_above_horizon,
       [] { return est(kA, kB, kK, nadir(), 1, Vec3(0, 0, -50), -Vec3::UnitZ()); }},
      {"upward_normal_localize_flat", Status::ray_above_horizon,
       [] { return flat(kA, kK, nadir(), 10, Vec3(0, 0, -50), -Vec3::UnitZ()); }},
      {"horizon_even_with_min_cos_negative", Status::ray_above_horizon,
       [] { return est(Vec2(600, 100), Vec2(700, 500), kPinhole, forward(), 1, Vec3::Zero(), Vec3::UnitZ(), with_min_cos(-1)); }},
      {"horizon_even_with_min_cos_zero", Status::ray_above_horizon,
       [] { return est(Vec2(640, 360), Vec2(700, 500), kPinhole, forward(), 1, Vec3::Zero(), Vec3::UnitZ(), with_min_cos(0)); }},
      {"horizon_localize_flat_min_cos_negative", Status::ray_above_horizon,
       [] { return flat(Vec2(600, 100), kPinhole, forward(), 10, Vec3::Zero(), Vec3::UnitZ(), with_min_cos(-1)); }},
      {"min_cos_nan_rejects_every_ray", Status::ray_above_horizon,
       [] { return est(kA, kB, kK, nadir(), 1, Vec3::Zero(), Vec3::UnitZ(), with_min_cos(NAN)); }},
      {"min_separation_negative_still_coincident", Status::coincident_points,
       [] { return est(kA, kA, kK, nadir(), 1, Vec3::Zero(), Vec3::UnitZ(), with_min_separation(-1)); }},
      {"min_separation_nan_rejects", Status::coincident_points,
       [] { return est(kA, kB, kK, nadir(), 1, Vec3::Zero(), Vec3::UnitZ(), with_min_separation(NAN)); }},
      // Points behind the camera.
      {"bearing_behind_camera", Status::behind_camera, [] { return bear(Vec3(0, 0, -1), kT, nadir()); }},
      {"bearing_in_image_plane_z0", Status::behind_camera, [] { return bear(Vec3(1, 0, 0), kT, nadir()); }},
      {"bearing_zero", Status::behind_camera, [] { return bear(Vec3::Zero(), kT, nadir()); }},
      {"second_bearing_behind", Status::behind_camera, [] { return bear(kS, Vec3(0.1, 0, -1), nadir()); }},
      {"bearing_negative_zero_z", Status::behind_camera, [] { return bear(Vec3(0.1, 0, -0.0), kT, nadir()); }},
      {"project_behind", Status::behind_camera, [] { return proj(kK, Vec3(0, 0, -1)); }},
      {"project_in_camera_plane", Status::behind_camera, [] { return proj(kK, Vec3(1, 0, 0)); }},
      {"project_origin", Status::behind_camera, [] { return proj(kK, Vec3::Zero()); }},
      {"bearing_huge_is_fine", Status::ok, [] { return bear(kS * 1e300, kT * 1e-300, nadir()); }},
      {"bearing_subnormal_is_fine", Status::ok, [] { return bear(kS * 1e-320, kT, nadir()); }},
      // Rotation matrices (tolerance 1e-6 on |C Cᵀ − I|).
      {"rotation_scaled_within_tolerance", Status::ok, [] { return est(kA, kB, kK, scaled(1 + 1e-7), 1); }},
      {"rotation_scaled_4e-7_within", Status::ok, [] { return est(kA, kB, kK, scaled(1 + 4e-7), 1); }},
      {"rotation_scaled_beyond_tolerance", Status::bad_rotation, [] { return est(kA, kB, kK, scaled(1 + 1e-6), 1); }},
      {"rotation_entry_off_by_2e-6", Status::bad_rotation, [] { return est(kA, kB, kK, perturbed(2e-6), 1); }},
      {"rotation_entry_off_by_1e-7", Status::ok, [] { return est(kA, kB, kK, perturbed(1e-7), 1); }},
      {"rotation_scaled_by_2", Status::bad_rotation, [] { return est(kA, kB, kK, scaled(2), 1); }},
      {"rotation_zero_matrix", Status::bad_rotation, [] { return est(kA, kB, kK, Mat3::Zero(), 1); }},
      {"rotation_reflection_det_minus_1", Status::bad_rotation, [] { return est(kA, kB, kK, reflected(), 1); }},
      {"rotation_permutation_det_minus_1", Status::bad_rotation,
       [] { return est(kA, kB, kK, permutation_det_minus_1(), 1); }},
      {"rotation_negated", Status::bad_rotation, [] { return est(kA, kB, kK, Mat3(-nadir()), 1); }},
      {"rotation_shear_1e-3", Status::bad_rotation, [] { return est(kA, kB, kK, shear(), 1); }},
      {"rotation_huge_entries", Status::bad_rotation, [] { return est(kA, kB, kK, scaled(1e200), 1); }},
      {"rotation_transpose_is_a_rotation", Status::ok,
       [] {
         const Status s = est(kA, kB, kK, transposed_rotation(), 1);
         return s == Status::bad_rotation ? s : Status::ok;  // (where it looks is another matter)
       }},
      {"rotation_loose_tolerance_option", Status::ok,
       [] { return est(kA, kB, kK, scaled(1 + 1e-4), 1, Vec3(0, 0, -50), Vec3::UnitZ(), with_tolerance(1e-3)); }},
      {"rotation_tolerance_negative", Status::bad_rotation,
       [] { return est(kA, kB, kK, nadir(), 1, Vec3(0, 0, -50), Vec3::UnitZ(), with_tolerance(-1)); }},
      {"rotation_tolerance_nan", Status::bad_rotation,
       [] { return est(kA, kB, kK, nadir(), 1, Vec3(0, 0, -50), Vec3::UnitZ(), with_tolerance(NAN)); }},
      {"rotation_beyond_tolerance_localize_flat", Status::bad_rotation,
       [] { return flat(kA, kK, scaled(1 + 1e-6), 50); }},
      {"rotation_reflection_localize_flat", Status::bad_rotation, [] { return flat(kA, kK, reflected(), 50); }},
      {"rotation_beyond_tolerance_from_bearings", Status::bad_rotation, [] { return bear(kS, kT, scaled(1 + 1e-6)); }},
      {"rotation_reflection_from_bearings", Status::bad_rotation, [] { return bear(kS, kT, reflected()); }},
      {"rotation_from_zero_quaternion", Status::non_finite_input,
       [] {
         const Mat3 C = camera_from_gimbal() * gimbal_from_body(0, deg(90)) * body_from_ned_quaternion(0, 0, 0, 0);
         return est(kA, kB, kK, C, 1);
       }},
      {"rotation_from_huge_quaternion", Status::ok,
       [] {
         const Mat3 Cb = body_from_ned_quaternion(1e200, 1e199, -2e199, 3e199);
         EXPECT_TRUE(is_rotation(Cb, 1e-12));
         EXPECT_EIGEN_NEAR(Cb, body_from_ned_quaternion(1, 0.1, -0.2, 0.3), 1e-15);
         return est(kA, kB, kK, Mat3(camera_from_gimbal() * gimbal_from_body(0, deg(90)) * Cb), 1);
       }},
      {"rotation_from_tiny_quaternion", Status::ok,
       [] {
         const Mat3 Cb = body_from_ned_quaternion(1e-200, 1e-201, -2e-201, 3e-201);
         EXPECT_EIGEN_NEAR(Cb, body_from_ned_quaternion(1, 0.1, -0.2, 0.3), 1e-15);
         return est(kA, kB, kK, Mat3(camera_from_gimbal() * gimbal_from_body(0, deg(90)) * Cb), 1);
       }},
      {"rotation_from_nan_angle", Status::non_finite_input,
       [] { return est(kA, kB, kK, camera_from_ned(0, NAN, 0, 0, deg(90)), 1); }},
      // Plane normals.
      {"normal_zero", Status::bad_plane_normal, [] { return est(kA, kB, kK, nadir(), 1, Vec3(0, 0, -50), Vec3::Zero()); }},
      {"normal_zero_localize_flat", Status::bad_plane_normal,
       [] { return flat(kA, kK, nadir(), 10, Vec3(0, 0, -50), Vec3::Zero()); }},
      {"normal_zero_from_bearings", Status::bad_plane_normal,
       [] { return bear(kS, kT, nadir(), 1, Vec3::Zero()); }},
      {"normal_zero_altitude_from_bearings", Status::bad_plane_normal,
       [] { return altitude_from_bearings(kS, kT, Vec3::Zero(), 1).status; }},
      {"normal_tiny_same_as_unit", Status::ok,
       [] {
         const Estimate a = estimate(kA, kB, kK, nadir(), 1, Vec3::Zero(), Vec3(0, 0, 1e-200));
         EXPECT_EQ(a.altitude, estimate(kA, kB, kK, nadir(), 1).altitude);
         return a.status;
       }},
      {"normal_huge_same_as_unit", Status::ok,
       [] {
         const Estimate a = estimate(kA, kB, kK, nadir(), 1, Vec3::Zero(), Vec3(0, 0, 1e300));
         EXPECT_EQ(a.altitude, estimate(kA, kB, kK, nadir(), 1).altitude);
         const Estimate b = estimate_from_bearings(kS, kT, nadir(), 1, Vec3::Zero(), Vec3(0, 0, 1e300));
         EXPECT_NEAR(b.altitude, estimate_from_bearings(kS, kT, nadir(), 1).altitude, 1e-12);
         return b.status;
       }},
      {"normal_subnormal_from_bearings", Status::ok,
       [] { return bear(kS, kT, nadir(), 1, Vec3(0, 0, 5e-324)); }},
      // Out-of-range magnitudes: never an ok with inf.
      {"camera_near_max_overflows_points", Status::non_finite_input,
       [=] { return est(kA, kB, kK, nadir(), 1e300, Vec3(dmax, dmax, dmax)); }},
      {"camera_at_max_midpoint_representable", Status::ok,
       [=] { return est(kA, kB, kK, nadir(), 1, Vec3(dmax, dmax, dmax)); }},
      {"camera_huge_but_representable", Status::ok, [] { return est(kA, kB, kK, nadir(), 1, Vec3(1e300, -1e300, 1e300)); }},
      {"localize_flat_camera_max_overflows", Status::non_finite_input,
       [=] { return flat(kA, kK, nadir(), 1e300, Vec3(0, 0, dmax)); }},
      {"localize_flat_altitude_zero", Status::bad_altitude, [] { return flat(kA, kK, nadir(), 0.0); }},
      {"localize_flat_altitude_negative", Status::bad_altitude, [] { return flat(kA, kK, nadir(), -10.0); }},
      {"project_overflowing_pixel", Status::non_finite_input, [] { return proj(kPinhole, Vec3(1e300, 0, 1e-10)); }},
      // Time stamps.
      {"velocity_equal_times", Status::bad_time,
       [] { return velocity_from_fixes(Vec3::Zero(), 1.0, Vec3::Ones(), 1.0).status; }},
      {"velocity_decreasing_times", Status::bad_time,
       [] { return velocity_from_fixes(Vec3::Zero(), 2.0, Vec3::Ones(), 1.0).status; }},
      {"velocity_negative_zero_time_equal", Status::bad_time,
       [] { return velocity_from_fixes(Vec3::Zero(), 0.0, Vec3::Ones(), -0.0).status; }},
      {"velocity_difference_overflows", Status::non_finite_input,
       [=] {
         const Velocity v = velocity_from_fixes(Vec3(-dmax, 0, 0), 0.0, Vec3(dmax, 0, 0), 1.0);
         EXPECT_TRUE(v.v_ned.array().isNaN().all());
         return v.status;
       }},
      {"velocity_subnormal_time_step_overflows", Status::non_finite_input,
       [=] { return velocity_from_fixes(Vec3::Zero(), 0.0, Vec3::Ones(), dmin).status; }},
      {"velocity_tiny_time_step_ok", Status::ok,
       [] { return velocity_from_fixes(Vec3::Zero(), 0.0, Vec3::Ones(), 1e-300).status; }},
      // Batch arrays.
      {"batch_null_pixels", Status::non_finite_input, [] { return batch_null(0); }},
      {"batch_null_rotations", Status::non_finite_input, [] { return batch_null(1); }},
      {"batch_null_lengths", Status::non_finite_input, [] { return batch_null(2); }},
      {"batch_empty_reads_nothing", Status::ok, [] { return batch_empty(); }},
      {"batch_null_outputs_skipped", Status::ok, [] { return batch_outputs_null(); }},
  };
}

void PrintTo(const NamedCase& c, std::ostream* os) { *os << c.name; }

class Named : public ::testing::TestWithParam<NamedCase> {};  // Cases/Named.Status/<case>

}  // namespace

TEST_P(Named, Status) {
  const NamedCase& c = GetParam();
  EXPECT_EQ(c.run(), c.expected) << c.name;
  // The process keeps working.
  EXPECT_EQ(estimate(kA, kB, kK, nadir(), 1.0).status, Status::ok);
}

INSTANTIATE_TEST_SUITE_P(Cases, Named, ::testing::ValuesIn(named_cases()),
                         [](const ::testing::TestParamInfo<NamedCase>& i) {
                           std::string n = i.param.name;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });
