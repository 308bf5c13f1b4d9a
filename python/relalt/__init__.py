"""relalt — relative altitude, localization and velocity of a ground target of known length
from one UAV camera (after Zhang & Liu), correct in every attitude.

Conventions: metres, radians, seconds; NED local frame; FRD body; gimbal elevation positive
down (+pi/2 = nadir); OpenCV camera axes (x right, y down, z optical axis) and pixels.
``C_ab`` maps frame-b components to frame-a components.
"""

from __future__ import annotations

from . import sim
from ._errors import GeometryError, TrackerError
from ._core import (
    BatchEstimate,
    Estimate,
    EstimateWithCovariance,
    FilterUpdate,
    Intrinsics,
    LossCause,
    PointState,
    Status,
    Tracker,
    TrackerOptions,
    TrackResult,
    TrackStatus,
    TargetFilter,
    TelemetryBuffer,
    TelemetryState,
    __version__,
    attitude_cov_from_angles,
    attitude_jacobian_angles,
    body_from_ned,
    body_from_ned_quaternion,
    camera_from_gimbal,
    camera_from_ned,
    camera_position,
    describe,
    estimate,
    estimate_batch,
    estimate_from_bearings,
    gimbal_from_body,
    ground_elevation,
    localize_flat,
    paper_altitude,
    quaternion_from_euler,
    velocity_from_fixes,
)

__all__ = [
    "BatchEstimate",
    "Estimate",
    "EstimateWithCovariance",
    "FilterUpdate",
    "GeometryError",
    "Intrinsics",
    "LossCause",
    "PointState",
    "Status",
    "TrackResult",
    "TrackStatus",
    "Tracker",
    "TrackerError",
    "TrackerOptions",
    "TargetFilter",
    "TelemetryBuffer",
    "TelemetryState",
    "__version__",
    "attitude_cov_from_angles",
    "attitude_jacobian_angles",
    "body_from_ned",
    "body_from_ned_quaternion",
    "camera_from_gimbal",
    "camera_from_ned",
    "camera_position",
    "describe",
    "estimate",
    "estimate_batch",
    "estimate_from_bearings",
    "gimbal_from_body",
    "ground_elevation",
    "localize_flat",
    "paper_altitude",
    "quaternion_from_euler",
    "sim",
    "velocity_from_fixes",
]
