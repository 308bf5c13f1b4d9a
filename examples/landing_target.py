#!/usr/bin/env python3
"""Each frame's relalt result as a MAVLink LANDING_TARGET, the message autopilots take for
precision landing, written to a tlog (each packet after its 8-byte big-endian time [µs]).

    python examples/landing_target.py --tlog landing.tlog                 # a simulated flight
    python examples/landing_target.py --tlog landing.tlog --autopilot ardupilot

The fields, from a relalt.PipelineResult of a marker target (Pipeline with the marker's four
corners as its shape, set_marker()):

  time_usec       the frame's capture time [µs] (the telemetry's clock)
  target_num      the marker's id
  frame           MAV_FRAME_LOCAL_NED
  x, y, z         the marker's centre in the local NED frame [m] (result.centroid_ned): the target
                  position an autopilot's local position estimate lives in
  position_valid  1 when x, y, z, q are known (an estimate with the camera's position), else 0;
                  --autopilot ardupilot always sends 0 (see below)
  angle_x/angle_y the marker centre's angular offset from the image centre [rad]: atan((u − cx)/fx),
                  atan((v − cy)/fy) (image right, image down)
  distance        from the camera to the marker's centre [m]
  size_x/size_y   the marker's angular extent along image x and y [rad]
  q               the marker's orientation in NED (w, x, y, z): a rotation about down by its yaw,
                  the direction from the print's bottom edge to its top (corners 3 → 0)
  type            LANDING_TARGET_TYPE_VISION_FIDUCIAL

PX4's MAVLink receiver takes a LANDING_TARGET with position_valid = 1 in MAV_FRAME_LOCAL_NED as
landing_target_pose (the absolute position x, y, z), which precision landing uses; with
position_valid = 0 it uses angle_x, angle_y as an IR-LOCK-style report instead. ArduPilot's
precision landing with a companion computer (PLND_ENABLED 1, PLND_TYPE 1) refuses a position in
any frame but MAV_FRAME_BODY_FRD and otherwise uses angle_x, angle_y and distance, the angles in
body axes (tan angle_x to the right, −tan angle_y forward): a nadir camera with the image's top
toward the nose, as relalt run's default mount, gives them as above.
"""

from __future__ import annotations

import argparse
import math
import os
import struct
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

os.environ.setdefault("MAVLINK20", "1")  # x, y, z, q, type, position_valid are MAVLink 2 fields

import relalt  # noqa: E402
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402


def marker_yaw(corners_ned: np.ndarray) -> float:
    """The yaw [rad] of the direction from the print's bottom edge to its top (corners 3 → 0 and
    2 → 1 averaged), in NED: 0 north, π/2 east."""
    up = (corners_ned[0] - corners_ned[3]) + (corners_ned[1] - corners_ned[2])
    return math.atan2(up[1], up[0])


def landing_target(result: Any, intrinsics: relalt.Intrinsics, target_num: int,
                   autopilot: str = "px4") -> Dict[str, Any]:
    """The LANDING_TARGET fields of one PipelineResult (see the module's doc), or None when the
    frame has no marker corners at all (no detection, nothing tracked)."""
    if autopilot not in ("px4", "ardupilot"):
        raise ValueError(f"autopilot must be 'px4' or 'ardupilot', got {autopilot!r}")
    uv = np.asarray(result.shape_points, dtype=float)
    if uv.shape != (4, 2) or not np.isfinite(uv).all():
        return None
    K = intrinsics
    ax = np.arctan((uv[:, 0] - K.cx) / K.fx)
    ay = np.arctan((uv[:, 1] - K.cy) / K.fy)
    c = uv.mean(axis=0)
    fields: Dict[str, Any] = dict(
        time_usec=int(round(result.capture_time * 1e6)), target_num=int(target_num),
        frame=mavlink.MAV_FRAME_LOCAL_NED,
        angle_x=math.atan((c[0] - K.cx) / K.fx), angle_y=math.atan((c[1] - K.cy) / K.fy),
        distance=0.0, size_x=float(ax.max() - ax.min()), size_y=float(ay.max() - ay.min()),
        x=0.0, y=0.0, z=0.0, q=[1.0, 0.0, 0.0, 0.0],
        type=mavlink.LANDING_TARGET_TYPE_VISION_FIDUCIAL, position_valid=0)
    if result.has_estimate:
        rel = np.asarray(result.relative_ned, dtype=float)
        fields["distance"] = float(np.linalg.norm(rel))
        cen = np.asarray(result.centroid_ned, dtype=float)
        pts = np.asarray(result.shape_points_ned, dtype=float)
        if np.isfinite(cen).all() and np.isfinite(pts).all():
            yaw = marker_yaw(pts)
            fields.update(x=float(cen[0]), y=float(cen[1]), z=float(cen[2]),
                          q=[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)],
                          position_valid=1 if autopilot == "px4" else 0)
    return fields


def encode(fields: Dict[str, Any], mav: Any) -> bytes:
    """One LANDING_TARGET packet (MAVLink 2) of `fields`."""
    return mav.landing_target_encode(**fields).pack(mav)


def write_tlog(path: str, packets: Iterable[Tuple[int, bytes]]) -> int:
    """A tlog of (time [µs], packet) pairs; returns how many were written."""
    n = 0
    with open(path, "wb") as f:
        for t_us, buf in packets:
            f.write(struct.pack(">Q", int(t_us)) + buf)
            n += 1
    return n


def simulated_flight(frames: int, seed: int) -> Tuple[Any, List[Any], relalt.Intrinsics, int]:
    """relalt.sim's paper-stationary flight over a 125 mm apriltag_36h11 marker (id 3), through a
    Pipeline that detects it in every frame: (simulator, results, intrinsics, marker id)."""
    from relalt import sim
    marker_id, side = 3, 0.125
    sc = sim.with_marker(sim.scenario("paper-stationary", frames=frames, seed=seed), "apriltag_36h11", id=marker_id,
                         side=side)
    s = sim.Simulator(sc)
    K = sc.camera.intrinsics
    pipe = relalt.Pipeline(K, shape=[[0, 0], [side, 0], [side, side], [0, side]], redetect_every=1)
    pipe.set_marker("apriltag_36h11", marker_id)
    tel = s.telemetry_table()
    pipe.add_telemetry_table(tel.stamp, tel.q_vb, tel.gimbal_azimuth, tel.gimbal_elevation, tel.uav_ned,
                             tel.camera_altitude)
    results = []
    for f in s:
        results.append(pipe.process(f.stamp, f.image) if pipe.started else pipe.start_detect(f.stamp, f.image))
    return s, results, K, marker_id


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description="relalt results as MAVLink LANDING_TARGET messages in a tlog")
    ap.add_argument("--tlog", required=True, help="the tlog to write")
    ap.add_argument("--frames", type=int, default=40, help="frames of the simulated flight")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4",
                    help="px4: position_valid with the LOCAL_NED position; ardupilot: angles and distance only")
    a = ap.parse_args(argv)
    _, results, K, marker_id = simulated_flight(a.frames, a.seed)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=mavlink.MAV_COMP_ID_ONBOARD_COMPUTER)
    packets = []
    for r in results:
        fields = landing_target(r, K, marker_id, a.autopilot)
        if fields is not None:
            packets.append((fields["time_usec"], encode(fields, mav)))
    n = write_tlog(a.tlog, packets)
    valid = sum(1 for r in results if r.has_estimate)
    print(f"{a.tlog}: {n} LANDING_TARGET messages ({valid} with an estimate) from {len(results)} frames")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
