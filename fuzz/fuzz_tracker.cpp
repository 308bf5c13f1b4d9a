// fuzz/fuzz_tracker.cpp — libFuzzer harness for the two-point tracker (tracker.hpp): raw bytes →
// small synthetic frames (0..96 px a side, 0 = empty; CV_8UC1, CV_8UC3, sometimes CV_16UC1,
// CV_32FC1, CV_8UC2, CV_8UC4, CV_8SC1, CV_64FC1; sometimes a non-contiguous view), with an
// anti-aliased checkerboard of fuzzed square size, offset and contrast (so corners exist), a
// constant image, noise, or a checkerboard with noise; fuzzed TrackerOptions (every field, out of
// range ones included: zero, negative, even or huge windows and levels, NaN/Inf thresholds); init()
// at fuzzed seeds (near a checkerboard corner, anywhere, NaN, outside), then up to 5 updates whose
// frames shift the pattern by a fuzzed sub-pixel amount, or are empty, of another size or type, a
// new pattern, or a re-init.
//
// Properties (any failure aborts, so libFuzzer keeps the input):
//   * statuses follow the inputs: bad options → bad_options (init and update), then an empty
//     frame → empty_frame, a type other than CV_8UC1/CV_8UC3 → bad_frame_type, a non-finite or
//     outside seed → bad_seed, update() before a successful init → not_initialized, a frame of
//     another size than init's → frame_size_changed; otherwise init gives ok, no_corner_near_seed,
//     seeds_coincide, untrackable_seed or no_blob_at_seed and update ok; never internal_error
//     (nothing here runs out of memory); a refused point's suggestion lies within suggest_radius;
//   * an input error leaves the tracker as it was: initialized() unchanged and, from update(),
//     the points of the last good result bit for bit; a failed init (no corner, coinciding seeds)
//     leaves it uninitialized;
//   * init ok ⇒ both points tracking, inside the frame, exactly at their seeds (refine none),
//     within seed_radius + 0.5 (corner) or blob_max_radius (blob), refine_offset = point − seed,
//     at least min_separation apart, with min_eigen >= the option;
//   * update ok ⇒ per point: tracking ⇒ position finite and inside the frame, cause none,
//     frames_lost 0, fb_error <= fb_threshold, min_eigen >= the option, quality not below
//     min_quality (NaN: unmeasurable); reacquired ⇒ inside, quality >= reacquire_threshold,
//     min_eigen >= the option, fb_error NaN; lost ⇒ finite position (the prediction), a cause that
//     update() gives (low_texture … not_found), frames_lost one more than in the last good result
//     (so 1 after a measured frame); quality in [−1, 1] or NaN;
//     both_measured() agrees with the states;
//   * with the twin flag, a second tracker fed the grey conversion of every BGR frame gives the
//     same results bit for bit (the tracker converts ROI by ROI).
// Sanitizers (ASan, UBSan, LSan) report everything else: any report is a failure. Each input
// runs in a few ms: frames are at most 96², options that are valid but would make the ROI larger
// than 400 px are scaled down (max_motion, search_radius, max_level).
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "fuzz_input.hpp"
#include "relalt/tracker.hpp"

using namespace relalt;
using relalt::fuzz::Input;
using relalt::fuzz::same;

namespace {

constexpr int kMaxSide = 96;
constexpr int kMaxRoi = 400;

/// An int option: mostly lo..hi, sometimes a silly value.
int int_option(Input& in, int lo, int hi, int dflt) {
  static constexpr int kSilly[] = {0, -1, -2, 1, 2, 3, 4, 6, 31, 32, 63, 64, 65, 99, 100, 101, 102,
                                   1000, 1 << 16, -1000, INT_MAX, INT_MIN, INT_MAX - 1, INT_MIN + 1};
  if (in.remaining() == 0) return dflt;
  const std::uint8_t b = in.byte();
  if (b < 232) return lo + b % (hi - lo + 1);
  return kSilly[(b - 232) % (sizeof kSilly / sizeof kSilly[0])];
}

TrackerOptions read_options(Input& in) {
  TrackerOptions o;
  o.seed_radius = in.scalar(0, 20, o.seed_radius);
  o.corner_quality = in.scalar(0, 0.2, o.corner_quality);
  o.corner_block_size = int_option(in, 2, 7, o.corner_block_size);
  o.subpix_half_window = int_option(in, 1, 8, o.subpix_half_window);
  o.min_separation = in.scalar(0, 10, o.min_separation);
  o.window = int_option(in, 3, 33, o.window);
  o.max_level = int_option(in, 0, 3, o.max_level);
  o.max_motion = in.scalar(0, 30, o.max_motion);
  o.lk_iterations = int_option(in, 0, 40, o.lk_iterations);
  o.lk_epsilon = in.scalar(0, 0.1, o.lk_epsilon);
  o.min_eigen = in.scalar(0, 0.01, o.min_eigen);
  o.fb_threshold = in.scalar(0, 2, o.fb_threshold);
  o.predict = in.flag(o.predict);
  o.affine_refine = in.flag(o.affine_refine);
  o.affine_iterations = int_option(in, 0, 20, o.affine_iterations);
  o.rekey_deformation = in.scalar(0, 0.5, o.rekey_deformation);
  o.template_size = int_option(in, 5, 41, o.template_size);
  o.min_quality = in.scalar(-1, 1, o.min_quality);
  o.template_update_quality = in.scalar(-1, 1, o.template_update_quality);
  o.template_update_fb = in.scalar(0, 1, o.template_update_fb);
  o.search_radius = in.scalar(0, 40, o.search_radius);
  o.reacquire_threshold = in.scalar(0, 1, o.reacquire_threshold);
  o.coast_damping = in.scalar(0, 1, o.coast_damping);
  // The seed-refinement options (read last, so the older seeds keep their meaning).
  o.refine = static_cast<Refine>(static_cast<std::uint8_t>(int_option(in, 0, 2, 0)));
  o.corner_ambiguity = in.scalar(0, 1, o.corner_ambiguity);
  o.blob_max_radius = in.scalar(0, 20, o.blob_max_radius);
  o.blob_min_contrast = in.scalar(0, 60, o.blob_min_contrast);
  o.min_isotropy = in.scalar(0, 0.5, o.min_isotropy);
  o.suggest_radius = in.scalar(0, 20, o.suggest_radius);
  // Valid but slow: keep the ROI (and the search) small enough for a few ms per input.
  if (Tracker::validate(o) == TrackStatus::ok) {
    o.search_radius = std::min(o.search_radius, 48.0);
    auto roi = [&] { return 2 * std::ceil(o.max_motion + (o.window / 2 + 2) * (1 << o.max_level)); };
    if (roi() > kMaxRoi) o.max_motion = std::max(1.0, std::min(o.max_motion, 40.0));
    while (roi() > kMaxRoi && o.max_level > 0) --o.max_level;  // (may break the template rule)
  }
  return o;
}

/// A frame: size, type, pattern.
struct FrameSpec {
  int w = 64, h = 64;
  int type = CV_8UC1;
  int pattern = 0;     // 0 checkerboard, 1 constant, 2 noise, 3 checkerboard + noise
  double square = 12;  // checkerboard square side [px]
  double ox = 0, oy = 0;  // checkerboard offset [px]: a corner at (ox + i·square, oy + j·square)
  int lo = 40, hi = 200;  // grey levels
  int noise = 0;          // noise amplitude
  std::uint32_t seed = 1;
  bool view = false;      // a non-contiguous view into a larger canvas
};

int read_type(Input& in) {
  const std::uint8_t b = in.byte(0);
  if (b % 16 < 9) return CV_8UC1;
  if (b % 16 < 13) return CV_8UC3;
  static constexpr int kWrong[] = {CV_16UC1, CV_32FC1, CV_8UC2, CV_8UC4, CV_8SC1, CV_64FC1, CV_16UC3, CV_32FC3};
  return kWrong[(b / 16) % 8];
}

void read_size(Input& in, FrameSpec& f) {
  f.w = in.byte(64) % (kMaxSide + 1);
  f.h = in.byte(64) % (kMaxSide + 1);
}

double offset(double v, double square) {
  // Offsets beyond a period are equivalent; NaN/Inf mean 0.
  return std::isfinite(v) ? std::fmod(v, 2 * square) : 0.0;
}

FrameSpec read_frame(Input& in) {
  FrameSpec f;
  read_size(in, f);
  f.type = read_type(in);
  const std::uint8_t p = in.byte(0);
  f.pattern = p & 3;
  f.view = (p & 4) != 0;
  f.square = 3 + in.byte(9) % 14;
  f.ox = offset(in.scalar(0, 24, 0.0), f.square);
  f.oy = offset(in.scalar(0, 24, 0.0), f.square);
  f.lo = in.byte(40);
  f.hi = in.byte(200);
  f.noise = in.byte(0) % 40;
  f.seed = 1u + in.byte(0);
  return f;
}

/// ∫₀ᵘ of the ±1 square wave of period 2·square starting at +1 at `o`.
double square_wave_integral(double u, double o, double square) {
  const double v = (u - o) / square;
  const double r = v - 2 * std::floor(v / 2);  // [0, 2)
  return square * (r < 1 ? r : 2 - r);
}

/// The frame of spec f: the checkerboard is box-filtered over each pixel (exact area coverage,
/// as a camera would see it), so sub-pixel offsets move it by sub-pixel amounts.
cv::Mat render(const FrameSpec& f) {
  if (f.w == 0 || f.h == 0) return cv::Mat(f.h, f.w, f.type);
  cv::Mat grey(f.h, f.w, CV_8UC1);
  std::vector<double> fx(static_cast<size_t>(f.w)), fy(static_cast<size_t>(f.h));
  for (int x = 0; x < f.w; ++x)
    fx[static_cast<size_t>(x)] =
        square_wave_integral(x + 0.5, f.ox, f.square) - square_wave_integral(x - 0.5, f.ox, f.square);
  for (int y = 0; y < f.h; ++y)
    fy[static_cast<size_t>(y)] =
        square_wave_integral(y + 0.5, f.oy, f.square) - square_wave_integral(y - 0.5, f.oy, f.square);
  const double mid = 0.5 * (f.lo + f.hi), amp = 0.5 * (f.hi - f.lo);
  std::uint32_t s = f.seed * 2654435761u + 1u;
  for (int y = 0; y < f.h; ++y) {
    uchar* row = grey.ptr<uchar>(y);
    for (int x = 0; x < f.w; ++x) {
      double v = mid;
      if (f.pattern == 0 || f.pattern == 3) v += amp * fx[static_cast<size_t>(x)] * fy[static_cast<size_t>(y)];
      if (f.pattern >= 2) {
        s ^= s << 13; s ^= s >> 17; s ^= s << 5;  // xorshift32
        const int amp_noise = f.pattern == 2 ? 128 : f.noise;
        v += static_cast<double>(static_cast<int>(s % (2u * amp_noise + 1u)) - amp_noise);
      }
      row[x] = cv::saturate_cast<uchar>(v);
    }
  }
  cv::Mat out;
  switch (f.type) {
    case CV_8UC1: out = grey; break;
    case CV_8UC3: {  // unequal channels: the grey conversion matters
      cv::Mat g2, r2;
      grey.convertTo(g2, CV_8U, 0.9, 10);
      grey.convertTo(r2, CV_8U, -0.7, 230);
      cv::merge(std::vector<cv::Mat>{grey, g2, r2}, out);
      break;
    }
    default: {
      const int depth = CV_MAT_DEPTH(f.type), cn = CV_MAT_CN(f.type);
      cv::Mat d;
      grey.convertTo(d, depth);
      if (cn == 1) {
        out = d;
      } else {
        std::vector<cv::Mat> planes(static_cast<size_t>(cn), d);
        cv::merge(planes, out);
      }
    }
  }
  if (f.view) {
    cv::Mat canvas(f.h + 5, f.w + 7, out.type(), cv::Scalar::all(17));
    cv::Mat v = canvas(cv::Rect(3, 2, f.w, f.h));
    out.copyTo(v);
    return v;
  }
  return out;
}

/// Seed: near a checkerboard corner (i, j) with a jitter, a fraction of the frame, or any value.
cv::Point2d read_seed(Input& in, const FrameSpec& f, int dflt_i, int dflt_j) {
  const std::uint8_t mode = in.byte(0) % 4;
  if (mode == 0 || mode == 3) {
    const int i = in.byte(static_cast<std::uint8_t>(dflt_i)) % 9, j = in.byte(static_cast<std::uint8_t>(dflt_j)) % 9;
    const double jx = in.scalar(-3, 3, 0.0);
    const double jy = in.scalar(-3, 3, 0.0);
    return cv::Point2d(f.ox + i * f.square + jx, f.oy + j * f.square + jy);
  }
  if (mode == 1) {
    const double u = in.scalar(-0.1, 1.1, 0.5);
    const double v = in.scalar(-0.1, 1.1, 0.5);
    return cv::Point2d(u * (f.w - 1), v * (f.h - 1));
  }
  const double x = in.scalar(-20, 120, 0.0);
  const double y = in.scalar(-20, 120, 0.0);
  return cv::Point2d(x, y);
}

bool finite(const cv::Point2d& p) { return std::isfinite(p.x) && std::isfinite(p.y); }
bool inside(const cv::Point2d& p, const cv::Size& s) {
  return p.x >= 0 && p.y >= 0 && p.x <= s.width - 1.0 && p.y <= s.height - 1.0;
}
bool good_type(const cv::Mat& m) { return m.type() == CV_8UC1 || m.type() == CV_8UC3; }

/// RELALT_FUZZ_PRINT=1: print every call and its result (to inspect a seed or a crash).
bool print_calls() {
  static const bool print = std::getenv("RELALT_FUZZ_PRINT") != nullptr;
  return print;
}

bool same_point(const TrackedPoint& a, const TrackedPoint& b) {
  return a.state == b.state && a.cause == b.cause && same(a.position.x, b.position.x) &&
         same(a.position.y, b.position.y) && same(a.fb_error, b.fb_error) && same(a.quality, b.quality) &&
         same(a.min_eigen, b.min_eigen) && a.frames_lost == b.frames_lost;
}
bool same_result(const TrackResult& a, const TrackResult& b) {
  return a.status == b.status && same_point(a.points[0], b.points[0]) && same_point(a.points[1], b.points[1]);
}

// The current call, printed when a property fails.
struct Case {
  TrackerOptions opt;
  bool options_valid = false;
  const char* call = "";
  int call_index = 0;
  FrameSpec frame;
  cv::Point2d seeds[2];
  TrackResult r;
} g_case;

void dump() {
  const Case& c = g_case;
  const TrackerOptions& o = c.opt;
  std::fprintf(stderr,
               "options (%s): seed_radius=%.17g corner_quality=%.17g block=%d subpix=%d min_sep=%.17g window=%d "
               "max_level=%d max_motion=%.17g lk_it=%d lk_eps=%.17g min_eigen=%.17g fb=%.17g predict=%d affine=%d "
               "affine_it=%d rekey=%.17g template=%d min_q=%.17g upd_q=%.17g upd_fb=%.17g search=%.17g "
               "reacq=%.17g damping=%.17g\n",
               c.options_valid ? "valid" : Tracker::describe_options(o), o.seed_radius, o.corner_quality,
               o.corner_block_size, o.subpix_half_window, o.min_separation, o.window, o.max_level, o.max_motion,
               o.lk_iterations, o.lk_epsilon, o.min_eigen, o.fb_threshold, o.predict, o.affine_refine,
               o.affine_iterations, o.rekey_deformation, o.template_size, o.min_quality, o.template_update_quality,
               o.template_update_fb, o.search_radius, o.reacquire_threshold, o.coast_damping);
  const FrameSpec& f = c.frame;
  std::fprintf(stderr, "call #%d %s: frame %dx%d type=%d pattern=%d square=%g offset=(%.17g, %.17g) levels=%d..%d "
               "noise=%d view=%d; seeds (%.17g, %.17g) (%.17g, %.17g)\n",
               c.call_index, c.call, f.w, f.h, f.type, f.pattern, f.square, f.ox, f.oy, f.lo, f.hi, f.noise, f.view,
               c.seeds[0].x, c.seeds[0].y, c.seeds[1].x, c.seeds[1].y);
  std::fprintf(stderr, "result: %s\n", to_string(c.r.status));
  for (const TrackedPoint& p : c.r.points)
    std::fprintf(stderr, "  %s (%s) at (%.17g, %.17g) fb=%.17g quality=%.17g min_eigen=%.17g frames_lost=%d\n",
                 to_string(p.state), to_string(p.cause), p.position.x, p.position.y, p.fb_error, p.quality,
                 p.min_eigen, p.frames_lost);
}

void check_quality(const TrackedPoint& p) {
  FUZZ_CHECK(std::isnan(p.quality) || (p.quality >= -1.0 - 1e-6 && p.quality <= 1.0 + 1e-6));
}

void check_init(const TrackResult& r, const TrackerOptions& o, const cv::Mat& frame, const cv::Point2d seeds[2]) {
  for (const TrackedPoint& p : r.points) check_quality(p);
  if (r.status != TrackStatus::ok) {
    for (const TrackedPoint& p : r.points) {
      FUZZ_CHECK(p.state != PointState::tracking && p.state != PointState::reacquired);
      // A refused point's suggestion is near it (and only a refused point has one).
      if (finite(p.suggestion)) {
        FUZZ_CHECK(r.status == TrackStatus::untrackable_seed);
        FUZZ_CHECK(cv::norm(p.suggestion - p.position) <= o.suggest_radius + 1.0);
      }
    }
    return;
  }
  for (int i = 0; i < 2; ++i) {
    const TrackedPoint& p = r.points[i];
    FUZZ_CHECK(p.state == PointState::tracking && p.cause == LossCause::none && p.frames_lost == 0);
    FUZZ_CHECK(finite(p.position) && inside(p.position, frame.size()));
    // The point is the seed itself unless refinement was asked for, and then within its bound.
    switch (o.refine) {
      case Refine::none: FUZZ_CHECK(p.position == seeds[i]); break;
      case Refine::corner: FUZZ_CHECK(cv::norm(p.position - seeds[i]) <= o.seed_radius + 0.5 + 1e-9); break;
      case Refine::blob: FUZZ_CHECK(cv::norm(p.position - seeds[i]) <= o.blob_max_radius + 1e-9); break;
    }
    FUZZ_CHECK(p.refine_offset == p.position - seeds[i]);
    FUZZ_CHECK(p.trackability >= 0 && p.isotropy >= 0 && p.isotropy <= 1 + 1e-12);
    FUZZ_CHECK(p.min_eigen >= o.min_eigen);
  }
  FUZZ_CHECK(cv::norm(r.points[0].position - r.points[1].position) >= o.min_separation);
  FUZZ_CHECK(r.both_measured());
}

void check_update(const TrackResult& r, const TrackResult& before, const TrackerOptions& o, const cv::Size& size) {
  FUZZ_CHECK(r.status == TrackStatus::ok);
  bool measured = true;
  for (int i = 0; i < 2; ++i) {
    const TrackedPoint& p = r.points[i];
    check_quality(p);
    // Consecutive frames lost: one more than before, 1 for a point measured in the last frame.
    if (p.state == PointState::lost) FUZZ_CHECK(p.frames_lost == before.points[i].frames_lost + 1);
    switch (p.state) {
      case PointState::tracking:
        FUZZ_CHECK(finite(p.position) && inside(p.position, size));
        FUZZ_CHECK(p.cause == LossCause::none && p.frames_lost == 0);
        FUZZ_CHECK(p.fb_error <= o.fb_threshold);
        FUZZ_CHECK(p.min_eigen >= o.min_eigen);
        FUZZ_CHECK(!(p.quality < o.min_quality));
        break;
      case PointState::reacquired:
        FUZZ_CHECK(finite(p.position) && inside(p.position, size));
        FUZZ_CHECK(p.cause == LossCause::none && p.frames_lost == 0);
        FUZZ_CHECK(p.quality >= o.reacquire_threshold);
        FUZZ_CHECK(p.min_eigen >= o.min_eigen);
        FUZZ_CHECK(std::isnan(p.fb_error));
        break;
      case PointState::lost:
        measured = false;
        FUZZ_CHECK(finite(p.position));
        FUZZ_CHECK(p.frames_lost >= 1);
        FUZZ_CHECK(p.cause != LossCause::none && p.cause != LossCause::not_initialized &&
                   p.cause != LossCause::no_corner && p.cause != LossCause::edge &&
                   p.cause != LossCause::ambiguous_corner && p.cause != LossCause::no_blob);
        FUZZ_CHECK(std::strcmp(to_string(p.cause), "unknown") != 0);
        break;
      default:
        FUZZ_CHECK(!"a named point state");
    }
  }
  FUZZ_CHECK(r.both_measured() == measured);
}

cv::Mat grey_of(const cv::Mat& m) {
  if (m.type() != CV_8UC3 || m.empty()) return m;
  cv::Mat g;
  cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
  return g;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool once = [] {
    cv::setNumThreads(1);  // deterministic and light on a shared machine; the tracker is serial anyway
    return true;
  }();
  (void)once;
  Input in(data, size);
  const std::uint8_t flags = in.byte(0);
  const bool custom_options = flags & 1;
  const bool twin_check = flags & 2;
  const TrackerOptions opt = custom_options ? read_options(in) : TrackerOptions{};
  const bool options_valid = Tracker::validate(opt) == TrackStatus::ok;
  g_case = Case{};
  g_case.opt = opt;
  g_case.options_valid = options_valid;
  relalt::fuzz::g_dump = dump;
  FUZZ_CHECK(options_valid == (Tracker::describe_options(opt)[0] == '\0'));

  Tracker tracker(opt), twin(opt);
  bool initialized = false;
  cv::Size init_size;
  TrackResult last;  // the last good result (what an input error repeats)

  FrameSpec spec = read_frame(in);
  cv::Point2d seeds[2];
  seeds[0] = read_seed(in, spec, 1, 1);
  seeds[1] = read_seed(in, spec, 3, 2);

  // init() on `frame`, with every check.
  auto do_init = [&](const cv::Mat& frame) {
    g_case.call = "init";
    g_case.frame = spec;
    g_case.seeds[0] = seeds[0];
    g_case.seeds[1] = seeds[1];
    const bool was = tracker.initialized();
    FUZZ_CHECK(was == initialized);
    const TrackResult r = tracker.init(frame, seeds[0], seeds[1]);
    g_case.r = r;
    if (twin_check) FUZZ_CHECK(same_result(r, twin.init(grey_of(frame), seeds[0], seeds[1])));
    TrackStatus input_error = TrackStatus::ok;
    if (!options_valid) input_error = TrackStatus::bad_options;
    else if (frame.empty()) input_error = TrackStatus::empty_frame;
    else if (!good_type(frame)) input_error = TrackStatus::bad_frame_type;
    else if (!finite(seeds[0]) || !finite(seeds[1]) || !inside(seeds[0], frame.size()) ||
             !inside(seeds[1], frame.size()))
      input_error = TrackStatus::bad_seed;
    if (input_error != TrackStatus::ok) {
      FUZZ_CHECK(r.status == input_error);
      FUZZ_CHECK(tracker.initialized() == was);  // left as it was
    } else {
      FUZZ_CHECK(r.status == TrackStatus::ok || r.status == TrackStatus::no_corner_near_seed ||
                 r.status == TrackStatus::seeds_coincide || r.status == TrackStatus::untrackable_seed ||
                 r.status == TrackStatus::no_blob_at_seed);
      initialized = r.status == TrackStatus::ok;
      FUZZ_CHECK(tracker.initialized() == initialized);
      last = initialized ? r : TrackResult{};
      init_size = frame.size();
    }
    if (print_calls()) dump();
    check_init(r, opt, frame, seeds);
  };

  do_init(render(spec));

  const int updates = in.byte(3) % 6;
  for (int k = 0; k < updates; ++k) {
    g_case.call_index = k + 1;
    const std::uint8_t op = in.byte(0);
    switch (op % 10) {
      case 6: read_size(in, spec); break;          // another size (or the same)
      case 7: spec.type = read_type(in); break;    // another type (or the same)
      case 8: spec = read_frame(in); break;        // another pattern
      case 9: {                                    // init again, on a shifted frame, new seeds
        const double dx = in.scalar(-3, 3, 1.0);
        if (std::isfinite(dx)) spec.ox += std::clamp(dx, -40.0, 40.0);
        seeds[0] = read_seed(in, spec, 1, 1);
        seeds[1] = read_seed(in, spec, 3, 2);
        do_init(render(spec));
        continue;
      }
      default: {                                   // shift the pattern (0..5)
        const double dx = in.scalar(-3, 3, 1.0);
        const double dy = in.scalar(-3, 3, 0.5);
        if (std::isfinite(dx)) spec.ox += std::clamp(dx, -40.0, 40.0);
        if (std::isfinite(dy)) spec.oy += std::clamp(dy, -40.0, 40.0);
        if (op % 10 == 5) spec.noise = in.byte(0) % 40;
      }
    }
    const cv::Mat frame = (op >> 4) == 15 ? cv::Mat() : render(spec);  // sometimes empty anyway
    g_case.call = "update";
    g_case.frame = spec;
    const TrackResult r = tracker.update(frame);
    g_case.r = r;
    if (print_calls()) dump();
    if (twin_check) FUZZ_CHECK(same_result(r, twin.update(grey_of(frame))));
    TrackStatus input_error = TrackStatus::ok;
    if (!options_valid) input_error = TrackStatus::bad_options;
    else if (!initialized) input_error = TrackStatus::not_initialized;
    else if (frame.empty()) input_error = TrackStatus::empty_frame;
    else if (!good_type(frame)) input_error = TrackStatus::bad_frame_type;
    else if (frame.size() != init_size) input_error = TrackStatus::frame_size_changed;
    if (input_error != TrackStatus::ok) {
      FUZZ_CHECK(r.status == input_error);
      FUZZ_CHECK(tracker.initialized() == initialized);
      // Nothing changes: the points of the last good result.
      if (initialized) FUZZ_CHECK(same_point(r.points[0], last.points[0]) && same_point(r.points[1], last.points[1]));
    } else {
      check_update(r, last, opt, frame.size());
      FUZZ_CHECK(tracker.initialized());
      last = r;
    }
  }
  return 0;
}
