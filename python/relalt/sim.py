"""relalt.sim — a flight simulator with exact ground truth (the C++ ``relalt::sim``).

It renders what a UAV camera would see — a textured ground plane at real scale (procedural, or
a photograph: the ``uav`` preset lays the real aerial photo aero1.jpg from opencv-doc when it is
installed, ``Scenario.note`` says which), a target of known length, stationary or moving —
along a camera trajectory, and outputs per frame the image, its time stamp, the telemetry that
arrived with it and the exact truth. ``TargetSpec.style`` says what marks the two target points:
``'checker'`` (the saddles of a 2x2 checker at each end of a plate: corners), ``'dots'`` (a disc
centred on each point), ``'car'`` (a car in plan view: its bumper ends on the centre line; the
``uav`` preset) or ``'marker'`` (an ArUco / AprilTag marker of side ``length``: the two points are
its corners 0 and 1, ``Truth.corner_pixels`` / ``corners_ned`` give all four; ``with_marker()``
puts one in any preset). ``NoiseSpec`` degrades the image as a camera does: motion blur over
``exposure`` (the mean of sub-renders; the truth is the mid-exposure pose), optical blur,
exposure drift (gain in [1 - gain_drift, 1 + gain_drift], offset in +-offset_drift: see
``Truth.gain``/``offset``), pixel noise and a JPEG round trip (``jpeg_quality``).

Conventions (as all of relalt): metres, radians, seconds; NED local frame (the NED origin is at
``ground.origin_altitude`` above the datum; the ground plane is ``z = origin_altitude -
ground.elevation``); FRD body; gimbal elevation positive down (+pi/2 = nadir); OpenCV camera
axes and pixels (origin at the centre of the top-left pixel).

Time: frame k is captured at ``truth.time``; its ``stamp`` is ``truth.time + camera_latency``
(frames arrive late), so look telemetry up at ``stamp - latency``. Telemetry samples are stamped
at their measurement time, at ``timing.telemetry_rate``, with noise (never in the rendering).

Example::

    import relalt
    sc = relalt.sim.scenario("paper-moving", frames=50, seed=1)
    sc.noise.image = 0.0                      # edit any field
    sim = relalt.sim.Simulator(sc)
    for f in sim:                             # renders frame after frame (GIL released)
        img = f.image                         # (480, 640) uint8, no copy
        t = f.truth                           # exact pixels, h, NED points, velocity, pose
        e = relalt.estimate(t.pixels, sc.camera.intrinsics, t.C_cv, sc.target.length,
                            camera_ned=t.camera_ned)
        assert abs(e.altitude - t.altitude) < 1e-9
    table = sim.truths()                      # all frames' truth as arrays
    tel = sim.telemetry_table()               # all telemetry as arrays

A marker target (detected without a click by ``relalt.detect_markers``)::

    sc = relalt.sim.with_marker(relalt.sim.scenario("uav", frames=60), "apriltag_36h11", id=3, side=1.5)
    sc.target.motion = "stationary"           # a landing pad, not the preset's driving car
    f = relalt.sim.Simulator(sc)[0]
    d = relalt.detect_markers(f.image, "apriltag_36h11")
    d.find(3) - f.truth.corner_pixels         # within ~0.5 px

Everything is a deterministic function of (scenario, seed, frame index).
"""

from __future__ import annotations

from ._core import sim as _sim

CameraSpec = _sim.CameraSpec
Frame = _sim.Frame
FrameIterator = _sim.FrameIterator
GroundSpec = _sim.GroundSpec
NoiseSpec = _sim.NoiseSpec
RoadSpec = _sim.RoadSpec
Scenario = _sim.Scenario
Simulator = _sim.Simulator
TargetSpec = _sim.TargetSpec
TelemetrySample = _sim.TelemetrySample
TelemetryTable = _sim.TelemetryTable
TimingSpec = _sim.TimingSpec
TrajectorySpec = _sim.TrajectorySpec
Truth = _sim.Truth
TruthTable = _sim.TruthTable
scenario = _sim.scenario
scenario_names = _sim.scenario_names
set_marker_target = _sim.set_marker_target


def with_marker(scenario: Scenario, dictionary: str = "apriltag_36h11", id: int = 0,
                side: float | None = None) -> Scenario:
    """A copy of ``scenario`` whose target is marker ``id`` of ``dictionary`` (a name of
    ``relalt.marker_dictionaries()``), ``side`` metres a side (default: the scenario's
    ``target.length``), on a one-cell white quiet zone; its corners 0 and 1 are the two target
    points. The motion is the preset's. ValueError naming a bad argument."""
    from ._core import marker_bitmap

    out = scenario.copy()
    set_marker_target(out, marker_bitmap(dictionary, id), out.target.length if side is None else side)
    return out


__all__ = [
    "CameraSpec",
    "Frame",
    "FrameIterator",
    "GroundSpec",
    "NoiseSpec",
    "RoadSpec",
    "Scenario",
    "Simulator",
    "TargetSpec",
    "TelemetrySample",
    "TelemetryTable",
    "TimingSpec",
    "TrajectorySpec",
    "Truth",
    "TruthTable",
    "scenario",
    "scenario_names",
    "set_marker_target",
    "with_marker",
]
