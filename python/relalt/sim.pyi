"""Type stubs for relalt.sim (the compiled relalt._core.sim, re-exported)."""

from __future__ import annotations

from typing import Iterator, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._core import Intrinsics, MarkerPad

ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]
U8 = npt.NDArray[np.uint8]
Scalar = Union[float, int, np.floating, np.integer]

class CameraSpec:
    width: int
    height: int
    intrinsics: Intrinsics
    mount: Literal["opencv", "paper"]
    def __init__(self) -> None: ...

class RoadSpec:
    enabled: bool
    east: float
    width: float
    line_width: float
    dash: float
    def __init__(self) -> None: ...

class GroundSpec:
    elevation: float
    origin_altitude: float
    texel: float
    tile: int
    shape_coverage: float
    road: RoadSpec
    image: Optional[U8]
    image_gsd: float
    image_mirror: bool
    def __init__(self) -> None: ...

class TargetSpec:
    style: Literal["checker", "dots", "car", "marker"]
    length: float
    width: float
    marker: float
    margin: float
    plate_gray: int
    dot_gray: int
    height: float
    motion: Literal["stationary", "circle", "line"]
    center_ne: F64
    heading: float
    radius: float
    speed: float
    roughness: float
    roughness_hz: float
    marker_bits: Optional[U8]
    def __init__(self) -> None: ...

class TrajectorySpec:
    offset_ned: F64
    follow: float
    wander: F64
    wander_hz: float
    yaw: float
    yaw_rate: float
    yaw_wander: float
    roll_wander: float
    pitch_wander: float
    attitude_hz: float
    gimbal: Literal["fixed", "track"]
    azimuth: float
    elevation: float
    elevation_min: float
    elevation_max: float
    pointing_jitter: float
    lever_body: F64
    lever_gimbal: F64
    def __init__(self) -> None: ...

class NoiseSpec:
    attitude: float
    attitude_bias: F64
    gimbal: float
    position: float
    position_bias: F64
    altitude: float
    altitude_bias: float
    exposure: float
    exposure_samples: int
    blur: float
    gain_drift: float
    offset_drift: float
    drift_hz: float
    image: float
    jpeg_quality: int
    def __init__(self) -> None: ...

class TimingSpec:
    frames: int
    fps: float
    frame_jitter: float
    camera_latency: float
    telemetry_rate: float
    telemetry_lead: float
    telemetry_delay: float
    def __init__(self) -> None: ...

class Scenario:
    name: str
    seed: int
    note: str
    camera: CameraSpec
    ground: GroundSpec
    target: TargetSpec
    trajectory: TrajectorySpec
    noise: NoiseSpec
    timing: TimingSpec
    def __init__(self) -> None: ...
    @property
    def plane_down(self) -> float: ...
    @property
    def target_down(self) -> float: ...
    def validate(self) -> None: ...
    def copy(self) -> Scenario: ...
    def __copy__(self) -> Scenario: ...
    def __deepcopy__(self, memo: dict) -> Scenario: ...

def scenario_names() -> List[str]: ...
def scenario(name: str, frames: Optional[int] = None, seed: int = 0) -> Scenario: ...
def set_marker_target(scenario: Scenario, bits: U8, side: Scalar) -> None: ...
def with_marker(scenario: Scenario, dictionary: str = "apriltag_36h11", id: int = 0,
                side: Optional[Scalar] = None) -> Scenario: ...
def pad_target(dictionary: str, placements: Sequence[Tuple[int, int, int, int]], cells: int,
               side: Scalar) -> Tuple[U8, MarkerPad]: ...
def with_pad(scenario: Scenario, dictionary: str, placements: Sequence[Tuple[int, int, int, int]], cells: int,
             side: Scalar) -> Tuple[Scenario, MarkerPad]: ...
def pad_corners_ned(truth: Truth, pad: MarkerPad, side: Scalar) -> F64: ...

class TelemetrySample:
    @property
    def stamp(self) -> float: ...
    @property
    def q_vb(self) -> F64: ...
    @property
    def euler(self) -> F64: ...
    @property
    def gimbal_azimuth(self) -> float: ...
    @property
    def gimbal_elevation(self) -> float: ...
    @property
    def uav_ned(self) -> F64: ...
    @property
    def camera_ned(self) -> F64: ...
    @property
    def camera_altitude(self) -> float: ...

class Truth:
    @property
    def time(self) -> float: ...
    @property
    def C_bv(self) -> F64: ...
    @property
    def C_gb(self) -> F64: ...
    @property
    def C_cv(self) -> F64: ...
    @property
    def q_vb(self) -> F64: ...
    @property
    def euler(self) -> F64: ...
    @property
    def gimbal_azimuth(self) -> float: ...
    @property
    def gimbal_elevation(self) -> float: ...
    @property
    def uav_ned(self) -> F64: ...
    @property
    def camera_ned(self) -> F64: ...
    @property
    def camera_altitude(self) -> float: ...
    @property
    def ground_elevation(self) -> float: ...
    @property
    def altitude(self) -> float: ...
    @property
    def points_ned(self) -> F64: ...
    @property
    def centroid_ned(self) -> F64: ...
    @property
    def velocity_ned(self) -> F64: ...
    @property
    def target_heading(self) -> float: ...
    @property
    def gain(self) -> float: ...
    @property
    def offset(self) -> float: ...
    @property
    def pixels(self) -> F64: ...
    @property
    def in_image(self) -> Tuple[bool, bool]: ...
    @property
    def visible(self) -> bool: ...
    @property
    def corners_ned(self) -> F64: ...
    @property
    def corner_pixels(self) -> F64: ...
    @property
    def corners_visible(self) -> bool: ...

class Frame:
    @property
    def index(self) -> int: ...
    @property
    def stamp(self) -> float: ...
    @property
    def image(self) -> U8: ...
    @property
    def truth(self) -> Truth: ...
    @property
    def telemetry(self) -> List[TelemetrySample]: ...

class TruthTable:
    time: F64
    stamp: F64
    altitude: F64
    camera_altitude: F64
    ground_elevation: F64
    gimbal_azimuth: F64
    gimbal_elevation: F64
    target_heading: F64
    pixels: F64
    points_ned: F64
    centroid_ned: F64
    velocity_ned: F64
    camera_ned: F64
    uav_ned: F64
    euler: F64
    q_vb: F64
    C_cv: F64
    C_bv: F64
    visible: npt.NDArray[np.bool_]
    corner_pixels: F64
    corners_ned: F64
    corners_visible: npt.NDArray[np.bool_]
    def __len__(self) -> int: ...

class TelemetryTable:
    stamp: F64
    q_vb: F64
    euler: F64
    gimbal_azimuth: F64
    gimbal_elevation: F64
    uav_ned: F64
    camera_ned: F64
    camera_altitude: F64
    def __len__(self) -> int: ...

class FrameIterator:
    def __iter__(self) -> FrameIterator: ...
    def __next__(self) -> Frame: ...

class Simulator:
    def __init__(self, scenario: Scenario) -> None: ...
    @property
    def scenario(self) -> Scenario: ...
    def __len__(self) -> int: ...
    def capture_time(self, k: int) -> float: ...
    def stamp(self, k: int) -> float: ...
    def truth(self, k: int) -> Truth: ...
    def truth_at(self, t: Scalar) -> Truth: ...
    def truths(self, frames: Optional[Sequence[int]] = None) -> TruthTable: ...
    def telemetry(self, t0: Scalar, t1: Scalar) -> List[TelemetrySample]: ...
    def telemetry_table(self, t0: Optional[Scalar] = None, t1: Optional[Scalar] = None) -> TelemetryTable: ...
    def telemetry_exact(self, t: Scalar) -> TelemetrySample: ...
    @property
    def telemetry_start(self) -> float: ...
    def render(self, k: int) -> Frame: ...
    def __getitem__(self, k: int) -> Frame: ...
    def image(self, k: int) -> U8: ...
    def render_truth(self, truth: Truth) -> U8: ...
    def exposure_times(self, k: int) -> List[float]: ...
    def __iter__(self) -> FrameIterator: ...
    def frames(self, start: int = 0, stop: Optional[int] = None, step: int = 1) -> FrameIterator: ...
    @property
    def ground_texture(self) -> U8: ...
    @property
    def ground_texel(self) -> float: ...
    @property
    def nominal_footprint(self) -> float: ...

__all__: List[str]
