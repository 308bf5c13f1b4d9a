// relalt/sim.cpp — see sim.hpp for the model and conventions.
#include "relalt/sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace relalt::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// ---- portable counter-based random numbers -------------------------------------------------

inline std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Stream identifiers: every random quantity has its own.
enum Stream : std::uint64_t {
  kSmooth = 1, kFrameJitter, kTelemetry, kImageNoise, kTexture, kShapes,
};

inline std::uint64_t hash3(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept {
  return splitmix64(splitmix64(splitmix64(seed) ^ (stream * 0xD1B54A32D192ED03ull)) ^ index);
}

inline double uniform01(std::uint64_t h) noexcept { return double(h >> 11) * 0x1.0p-53; }

/// Standard normal from two hashed counters (Box–Muller).
inline double gauss(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept {
  const double u1 = uniform01(hash3(seed, stream, 2 * index)) + 0x1.0p-54;
  const double u2 = uniform01(hash3(seed, stream, 2 * index + 1));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

/// A small sequential generator for texture building (deterministic, portable).
struct Rng {
  std::uint64_t state;
  explicit Rng(std::uint64_t s) : state(splitmix64(s)) {}
  std::uint64_t next() noexcept { return splitmix64(state++); }
  double uniform() noexcept { return uniform01(next()); }
  double uniform(double a, double b) noexcept { return a + (b - a) * uniform(); }
};

/// Smooth bounded random function of time: Σ w_i sin(2π f_i t + φ_i), Σ w_i = 1, so |n(t)| <= 1,
/// frequencies in [0.25, 1] · fmax. Exact derivative.
struct Smooth {
  static constexpr int K = 4;
  std::array<double, K> w{}, om{}, ph{};
  Smooth() = default;
  Smooth(std::uint64_t seed, std::uint64_t id, double fmax) {
    double sum = 0.0;
    for (int i = 0; i < K; ++i) {
      const std::uint64_t b = 8 * id + 2 * static_cast<std::uint64_t>(i);
      w[i] = 0.5 + 0.5 * uniform01(hash3(seed, kSmooth, 4 * b));
      om[i] = 2.0 * kPi * fmax * (0.25 + 0.75 * uniform01(hash3(seed, kSmooth, 4 * b + 1)));
      ph[i] = 2.0 * kPi * uniform01(hash3(seed, kSmooth, 4 * b + 2));
      sum += w[i];
    }
    for (double& x : w) x /= sum;
  }
  double value(double t) const noexcept {
    double s = 0.0;
    for (int i = 0; i < K; ++i) s += w[i] * std::sin(om[i] * t + ph[i]);
    return s;
  }
  double deriv(double t) const noexcept {
    double s = 0.0;
    for (int i = 0; i < K; ++i) s += w[i] * om[i] * std::cos(om[i] * t + ph[i]);
    return s;
  }
};

Mat3 rotation_from_vector(const Vec3& r) {
  const double a = r.norm();
  if (a < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(a, r / a).toRotationMatrix();
}

double wrap_pi(double a) { return std::remainder(a, 2.0 * kPi); }

[[noreturn]] void bad(const std::string& msg) { throw std::invalid_argument(msg); }

bool finite(const Vec3& v) { return v.allFinite(); }

/// Fraction of the texel [j − 0.5, j + 0.5] covered by the interval [a, b].
double coverage(double j, double a, double b) {
  const double lo = std::max(j - 0.5, a), hi = std::min(j + 0.5, b);
  return std::clamp(hi - lo, 0.0, 1.0);
}

// ---- textures ------------------------------------------------------------------------------

/// Wrap-pad, resize ×2 (cubic), crop: periodic upsampling of a periodic float tile.
cv::Mat upsample_periodic(const cv::Mat& src) {
  const int p = 2;
  cv::Mat pad, up;
  cv::copyMakeBorder(src, pad, p, p, p, p, cv::BORDER_WRAP);
  cv::resize(pad, up, cv::Size(pad.cols * 2, pad.rows * 2), 0, 0, cv::INTER_CUBIC);
  return up(cv::Rect(2 * p, 2 * p, src.cols * 2, src.rows * 2)).clone();
}

/// Periodic pyrDown (texel j of the result centred on texel 2j of the source).
cv::Mat downsample_periodic(const cv::Mat& src) {
  const int p = 4;
  cv::Mat pad, dn;
  cv::copyMakeBorder(src, pad, p, p, p, p, cv::BORDER_WRAP);
  cv::pyrDown(pad, dn);
  return dn(cv::Rect(p / 2, p / 2, src.cols / 2, src.rows / 2)).clone();
}

/// Multi-octave periodic value noise, n × n, zero mean, unit standard deviation.
cv::Mat value_noise(int n, std::uint64_t seed) {
  Rng rng(hash3(seed, kTexture, 0));
  int s = 8;
  cv::Mat acc(s, s, CV_32F);
  for (int i = 0; i < s * s; ++i) acc.at<float>(i) = float(rng.uniform(-1, 1));
  double amp = 1.0;
  while (s < n) {
    acc = upsample_periodic(acc);
    s *= 2;
    amp *= 0.85;
    // The finest octave is left out: features of >= 4 texels (~4 px at the automatic texel).
    if (s <= n / 4) {
      for (int i = 0; i < s * s; ++i) acc.at<float>(i) += float(amp * rng.uniform(-1, 1));
    }
  }
  cv::Scalar mean, sd;
  cv::meanStdDev(acc, mean, sd);
  acc = (acc - mean[0]) / std::max(sd[0], 1e-9);
  return acc;
}

/// Draws a filled convex polygon (texel coordinates) on a periodic tile: wrapped copies too.
void fill_wrapped(cv::Mat& tile, const std::vector<cv::Point2d>& poly, int gray) {
  const int n = tile.cols;
  double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300;
  for (const auto& p : poly) {
    lo_x = std::min(lo_x, p.x); hi_x = std::max(hi_x, p.x);
    lo_y = std::min(lo_y, p.y); hi_y = std::max(hi_y, p.y);
  }
  constexpr int shift = 4;  // sub-texel vertex precision for cv::fillConvexPoly
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      if (hi_x + dx * n < -1 || lo_x + dx * n > n + 1 || hi_y + dy * n < -1 || lo_y + dy * n > n + 1) continue;
      std::vector<cv::Point> pts;
      for (const auto& p : poly)
        pts.emplace_back(int(std::lround((p.x + dx * n) * (1 << shift))),
                         int(std::lround((p.y + dy * n) * (1 << shift))));
      cv::fillConvexPoly(tile, pts, cv::Scalar(gray), cv::LINE_AA, shift);
    }
}

/// Paints a road running north (a band of texel columns, wrapped east) on the N × M `tile`;
/// `base` (same size, 8-bit) gives the asphalt its faint texture.
void paint_road(cv::Mat& tile, const cv::Mat& base, double texel, const RoadSpec& r) {
  // col = east / texel (mod N); rows run south.
  const int n = tile.cols, rows = tile.rows;
  const double period = n * texel;
  double e0 = std::fmod(r.east, period);
  if (e0 < 0) e0 += period;
  const double c0 = e0 / texel, hw = 0.5 * r.width / texel, lw = r.line_width / texel;
  const double dash = r.dash / texel;
  for (int shiftk = -1; shiftk <= 1; ++shiftk) {
    const double c = c0 + shiftk * n;
    const int j0 = std::max(0, int(std::floor(c - hw - 1))), j1 = std::min(n - 1, int(std::ceil(c + hw + 1)));
    for (int j = j0; j <= j1; ++j) {
      const double road = coverage(j, c - hw, c + hw);
      const double edge = coverage(j, c - hw + 0.3 * lw, c - hw + 1.3 * lw) +
                          coverage(j, c + hw - 1.3 * lw, c + hw - 0.3 * lw);
      const double centre = coverage(j, c - 0.5 * lw, c + 0.5 * lw);
      if (road <= 0) continue;
      for (int i = 0; i < rows; ++i) {
        std::uint8_t& px = tile.at<std::uint8_t>(i, j);
        const double asphalt = 80.0 + 0.12 * (double(base.at<std::uint8_t>(i, j)) - 128.0);
        double v = asphalt;
        if (edge > 0) v = v + edge * (215.0 - v);
        if (centre > 0) {
          const double ph = std::fmod(double(i), 2.0 * dash);
          const double on = coverage(ph, 0.0, dash) + coverage(ph, 2.0 * dash, 3.0 * dash);
          v = v + centre * std::min(on, 1.0) * (215.0 - v);
        }
        px = cv::saturate_cast<std::uint8_t>(double(px) + road * (v - double(px)));
      }
    }
  }
}

cv::Mat procedural_ground(const GroundSpec& g, double texel, std::uint64_t seed) {
  const int n = g.tile;
  const cv::Mat noise = value_noise(n, seed);
  cv::Mat base;
  noise.convertTo(base, CV_8U, 38.0, 128.0);
  // Sharp-edged patches (stones, tufts, debris): rectangles and ellipses of log-uniform sizes
  // from 3 to 40 texels, as many as cover `shape_coverage` of the tile (with overlaps).
  cv::Mat shapes = base.clone();
  Rng rng(hash3(seed, kShapes, 0));
  const double smin = 3.0, smax = 40.0;
  // E[a·b] for a log-uniform a and b = a·U(0.3, 1): E[a²]·0.65.
  const double ea2 = (smax * smax - smin * smin) / (2.0 * std::log(smax / smin));
  const long count = long(g.shape_coverage * double(n) * double(n) / (0.65 * 0.9 * ea2));
  for (long i = 0; i < count; ++i) {
    const double cx = rng.uniform(0, n), cy = rng.uniform(0, n);
    const double a = smin * std::pow(smax / smin, rng.uniform());
    const double b = a * rng.uniform(0.3, 1.0);
    const double ang = rng.uniform(0, kPi);
    const int gray = int(rng.uniform(15, 245));
    const bool ellipse = rng.uniform() < 0.4;
    std::vector<cv::Point2d> poly;
    const int m = ellipse ? 24 : 4;
    for (int k = 0; k < m; ++k) {
      double x, y;
      if (ellipse) {
        const double t = 2 * kPi * k / m;
        x = 0.5 * a * std::cos(t); y = 0.5 * b * std::sin(t);
      } else {
        x = (k == 0 || k == 3 ? -0.5 : 0.5) * a; y = (k < 2 ? -0.5 : 0.5) * b;
      }
      poly.emplace_back(cx + x * std::cos(ang) - y * std::sin(ang), cy + x * std::sin(ang) + y * std::cos(ang));
    }
    fill_wrapped(shapes, poly, gray);
  }
  cv::Mat tile;
  cv::addWeighted(shapes, 0.65, base, 0.35, 0.0, tile);

  if (g.road.enabled) paint_road(tile, base, texel, g.road);
  return tile;
}

/// One row of the ground map: undistorted rays (x, y interleaved) → fixed-point (1/32 texel)
/// texture coordinates wrapped into the N × M tile and offset by `pad`; -512 marks the sky.
/// Branch-free single precision, so that it vectorizes (sim.cpp is built -fno-trapping-math).
/// Pinhole rays are computed (x = x0 + u·dx, y fixed), not read: the ray map is 16 MB at 1080p.
template <bool kPinhole>
void ground_row(const float* __restrict r, float x0, float dx, float y0, int* __restrict xs, int* __restrict ys,
                int W, const float* g, const float* d, float z2, float pad, float fN, float fM) {
  const float invN = 1.f / fN, invM = 1.f / fM;
  for (int u = 0; u < W; ++u) {
    const float x = kPinhole ? x0 + float(u) * dx : r[2 * u];
    const float y = kPinhole ? y0 : r[2 * u + 1];
    const float cz = g[6] * x + g[7] * y + g[8];
    const float dz = d[0] * x + d[1] * y + d[2];
    const float hz = dz * dz - z2 * (x * x + y * y + 1.f);
    const float iz = 1.f / cz;
    float cc = (g[0] * x + g[1] * y + g[2]) * iz, rr = (g[3] * x + g[4] * y + g[5]) * iz;
    float q = cc * invN;
    float fk = float(int(q));
    fk = q < fk ? fk - 1.f : fk;
    cc -= fk * fN;
    q = rr * invM;
    fk = float(int(q));
    fk = q < fk ? fk - 1.f : fk;
    rr -= fk * fM;
    const int X = int((cc + pad) * 32.f + 0.5f), Y = int((rr + pad) * 32.f + 0.5f);
    const int ok = (cz > 0.f) & (dz > 0.f) & (hz > 0.f) & (cc > -1.f) & (rr > -1.f) & (cc < fN + 1.f) & (rr < fM + 1.f);
    xs[u] = ok ? X : -512;
    ys[u] = ok ? Y : -512;
  }
}

/// The path of `file` in the ground-photograph search path (sim.hpp, scenario()), or "" with
/// the directories searched in *searched.
std::string find_photo(const std::string& file, std::string* searched) {
  std::vector<std::string> dirs;
  if (const char* d = std::getenv("RELALT_SIM_DATA")) {
    dirs.emplace_back(d);  // only there: a test (or a user) can point it at an empty folder
  } else {
    if (const char* o = std::getenv("OPENCV_SAMPLES_DATA_PATH")) dirs.emplace_back(o);
    dirs.emplace_back("/usr/share/doc/opencv-doc/examples/data");
    dirs.emplace_back("/usr/share/opencv4/samples/data");
  }
  searched->clear();
  for (const std::string& d : dirs) {
    const std::string path = d + "/" + file;
    if (std::ifstream(path).good()) return path;
    *searched += (searched->empty() ? "" : ", ") + d;
  }
  return "";
}

/// The uav preset's ground: the aerial photograph aero1.jpg as an orthophoto, or a note why not.
void use_ground_photo(Scenario& s) {
  // aero1.jpg is an oblique view from ~1 km (its own scale is ~1 m/px, far too coarse for a
  // camera that resolves 3 cm at 50 m: the frame would span ~60 of its pixels). Laid at
  // 0.1 m/px it is a real-world texture ~3 footprints per texel (the ground a little soft),
  // covering 64 m × 48 m per copy, so a frame holds about one mirrored period and no repeats.
  constexpr double kGsd = 0.1;
  std::string searched;
  const std::string path = find_photo("aero1.jpg", &searched);
  cv::Mat img;
  if (!path.empty()) img = cv::imread(path, cv::IMREAD_COLOR);
  if (img.empty()) {
    s.note = path.empty() ? "ground: procedural (aero1.jpg not found in " + searched +
                                "; install Debian's opencv-doc for the aerial photograph)"
                          : "ground: procedural (" + path + " could not be read)";
    return;
  }
  s.ground.image = img;
  s.ground.image_gsd = kGsd;
  s.ground.image_mirror = true;
  std::ostringstream os;
  os << "ground: aerial photograph " << path << " (" << img.cols << "x" << img.rows << ") at " << kGsd
     << " m/px, mirror-tiled";
  s.note = os.str();
}

/// std::invalid_argument unless `bits` are marker cells (TargetSpec::marker_bits).
void check_marker_bits(const cv::Mat& bits) {
  if (bits.empty()) bad("target.marker_bits must be given for style marker (relalt::marker_bitmap())");
  if (bits.type() != CV_8UC1 || bits.rows != bits.cols || bits.rows < 3 || bits.rows > 64)
    bad("target.marker_bits must be a square CV_8UC1 bitmap of 3 to 64 cells a side");
  double lo = 0, hi = 0;
  cv::minMaxLoc(bits, &lo, &hi);
  if (hi > 1) bad("target.marker_bits must hold only 0 (black) and 1 (white)");
}

}  // namespace

void set_marker_target(Scenario& s, const cv::Mat& bits, double side) {
  check_marker_bits(bits);
  if (!(side > 0.0) || !std::isfinite(side)) bad("marker side must be > 0 [m]");
  s.target.style = TargetStyle::marker;
  s.target.marker_bits = bits.clone();
  s.target.length = side;
  s.target.margin = side / bits.rows;  // a quiet zone of one cell
}

// ---- scenario presets ----------------------------------------------------------------------

std::vector<std::string> scenario_names() { return {"paper-stationary", "paper-moving", "uav"}; }

Scenario scenario(const std::string& name, int frames, std::uint64_t seed) {
  Scenario s;
  s.name = name;
  s.seed = seed;
  if (name == "paper-stationary" || name == "paper-moving") {
    // Logitech-class webcam, ~60° horizontal field of view, 640×480.
    const double f = 320.0 / std::tan(30.0 * kDeg);
    s.camera.width = 640;
    s.camera.height = 480;
    s.camera.intrinsics = Intrinsics{f, f, 319.5, 239.5, {}};
    s.ground.elevation = 0.0;  // the lab floor is the datum
    s.ground.origin_altitude = 0.0;
    s.ground.tile = 4096;
    s.target = TargetSpec{};  // 125 mm between the points
    s.trajectory.offset_ned = Vec3(0.0, 0.0, -1.3);
    s.trajectory.wander = Vec3(0.12, 0.12, 0.33);  // hand-held: 1.0–1.6 m above the target
    s.trajectory.wander_hz = 0.12;
    s.trajectory.yaw = 0.0;
    s.trajectory.yaw_wander = 60.0 * kDeg;
    s.trajectory.roll_wander = 4.0 * kDeg;
    s.trajectory.pitch_wander = 4.0 * kDeg;
    s.trajectory.attitude_hz = 0.25;
    s.trajectory.gimbal = GimbalMode::fixed;  // webcam pointed straight down when level
    s.trajectory.azimuth = 0.0;
    s.trajectory.elevation = 90.0 * kDeg;
    s.noise.attitude = 0.2 * kDeg;   // OptiTrack rigid body
    s.noise.position = 0.001;
    s.noise.altitude = 0.001;
    s.noise.image = 2.0;
    s.noise.blur = 0.7;
    s.timing.fps = 10.0;
    s.timing.frame_jitter = 0.004;
    s.timing.camera_latency = 0.05;
    s.timing.telemetry_rate = 100.0;
    s.timing.frames = 300;
    if (name == "paper-moving") {
      s.target.motion = TargetMotion::circle;
      s.target.center_ne = Vec2(0.0, 0.0);
      s.target.radius = 0.3;
      s.target.speed = 0.04;
      s.target.roughness = 0.25;
      s.target.roughness_hz = 0.05;
      s.trajectory.follow = 0.8;
      s.trajectory.wander = Vec3(0.08, 0.08, 0.3);
      s.timing.frames = 450;
    }
  } else if (name == "uav") {
    const double f = 960.0 / std::tan(30.0 * kDeg);
    s.camera.width = 1920;
    s.camera.height = 1080;
    s.camera.intrinsics = Intrinsics{f, f, 959.5, 539.5, {}};
    s.ground.elevation = 37.0;        // the ground is 37 m above the datum ...
    s.ground.origin_altitude = 37.0;  // ... and the NED origin (home) is on it
    s.ground.tile = 8192;  // the procedural fallback
    s.ground.road = RoadSpec{true, 0.0, 7.0, 0.15, 3.0};
    use_ground_photo(s);
    // A silver car; its bumper ends are the points. marker/margin serve style = checker or dots
    // (a 4.5 m plate with 0.25 m markers, plate_gray 60 suits those).
    s.target.style = TargetStyle::car;
    s.target.length = 4.5;
    s.target.width = 1.8;
    s.target.marker = 0.25;
    s.target.margin = 0.25;
    s.target.plate_gray = 205;
    s.target.motion = TargetMotion::line;
    s.target.center_ne = Vec2(0.0, 1.75);  // right-hand lane, driving north
    s.target.heading = 0.0;
    s.target.speed = 10.0;
    s.target.roughness = 0.1;
    s.target.roughness_hz = 0.1;
    s.trajectory.offset_ned = Vec3(-8.0, -14.0, -50.0);
    s.trajectory.follow = 1.0;
    s.trajectory.wander = Vec3(14.0, 14.0, 2.0);
    s.trajectory.wander_hz = 0.1;
    s.trajectory.yaw = 0.0;
    s.trajectory.yaw_wander = 15.0 * kDeg;
    s.trajectory.roll_wander = 3.0 * kDeg;
    s.trajectory.pitch_wander = 3.0 * kDeg;
    s.trajectory.attitude_hz = 0.4;
    s.trajectory.gimbal = GimbalMode::track;
    s.trajectory.elevation_min = 60.0 * kDeg;
    s.trajectory.elevation_max = 90.0 * kDeg;
    s.trajectory.pointing_jitter = 1.5 * kDeg;
    s.trajectory.lever_body = Vec3(0.1, 0.0, 0.15);
    s.trajectory.lever_gimbal = Vec3(0.03, 0.0, 0.0);
    s.noise.attitude = 0.3 * kDeg;
    s.noise.gimbal = 0.1 * kDeg;
    s.noise.position = 0.5;
    s.noise.altitude = 0.3;
    s.noise.image = 1.5;
    s.noise.blur = 0.6;
    s.noise.exposure = 0.001;     // 1/1000 s, a daylight shutter
    s.noise.gain_drift = 0.08;    // auto-exposure hunting as the scene changes
    s.noise.offset_drift = 4.0;
    s.noise.drift_hz = 0.1;
    s.noise.jpeg_quality = 90;    // a compressed stream
    s.timing.fps = 30.0;
    s.timing.camera_latency = 0.08;
    s.timing.telemetry_rate = 50.0;
    s.timing.frames = 600;
  } else {
    std::string names;
    for (const auto& n : scenario_names()) names += (names.empty() ? "" : ", ") + n;
    bad("unknown scenario '" + name + "' (known: " + names + ")");
  }
  if (frames >= 0) s.timing.frames = frames;
  return s;
}

void validate(const Scenario& s) {
  const CameraSpec& c = s.camera;
  if (c.width < 8 || c.height < 8 || c.width > 16384 || c.height > 16384)
    bad("camera.width and camera.height must be in [8, 16384]");
  if (!c.intrinsics.valid()) bad("camera.intrinsics must be finite with fx, fy > 0");
  const GroundSpec& g = s.ground;
  if (!std::isfinite(g.elevation) || !std::isfinite(g.origin_altitude))
    bad("ground.elevation and ground.origin_altitude must be finite");
  if (g.image.empty()) {
    if (g.tile < 256 || g.tile > 16384 || (g.tile & (g.tile - 1)) != 0)
      bad("ground.tile must be a power of two in [256, 16384]");
    if (!(g.texel >= 0.0) || !std::isfinite(g.texel)) bad("ground.texel must be >= 0 (0: automatic)");
    if (!(g.shape_coverage >= 0.0 && g.shape_coverage <= 10.0)) bad("ground.shape_coverage must be in [0, 10]");
  } else {
    if (g.image.depth() != CV_8U || (g.image.channels() != 1 && g.image.channels() != 3))
      bad("ground.image must be 8-bit with 1 or 3 channels");
    if (g.image.cols < 16 || g.image.rows < 16 || g.image.cols > 8192 || g.image.rows > 8192)
      bad("ground.image must be 16 to 8192 pixels a side");
    if (!(g.image_gsd > 0.0) || !std::isfinite(g.image_gsd)) bad("ground.image_gsd must be > 0");
  }
  if (g.road.enabled && !(g.road.width > 0 && g.road.line_width > 0 && g.road.dash > 0 &&
                          std::isfinite(g.road.east)))
    bad("ground.road: width, line_width, dash must be > 0 and east finite");
  const TargetSpec& t = s.target;
  if (t.style != TargetStyle::checker && t.style != TargetStyle::dots && t.style != TargetStyle::car &&
      t.style != TargetStyle::marker)
    bad("target.style must be checker, dots, car or marker");
  if (!(t.length > 0.0) || !std::isfinite(t.length)) bad("target.length must be > 0");
  if (t.style == TargetStyle::marker) {
    check_marker_bits(t.marker_bits);
  } else {
    if (!(t.marker > 0.0) || !std::isfinite(t.marker)) bad("target.marker must be > 0");
    if (!(t.marker < 0.5 * t.length)) bad("target.marker must be < target.length / 2");
  }
  if (!(t.width > 0.0) || !std::isfinite(t.width)) bad("target.width must be > 0");
  if (!(t.margin >= 0.0) || !std::isfinite(t.margin)) bad("target.margin must be >= 0");
  if (t.plate_gray < 0 || t.plate_gray > 255) bad("target.plate_gray must be in [0, 255]");
  if (t.dot_gray < 0 || t.dot_gray > 255) bad("target.dot_gray must be in [0, 255]");
  if (t.style == TargetStyle::dots && t.dot_gray == t.plate_gray)
    bad("target.dot_gray must differ from target.plate_gray (the dots would be invisible)");
  if (!std::isfinite(t.height)) bad("target.height must be finite");
  if (!t.center_ne.allFinite() || !std::isfinite(t.heading) || !std::isfinite(t.speed))
    bad("target.center_ne, heading and speed must be finite");
  if (t.motion == TargetMotion::circle && !(t.radius > 0.0)) bad("target.radius must be > 0");
  if (!(t.roughness >= 0.0 && t.roughness < 1.0)) bad("target.roughness must be in [0, 1)");
  if (!(t.roughness_hz > 0.0) || !std::isfinite(t.roughness_hz)) bad("target.roughness_hz must be > 0");
  const TrajectorySpec& r = s.trajectory;
  if (!finite(r.offset_ned) || !finite(r.wander) || !finite(r.lever_body) || !finite(r.lever_gimbal))
    bad("trajectory vectors must be finite");
  if ((r.wander.array() < 0).any()) bad("trajectory.wander must be >= 0");
  if (!(r.wander_hz > 0.0) || !(r.attitude_hz > 0.0)) bad("trajectory.wander_hz and attitude_hz must be > 0");
  for (double a : {r.follow, r.yaw, r.yaw_rate, r.yaw_wander, r.roll_wander, r.pitch_wander, r.azimuth,
                   r.elevation, r.elevation_min, r.elevation_max, r.pointing_jitter})
    if (!std::isfinite(a)) bad("trajectory angles and follow must be finite");
  if (r.gimbal == GimbalMode::track && !(r.elevation_min <= r.elevation_max))
    bad("trajectory.elevation_min must be <= elevation_max");
  const NoiseSpec& n = s.noise;
  for (double a : {n.attitude, n.gimbal, n.position, n.altitude, n.image, n.blur})
    if (!(a >= 0.0) || !std::isfinite(a)) bad("noise σ values must be finite and >= 0");
  if (!finite(n.attitude_bias) || !finite(n.position_bias) || !std::isfinite(n.altitude_bias))
    bad("noise biases must be finite");
  const TimingSpec& m = s.timing;
  // The exposure fits in a frame interval (checked with fps below, which must be valid first).
  if (!(n.exposure >= 0.0) || !std::isfinite(n.exposure)) bad("noise.exposure must be >= 0 [s]");
  if (m.fps > 0.0 && std::isfinite(m.fps) && !(n.exposure <= 1.0 / m.fps))
    bad("noise.exposure must be <= 1 / timing.fps (one frame interval)");
  if (n.exposure_samples < 0 || n.exposure_samples > 64) bad("noise.exposure_samples must be in [0, 64] (0: automatic)");
  if (!(n.gain_drift >= 0.0 && n.gain_drift < 1.0)) bad("noise.gain_drift must be in [0, 1)");
  if (!(n.offset_drift >= 0.0 && n.offset_drift <= 255.0)) bad("noise.offset_drift must be in [0, 255] gray levels");
  if (!(n.drift_hz > 0.0) || !std::isfinite(n.drift_hz)) bad("noise.drift_hz must be > 0");
  if (n.jpeg_quality < 0 || n.jpeg_quality > 100) bad("noise.jpeg_quality must be in [0, 100] (0: no JPEG)");
  if (m.frames < 1 || m.frames > 10000000) bad("timing.frames must be >= 1");
  if (!(m.fps > 0.0) || !std::isfinite(m.fps)) bad("timing.fps must be > 0");
  if (!(m.frame_jitter >= 0.0) || !std::isfinite(m.frame_jitter)) bad("timing.frame_jitter must be >= 0");
  if (!(m.camera_latency >= 0.0) || !std::isfinite(m.camera_latency)) bad("timing.camera_latency must be >= 0");
  if (!(m.telemetry_rate > 0.0) || !std::isfinite(m.telemetry_rate)) bad("timing.telemetry_rate must be > 0");
  if (!(m.telemetry_lead >= 0.0) || !std::isfinite(m.telemetry_lead)) bad("timing.telemetry_lead must be >= 0");
  if (!(m.telemetry_delay >= 0.0) || !std::isfinite(m.telemetry_delay)) bad("timing.telemetry_delay must be >= 0");
}

// ---- helpers -------------------------------------------------------------------------------

Vec3 euler_from_body_from_ned(const Mat3& C) noexcept {
  const double roll = std::atan2(C(1, 2), C(2, 2));
  const double pitch = std::asin(std::clamp(-C(0, 2), -1.0, 1.0));
  const double yaw = std::atan2(C(0, 1), C(0, 0));
  return Vec3(roll, pitch, yaw);
}

Vec4 quaternion_from_body_from_ned(const Mat3& C_bv) noexcept {
  const Eigen::Quaterniond q(Mat3(C_bv.transpose()));  // R(q_vb) = C_vb
  Vec4 v(q.w(), q.x(), q.y(), q.z());
  if (v[0] < 0) v = -v;
  return v / v.norm();
}

// ---- simulator -----------------------------------------------------------------------------

struct Simulator::Impl {
  Scenario s;
  // Motion generators.
  Smooth tgt_r, tgt_s, wander[3], yaw_n, roll_n, pitch_n, jit_az, jit_el;
  Smooth gain_n, offset_n;  // exposure drift
  // Camera.
  Mat3 Kmat;
  cv::Mat rays;  // CV_32FC2 undistorted normalized (x, y) per pixel; NaN where undistortion fails
  // Ground texture.
  cv::Mat ground_pad;  // the tile with a wrapped border of `pad` texels
  cv::Mat ground;      // view of the tile inside ground_pad
  double texel = 0.0;
  int pad = kPad;      // wider for a (small) image tile, so that warpPerspective's fast path fits
  // Target texture (premultiplied gray and alpha), its texel, and the saddle coordinates.
  // Target textures at several resolutions (a mip ladder, ×1.25 per step); a frame uses the
  // finest whose texel is at least the pixel footprint, so bilinear sampling anti-aliases.
  struct TargetLevel {
    cv::Mat gray, alpha;  // gray is 0 outside the plate (premultiplied by alpha)
    double texel = 0.0, col_mid = 0.0, row_mid = 0.0;
  };
  std::vector<TargetLevel> tgt_levels;
  double fp_min = 0.0, fp_max = 0.0;
  double footprint = 0.0;
  std::vector<std::int16_t> noise_table;  // W·H + extra samples of σ·N(0,1), in 1/16 gray levels
  static constexpr std::size_t noise_table_extra = 1 << 16;

  void build_noise() {
    if (!(s.noise.image > 0)) return;
    const std::size_t n = std::size_t(s.camera.width) * std::size_t(s.camera.height) + noise_table_extra;
    noise_table.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double z = std::clamp(16.0 * s.noise.image * gauss(s.seed, kImageNoise, (1ull << 40) + i), -32000.0, 32000.0);
      noise_table[i] = std::int16_t(std::lround(z));
    }
  }

  // -- motion --
  struct TargetState {
    Vec2 c = Vec2::Zero(), v = Vec2::Zero();
    double heading = 0.0;
  };

  TargetState target_at(double t) const {
    const TargetSpec& T = s.target;
    TargetState st;
    const double tr = 1.0 / (2.0 * kPi * T.roughness_hz);
    switch (T.motion) {
      case TargetMotion::stationary:
        st.c = T.center_ne;
        st.heading = T.heading;
        break;
      case TargetMotion::circle: {
        const double w0 = T.speed / T.radius;
        const double th = T.heading + w0 * (t + T.roughness * tr * tgt_s.value(t));
        const double thd = w0 * (1.0 + T.roughness * tr * tgt_s.deriv(t));
        const double r = T.radius * (1.0 + T.roughness * tgt_r.value(t));
        const double rd = T.radius * T.roughness * tgt_r.deriv(t);
        const Vec2 e(std::cos(th), std::sin(th)), et(-std::sin(th), std::cos(th));
        st.c = T.center_ne + r * e;
        st.v = rd * e + r * thd * et;
        st.heading = st.v.squaredNorm() > 0 ? std::atan2(st.v.y(), st.v.x()) : th + kPi / 2;
        break;
      }
      case TargetMotion::line: {
        const double sd = T.speed * (t + T.roughness * tr * tgt_s.value(t));
        const double sdd = T.speed * (1.0 + T.roughness * tr * tgt_s.deriv(t));
        const Vec2 d(std::cos(T.heading), std::sin(T.heading));
        st.c = T.center_ne + sd * d;
        st.v = sdd * d;
        st.heading = T.heading;
        break;
      }
    }
    return st;
  }

  struct Pose {
    Vec3 uav = Vec3::Zero();
    Vec3 euler = Vec3::Zero();
    Mat3 C_bv = Mat3::Identity(), C_gb = Mat3::Identity();
    double az = 0.0, el = 0.0;
  };

  Pose pose_at(double t, const TargetState& ts) const {
    const TrajectorySpec& R = s.trajectory;
    Pose p;
    p.uav = R.offset_ned + R.follow * Vec3(ts.c.x(), ts.c.y(), 0.0);
    for (int i = 0; i < 3; ++i) p.uav[i] += R.wander[i] * wander[i].value(t);
    p.euler = Vec3(R.roll_wander * roll_n.value(t), R.pitch_wander * pitch_n.value(t),
                   wrap_pi(R.yaw + R.yaw_rate * t + R.yaw_wander * yaw_n.value(t)));
    p.C_bv = body_from_ned(p.euler[0], p.euler[1], p.euler[2]);
    if (R.gimbal == GimbalMode::fixed) {
      p.az = R.azimuth;
      p.el = R.elevation;
    } else {
      const Vec3 aim(ts.c.x(), ts.c.y(), s.target_down());
      const Vec3 pivot = p.uav + p.C_bv.transpose() * R.lever_body;
      const Vec3 los_b = p.C_bv * (aim - pivot);
      p.az = std::atan2(los_b.y(), los_b.x()) + R.pointing_jitter * jit_az.value(t);
      p.el = std::atan2(los_b.z(), std::hypot(los_b.x(), los_b.y())) + R.pointing_jitter * jit_el.value(t);
      p.el = std::clamp(p.el, R.elevation_min, R.elevation_max);
    }
    p.C_gb = gimbal_from_body(p.az, p.el);
    return p;
  }

  Truth truth_at(double t) const {
    Truth tr;
    tr.time = t;
    const TargetState ts = target_at(t);
    const Pose p = pose_at(t, ts);
    tr.C_bv = p.C_bv;
    tr.C_gb = p.C_gb;
    tr.C_cv = camera_from_gimbal(s.camera.mount) * p.C_gb * p.C_bv;
    tr.q_vb = quaternion_from_body_from_ned(p.C_bv);
    tr.euler = p.euler;
    tr.gimbal_azimuth = p.az;
    tr.gimbal_elevation = p.el;
    tr.uav_ned = p.uav;
    tr.camera_ned = camera_position(p.uav, p.C_bv, s.trajectory.lever_body, p.C_gb, s.trajectory.lever_gimbal);
    tr.camera_altitude = s.ground.origin_altitude - tr.camera_ned.z();
    tr.ground_elevation = s.ground.elevation;
    const double zt = s.target_down();
    tr.altitude = zt - tr.camera_ned.z();
    const Vec3 c(ts.c.x(), ts.c.y(), zt);
    const Vec3 f(std::cos(ts.heading), std::sin(ts.heading), 0.0);
    const double L = s.target.length;
    tr.points_ned.row(0) = (c + 0.5 * L * f).transpose();
    tr.points_ned.row(1) = (c - 0.5 * L * f).transpose();
    tr.centroid_ned = c;
    tr.velocity_ned = Vec3(ts.v.x(), ts.v.y(), 0.0);
    tr.target_heading = wrap_pi(ts.heading);
    tr.gain = 1.0 + s.noise.gain_drift * gain_n.value(t);
    tr.offset = s.noise.offset_drift * offset_n.value(t);
    if (s.target.style == TargetStyle::marker) marker_corners(f, tr);
    tr.visible = true;
    for (int i = 0; i < 2; ++i) {
      Vec2 uv;
      const Status st = project(s.camera.intrinsics, tr.C_cv * (tr.points_ned.row(i).transpose() - tr.camera_ned), &uv);
      if (st == Status::ok) {
        tr.pixels.row(i) = uv.transpose();
        tr.in_image[i] = uv.x() >= 0 && uv.y() >= 0 && uv.x() <= s.camera.width - 1 && uv.y() <= s.camera.height - 1;
      } else {
        tr.pixels.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
        tr.in_image[i] = false;
      }
      tr.visible = tr.visible && tr.in_image[i];
    }
    return tr;
  }

  /// Truth::corners_ned / corner_pixels of the marker style: corners 0 and 1 are the points, the
  /// print lies to the left of the heading f (its top edge runs front to rear).
  void marker_corners(const Vec3& f, Truth& tr) const {
    const Vec3 down_print(f.y(), -f.x(), 0.0);  // the print's +y: left of the heading (= −right)
    const double L = s.target.length;
    tr.corners_ned.row(0) = tr.points_ned.row(0);
    tr.corners_ned.row(1) = tr.points_ned.row(1);
    tr.corners_ned.row(2) = tr.points_ned.row(1) + L * down_print.transpose();
    tr.corners_ned.row(3) = tr.points_ned.row(0) + L * down_print.transpose();
    tr.corners_visible = true;
    for (int i = 0; i < 4; ++i) {
      Vec2 uv;
      const Status st = project(s.camera.intrinsics, tr.C_cv * (tr.corners_ned.row(i).transpose() - tr.camera_ned), &uv);
      const bool in = st == Status::ok && uv.x() >= 0 && uv.y() >= 0 && uv.x() <= s.camera.width - 1 &&
                      uv.y() <= s.camera.height - 1;
      if (st == Status::ok) tr.corner_pixels.row(i) = uv.transpose();
      tr.corners_visible = tr.corners_visible && in;
    }
  }

  double capture_time(int k) const {
    const double dt = 1.0 / s.timing.fps;
    double t = k * dt;
    if (s.timing.frame_jitter > 0) {
      // Clamped to ±0.45 dt, so capture times stay strictly increasing; frame 0 is at t = 0.
      const double j = s.timing.frame_jitter * gauss(s.seed, kFrameJitter, std::uint64_t(k));
      if (k > 0) t += std::clamp(j, -0.45 * dt, 0.45 * dt);
    }
    return t;
  }

  // -- telemetry --
  TelemetrySample telemetry_from(double stamp, const Truth& tr, bool noisy, std::uint64_t j) const {
    TelemetrySample o;
    o.stamp = stamp;
    Mat3 C_bv = tr.C_bv;
    double az = tr.gimbal_azimuth, el = tr.gimbal_elevation;
    Vec3 uav = tr.uav_ned;
    double alt = tr.camera_altitude;
    if (noisy) {
      const NoiseSpec& n = s.noise;
      auto g = [&](std::uint64_t k) { return gauss(s.seed, kTelemetry, 16 * j + k); };
      const Vec3 dr = n.attitude_bias + n.attitude * Vec3(g(0), g(1), g(2));
      if (dr.squaredNorm() > 0) C_bv = rotation_from_vector(dr) * C_bv;
      az += n.gimbal * g(3);
      el += n.gimbal * g(4);
      uav += n.position_bias + n.position * Vec3(g(5), g(6), g(7));
      alt += n.altitude_bias + n.altitude * g(8);
    }
    o.q_vb = quaternion_from_body_from_ned(C_bv);
    o.euler = noisy ? euler_from_body_from_ned(C_bv) : tr.euler;
    o.gimbal_azimuth = az;
    o.gimbal_elevation = el;
    o.uav_ned = uav;
    o.camera_ned = noisy ? camera_position(uav, C_bv, s.trajectory.lever_body, gimbal_from_body(az, el),
                                           s.trajectory.lever_gimbal)
                         : tr.camera_ned;
    o.camera_altitude = alt;
    return o;
  }

  double telemetry_start() const { return -s.timing.telemetry_lead; }
  double telemetry_time(long j) const { return telemetry_start() + double(j) / s.timing.telemetry_rate; }

  std::vector<TelemetrySample> telemetry(double t0, double t1) const {
    std::vector<TelemetrySample> out;
    const double rate = s.timing.telemetry_rate;
    long j = 0;
    if (t0 > telemetry_start()) j = std::max(0L, long(std::floor((t0 - telemetry_start()) * rate)) - 1);
    for (; telemetry_time(j) <= t1; ++j) {
      const double tj = telemetry_time(j);
      if (tj > t0) out.push_back(telemetry_from(tj, truth_at(tj), true, std::uint64_t(j)));
    }
    return out;
  }

  // -- rendering --
  void build_rays() {
    const Intrinsics& K = s.camera.intrinsics;
    rays.create(s.camera.height, s.camera.width, CV_32FC2);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int v = 0; v < rays.rows; ++v) {
      auto* row = rays.ptr<cv::Vec2f>(v);
      for (int u = 0; u < rays.cols; ++u) {
        Vec2 xy;
        if (undistort(K, Vec2(u, v), &xy) == Status::ok) row[u] = cv::Vec2f(float(xy.x()), float(xy.y()));
        else row[u] = cv::Vec2f(nan, nan);
      }
    }
  }

  /// Metres per pixel (sqrt of the area) on the target plane at pixel uv, or NaN.
  double footprint_at(const Truth& tr, const Vec2& uv) const {
    const Intrinsics& K = s.camera.intrinsics;
    const Mat3 C_vc = tr.C_cv.transpose();
    auto ground = [&](const Vec2& p, Vec3* X) {
      const Vec3 r = C_vc * Vec3((p.x() - K.cx) / K.fx, (p.y() - K.cy) / K.fy, 1.0);
      if (!(r.z() > 1e-6)) return false;
      *X = tr.camera_ned + r * (tr.altitude / r.z());
      return true;
    };
    Vec3 a, b, c;
    if (!ground(uv, &a) || !ground(uv + Vec2(1, 0), &b) || !ground(uv + Vec2(0, 1), &c))
      return std::numeric_limits<double>::quiet_NaN();
    return std::sqrt((b - a).cross(c - a).norm());
  }

  void build_footprint() {
    const int n = s.timing.frames;
    const int m = std::min(n, 64);
    std::vector<double> fp;
    for (int i = 0; i < m; ++i) {
      const int k = m == 1 ? 0 : int(std::lround(double(i) * (n - 1) / (m - 1)));
      const Truth tr = truth_at(capture_time(k));
      Vec2 uv = Vec2(s.camera.intrinsics.cx, s.camera.intrinsics.cy);
      Vec2 mid = 0.5 * (tr.pixels.row(0) + tr.pixels.row(1)).transpose();
      if (mid.allFinite() && mid.x() >= 0 && mid.y() >= 0 && mid.x() < s.camera.width && mid.y() < s.camera.height)
        uv = mid;
      const double f = footprint_at(tr, uv);
      if (std::isfinite(f)) fp.push_back(f);
    }
    if (fp.empty()) bad("trajectory: the camera never sees the target plane");
    std::sort(fp.begin(), fp.end());
    footprint = fp[fp.size() / 2];
    fp_min = fp.front();
    fp_max = fp.back();
  }

  void build_ground() {
    const GroundSpec& g = s.ground;
    if (g.image.empty()) {
      texel = g.texel > 0 ? g.texel : footprint;
      ground = procedural_ground(g, texel, s.seed);
    } else {
      cv::Mat gray;
      if (g.image.channels() == 3) cv::cvtColor(g.image, gray, cv::COLOR_BGR2GRAY);
      else gray = g.image.clone();
      if (g.image_mirror) {
        cv::Mat lr, ud, both, top, bottom;
        cv::flip(gray, lr, 1);
        cv::flip(gray, ud, 0);
        cv::flip(gray, both, -1);
        cv::hconcat(gray, lr, top);
        cv::hconcat(ud, both, bottom);
        cv::vconcat(top, bottom, gray);
      }
      texel = g.image_gsd;
      while (texel * 2.0 <= footprint && gray.cols >= 32 && gray.rows >= 32 && gray.cols % 2 == 0 &&
             gray.rows % 2 == 0) {
        gray = downsample_periodic(gray);
        texel *= 2.0;
      }
      if (g.road.enabled) paint_road(gray, gray.clone(), texel, g.road);
      ground = gray;
      // Half a tile of wrapped border (at most 1024 texels): a view smaller than the tile then
      // always fits the padded texture, and renders with one warpPerspective.
      pad = std::clamp(std::min(ground.cols, ground.rows) / 2, kPad, 1024);
    }
    cv::copyMakeBorder(ground, ground_pad, pad, pad, pad, pad, cv::BORDER_WRAP);
    ground = ground_pad(cv::Rect(pad, pad, ground.cols, ground.rows));
  }

  TargetLevel make_target_level(int nL) const {
    const TargetSpec& T = s.target;
    TargetLevel L;
    L.texel = T.length / nL;
    if (T.style == TargetStyle::car) return make_car_level(nL, L);
    if (T.style == TargetStyle::marker) return make_marker_level(nL, L);
    const int m = std::max(2, int(std::lround(T.marker / L.texel)));
    const int mg = std::max(1, int(std::lround(T.margin / L.texel)));
    int w = std::max(2 * m + 2 * mg, int(std::lround(T.width / L.texel)));
    w += w % 2;
    const int border = 1;  // transparent frame: bilinear sampling fades the plate's edge
    const int cols = nL + 2 * m + 2 * mg + 2 * border, rows = w + 2 * border;
    // Points on texel corners (texel centres are integers, so corners are at half-integers).
    const double c_rear = border + mg + m - 0.5, c_front = c_rear + nL, r_mid = border + w / 2 - 0.5;
    L.col_mid = 0.5 * (c_rear + c_front);
    L.row_mid = r_mid;
    L.gray = cv::Mat::zeros(rows, cols, CV_8U);
    L.alpha = cv::Mat::zeros(rows, cols, CV_8U);
    // Dots: texel coverage of the disc from kSub × kSub samples placed symmetrically about the
    // centre (a texel corner), so the coverage, hence the intensity centroid, is symmetric.
    constexpr int kSub = 8;
    const double rd = 0.5 * T.marker / L.texel;
    for (int i = border; i < rows - border; ++i)
      for (int j = border; j < cols - border; ++j) {
        double v = T.plate_gray;
        for (int k = 0; k < 2; ++k) {
          const double cs = k == 0 ? c_front : c_rear;
          if (T.style == TargetStyle::checker) {
            if (std::abs(j - cs) < m && std::abs(i - r_mid) < m) {
              const bool sx = j > cs, sy = i > r_mid;
              const bool white = (sx == sy) == (k == 0);
              v = white ? 235 : 20;
            }
          } else if (std::abs(j - cs) < rd + 1 && std::abs(i - r_mid) < rd + 1) {
            int in = 0;
            for (int a = 0; a < kSub; ++a)
              for (int b = 0; b < kSub; ++b) {
                const double x = j - cs + (a + 0.5) / kSub - 0.5, y = i - r_mid + (b + 0.5) / kSub - 0.5;
                in += x * x + y * y < rd * rd;
              }
            v += (T.dot_gray - T.plate_gray) * double(in) / (kSub * kSub);
          }
        }
        L.gray.at<std::uint8_t>(i, j) = cv::saturate_cast<std::uint8_t>(v);
        L.alpha.at<std::uint8_t>(i, j) = 255;
      }
    return L;
  }

  /// Car in plan view (x forward, y right, metres from the centre): body |x/a|^8 + |y/b|^2 <= 1
  /// (a = length/2, b = width/2: straight-ish sides, bumpers curved in plan with a radius of
  /// 4·b²/a at their ends, rounded corners), so its outline crosses the axis exactly at the two
  /// points (±a, 0). Windscreen and rear window dark, the windscreen the larger; a dark badge on
  /// the centre line near each end (a maker's badge on the bonnet and boot lid): a bumper alone
  /// fixes its end point only along the axis, the badge gives a tracker's window a 2-D feature.
  TargetLevel make_car_level(int nL, TargetLevel L) const {
    const TargetSpec& T = s.target;
    const double a = 0.5 * T.length, b = 0.5 * T.width, tx = L.texel;
    const int border = 1;
    int w = int(std::ceil(T.width / tx));
    w += w % 2;
    const int cols = nL + 2 * border, rows = w + 2 * border;
    L.col_mid = border - 0.5 + 0.5 * nL;  // the bumpers at texel corners: cols border − ½ and border − ½ + nL
    L.row_mid = border + w / 2 - 0.5;
    L.gray = cv::Mat::zeros(rows, cols, CV_8U);
    L.alpha = cv::Mat::zeros(rows, cols, CV_8U);
    const double body = T.plate_gray, glass = std::min(45.0, 0.25 * body);
    // A window: |y| below a half-width shrinking from wf (front edge) to wr (rear edge), between
    // x0 > x1 (fractions of a, front to rear).
    auto window = [&](double x, double y, double x0, double x1, double w0, double w1) {
      if (!(x <= x0 * a && x >= x1 * a)) return false;
      const double f = (x0 * a - x) / ((x0 - x1) * a);
      return std::abs(y) <= b * (w0 + f * (w1 - w0));
    };
    constexpr int kSub = 6;
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) {
        double cov = 0.0, sum = 0.0;
        for (int p = 0; p < kSub; ++p)
          for (int q = 0; q < kSub; ++q) {
            const double x = (j - L.col_mid + (p + 0.5) / kSub - 0.5) * tx;
            const double y = (i - L.row_mid + (q + 0.5) / kSub - 0.5) * tx;
            const double xa = x / a, yb = y / b;
            if (xa * xa * xa * xa * xa * xa * xa * xa + yb * yb > 1.0) continue;
            cov += 1.0;
            // Windscreen from 0.45a to 0.15a behind the front, rear window from −0.45a to −0.62a.
            const bool dark = window(x, y, 0.45, 0.15, 0.80, 0.72) || window(x, y, -0.45, -0.62, 0.72, 0.78) ||
                              std::hypot(x - (a - 0.035 * T.length), y) < 0.0135 * T.length ||
                              std::hypot(x + (a - 0.03 * T.length), y) < 0.0135 * T.length;
            sum += dark ? glass : body;
          }
        // Premultiplied: gray = coverage × colour, alpha = coverage.
        L.gray.at<std::uint8_t>(i, j) = cv::saturate_cast<std::uint8_t>(sum / (kSub * kSub));
        L.alpha.at<std::uint8_t>(i, j) = cv::saturate_cast<std::uint8_t>(255.0 * cov / (kSub * kSub));
      }
    return L;
  }

  /// A marker (TargetSpec::marker_bits) of nL texels a side, nL a multiple of the cells, on a
  /// white quiet zone: corner 0 (point 0, front) at column c_front, corner 1 (point 1) at c_rear,
  /// both on row r_top; the print's x runs towards −column, its y towards −row (a 180° turn of
  /// the texture axes, so not mirrored).
  TargetLevel make_marker_level(int nL, TargetLevel L) const {
    const TargetSpec& T = s.target;
    const cv::Mat& bits = T.marker_bits;
    const int n = bits.rows, per = nL / n;  // texels per cell
    const int mg = int(std::lround(T.margin / L.texel));
    const int border = 1;  // transparent frame: bilinear sampling fades the plate's edge
    const int side = nL + 2 * mg + 2 * border;
    const double c_rear = border + mg - 0.5, c_front = c_rear + nL, r_top = border + mg - 0.5 + nL;
    L.col_mid = 0.5 * (c_rear + c_front);
    L.row_mid = r_top;
    L.gray = cv::Mat::zeros(side, side, CV_8U);
    L.alpha = cv::Mat::zeros(side, side, CV_8U);
    for (int i = border; i < side - border; ++i)
      for (int j = border; j < side - border; ++j) {
        int v = 235;  // paper
        // Texel centres are integers, cell edges half-integers: a texel lies in one cell.
        const double x = c_front - j, y = r_top - i;
        if (x > 0 && x < nL && y > 0 && y < nL) v = bits.at<std::uint8_t>(int(y) / per, int(x) / per) ? 235 : 20;
        L.gray.at<std::uint8_t>(i, j) = std::uint8_t(v);
        L.alpha.at<std::uint8_t>(i, j) = 255;
      }
    return L;
  }

  void build_target() {
    const double L = s.target.length;
    const int cells = s.target.style == TargetStyle::marker ? s.target.marker_bits.rows : 1;
    // From texels of fp_min / 1.25 up to beyond fp_max · 1.25; at least 8 texels along l (a
    // marker: a whole number of texels per cell, at least one).
    const int min_nL = cells > 1 ? cells * std::max(1, 8 / cells) : 8;
    int prev = -1;
    for (double tx = fp_min / 1.25;; tx *= 1.25) {
      int nL = std::max(8, int(std::floor(L / tx)));
      if (cells > 1) nL = cells * std::max(1, nL / cells);
      if (nL != prev) tgt_levels.push_back(make_target_level(nL));
      prev = nL;
      if (tx > fp_max * 1.25 || nL == min_nL || tgt_levels.size() > 40) break;
    }
  }

  const TargetLevel& target_level(const Truth& tr) const {
    Vec2 mid = 0.5 * (tr.pixels.row(0) + tr.pixels.row(1)).transpose();
    double fp = mid.allFinite() ? footprint_at(tr, mid) : std::numeric_limits<double>::quiet_NaN();
    if (!std::isfinite(fp)) fp = footprint;
    for (const TargetLevel& l : tgt_levels)
      if (l.texel >= fp) return l;
    return tgt_levels.back();
  }

  /// Texture → camera-ray homography pieces. Ground: X − p_c = A · (col, row, 1).
  Mat3 ground_A(const Truth& tr, double col0, double row0) const {
    Mat3 A;
    // north = −row·texel, east = col·texel, with the tile origin shifted by (col0, row0) texels.
    A << 0, -texel, -row0 * texel - tr.camera_ned.x(),
         texel, 0, col0 * texel - tr.camera_ned.y(),
         0, 0, s.plane_down() - tr.camera_ned.z();
    return A;
  }

  Mat3 target_B(const Truth& tr, const TargetLevel& lv) const {
    const Vec3 f(std::cos(tr.target_heading), std::sin(tr.target_heading), 0.0);
    const Vec3 r(-f.y(), f.x(), 0.0);
    const Vec3 base = tr.centroid_ned - tr.camera_ned - lv.col_mid * lv.texel * f - lv.row_mid * lv.texel * r;
    Mat3 B;
    B.col(0) = lv.texel * f;
    B.col(1) = lv.texel * r;
    B.col(2) = base;
    return B;
  }

  static constexpr int kPad = 2;       // wrapped border around the ground tile [texels]
  static constexpr int kSky = 200;     // gray level of rays at or above the horizon
  static constexpr double kZmin = 0.02;  // rays within ~1° of the horizon show the sky

  void render_ground(const Truth& tr, cv::Mat& out) const {
    const int W = s.camera.width, H = s.camera.height;
    const double N = ground.cols, M = ground.rows;
    const Intrinsics& K = s.camera.intrinsics;
    const Mat3 C_vc = tr.C_cv.transpose();
    Mat3 A = ground_A(tr, 0, 0);
    Mat3 G = (tr.C_cv * A).inverse();  // normalized ray → texture (homogeneous)
    // Texture coordinates of the image corners (undistorted pinhole); below the horizon?
    bool below = true;
    Vec2 cs[4];
    {
      int i = 0;
      for (const Vec2& uv : {Vec2(-0.5, -0.5), Vec2(W - 0.5, -0.5), Vec2(-0.5, H - 0.5), Vec2(W - 0.5, H - 0.5)}) {
        const Vec3 x((uv.x() - K.cx) / K.fx, (uv.y() - K.cy) / K.fy, 1.0);
        const Vec3 c = G * x;
        if (!((C_vc * x).normalized().z() > kZmin) || !(c.z() > 0)) below = false;
        cs[i++] = Vec2(c.x() / c.z(), c.y() / c.z());
      }
    }
    // Fast path (no distortion, no sky): one homography, shifted by whole tiles so the view's
    // footprint centre lies in the tile; used when the whole footprint fits in the padded tile.
    if (!K.has_distortion() && below) {
      const Vec2 mid = 0.25 * (cs[0] + cs[1] + cs[2] + cs[3]);
      const double col0 = N * std::floor(mid.x() / N), row0 = M * std::floor(mid.y() / M);
      bool fits = true;
      for (const Vec2& c : cs) {
        const double x = c.x() - col0, y = c.y() - row0;
        if (!(x > 1 - pad && x < N + pad - 2 && y > 1 - pad && y < M + pad - 2)) fits = false;
      }
      if (fits) {
        Mat3 Kc;
        Kc << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1;
        Mat3 T;  // padded-texture coordinates → tile coordinates shifted by (col0, row0)
        T << 1, 0, col0 - pad, 0, 1, row0 - pad, 0, 0, 1;
        const Mat3 Hm = Kc * tr.C_cv * A * T;  // padded texture → pixel
        cv::Mat Hcv(3, 3, CV_64F);
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) Hcv.at<double>(i, j) = Hm(i, j);
        cv::warpPerspective(ground_pad, out, Hcv, cv::Size(W, H), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                            cv::Scalar(kSky));
        return;
      }
    }
    // General path: per-pixel rays (undistorted) → plane → texture coordinates wrapped into
    // the tile, written directly in cv::remap's fixed-point format (1/32 texel). Single
    // precision and branch-free so that the compiler vectorizes it; the tile is re-centred on
    // the view first so the coordinates stay small.
    {
      const Vec3 c = G * Vec3(0, 0, 1);
      if (c.z() > 1e-12) {
        A = ground_A(tr, N * std::floor(c.x() / c.z() / N), M * std::floor(c.y() / c.z() / M));
        G = (tr.C_cv * A).inverse();
      }
    }
    cv::Mat m1(H, W, CV_16SC2), m2(H, W, CV_16UC1);
    float g[9], d[3];
    for (int i = 0; i < 9; ++i) g[i] = float(G(i / 3, i % 3));
    for (int i = 0; i < 3; ++i) d[i] = float(C_vc(2, i));
    std::vector<int> Xs(W), Ys(W);
    for (int v = 0; v < H; ++v) {
      const int* xs = Xs.data();
      const int* ys = Ys.data();
      if (K.has_distortion())
        ground_row<false>(rays.ptr<float>(v), 0.f, 0.f, 0.f, Xs.data(), Ys.data(), W, g, d, float(kZmin * kZmin),
                          float(pad), float(N), float(M));
      else
        ground_row<true>(nullptr, float(-K.cx / K.fx), float(1.0 / K.fx), float((v - K.cy) / K.fy), Xs.data(),
                         Ys.data(), W, g, d, float(kZmin * kZmin), float(pad), float(N), float(M));
      short* o1 = m1.ptr<short>(v);
      std::uint16_t* o2 = m2.ptr<std::uint16_t>(v);
      for (int u = 0; u < W; ++u) {
        o1[2 * u] = short(xs[u] >> 5);
        o1[2 * u + 1] = short(ys[u] >> 5);
        o2[u] = std::uint16_t(((ys[u] & 31) << 5) | (xs[u] & 31));
      }
    }
    cv::remap(ground_pad, out, m1, m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(kSky));
  }

  void render_target(const Truth& tr, cv::Mat& out) const {
    const int W = s.camera.width, H = s.camera.height;
    const TargetLevel& lv = target_level(tr);
    const Mat3 B = target_B(tr, lv);
    const Mat3 CB = tr.C_cv * B;
    // Bounding box: the texture outline (and edge midpoints, for distortion) projected.
    int u0 = W, v0 = H, u1 = -1, v1 = -1;
    bool whole = false;
    const double cw = lv.gray.cols - 0.5, rh = lv.gray.rows - 0.5;
    for (int i = 0; i <= 4 && !whole; ++i)
      for (int j = 0; j <= 4; ++j) {
        if (i > 0 && i < 4 && j > 0 && j < 4) continue;
        const Vec3 Xc = CB * Vec3(-0.5 + (cw + 0.5) * i / 4.0, -0.5 + (rh + 0.5) * j / 4.0, 1.0);
        Vec2 uv;
        if (project(s.camera.intrinsics, Xc, &uv) != Status::ok) {
          whole = true;
          break;
        }
        u0 = std::min(u0, int(std::floor(uv.x())) - 3);
        v0 = std::min(v0, int(std::floor(uv.y())) - 3);
        u1 = std::max(u1, int(std::ceil(uv.x())) + 3);
        v1 = std::max(v1, int(std::ceil(uv.y())) + 3);
      }
    if (whole) {
      u0 = 0; v0 = 0; u1 = W - 1; v1 = H - 1;
    }
    u0 = std::max(u0, 0); v0 = std::max(v0, 0);
    u1 = std::min(u1, W - 1); v1 = std::min(v1, H - 1);
    if (u1 < u0 || v1 < v0) return;
    const Mat3 G = CB.inverse();
    // Each pixel is the mean of kSs × kSs samples over its area (a sensor integrates over the
    // pixel; point samples of the texel grid alias, moving a mark's intensity centroid by up to
    // ~0.04 px), each a bilinear texture sample in double precision (cv::remap rounds positions
    // to 1/32 texel). Sub-pixel rays: the pixel's ray plus central differences of the ray map,
    // so a sample's homogeneous texture coordinates are c + ox·cu + oy·cv.
    constexpr int kSs = 3;
    const int tw = lv.gray.cols, th = lv.gray.rows;
    auto ray = [&](int v, int u) { return rays.at<cv::Vec2f>(std::clamp(v, 0, H - 1), std::clamp(u, 0, W - 1)); };
    for (int v = v0; v <= v1; ++v) {
      auto* d = out.ptr<std::uint8_t>(v);
      for (int u = u0; u <= u1; ++u) {
        const cv::Vec2f r = ray(v, u);
        const cv::Vec2f du = 0.5f * (ray(v, u + 1) - ray(v, u - 1)), dv = 0.5f * (ray(v + 1, u) - ray(v - 1, u));
        const Vec3 c = G * Vec3(r[0], r[1], 1.0), cu = G * Vec3(du[0], du[1], 0.0), cv = G * Vec3(dv[0], dv[1], 0.0);
        if (!c.allFinite() || !cu.allFinite() || !cv.allFinite()) continue;  // no ray (NaN) here
        // The bounding box's corners: no sample of a pixel whose centre maps 2 texels beyond the
        // texture falls on it (samples are within a third of a pixel, about a texel, of the centre).
        if (c.z() > 0) {
          const double x = c.x() / c.z(), y = c.y() / c.z();
          if (x < -2.0 || y < -2.0 || x > tw + 1.0 || y > th + 1.0) continue;
        }
        double g = 0.0, a = 0.0;
        for (int sy = 0; sy < kSs; ++sy)
          for (int sx = 0; sx < kSs; ++sx) {
            const double ox = (sx + 0.5) / kSs - 0.5, oy = (sy + 0.5) / kSs - 0.5;
            const Vec3 q = c + ox * cu + oy * cv;
            if (!(q.z() > 0)) continue;  // behind the camera
            const double iz = 1.0 / q.z(), tx = q.x() * iz, ty = q.y() * iz;
            // The texture's outer texels are transparent (zero), so samples outside
            // [0, tw − 1) × [0, th − 1) add nothing and all four taps of the others are inside.
            if (!(tx >= 0.0 && ty >= 0.0 && tx < tw - 1 && ty < th - 1)) continue;
            const int j = int(tx), i = int(ty);
            const double ax = tx - j, ay = ty - i;
            const std::uint8_t* g0 = lv.gray.ptr<std::uint8_t>(i) + j;
            const std::uint8_t* g1 = lv.gray.ptr<std::uint8_t>(i + 1) + j;
            const std::uint8_t* a0 = lv.alpha.ptr<std::uint8_t>(i) + j;
            const std::uint8_t* a1 = lv.alpha.ptr<std::uint8_t>(i + 1) + j;
            g += (1.0 - ay) * ((1.0 - ax) * g0[0] + ax * g0[1]) + ay * ((1.0 - ax) * g1[0] + ax * g1[1]);
            a += (1.0 - ay) * ((1.0 - ax) * a0[0] + ax * a0[1]) + ay * ((1.0 - ax) * a1[0] + ax * a1[1]);
          }
        g /= kSs * kSs;
        a /= kSs * kSs;
        // lv.gray is premultiplied by alpha: over-compositing is d·(1 − α) + g.
        if (a > 0.0) d[u] = cv::saturate_cast<std::uint8_t>(d[u] * (1.0 - a / 255.0) + g);
      }
    }
  }

  void render_clean(const Truth& tr, cv::Mat& out) const {
    render_ground(tr, out);
    render_target(tr, out);
  }

  /// Sub-render times of an exposure centred on t (sim.hpp, model: motion blur).
  std::vector<double> exposure_times(double t) const {
    const double E = s.noise.exposure;
    if (!(E > 0)) return {t};
    const int n = s.noise.exposure_samples > 0 ? s.noise.exposure_samples : auto_exposure_samples(t, E);
    std::vector<double> ts(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) ts[std::size_t(i)] = t + E * ((i + 0.5) / n - 0.5);
    return ts;
  }

  /// The fewest sub-renders (1–16) that keep successive ones ≤ 0.5 px apart: the largest image
  /// motion over the exposure of the target points and of the ground seen at the image corners
  /// (one — the mid-exposure pose — when everything moves less than half a pixel).
  int auto_exposure_samples(double t, double E) const {
    const Truth a = truth_at(t - 0.5 * E), b = truth_at(t + 0.5 * E), m = truth_at(t);
    double d = 0.0;
    for (int i = 0; i < 2; ++i)
      if (a.pixels.row(i).allFinite() && b.pixels.row(i).allFinite())
        d = std::max(d, (a.pixels.row(i) - b.pixels.row(i)).norm());
    const Intrinsics& K = s.camera.intrinsics;
    const double W = s.camera.width - 1.0, H = s.camera.height - 1.0;
    for (const Vec2& uv : {Vec2(0, 0), Vec2(W, 0), Vec2(0, H), Vec2(W, H)}) {
      Vec2 xy;
      if (undistort(K, uv, &xy) != Status::ok) continue;
      const Vec3 r = m.C_cv.transpose() * Vec3(xy.x(), xy.y(), 1.0);
      if (!(r.normalized().z() > kZmin)) continue;  // sky: nothing to smear
      const Vec3 X = m.camera_ned + r * ((s.plane_down() - m.camera_ned.z()) / r.z());
      Vec2 pa, pb;
      if (project(K, a.C_cv * (X - a.camera_ned), &pa) == Status::ok &&
          project(K, b.C_cv * (X - b.camera_ned), &pb) == Status::ok)
        d = std::max(d, (pa - pb).norm());
    }
    return std::clamp(int(std::ceil(d / 0.5)), 1, 16);
  }

  /// The frame at capture time t: the mean of the exposure's sub-renders (float accumulation).
  void render_exposure(double t, cv::Mat& out) const {
    const std::vector<double> ts = exposure_times(t);
    if (ts.size() == 1) {
      render_clean(truth_at(ts[0]), out);
      return;
    }
    cv::Mat acc = cv::Mat::zeros(out.size(), CV_32F), sub(out.size(), CV_8U);
    for (double ti : ts) {
      render_clean(truth_at(ti), sub);
      cv::accumulate(sub, acc);
    }
    acc.convertTo(out, CV_8U, 1.0 / double(ts.size()));
  }

  /// Optical blur, exposure drift, pixel noise, JPEG (sim.hpp, model: image degradations).
  void add_effects(int k, const Truth& tr, cv::Mat& out) const {
    if (s.noise.blur > 0) cv::GaussianBlur(out, out, cv::Size(0, 0), s.noise.blur, s.noise.blur, cv::BORDER_REFLECT);
    if (tr.gain != 1.0 || tr.offset != 0.0) out.convertTo(out, CV_8U, tr.gain, tr.offset);
    if (s.noise.image > 0) {
      // A fixed table of Gaussian samples (1/16 gray level) read from a per-frame random offset:
      // one vectorizable add per pixel instead of a random draw per pixel.
      const std::size_t n = out.total();
      const std::size_t off = std::size_t(hash3(s.seed, kImageNoise, std::uint64_t(k)) % noise_table_extra);
      const std::int16_t* z = noise_table.data() + off;
      for (int v = 0; v < out.rows; ++v) {
        std::uint8_t* p = out.ptr<std::uint8_t>(v);
        const std::int16_t* zr = z + std::size_t(v) * std::size_t(out.cols);
        for (int u = 0; u < out.cols; ++u) {
          const int val = ((int(p[u]) << 4) + zr[u] + 8) >> 4;
          p[u] = std::uint8_t(std::clamp(val, 0, 255));
        }
      }
      (void)n;
    }
    if (s.noise.jpeg_quality > 0) {
      std::vector<std::uint8_t> buf;
      cv::imencode(".jpg", out, buf, {cv::IMWRITE_JPEG_QUALITY, s.noise.jpeg_quality});
      cv::imdecode(buf, cv::IMREAD_GRAYSCALE, &out);
    }
  }
};

Simulator::Simulator(Scenario s) : impl_(std::make_unique<Impl>()) {
  validate(s);
  Impl& I = *impl_;
  I.s = std::move(s);
  const std::uint64_t seed = I.s.seed;
  const auto& T = I.s.target;
  const auto& R = I.s.trajectory;
  I.tgt_r = Smooth(seed, 1, T.roughness_hz);
  I.tgt_s = Smooth(seed, 2, T.roughness_hz);
  for (int i = 0; i < 3; ++i) I.wander[i] = Smooth(seed, 3 + i, R.wander_hz);
  I.yaw_n = Smooth(seed, 6, R.attitude_hz);
  I.roll_n = Smooth(seed, 7, R.attitude_hz);
  I.pitch_n = Smooth(seed, 8, R.attitude_hz);
  I.jit_az = Smooth(seed, 9, R.attitude_hz);
  I.jit_el = Smooth(seed, 10, R.attitude_hz);
  I.gain_n = Smooth(seed, 11, I.s.noise.drift_hz);
  I.offset_n = Smooth(seed, 12, I.s.noise.drift_hz);
  for (int k = 0; k < I.s.timing.frames; ++k) {
    const Truth tr = I.truth_at(I.capture_time(k));
    if (!(tr.altitude > 0.0)) {
      std::ostringstream os;
      os << "trajectory: the camera is not above the target plane at frame " << k << " (h = " << tr.altitude << ")";
      bad(os.str());
    }
  }
  I.build_rays();
  I.build_footprint();
  I.build_ground();
  I.build_target();
  I.build_noise();
}

Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

const Scenario& Simulator::scenario() const noexcept { return impl_->s; }
int Simulator::size() const noexcept { return impl_->s.timing.frames; }
double Simulator::capture_time(int k) const { return impl_->capture_time(k); }
double Simulator::stamp(int k) const { return impl_->capture_time(k) + impl_->s.timing.camera_latency; }
Truth Simulator::truth_at(double t) const { return impl_->truth_at(t); }
double Simulator::telemetry_start() const noexcept { return impl_->telemetry_start(); }

TelemetrySample Simulator::telemetry_sample(long j) const {
  if (j < 0) throw std::out_of_range("telemetry sample index must be >= 0");
  const double t = impl_->telemetry_time(j);
  return impl_->telemetry_from(t, impl_->truth_at(t), true, std::uint64_t(j));
}

TelemetrySample Simulator::telemetry_exact(double t) const {
  return impl_->telemetry_from(t, impl_->truth_at(t), false, 0);
}

std::vector<TelemetrySample> Simulator::telemetry(double t0, double t1) const { return impl_->telemetry(t0, t1); }

void Simulator::render_truth(const Truth& truth, cv::Mat& out) const {
  out.create(impl_->s.camera.height, impl_->s.camera.width, CV_8U);
  impl_->render_clean(truth, out);
}

void Simulator::render_image(int k, cv::Mat& out) const {
  if (k < 0 || k >= size()) throw std::out_of_range("frame index " + std::to_string(k) + " outside [0, " + std::to_string(size()) + ")");
  out.create(impl_->s.camera.height, impl_->s.camera.width, CV_8U);
  const Truth tr = truth(k);
  impl_->render_exposure(tr.time, out);
  impl_->add_effects(k, tr, out);
}

std::vector<double> Simulator::exposure_times(int k) const {
  if (k < 0 || k >= size()) throw std::out_of_range("frame index " + std::to_string(k) + " outside [0, " + std::to_string(size()) + ")");
  return impl_->exposure_times(capture_time(k));
}

Frame Simulator::render(int k) const {
  Frame f;
  render_image(k, f.image);
  f.index = k;
  f.truth = truth(k);
  f.stamp = stamp(k);
  const double delay = impl_->s.timing.telemetry_delay;
  const double t0 = k == 0 ? -std::numeric_limits<double>::infinity() : stamp(k - 1) - delay;
  f.telemetry = telemetry(t0, f.stamp - delay);
  return f;
}

const cv::Mat& Simulator::ground_texture() const noexcept { return impl_->ground; }
double Simulator::ground_texel() const noexcept { return impl_->texel; }
double Simulator::nominal_footprint() const noexcept { return impl_->footprint; }

}  // namespace relalt::sim
