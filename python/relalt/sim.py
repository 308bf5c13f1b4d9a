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

A landing pad of several markers (one bitmap on one grid of cells; ``pad_target()``)::

    sc, pad = relalt.sim.with_pad(relalt.sim.scenario("paper-stationary", frames=10), "apriltag_36h11",
                                  [(0, 4, 4, 4), (5, 1, 40, 6)], cells=50, side=0.6)
    f = relalt.sim.Simulator(sc)[0]
    relalt.find_pad(f.image, "apriltag_36h11", pad).corners  # vs relalt.sim.pad_corners_ned(f.truth, pad, 0.6)

Everything is a deterministic function of (scenario, seed, frame index).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence, Tuple

from ._core import sim as _sim

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

    from ._core import MarkerPad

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


def pad_target(dictionary: str, placements: Sequence[Tuple[int, int, int, int]], cells: int,
               side: float) -> Tuple["npt.NDArray[np.uint8]", "MarkerPad"]:
    """A landing pad as one marker bitmap for the ``marker`` target style (``set_marker_target``
    takes any bitmap up to 256 cells a side): ``placements`` are ``(id, scale, row, col)``, marker
    ``id``'s cells ``scale`` × ``scale`` bitmap cells each, its top-left at bitmap cell (row, col),
    on white; ``cells`` the bitmap's side in cells, ``side`` its side [m]. Returns (bits, pad): the
    (cells, cells) uint8 bitmap and the relalt.MarkerPad of the same layout, the pad's origin at
    the bitmap's centre, x towards the top of the print, y to its right (pad.hpp's frame). Every
    marker needs a white quiet zone of one of its own cells inside the bitmap (ValueError)."""
    import numpy as np

    from ._core import MarkerPad, marker_bitmap

    bits = np.ones((cells, cells), np.uint8)
    c = side / cells
    markers = []
    for pid, scale, row, col in placements:
        m = np.kron(marker_bitmap(dictionary, pid), np.ones((scale, scale), np.uint8))
        k = m.shape[0]
        if row < scale or col < scale or row + k + scale > cells or col + k + scale > cells:
            raise ValueError(f"placements: marker {pid} and its quiet zone of {scale} cells must fit in {cells} cells")
        if not bits[row - scale:row + k + scale, col - scale:col + k + scale].all():
            raise ValueError(f"placements: marker {pid} overlaps another one or its quiet zone")
        bits[row:row + k, col:col + k] = m
        markers.append((pid, k * c, (cells / 2 - (row + k / 2)) * c, ((col + k / 2) - cells / 2) * c, 0.0))
    return bits, MarkerPad(markers)


def with_pad(scenario: Scenario, dictionary: str, placements: Sequence[Tuple[int, int, int, int]], cells: int,
             side: float) -> Tuple[Scenario, "MarkerPad"]:
    """A copy of ``scenario`` whose target is the pad of ``pad_target()`` (same arguments), and the
    relalt.MarkerPad. ``pad_corners_ned(truth, pad, side)`` gives each marker's true corners."""
    bits, pad = pad_target(dictionary, placements, cells, side)
    out = scenario.copy()
    set_marker_target(out, bits, side)
    return out, pad


def pad_corners_ned(truth: Truth, pad: "MarkerPad", side: float) -> "npt.NDArray[np.float64]":
    """(n_markers, 4, 3) NED corners [m] of every marker of a ``with_pad()`` target at ``truth``:
    the bitmap's corners (``truth.corners_ned``) map the pad's plane affinely."""
    import numpy as np

    tl, tr, _, bl = np.asarray(truth.corners_ned)
    xy = np.asarray(pad.corners)  # (n, 4, 2) pad coordinates, origin at the bitmap's centre
    u = xy[..., 1] / side + 0.5     # along the top edge (TL -> TR), 0..1
    v = 0.5 - xy[..., 0] / side     # down the print (TL -> BL), 0..1
    return tl + u[..., None] * (tr - tl) + v[..., None] * (bl - tl)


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
    "pad_corners_ned",
    "pad_target",
    "scenario",
    "scenario_names",
    "set_marker_target",
    "with_marker",
    "with_pad",
]
