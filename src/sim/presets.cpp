// The scenario presets (sim.hpp: scenario(), scenario_names(), set_marker_target()).
#include <cmath>
#include <string>
#include <vector>

#include "common.hpp"
#include "ground_photo.hpp"
#include "validate.hpp"

namespace relalt::sim {

using namespace detail;

namespace {

/// The paper's stationary-target experiment: a hand-held webcam over a lab floor.
void paper_stationary(Scenario& s) {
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
}

/// The paper's moving-target experiment: the stationary one, the target moved by hand on a rough circle.
void paper_moving(Scenario& s) {
  paper_stationary(s);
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

/// A gimballed camera at 50 m following a car driving at 10 m/s.
void uav(Scenario& s) {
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
}

struct Preset {
  const char* name;
  void (*make)(Scenario&);
};

/// Every preset: the one list of their names (scenario_names(), relalt.sim.scenario_names(),
/// the command line's --scenario).
constexpr Preset kPresets[] = {
    {"paper-stationary", paper_stationary},
    {"paper-moving", paper_moving},
    {"uav", uav},
};

}  // namespace

std::vector<std::string> scenario_names() {
  std::vector<std::string> names;
  for (const Preset& p : kPresets) names.emplace_back(p.name);
  return names;
}

Scenario scenario(const std::string& name, int frames, std::uint64_t seed) {
  Scenario s;
  s.name = name;
  s.seed = seed;
  const Preset* preset = nullptr;
  for (const Preset& p : kPresets)
    if (name == p.name) preset = &p;
  if (preset == nullptr) {
    std::string names;
    for (const auto& n : scenario_names()) names += (names.empty() ? "" : ", ") + n;
    bad("unknown scenario '" + name + "' (known: " + names + ")");
  }
  preset->make(s);
  if (frames >= 0) s.timing.frames = frames;
  return s;
}

void set_marker_target(Scenario& s, const cv::Mat& bits, double side) {
  check_marker_bits(bits);
  if (!(side > 0.0) || !std::isfinite(side)) bad("marker side must be > 0 [m]");
  s.target.style = TargetStyle::marker;
  s.target.marker_bits = bits.clone();
  s.target.length = side;
  s.target.margin = side / bits.rows;  // a quiet zone of one cell
}

}  // namespace relalt::sim
