// fuzz/fuzz_telemetry.cpp — libFuzzer harness for the telemetry ring buffer (telemetry.hpp):
// raw bytes → a TelemetryBuffer of fuzzed capacity (0..64; below 2 is raised to 2) and options
// (latency and max_gap of any value, NaN, ±Inf and negative included: nothing enforces
// TelemetryOptions::valid()), then a fuzzed sequence of push(), at(), at_frame(), clear() and
// set_options() calls. Samples carry arbitrary doubles (NaN, Inf, huge, subnormal), zero, tiny,
// huge and negated quaternions, and non-increasing time stamps.
//
// A shadow copy of the accepted samples is kept; after every call the buffer must agree with it.
// Properties (any failure aborts, so libFuzzer keeps the input):
//   * push(): ok only for finite fields (altitude may be NaN), a non-zero quaternion and a time
//     later than the newest; ok for every such sample whose quaternion norm is >= 1e-11 (the
//     library's zero threshold is 1e-12); NaN/Inf → non_finite_input, a zero quaternion →
//     bad_rotation, an earlier or equal time → bad_time. Accepted: the size grows by one up to
//     the capacity, then stays there and the oldest sample is dropped; the stored quaternion is
//     the pushed one normalized (unit to 1e-9) and every other field is stored bit for bit.
//     Rejected: size, oldest and newest time and the contents unchanged;
//   * the contents equal the shadow's, in order, with strictly increasing times;
//   * at(t): t is echoed; non-finite t → non_finite_input, outside [oldest, newest] or empty →
//     stale_telemetry; at a sample's time → ok and that sample bit for bit; between two samples
//     ok unless their gap exceeds max_gap (then telemetry_gap; with a valid max_gap exactly that
//     rule). ok ⇒ every number finite (altitude NaN iff a bracketing sample lacks it), the
//     quaternion unit to 1e-9 and on the short arc between the two samples, the elevation,
//     position and altitude inside the bracketing samples' bounding box (to rounding), the
//     azimuth between the first sample's and the first plus the wrapped difference, C_cv()
//     finite; status != ok ⇒ every number NaN;
//   * at_frame(f) equals at(f − latency) bit for bit;
//   * clear() empties the buffer (oldest/newest NaN, every query stale or non-finite).
// Sanitizers (ASan, UBSan, LSan) report everything else: any report is a failure.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "fuzz_input.hpp"
#include "relalt/telemetry.hpp"

using namespace relalt;
using relalt::fuzz::Input;
using relalt::fuzz::same;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kEps = std::numeric_limits<double>::epsilon();

// The current operation, printed when a property fails.
struct Case {
  std::size_t capacity = 0;
  TelemetryOptions opt;
  int op_index = -1;
  const char* op = "";
  TelemetrySample s;  // the sample pushed
  double t = kNaN;    // the query
  Status status = Status::ok;
  TelemetryState r;
} g_case;

void dump() {
  const Case& c = g_case;
  std::fprintf(stderr, "capacity=%zu latency=%.17g max_gap=%.17g; op #%d: %s\n", c.capacity, c.opt.latency,
               c.opt.max_gap, c.op_index, c.op);
  std::fprintf(stderr, "sample: t=%.17g q=(%.17g, %.17g, %.17g, %.17g) az=%.17g el=%.17g p=(%.17g, %.17g, %.17g) "
               "alt=%.17g; push status=%s\n",
               c.s.t, c.s.q_vb.w(), c.s.q_vb.x(), c.s.q_vb.y(), c.s.q_vb.z(), c.s.azimuth, c.s.elevation,
               c.s.p_ned.x(), c.s.p_ned.y(), c.s.p_ned.z(), c.s.altitude, to_string(c.status));
  std::fprintf(stderr, "query t=%.17g: status=%s t=%.17g q=(%.17g, %.17g, %.17g, %.17g) az=%.17g el=%.17g "
               "p=(%.17g, %.17g, %.17g) alt=%.17g\n",
               c.t, to_string(c.r.status), c.r.t, c.r.q_vb.w(), c.r.q_vb.x(), c.r.q_vb.y(), c.r.q_vb.z(),
               c.r.azimuth, c.r.elevation, c.r.p_ned.x(), c.r.p_ned.y(), c.r.p_ned.z(), c.r.altitude);
}

/// One line per operation: what it was and what it gave.
void trace(const TelemetryBuffer& buf) {
  const Case& c = g_case;
  std::fprintf(stderr, "#%d %-11s", c.op_index, c.op);
  if (std::strcmp(c.op, "push") == 0)
    std::fprintf(stderr, " t=%.9g -> %s", c.s.t, to_string(c.status));
  else if (std::strcmp(c.op, "set_options") == 0)
    std::fprintf(stderr, " latency=%.9g max_gap=%.9g", c.opt.latency, c.opt.max_gap);
  else
    std::fprintf(stderr, " t=%.9g -> %s az=%.6g p=(%.6g, %.6g, %.6g)", c.t, to_string(c.r.status), c.r.azimuth,
                 c.r.p_ned.x(), c.r.p_ned.y(), c.r.p_ned.z());
  std::fprintf(stderr, "  [size %zu, %.9g .. %.9g]\n", buf.size(), buf.oldest_time(), buf.newest_time());
}

/// A position all NaN is an unknown one (no fix: telemetry.hpp); any other NaN or an infinity is bad.
bool unknown_position(const Vec3& p) { return p.array().isNaN().all(); }

bool finite_sample(const TelemetrySample& s) {
  return std::isfinite(s.t) && s.q_vb.coeffs().allFinite() && std::isfinite(s.azimuth) &&
         std::isfinite(s.elevation) && (s.p_ned.allFinite() || unknown_position(s.p_ned)) &&
         !std::isinf(s.altitude);
}

bool same_sample(const TelemetrySample& a, const TelemetrySample& b) {
  bool eq = same(a.t, b.t) && same(a.azimuth, b.azimuth) && same(a.elevation, b.elevation) &&
            same(a.altitude, b.altitude);
  for (int k = 0; k < 4; ++k) eq = eq && same(a.q_vb.coeffs()[k], b.q_vb.coeffs()[k]);
  for (int k = 0; k < 3; ++k) eq = eq && same(a.p_ned[k], b.p_ned[k]);
  return eq;
}

bool all_nan(const TelemetryState& r) {
  return r.q_vb.coeffs().array().isNaN().all() && std::isnan(r.azimuth) && std::isnan(r.elevation) &&
         r.p_ned.array().isNaN().all() && std::isnan(r.altitude);
}

bool same_state(const TelemetryState& a, const TelemetryState& b) {
  bool eq = a.status == b.status && same(a.t, b.t) && same(a.azimuth, b.azimuth) &&
            same(a.elevation, b.elevation) && same(a.altitude, b.altitude);
  for (int k = 0; k < 4; ++k) eq = eq && same(a.q_vb.coeffs()[k], b.q_vb.coeffs()[k]);
  for (int k = 0; k < 3; ++k) eq = eq && same(a.p_ned[k], b.p_ned[k]);
  return eq;
}

/// x within [min(a, b), max(a, b)] to the rounding of a + s·(b − a) (a few ulps of |a| + |b|).
bool between(double x, double a, double b) {
  const double tol = 4 * kEps * (std::abs(a) + std::abs(b)) + 4 * std::numeric_limits<double>::denorm_min();
  return x >= std::min(a, b) - tol && x <= std::max(a, b) + tol;
}

/// A quaternion's norm (+Inf when it exceeds DBL_MAX) and its unit version, computed without
/// overflow or underflow (scaled by the largest coefficient first); (0, 0) for a zero one.
double qnorm(const Eigen::Quaterniond& q, Eigen::Vector4d* unit) {
  const double m = q.coeffs().cwiseAbs().maxCoeff();
  if (!(m > 0.0)) {
    unit->setZero();
    return 0.0;
  }
  const Eigen::Vector4d c = q.coeffs() / m;
  *unit = c / c.norm();
  return m * c.norm();
}

/// Buffer == shadow: size, capacity, times, every sample bit for bit.
void check_contents(const TelemetryBuffer& buf, const std::vector<TelemetrySample>& shadow, std::size_t cap) {
  FUZZ_CHECK(buf.capacity() == cap);
  FUZZ_CHECK(buf.size() == shadow.size());
  FUZZ_CHECK(buf.size() <= buf.capacity());
  FUZZ_CHECK(buf.empty() == shadow.empty());
  if (shadow.empty()) {
    FUZZ_CHECK(std::isnan(buf.oldest_time()) && std::isnan(buf.newest_time()));
    return;
  }
  FUZZ_CHECK(same(buf.oldest_time(), shadow.front().t));
  FUZZ_CHECK(same(buf.newest_time(), shadow.back().t));
  for (std::size_t i = 0; i < shadow.size(); ++i) {
    FUZZ_CHECK(same_sample(buf.sample(i), shadow[i]));
    if (i) FUZZ_CHECK(shadow[i].t > shadow[i - 1].t);
  }
}

/// at(t) against the shadow.
void check_query(const TelemetryState& r, double t, const std::vector<TelemetrySample>& shadow,
                 const TelemetryOptions& opt) {
  g_case.t = t;
  g_case.r = r;
  FUZZ_CHECK(same(r.t, t));
  FUZZ_CHECK(std::strcmp(to_string(r.status), "unknown") != 0);
  if (!std::isfinite(t)) {
    FUZZ_CHECK(r.status == Status::non_finite_input);
  } else if (shadow.empty() || t < shadow.front().t || t > shadow.back().t) {
    FUZZ_CHECK(r.status == Status::stale_telemetry);
  } else {
    // First sample not earlier than t.
    const auto it = std::lower_bound(shadow.begin(), shadow.end(), t,
                                     [](const TelemetrySample& s, double x) { return s.t < x; });
    FUZZ_CHECK(it != shadow.end());
    if (it->t == t) {
      // At a sample: that sample, bit for bit.
      FUZZ_CHECK(r.status == Status::ok);
      FUZZ_CHECK(same(r.azimuth, it->azimuth) && same(r.elevation, it->elevation) &&
                 same(r.altitude, it->altitude));
      for (int k = 0; k < 4; ++k) FUZZ_CHECK(same(r.q_vb.coeffs()[k], it->q_vb.coeffs()[k]));
      for (int k = 0; k < 3; ++k) FUZZ_CHECK(same(r.p_ned[k], it->p_ned[k]));
    } else {
      FUZZ_CHECK(it != shadow.begin());
      const TelemetrySample& b = *it;
      const TelemetrySample& a = *(it - 1);
      FUZZ_CHECK(a.t < t && t < b.t);
      const double span = b.t - a.t;
      if (opt.valid()) {
        FUZZ_CHECK(r.status == (span > opt.max_gap ? Status::telemetry_gap : Status::ok));
      } else {
        FUZZ_CHECK(r.status == Status::ok || r.status == Status::telemetry_gap);
      }
      if (r.status == Status::ok) {
        FUZZ_CHECK(r.q_vb.coeffs().allFinite());
        FUZZ_CHECK(std::abs(r.q_vb.norm() - 1.0) < 1e-9);
        // On the short arc from a to ±b: no farther from either end than the ends are apart.
        const double ab = std::abs(a.q_vb.dot(b.q_vb));
        FUZZ_CHECK(std::abs(r.q_vb.dot(a.q_vb)) >= ab - 1e-9);
        FUZZ_CHECK(std::abs(r.q_vb.dot(b.q_vb)) >= ab - 1e-9);
        FUZZ_CHECK(std::isfinite(r.azimuth) && std::isfinite(r.elevation));
        FUZZ_CHECK(between(r.elevation, a.elevation, b.elevation));
        if (unknown_position(a.p_ned) || unknown_position(b.p_ned)) {
          FUZZ_CHECK(unknown_position(r.p_ned));  // unknown at either end: unknown between
        } else {
          FUZZ_CHECK(r.p_ned.allFinite());
          for (int k = 0; k < 3; ++k) FUZZ_CHECK(between(r.p_ned[k], a.p_ned[k], b.p_ned[k]));
        }
        if (std::isnan(a.altitude) || std::isnan(b.altitude)) {
          FUZZ_CHECK(std::isnan(r.altitude));
        } else {
          FUZZ_CHECK(std::isfinite(r.altitude) && between(r.altitude, a.altitude, b.altitude));
        }
        // The azimuth moves from a's by at most π (the short way round).
        const double tol_az = 8 * kEps * (std::abs(a.azimuth) + M_PI);
        FUZZ_CHECK(std::abs(r.azimuth - a.azimuth) <= M_PI + tol_az);
        const double d = b.azimuth - a.azimuth;
        if (std::isfinite(d)) {
          double w = std::remainder(d, 2 * M_PI);
          if (w <= -M_PI) w += 2 * M_PI;
          const double lo = std::min(a.azimuth, a.azimuth + w), hi = std::max(a.azimuth, a.azimuth + w);
          FUZZ_CHECK(r.azimuth >= lo - tol_az && r.azimuth <= hi + tol_az);
        }
        FUZZ_CHECK(r.C_cv().allFinite());
      }
    }
  }
  if (r.status != Status::ok) FUZZ_CHECK(all_nan(r));
}

double time_scalar(Input& in) { return in.scalar(-100, 100, 0.0); }

TelemetryOptions read_options(Input& in) {
  TelemetryOptions o;
  o.latency = in.scalar(-0.5, 0.5, 0.0);
  o.max_gap = in.scalar(0, 2, 0.5);
  return o;
}

/// A query time: a fraction of [oldest, newest], a sample's time, the next double either side
/// of it, the midpoint between two samples, or any value.
double query_time(Input& in, const TelemetryBuffer& buf, int mode) {
  if (buf.empty() || mode == 4) return time_scalar(in);
  const std::size_t n = buf.size();
  switch (mode) {
    case 1: return buf.sample(in.byte() % n).t;
    case 2: {
      const double t = buf.sample(in.byte() % n).t;
      return std::nextafter(t, in.flag() ? std::numeric_limits<double>::infinity()
                                         : -std::numeric_limits<double>::infinity());
    }
    case 3: {
      const std::size_t i = in.byte() % n;
      const double a = buf.sample(i).t, b = buf.sample(std::min(i + 1, n - 1)).t;
      return a + 0.5 * (b - a);
    }
    default: {
      const double u = in.scalar(-0.2, 1.2, 0.5);
      return buf.oldest_time() + u * (buf.newest_time() - buf.oldest_time());
    }
  }
}

TelemetrySample read_sample(Input& in, const TelemetryBuffer& buf, int tmode) {
  TelemetrySample s;
  const double newest = buf.empty() ? 0.0 : buf.newest_time();
  switch (tmode) {
    case 0: s.t = newest + in.scalar(0, 0.3, 0.05); break;                   // usually later
    case 1: s.t = time_scalar(in); break;                                     // anything
    case 2: s.t = std::nextafter(newest, std::numeric_limits<double>::infinity()); break;  // just later
    default: s.t = newest + in.scalar(-0.3, 0.3, 0.0); break;                 // maybe earlier
  }
  const int qmode = in.byte() & 3;
  switch (qmode) {
    case 0: {  // Euler angles
      const double roll = in.scalar(-M_PI, M_PI, 0.0);
      const double pitch = in.scalar(-M_PI / 2, M_PI / 2, 0.0);
      const double yaw = in.scalar(-M_PI, M_PI, 0.0);
      s.q_vb = quaternion_from_euler(roll, pitch, yaw);
      break;
    }
    case 1: {  // four numbers
      const double w = in.scalar(-1, 1, 1.0);
      const double x = in.scalar(-1, 1, 0.0);
      const double y = in.scalar(-1, 1, 0.0);
      const double z = in.scalar(-1, 1, 0.0);
      s.q_vb = Eigen::Quaterniond(w, x, y, z);
      break;
    }
    case 2: {  // the newest sample's quaternion, scaled (negative: the other sign, short arc)
      const double k = in.scalar(-2, 2, -1.0);
      if (!buf.empty()) s.q_vb.coeffs() = buf.sample(buf.size() - 1).q_vb.coeffs() * k;
      break;
    }
    default: {  // zero, or nearly
      s.q_vb = Eigen::Quaterniond(in.scalar(-1e-11, 1e-11, 0.0), 0, 0, 0);
      break;
    }
  }
  s.azimuth = in.scalar(-M_PI, M_PI, 0.0);
  s.elevation = in.scalar(-M_PI / 2, M_PI / 2, M_PI / 2);
  for (int k = 0; k < 3; ++k) s.p_ned[k] = in.scalar(-100, 100, 0.0);
  s.altitude = in.flag() ? in.scalar(-100, 1000, 100.0) : kNaN;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  const std::size_t requested = in.byte(8) % 65;
  TelemetryOptions opt = read_options(in);
  g_case = Case{};
  g_case.capacity = requested;
  g_case.opt = opt;
  relalt::fuzz::g_dump = dump;
  const std::size_t cap = std::max<std::size_t>(requested, 2);
  TelemetryBuffer buf(requested, opt);
  std::vector<TelemetrySample> shadow;
  shadow.reserve(cap + 1);
  check_contents(buf, shadow, cap);

  for (int op_index = 0; op_index < 2048 && in.remaining() > 0; ++op_index) {
    const std::uint8_t op = in.byte();
    const int kind = op & 15, mode = op >> 4;
    g_case.op_index = op_index;
    if (kind <= 6) {  // push
      g_case.op = "push";
      const TelemetrySample s = read_sample(in, buf, mode & 3);
      g_case.s = s;
      const std::size_t size_before = buf.size();
      const double oldest_before = buf.oldest_time(), newest_before = buf.newest_time();
      const Status st = buf.push(s);
      g_case.status = st;
      FUZZ_CHECK(std::strcmp(to_string(st), "unknown") != 0);
      const bool fin = finite_sample(s);
      Eigen::Vector4d unit;
      const double n = fin ? qnorm(s.q_vb, &unit) : kNaN;
      const bool later = shadow.empty() || s.t > shadow.back().t;
      if (st == Status::ok) {
        FUZZ_CHECK(fin && n > 0.0 && later);
        FUZZ_CHECK(buf.size() == std::min(size_before + 1, cap));
        // Stored: the quaternion normalized, the rest bit for bit.
        const TelemetrySample& stored = buf.sample(buf.size() - 1);
        FUZZ_CHECK(stored.q_vb.coeffs().allFinite());
        FUZZ_CHECK(std::abs(stored.q_vb.norm() - 1.0) < 1e-9);
        FUZZ_CHECK((stored.q_vb.coeffs() - unit).cwiseAbs().maxCoeff() < 1e-12);
        TelemetrySample expect = s;
        expect.q_vb = stored.q_vb;
        FUZZ_CHECK(same_sample(stored, expect));
        if (shadow.size() == cap) shadow.erase(shadow.begin());
        shadow.push_back(expect);
      } else {
        if (!fin) FUZZ_CHECK(st == Status::non_finite_input);
        else if (s.q_vb.coeffs().isZero(0.0)) FUZZ_CHECK(st == Status::bad_rotation);
        else if (n >= 1e-11) FUZZ_CHECK(st == Status::bad_time && !later);
        else FUZZ_CHECK(st == Status::bad_rotation || (st == Status::bad_time && !later));
        FUZZ_CHECK(buf.size() == size_before);
        FUZZ_CHECK(same(buf.oldest_time(), oldest_before) && same(buf.newest_time(), newest_before));
      }
      check_contents(buf, shadow, cap);
    } else if (kind <= 11) {  // at()
      g_case.op = "at";
      const double t = query_time(in, buf, mode & 7);
      check_query(buf.at(t), t, shadow, buf.options());
    } else if (kind <= 13) {  // at_frame()
      g_case.op = "at_frame";
      const double frame_time = query_time(in, buf, mode & 7) + buf.options().latency;
      const TelemetryState r = buf.at_frame(frame_time);
      const double t = frame_time - buf.options().latency;
      FUZZ_CHECK(same_state(r, buf.at(t)));
      check_query(r, t, shadow, buf.options());
    } else if (kind == 14) {  // set_options()
      g_case.op = "set_options";
      opt = read_options(in);
      buf.set_options(opt);
      g_case.opt = opt;
      FUZZ_CHECK(same(buf.options().latency, opt.latency) && same(buf.options().max_gap, opt.max_gap));
      check_contents(buf, shadow, cap);
    } else {  // clear()
      g_case.op = "clear";
      buf.clear();
      shadow.clear();
      check_contents(buf, shadow, cap);
      const double t = time_scalar(in);
      check_query(buf.at(t), t, shadow, buf.options());
    }
    // RELALT_FUZZ_PRINT=1: print every operation (to inspect a seed or a crash).
    static const bool print = std::getenv("RELALT_FUZZ_PRINT") != nullptr;
    if (print) trace(buf);
  }
  return 0;
}
