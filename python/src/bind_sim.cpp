// Bindings of the sim part: relalt._core.sim (re-exported as relalt.sim).
#include <pybind11/stl.h>

#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common.hpp"
#include "relalt/sim.hpp"

namespace relalt::bind {

namespace {

using namespace relalt::sim;

template <typename E>
struct Names;
template <>
struct Names<Mount> {
  static constexpr const char* field = "mount";
  static std::vector<std::pair<Mount, const char*>> all() { return {{Mount::opencv, "opencv"}, {Mount::paper, "paper"}}; }
};
template <>
struct Names<TargetMotion> {
  static constexpr const char* field = "motion";
  static std::vector<std::pair<TargetMotion, const char*>> all() {
    return {{TargetMotion::stationary, "stationary"}, {TargetMotion::circle, "circle"}, {TargetMotion::line, "line"}};
  }
};
template <>
struct Names<TargetStyle> {
  static constexpr const char* field = "style";
  static std::vector<std::pair<TargetStyle, const char*>> all() {
    return {{TargetStyle::checker, "checker"}, {TargetStyle::dots, "dots"}, {TargetStyle::car, "car"},
            {TargetStyle::marker, "marker"}};
  }
};
template <>
struct Names<GimbalMode> {
  static constexpr const char* field = "gimbal";
  static std::vector<std::pair<GimbalMode, const char*>> all() {
    return {{GimbalMode::fixed, "fixed"}, {GimbalMode::track, "track"}};
  }
};

template <typename E>
std::string enum_name(E e) {
  for (const auto& [v, n] : Names<E>::all())
    if (v == e) return n;
  return "?";
}

template <typename E>
E enum_value(const std::string& s) {
  std::string known;
  for (const auto& [v, n] : Names<E>::all()) {
    if (s == n) return v;
    known += std::string(known.empty() ? "'" : ", '") + n + "'";
  }
  throw py::value_error(std::string(Names<E>::field) + " must be one of " + known + ", got '" + s + "'");
}

/// A string-valued property backed by an enum member.
template <typename C, typename E>
void enum_property(py::class_<C>& cls, const char* name, E C::*member, const char* doc) {
  cls.def_property(
      name, [member](const C& c) { return enum_name(c.*member); },
      [member](C& c, const std::string& s) { c.*member = enum_value<E>(s); }, doc);
}

/// A zero-copy numpy view of an 8-bit cv::Mat kept alive by `owner`: (H, W), or (H, W, C) for
/// C > 1 channels (a BGR ground image).
py::array mat_view(const cv::Mat& m, py::handle owner) {
  if (m.empty()) return py::array_t<std::uint8_t>(std::vector<py::ssize_t>{0, 0});
  const py::ssize_t c = m.channels();
  if (c == 1)
    return py::array_t<std::uint8_t>({py::ssize_t(m.rows), py::ssize_t(m.cols)},
                                     {py::ssize_t(m.step[0]), py::ssize_t(1)}, m.data, owner);
  return py::array_t<std::uint8_t>({py::ssize_t(m.rows), py::ssize_t(m.cols), c},
                                   {py::ssize_t(m.step[0]), c, py::ssize_t(1)}, m.data, owner);
}

/// A zero-copy numpy view of a cv::Mat that owns a reference to the pixels.
py::array mat_owned(const cv::Mat& m) {
  auto* keep = new cv::Mat(m);
  py::capsule cap(keep, [](void* p) { delete static_cast<cv::Mat*>(p); });
  return mat_view(*keep, cap);
}

cv::Mat image_from(py::handle obj, const char* name) {
  if (obj.is_none()) return cv::Mat();
  auto a = py::array::ensure(obj);
  if (!a || a.dtype().kind() != 'u' || a.itemsize() != 1)
    throw py::type_error(std::string(name) + " must be a uint8 array (H, W) or (H, W, 3), or None");
  auto c = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!(c.ndim() == 2 || (c.ndim() == 3 && c.shape(2) == 3)))
    throw py::value_error(std::string(name) + " must have shape (H, W) or (H, W, 3), got " + shape_str(c));
  const int type = c.ndim() == 2 ? CV_8UC1 : CV_8UC3;
  cv::Mat view(int(c.shape(0)), int(c.shape(1)), type, const_cast<std::uint8_t*>(c.data()));
  return view.clone();
}

/// TargetSpec.marker_bits from a (n, n) uint8 array (or None); the values are checked by validate().
cv::Mat bits_from(py::handle obj) {
  if (obj.is_none()) return cv::Mat();
  const cv::Mat m = image_from(obj, "target.marker_bits");
  if (m.channels() != 1) throw py::value_error("target.marker_bits must have shape (n, n)");
  return m;
}

// ---- tables over many frames / samples ----------------------------------------------------

struct TruthTable {
  py::array_t<double> time, stamp, altitude, camera_altitude, ground_elevation, gimbal_azimuth, gimbal_elevation,
      target_heading;
  py::array_t<double> pixels, points_ned, centroid_ned, velocity_ned, camera_ned, uav_ned, euler, q_vb, C_cv, C_bv;
  py::array_t<bool> visible;
  py::array_t<double> corner_pixels, corners_ned;
  py::array_t<bool> corners_visible;
};

TruthTable truth_table(const Simulator& sim, const std::vector<int>& idx) {
  const py::ssize_t n = py::ssize_t(idx.size());
  auto v1 = [&] { return py::array_t<double>(n); };
  auto v2 = [&](py::ssize_t a) { return py::array_t<double>({n, a}); };
  auto v3 = [&](py::ssize_t a, py::ssize_t b) { return py::array_t<double>({n, a, b}); };
  TruthTable t{v1(), v1(), v1(), v1(), v1(), v1(), v1(), v1(), v3(2, 2), v3(2, 3), v2(3), v2(3), v2(3), v2(3),
               v2(3), v2(4), v3(3, 3), v3(3, 3), py::array_t<bool>(n), v3(4, 2), v3(4, 3), py::array_t<bool>(n)};
  double *time = t.time.mutable_data(), *stamp = t.stamp.mutable_data(), *alt = t.altitude.mutable_data(),
         *calt = t.camera_altitude.mutable_data(), *gel = t.ground_elevation.mutable_data(),
         *az = t.gimbal_azimuth.mutable_data(), *el = t.gimbal_elevation.mutable_data(),
         *hd = t.target_heading.mutable_data(), *px = t.pixels.mutable_data(), *pts = t.points_ned.mutable_data(),
         *cen = t.centroid_ned.mutable_data(), *vel = t.velocity_ned.mutable_data(),
         *cam = t.camera_ned.mutable_data(), *uav = t.uav_ned.mutable_data(), *eul = t.euler.mutable_data(),
         *q = t.q_vb.mutable_data(), *ccv = t.C_cv.mutable_data(), *cbv = t.C_bv.mutable_data();
  bool* vis = t.visible.mutable_data();
  double *cpx = t.corner_pixels.mutable_data(), *cned = t.corners_ned.mutable_data();
  bool* cvis = t.corners_visible.mutable_data();
  {
    py::gil_scoped_release nogil;
    for (py::ssize_t i = 0; i < n; ++i) {
      const int k = idx[std::size_t(i)];
      const Truth r = sim.truth(k);
      time[i] = r.time;
      stamp[i] = sim.stamp(k);
      alt[i] = r.altitude;
      calt[i] = r.camera_altitude;
      gel[i] = r.ground_elevation;
      az[i] = r.gimbal_azimuth;
      el[i] = r.gimbal_elevation;
      hd[i] = r.target_heading;
      for (int j = 0; j < 4; ++j) px[4 * i + j] = r.pixels(j / 2, j % 2);
      for (int j = 0; j < 6; ++j) pts[6 * i + j] = r.points_ned(j / 3, j % 3);
      for (int j = 0; j < 3; ++j) {
        cen[3 * i + j] = r.centroid_ned[j];
        vel[3 * i + j] = r.velocity_ned[j];
        cam[3 * i + j] = r.camera_ned[j];
        uav[3 * i + j] = r.uav_ned[j];
        eul[3 * i + j] = r.euler[j];
      }
      for (int j = 0; j < 4; ++j) q[4 * i + j] = r.q_vb[j];
      for (int j = 0; j < 9; ++j) {
        ccv[9 * i + j] = r.C_cv(j / 3, j % 3);
        cbv[9 * i + j] = r.C_bv(j / 3, j % 3);
      }
      vis[i] = r.visible;
      for (int j = 0; j < 8; ++j) cpx[8 * i + j] = r.corner_pixels(j / 2, j % 2);
      for (int j = 0; j < 12; ++j) cned[12 * i + j] = r.corners_ned(j / 3, j % 3);
      cvis[i] = r.corners_visible;
    }
  }
  return t;
}

struct TelemetryTable {
  py::array_t<double> stamp, q_vb, euler, gimbal_azimuth, gimbal_elevation, uav_ned, camera_ned, camera_altitude;
};

TelemetryTable telemetry_table(const std::vector<TelemetrySample>& s) {
  const py::ssize_t n = py::ssize_t(s.size());
  TelemetryTable t{py::array_t<double>(n), py::array_t<double>({n, py::ssize_t(4)}),
                   py::array_t<double>({n, py::ssize_t(3)}), py::array_t<double>(n), py::array_t<double>(n),
                   py::array_t<double>({n, py::ssize_t(3)}), py::array_t<double>({n, py::ssize_t(3)}),
                   py::array_t<double>(n)};
  double *st = t.stamp.mutable_data(), *q = t.q_vb.mutable_data(), *e = t.euler.mutable_data(),
         *az = t.gimbal_azimuth.mutable_data(), *el = t.gimbal_elevation.mutable_data(),
         *u = t.uav_ned.mutable_data(), *c = t.camera_ned.mutable_data(), *a = t.camera_altitude.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) {
    const TelemetrySample& m = s[std::size_t(i)];
    st[i] = m.stamp;
    for (int j = 0; j < 4; ++j) q[4 * i + j] = m.q_vb[j];
    for (int j = 0; j < 3; ++j) {
      e[3 * i + j] = m.euler[j];
      u[3 * i + j] = m.uav_ned[j];
      c[3 * i + j] = m.camera_ned[j];
    }
    az[i] = m.gimbal_azimuth;
    el[i] = m.gimbal_elevation;
    a[i] = m.camera_altitude;
  }
  return t;
}

int frame_index(const Simulator& s, py::ssize_t k) {
  const py::ssize_t n = s.size();
  if (k < 0) k += n;
  if (k < 0 || k >= n) throw py::index_error("frame index out of range [0, " + std::to_string(n) + ")");
  return int(k);
}

struct FrameIterator {
  py::object sim;  // keeps the Simulator alive
  int k = 0, stop = 0, step = 1;
};

Frame render_nogil(const Simulator& s, int k) {
  py::gil_scoped_release nogil;
  return s.render(k);
}

}  // namespace

void bind_sim(py::module_& m) {
  py::module_ sm = m.def_submodule(
      "sim",
      "Flight simulator with exact ground truth (relalt::sim): textured ground, a target of known length,\n"
      "a camera trajectory, telemetry noise and camera latency. See relalt.sim for the overview.");

  // ---- scenario description ----------------------------------------------------------------
  py::class_<CameraSpec> cam(sm, "CameraSpec", "Image size, intrinsics (relalt.Intrinsics) and mount.");
  cam.def(py::init<>())
      .def_readwrite("width", &CameraSpec::width, "[px]")
      .def_readwrite("height", &CameraSpec::height, "[px]")
      .def_readwrite("intrinsics", &CameraSpec::intrinsics, "relalt.Intrinsics (assign a new one to change it)");
  enum_property(cam, "mount", &CameraSpec::mount, "'opencv' (default) or 'paper' (Eq. 11)");

  py::class_<RoadSpec>(sm, "RoadSpec", "A straight road running north, painted into the ground texture.")
      .def(py::init<>())
      .def_readwrite("enabled", &RoadSpec::enabled)
      .def_readwrite("east", &RoadSpec::east, "east coordinate of the centre line [m]")
      .def_readwrite("width", &RoadSpec::width, "[m]")
      .def_readwrite("line_width", &RoadSpec::line_width, "[m]")
      .def_readwrite("dash", &RoadSpec::dash, "centre-line dash length [m]");

  py::class_<GroundSpec>(sm, "GroundSpec",
                         "The ground plane: its elevation above the datum, the NED origin's altitude, and its texture.\n\n"
                         "The plane is z_ned = origin_altitude - elevation. The texture tiles periodically; texel (col, row) "
                         "is at (north, east) = (-row, col) * texel.")
      .def(py::init<>())
      .def_readwrite("elevation", &GroundSpec::elevation, "ground height above the datum [m, up]")
      .def_readwrite("origin_altitude", &GroundSpec::origin_altitude, "NED origin's height above the datum [m, up]")
      .def_readwrite("texel", &GroundSpec::texel, "procedural texture resolution [m/texel]; 0 = automatic")
      .def_readwrite("tile", &GroundSpec::tile, "procedural tile size [texels], a power of two")
      .def_readwrite("shape_coverage", &GroundSpec::shape_coverage, "sharp-edged shapes' expected area coverage")
      .def_readwrite("road", &GroundSpec::road)
      .def_property(
          "image", [](const GroundSpec& g) -> typed::OptImage {
            return typed::OptImage(g.image.empty() ? py::none() : py::object(mat_owned(g.image.clone())));
          },
          [](GroundSpec& g, typed::OptImage a) { g.image = image_from(a, "ground.image"); },
          "optional user texture (uint8 (H, W) or (H, W, 3) BGR), or None for the procedural one; pixel "
          "(col, row) at (north, east) = (-row, col) * image_gsd")
      .def_readwrite("image_gsd", &GroundSpec::image_gsd, "user texture's ground sample distance [m/px]")
      .def_readwrite("image_mirror", &GroundSpec::image_mirror,
                     "tile the image by mirroring (period 2W x 2H, no seams) instead of wrapping it");

  py::class_<TargetSpec> tgt(sm, "TargetSpec",
                             "A flat target whose two points are `length` apart; point 0 is the front. style: "
                             "'checker' (a plate with a 2x2 checker at each end: the saddles are the points), "
                             "'dots' (a disc centred on each point) or 'car' (a car in plan view: the points are "
                             "its bumper ends on the centre line).");
  tgt.def(py::init<>())
      .def_readwrite("length", &TargetSpec::length, "distance between the two points [m]")
      .def_readwrite("width", &TargetSpec::width, "plate or car width [m]")
      .def_readwrite("marker", &TargetSpec::marker, "checker square size / dot diameter [m]")
      .def_readwrite("margin", &TargetSpec::margin, "plate beyond the markers [m]")
      .def_readwrite("plate_gray", &TargetSpec::plate_gray, "plate or car body brightness, 0-255")
      .def_readwrite("dot_gray", &TargetSpec::dot_gray, "dots: disc brightness, 0-255")
      .def_readwrite("height", &TargetSpec::height, "plate above the ground [m]")
      .def_readwrite("center_ne", &TargetSpec::center_ne, "position / circle centre / line start (north, east) [m]")
      .def_readwrite("heading", &TargetSpec::heading, "[rad]")
      .def_readwrite("radius", &TargetSpec::radius, "circle radius [m]")
      .def_readwrite("speed", &TargetSpec::speed, "[m/s]")
      .def_readwrite("roughness", &TargetSpec::roughness, "relative variation of radius and speed")
      .def_readwrite("roughness_hz", &TargetSpec::roughness_hz, "[Hz]")
      .def_property(
          "marker_bits", [](const TargetSpec& t) -> typed::OptImage {
            return typed::OptImage(t.marker_bits.empty() ? py::none() : py::object(mat_owned(t.marker_bits.clone())));
          },
          [](TargetSpec& t, typed::OptImage a) { t.marker_bits = bits_from(a); },
          "style 'marker': the marker's cells, uint8 (n, n), 1 = white, 0 = black, row 0 the top of the print, "
          "the black border included (relalt.marker_bitmap()), or None");
  enum_property(tgt, "motion", &TargetSpec::motion, "'stationary', 'circle' or 'line'");
  enum_property(tgt, "style", &TargetSpec::style, "'checker', 'dots', 'car' or 'marker'");

  py::class_<TrajectorySpec> trj(sm, "TrajectorySpec",
                                 "UAV position = offset_ned + follow * target (north, east) + wander(t); smooth "
                                 "random attitude; gimbal fixed or tracking the target.");
  trj.def(py::init<>())
      .def_readwrite("offset_ned", &TrajectorySpec::offset_ned, "[m]")
      .def_readwrite("follow", &TrajectorySpec::follow, "0..1")
      .def_readwrite("wander", &TrajectorySpec::wander, "peak excursion per NED axis [m]")
      .def_readwrite("wander_hz", &TrajectorySpec::wander_hz, "[Hz]")
      .def_readwrite("yaw", &TrajectorySpec::yaw, "[rad]")
      .def_readwrite("yaw_rate", &TrajectorySpec::yaw_rate, "[rad/s]")
      .def_readwrite("yaw_wander", &TrajectorySpec::yaw_wander, "[rad]")
      .def_readwrite("roll_wander", &TrajectorySpec::roll_wander, "[rad]")
      .def_readwrite("pitch_wander", &TrajectorySpec::pitch_wander, "[rad]")
      .def_readwrite("attitude_hz", &TrajectorySpec::attitude_hz, "[Hz]")
      .def_readwrite("azimuth", &TrajectorySpec::azimuth, "fixed gimbal azimuth [rad]")
      .def_readwrite("elevation", &TrajectorySpec::elevation, "fixed gimbal elevation [rad], +pi/2 = nadir")
      .def_readwrite("elevation_min", &TrajectorySpec::elevation_min, "tracking limit [rad]")
      .def_readwrite("elevation_max", &TrajectorySpec::elevation_max, "tracking limit [rad]")
      .def_readwrite("pointing_jitter", &TrajectorySpec::pointing_jitter, "tracking aim error [rad]")
      .def_readwrite("lever_body", &TrajectorySpec::lever_body, "r_b, body axes [m]")
      .def_readwrite("lever_gimbal", &TrajectorySpec::lever_gimbal, "r_g, gimbal axes [m]");
  enum_property(trj, "gimbal", &TrajectorySpec::gimbal, "'fixed' or 'track'");

  py::class_<NoiseSpec>(sm, "NoiseSpec", "Telemetry noise (never in the rendering) and image noise.")
      .def(py::init<>())
      .def_readwrite("attitude", &NoiseSpec::attitude, "sigma per axis [rad]")
      .def_readwrite("attitude_bias", &NoiseSpec::attitude_bias, "rotation vector [rad]")
      .def_readwrite("gimbal", &NoiseSpec::gimbal, "sigma of azimuth and elevation [rad]")
      .def_readwrite("position", &NoiseSpec::position, "sigma per axis [m]")
      .def_readwrite("position_bias", &NoiseSpec::position_bias, "[m]")
      .def_readwrite("altitude", &NoiseSpec::altitude, "sigma of the absolute altitude [m]")
      .def_readwrite("altitude_bias", &NoiseSpec::altitude_bias, "[m]")
      .def_readwrite("exposure", &NoiseSpec::exposure, "exposure time [s] (motion blur; 0: an instant)")
      .def_readwrite("exposure_samples", &NoiseSpec::exposure_samples,
                     "sub-renders averaged over the exposure, 1-64; 0: automatic")
      .def_readwrite("blur", &NoiseSpec::blur, "Gaussian blur sigma [px]")
      .def_readwrite("gain_drift", &NoiseSpec::gain_drift, "a: exposure gain in [1 - a, 1 + a]")
      .def_readwrite("offset_drift", &NoiseSpec::offset_drift, "b: exposure offset in [-b, b] [gray levels]")
      .def_readwrite("drift_hz", &NoiseSpec::drift_hz, "highest drift frequency [Hz]")
      .def_readwrite("image", &NoiseSpec::image, "pixel noise sigma [gray levels]")
      .def_readwrite("jpeg_quality", &NoiseSpec::jpeg_quality, "JPEG round trip quality 1-100; 0: none");

  py::class_<TimingSpec>(sm, "TimingSpec", "Frame count and rate, jitter, camera latency, telemetry rate.")
      .def(py::init<>())
      .def_readwrite("frames", &TimingSpec::frames)
      .def_readwrite("fps", &TimingSpec::fps, "[Hz]")
      .def_readwrite("frame_jitter", &TimingSpec::frame_jitter, "[s]")
      .def_readwrite("camera_latency", &TimingSpec::camera_latency, "frame stamp - capture time [s]")
      .def_readwrite("telemetry_rate", &TimingSpec::telemetry_rate, "[Hz]")
      .def_readwrite("telemetry_lead", &TimingSpec::telemetry_lead, "telemetry starts this long before frame 0 [s]")
      .def_readwrite("telemetry_delay", &TimingSpec::telemetry_delay,
                     "a sample reaches the consumer this long after its stamp [s]");

  py::class_<Scenario>(sm, "Scenario",
                       "A complete, editable description of a simulated flight. Get a preset with "
                       "relalt.sim.scenario(name), edit fields in place, then build a Simulator.")
      .def(py::init<>())
      .def_readwrite("name", &Scenario::name)
      .def_readwrite("seed", &Scenario::seed)
      .def_readwrite("note", &Scenario::note, "one line on what a preset chose from what is installed")
      .def_readwrite("camera", &Scenario::camera)
      .def_readwrite("ground", &Scenario::ground)
      .def_readwrite("target", &Scenario::target)
      .def_readwrite("trajectory", &Scenario::trajectory)
      .def_readwrite("noise", &Scenario::noise)
      .def_readwrite("timing", &Scenario::timing)
      .def_property_readonly("plane_down", &Scenario::plane_down, "z (down) of the ground plane in NED [m]")
      .def_property_readonly("target_down", &Scenario::target_down, "z (down) of the target plane in NED [m]")
      .def("validate", [](const Scenario& s) { validate(s); },
           "Raise ValueError naming the first bad field; None if the description is valid.")
      .def("copy", [](const Scenario& s) {
        Scenario c = s;
        c.ground.image = s.ground.image.clone();
        c.target.marker_bits = s.target.marker_bits.clone();
        return c;
      }, "A deep copy.")
      .def("__copy__", [](const Scenario& s) {
        Scenario c = s;
        c.ground.image = s.ground.image.clone();
        c.target.marker_bits = s.target.marker_bits.clone();
        return c;
      })
      .def("__deepcopy__", [](const Scenario& s, py::dict) {
        Scenario c = s;
        c.ground.image = s.ground.image.clone();
        c.target.marker_bits = s.target.marker_bits.clone();
        return c;
      }, py::arg("memo"))
      .def("__repr__", [](const Scenario& s) {
        std::ostringstream os;
        os << "Scenario(name='" << s.name << "', seed=" << s.seed << ", " << s.camera.width << "x" << s.camera.height
           << ", frames=" << s.timing.frames << " at " << s.timing.fps << " fps, target " << s.target.length << " m "
           << enum_name(s.target.motion) << ")";
        return os.str();
      });

  sm.def("scenario_names", &scenario_names, "Names of the presets.");
  sm.def("set_marker_target", [](Scenario& s, typed::Image bits, typed::Float side) {
    set_marker_target(s, bits_from(bits), finite_scalar(side, "side"));
  }, py::arg("scenario"), py::arg("bits"), py::arg("side"),
  "Make the scenario's target (in place) a square marker of side `side` [m] with cells `bits`\n"
  "(relalt.marker_bitmap()): style 'marker', target.length = side, a one-cell quiet zone. The motion\n"
  "is the preset's. ValueError for bad bits or side.");
  sm.def("scenario", [](const std::string& name, typed::OptInteger frames, typed::Integer seed) {
    int n = -1;
    if (!frames.is_none()) {
      if (!py::isinstance<py::int_>(frames) || py::isinstance<py::bool_>(frames))
        throw py::type_error("frames must be an int or None");
      const long long v = frames.cast<long long>();
      if (v < 1 || v > 10000000) throw py::value_error("frames must be >= 1, got " + std::to_string(v));
      n = int(v);
    }
    if (!py::isinstance<py::int_>(seed) || py::isinstance<py::bool_>(seed)) throw py::type_error("seed must be an int");
    const long long sd = seed.cast<long long>();
    if (sd < 0) throw py::value_error("seed must be >= 0, got " + std::to_string(sd));
    return scenario(name, n, std::uint64_t(sd));
  }, py::arg("name"), py::arg("frames") = py::none(), py::arg("seed") = 0,
  "A named preset: 'paper-stationary', 'paper-moving' or 'uav'.\n\n"
  "frames: None keeps the preset's count (300, 450, 600); seed drives every random choice.\n"
  "Raises ValueError for an unknown name.");

  // ---- records -----------------------------------------------------------------------------
  py::class_<TelemetrySample>(sm, "TelemetrySample", "One telemetry sample (noisy per the scenario).")
      .def_readonly("stamp", &TelemetrySample::stamp, "measurement time [s]")
      .def_property_readonly("q_vb", [](const TelemetrySample& t) { return Vec4(t.q_vb); },
                             "attitude quaternion (w, x, y, z), Hamilton, body -> NED")
      .def_property_readonly("euler", [](const TelemetrySample& t) { return Vec3(t.euler); }, "(roll, pitch, yaw) [rad]")
      .def_readonly("gimbal_azimuth", &TelemetrySample::gimbal_azimuth, "[rad]")
      .def_readonly("gimbal_elevation", &TelemetrySample::gimbal_elevation, "[rad], positive down")
      .def_property_readonly("uav_ned", [](const TelemetrySample& t) { return Vec3(t.uav_ned); }, "[m]")
      .def_property_readonly("camera_ned", [](const TelemetrySample& t) { return Vec3(t.camera_ned); }, "[m]")
      .def_readonly("camera_altitude", &TelemetrySample::camera_altitude, "above the datum [m, up]")
      .def("__repr__", [](const TelemetrySample& t) {
        std::ostringstream os;
        os << "TelemetrySample(stamp=" << t.stamp << ")";
        return os.str();
      });

  py::class_<Truth>(sm, "Truth", "The exact state at a capture time.")
      .def_readonly("time", &Truth::time, "capture time [s]")
      .def_property_readonly("C_bv", [](const Truth& t) { return Mat3(t.C_bv); }, "NED -> body")
      .def_property_readonly("C_gb", [](const Truth& t) { return Mat3(t.C_gb); }, "body -> gimbal")
      .def_property_readonly("C_cv", [](const Truth& t) { return Mat3(t.C_cv); }, "NED -> camera (for relalt.estimate)")
      .def_property_readonly("q_vb", [](const Truth& t) { return Vec4(t.q_vb); }, "(w, x, y, z)")
      .def_property_readonly("euler", [](const Truth& t) { return Vec3(t.euler); }, "(roll, pitch, yaw) [rad]")
      .def_readonly("gimbal_azimuth", &Truth::gimbal_azimuth, "[rad]")
      .def_readonly("gimbal_elevation", &Truth::gimbal_elevation, "[rad]")
      .def_property_readonly("uav_ned", [](const Truth& t) { return Vec3(t.uav_ned); }, "[m]")
      .def_property_readonly("camera_ned", [](const Truth& t) { return Vec3(t.camera_ned); }, "camera centre [m]")
      .def_readonly("camera_altitude", &Truth::camera_altitude, "above the datum [m, up]")
      .def_readonly("ground_elevation", &Truth::ground_elevation, "above the datum [m, up]")
      .def_readonly("altitude", &Truth::altitude, "h: camera height above the target plane [m]")
      .def_property_readonly("points_ned", [](const Truth& t) { return RowMat23(t.points_ned); },
                             "(2, 3) front and rear target points, NED [m]")
      .def_property_readonly("centroid_ned", [](const Truth& t) { return Vec3(t.centroid_ned); }, "[m]")
      .def_property_readonly("velocity_ned", [](const Truth& t) { return Vec3(t.velocity_ned); }, "[m/s]")
      .def_readonly("target_heading", &Truth::target_heading, "[rad]")
      .def_readonly("gain", &Truth::gain, "exposure drift: the rendered gray is gain * I + offset")
      .def_readonly("offset", &Truth::offset, "exposure drift offset [gray levels]")
      .def_property_readonly("pixels", [](const Truth& t) { return RowMat22(t.pixels); },
                             "(2, 2) exact pixels (u, v) of the two points (NaN behind the camera)")
      .def_property_readonly("in_image", [](const Truth& t) { return py::make_tuple(t.in_image[0], t.in_image[1]); })
      .def_readonly("visible", &Truth::visible, "both points inside the image")
      .def_property_readonly("corners_ned", [](const Truth& t) { return RowMat43(t.corners_ned); },
                             "style 'marker': (4, 3) the marker's corners clockwise from the print's top-left "
                             "(rows 0, 1 = the two points), NED [m]; NaN for other styles")
      .def_property_readonly("corner_pixels", [](const Truth& t) { return RowMat42(t.corner_pixels); },
                             "style 'marker': (4, 2) exact pixels (u, v) of the corners; NaN for other styles")
      .def_readonly("corners_visible", &Truth::corners_visible, "style 'marker': all four corners inside the image")
      .def("__repr__", [](const Truth& t) {
        std::ostringstream os;
        os << "Truth(time=" << t.time << ", altitude=" << t.altitude << ", visible=" << (t.visible ? "True" : "False") << ")";
        return os.str();
      });

  py::class_<Frame>(sm, "Frame", "A rendered frame with its truth and the telemetry that arrived with it.")
      .def_readonly("index", &Frame::index)
      .def_readonly("stamp", &Frame::stamp, "reported time stamp = truth.time + camera_latency [s]")
      .def_property_readonly("image",
                             [](py::object self) { return typed::Image(mat_view(self.cast<const Frame&>().image, self)); },
                             "(H, W) uint8, a view of the frame's pixels (no copy)")
      .def_readonly("truth", &Frame::truth)
      .def_readonly("telemetry", &Frame::telemetry,
                    "list of TelemetrySample that arrived (stamp + telemetry_delay) in (previous frame's stamp, "
                    "this stamp]")
      .def("__repr__", [](const Frame& f) {
        std::ostringstream os;
        os << "Frame(index=" << f.index << ", stamp=" << f.stamp << ", telemetry=" << f.telemetry.size() << " samples)";
        return os.str();
      });

  py::class_<TruthTable>(sm, "TruthTable", "Truth of many frames as arrays (first axis: frame).")
      .def_readonly("time", &TruthTable::time, "(N,) capture time [s]")
      .def_readonly("stamp", &TruthTable::stamp, "(N,) frame stamp [s]")
      .def_readonly("altitude", &TruthTable::altitude, "(N,) h [m]")
      .def_readonly("camera_altitude", &TruthTable::camera_altitude, "(N,) [m]")
      .def_readonly("ground_elevation", &TruthTable::ground_elevation, "(N,) [m]")
      .def_readonly("gimbal_azimuth", &TruthTable::gimbal_azimuth, "(N,) [rad]")
      .def_readonly("gimbal_elevation", &TruthTable::gimbal_elevation, "(N,) [rad]")
      .def_readonly("target_heading", &TruthTable::target_heading, "(N,) [rad]")
      .def_readonly("pixels", &TruthTable::pixels, "(N, 2, 2) [px]")
      .def_readonly("points_ned", &TruthTable::points_ned, "(N, 2, 3) [m]")
      .def_readonly("centroid_ned", &TruthTable::centroid_ned, "(N, 3) [m]")
      .def_readonly("velocity_ned", &TruthTable::velocity_ned, "(N, 3) [m/s]")
      .def_readonly("camera_ned", &TruthTable::camera_ned, "(N, 3) [m]")
      .def_readonly("uav_ned", &TruthTable::uav_ned, "(N, 3) [m]")
      .def_readonly("euler", &TruthTable::euler, "(N, 3) [rad]")
      .def_readonly("q_vb", &TruthTable::q_vb, "(N, 4) (w, x, y, z)")
      .def_readonly("C_cv", &TruthTable::C_cv, "(N, 3, 3)")
      .def_readonly("C_bv", &TruthTable::C_bv, "(N, 3, 3)")
      .def_readonly("visible", &TruthTable::visible, "(N,) bool")
      .def_readonly("corner_pixels", &TruthTable::corner_pixels, "(N, 4, 2) style 'marker': corner pixels [px]")
      .def_readonly("corners_ned", &TruthTable::corners_ned, "(N, 4, 3) style 'marker': corners, NED [m]")
      .def_readonly("corners_visible", &TruthTable::corners_visible, "(N,) bool, style 'marker'")
      .def("__len__", [](const TruthTable& t) { return t.time.size(); });

  py::class_<TelemetryTable>(sm, "TelemetryTable", "Telemetry samples as arrays (first axis: sample).")
      .def_readonly("stamp", &TelemetryTable::stamp, "(M,) [s]")
      .def_readonly("q_vb", &TelemetryTable::q_vb, "(M, 4) (w, x, y, z)")
      .def_readonly("euler", &TelemetryTable::euler, "(M, 3) [rad]")
      .def_readonly("gimbal_azimuth", &TelemetryTable::gimbal_azimuth, "(M,) [rad]")
      .def_readonly("gimbal_elevation", &TelemetryTable::gimbal_elevation, "(M,) [rad]")
      .def_readonly("uav_ned", &TelemetryTable::uav_ned, "(M, 3) [m]")
      .def_readonly("camera_ned", &TelemetryTable::camera_ned, "(M, 3) [m]")
      .def_readonly("camera_altitude", &TelemetryTable::camera_altitude, "(M,) [m]")
      .def("__len__", [](const TelemetryTable& t) { return t.stamp.size(); });

  // ---- simulator ---------------------------------------------------------------------------
  py::class_<FrameIterator>(sm, "FrameIterator")
      .def("__iter__", [](FrameIterator& it) -> FrameIterator& { return it; }, py::return_value_policy::reference)
      .def("__next__", [](FrameIterator& it) {
        if (it.k >= it.stop) throw py::stop_iteration();
        const int k = it.k;
        it.k += it.step;
        return render_nogil(it.sim.cast<const Simulator&>(), k);
      });

  py::class_<Simulator>(sm, "Simulator",
                        "Renders a Scenario. Construction validates it (ValueError naming the field) and builds "
                        "the textures; rendering releases the GIL.\n\n"
                        "len(sim) frames; sim[k] or sim.render(k) renders frame k; iterating renders them in order.")
      .def(py::init([](const Scenario& s) {
        py::gil_scoped_release nogil;
        return std::make_unique<Simulator>(s);
      }), py::arg("scenario"))
      .def_property_readonly("scenario", [](const Simulator& s) {
        Scenario c = s.scenario();
        c.ground.image = c.ground.image.clone();
        return c;
      }, "a copy of the scenario")
      .def("__len__", &Simulator::size)
      .def("capture_time", [](const Simulator& s, py::ssize_t k) { return s.capture_time(frame_index(s, k)); },
           py::arg("k"), "capture time of frame k [s]")
      .def("stamp", [](const Simulator& s, py::ssize_t k) { return s.stamp(frame_index(s, k)); }, py::arg("k"),
           "reported stamp of frame k = capture time + camera_latency [s]")
      .def("truth", [](const Simulator& s, py::ssize_t k) { return s.truth(frame_index(s, k)); }, py::arg("k"),
           "exact state at frame k's capture (no rendering)")
      .def("truth_at", [](const Simulator& s, typed::Float t) { return s.truth_at(finite_scalar(t, "t")); },
           py::arg("t"), "exact state at any time t [s]")
      .def("truths", [](const Simulator& s, typed::OptIndices frames) {
        std::vector<int> idx;
        if (frames.is_none()) {
          for (int k = 0; k < s.size(); ++k) idx.push_back(k);
        } else {
          for (auto h : frames) idx.push_back(frame_index(s, h.cast<py::ssize_t>()));
        }
        return truth_table(s, idx);
      }, py::arg("frames") = py::none(), "TruthTable of the given frame indices (default: all)")
      .def("telemetry", [](const Simulator& s, typed::Float t0, typed::Float t1) {
        const double a = finite_scalar(t0, "t0"), b = finite_scalar(t1, "t1");
        py::gil_scoped_release nogil;
        return s.telemetry(a, b);
      }, py::arg("t0"), py::arg("t1"), "list of TelemetrySample with stamp in (t0, t1]")
      .def("telemetry_table", [](const Simulator& s, typed::OptFloat t0, typed::OptFloat t1) {
        const double a = t0.is_none() ? -std::numeric_limits<double>::infinity() : finite_scalar(t0, "t0");
        const double b = t1.is_none() ? s.stamp(s.size() - 1) : finite_scalar(t1, "t1");
        std::vector<TelemetrySample> v;
        {
          py::gil_scoped_release nogil;
          v = s.telemetry(a, b);
        }
        return telemetry_table(v);
      }, py::arg("t0") = py::none(), py::arg("t1") = py::none(),
      "TelemetryTable of the samples with stamp in (t0, t1]; defaults: from the start of telemetry to the "
      "last frame's stamp")
      .def("telemetry_exact",
           [](const Simulator& s, typed::Float t) { return s.telemetry_exact(finite_scalar(t, "t")); },
           py::arg("t"), "noise-free telemetry at time t")
      .def_property_readonly("telemetry_start", &Simulator::telemetry_start, "time of the first sample [s]")
      .def("render", [](const Simulator& s, py::ssize_t k) { return render_nogil(s, frame_index(s, k)); },
           py::arg("k"), "Frame k: image, truth and the telemetry that arrived with it")
      .def("__getitem__", [](const Simulator& s, py::ssize_t k) { return render_nogil(s, frame_index(s, k)); })
      .def("image", [](const Simulator& s, py::ssize_t k) {
        const int i = frame_index(s, k);
        cv::Mat img;
        {
          py::gil_scoped_release nogil;
          s.render_image(i, img);
        }
        return typed::Image(mat_owned(img));
      }, py::arg("k"), "only the (H, W) uint8 image of frame k")
      .def("render_truth", [](const Simulator& s, const Truth& t) {
        cv::Mat img;
        {
          py::gil_scoped_release nogil;
          s.render_truth(t, img);
        }
        return typed::Image(mat_owned(img));
      }, py::arg("truth"), "the image at an arbitrary Truth's pose alone: no motion blur, optical blur, drift, "
         "noise or JPEG")
      .def("exposure_times", [](const Simulator& s, py::ssize_t k) { return s.exposure_times(frame_index(s, k)); },
           py::arg("k"), "sub-render times of frame k's exposure [s] (one, its capture time, without motion blur)")
      .def("__iter__", [](py::object self) {
        return FrameIterator{self, 0, self.cast<const Simulator&>().size(), 1};
      })
      .def("frames", [](py::object self, py::ssize_t start, typed::OptInt stop, py::ssize_t step) {
        const Simulator& s = self.cast<const Simulator&>();
        if (step < 1) throw py::value_error("step must be >= 1, got " + std::to_string(step));
        const py::ssize_t n = s.size();
        auto clamp = [&](py::ssize_t v) { return std::clamp<py::ssize_t>(v < 0 ? v + n : v, 0, n); };
        const py::ssize_t b = clamp(start);
        const py::ssize_t e = stop.is_none() ? n : clamp(stop.cast<py::ssize_t>());
        return FrameIterator{self, int(b), int(e), int(step)};
      }, py::arg("start") = 0, py::arg("stop") = py::none(), py::arg("step") = 1,
      "iterator over frames start, start+step, ... < stop")
      .def_property_readonly("ground_texture", [](py::object self) {
        return typed::Image(mat_view(self.cast<const Simulator&>().ground_texture(), self));
      }, "the ground tile (uint8, a view), texel (col, row) at (north, east) = (-row, col) * ground_texel")
      .def_property_readonly("ground_texel", &Simulator::ground_texel, "[m/texel]")
      .def_property_readonly("nominal_footprint", &Simulator::nominal_footprint,
                             "median ground footprint of a pixel at the target [m/px]")
      .def("__repr__", [](const Simulator& s) {
        std::ostringstream os;
        os << "Simulator(" << s.scenario().name << ", " << s.size() << " frames)";
        return os.str();
      });
}

}  // namespace relalt::bind
