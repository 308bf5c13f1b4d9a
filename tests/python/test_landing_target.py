"""examples/landing_target.py: relalt's per-frame marker results as MAVLink LANDING_TARGET
messages in a tlog, read back by pymavlink's own tlog reader (mavutil) and checked against the
simulator's truth (the marker's corners in NED and in the image, the camera's position)."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402  (the test extra has it)

FRAMES = 16


@pytest.fixture(scope="module")
def ex(load_by_path):
    return load_by_path("examples/landing_target.py")


@pytest.fixture(scope="module")
def flight(ex):
    return ex.simulated_flight(FRAMES, seed=4)


def read_back(path):
    log = mavutil.mavlink_connection(path, dialect="common")
    out = []
    try:
        while True:
            m = log.recv_match(type="LANDING_TARGET")
            if m is None:
                return out
            out.append(m)
    finally:
        log.close()


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_landing_target_round_trip_against_the_truth(ex, flight, tmp_path, autopilot):
    s, results, K, marker_id = flight
    mav = ex.mavlink.MAVLink(None, srcSystem=1, srcComponent=ex.mavlink.MAV_COMP_ID_ONBOARD_COMPUTER)
    packets = [(f["time_usec"], ex.encode(f, mav)) for f in (ex.landing_target(r, K, marker_id, autopilot) for r in results)
               if f is not None]
    path = str(tmp_path / "landing.tlog")
    assert ex.write_tlog(path, packets) == len(results)  # every frame of this flight has the corners
    msgs = read_back(path)
    assert len(msgs) == len(results)
    truths = s.truths()
    corners_ned = np.asarray(truths.corners_ned)
    corner_px = np.asarray(truths.corner_pixels)
    camera_ned = np.asarray(truths.camera_ned)
    for k, (m, r) in enumerate(zip(msgs, results)):
        assert m.time_usec == int(round(r.capture_time * 1e6))
        assert m.target_num == marker_id
        assert m.frame == mavutil.mavlink.MAV_FRAME_LOCAL_NED
        assert m.type == mavutil.mavlink.LANDING_TARGET_TYPE_VISION_FIDUCIAL
        centre = corners_ned[k].mean(axis=0)
        c_px = corner_px[k].mean(axis=0)
        # angles: the true marker centre's pixel through the intrinsics (within the detector's ~0.2 px)
        assert m.angle_x == pytest.approx(math.atan((c_px[0] - K.cx) / K.fx), abs=0.3 / K.fx)
        assert m.angle_y == pytest.approx(math.atan((c_px[1] - K.cy) / K.fy), abs=0.3 / K.fy)
        side_px = np.linalg.norm(corner_px[k][1] - corner_px[k][0])
        assert m.size_x > 0.5 * side_px / K.fx and m.size_y > 0.5 * side_px / K.fy
        if not r.has_estimate:
            assert m.position_valid == 0
            continue
        rng = np.linalg.norm(centre - camera_ned[k])
        assert m.distance == pytest.approx(rng, rel=0.02)
        if autopilot == "ardupilot":
            assert m.position_valid == 0  # ArduPilot refuses a LOCAL_NED position
            continue
        assert m.position_valid == 1
        assert np.allclose([m.x, m.y, m.z], centre, atol=0.02 * rng)
        yaw = ex.marker_yaw(corners_ned[k])
        w, x, y, z = m.q
        assert abs(w * w + z * z - 1.0) < 1e-6 and abs(x) < 1e-9 and abs(y) < 1e-9
        got = 2 * math.atan2(z, w)
        assert abs(math.remainder(got - yaw, 2 * math.pi)) < math.radians(2.0)
    assert sum(m.position_valid for m in msgs) >= (0 if autopilot == "ardupilot" else len(msgs) - 2)


def test_marker_yaw_of_known_squares(ex):
    # corners 0 top-left, 1 top-right, 2 bottom-right, 3 bottom-left of the print; top toward north
    sq = np.array([[1.0, -1.0, 0], [1.0, 1.0, 0], [-1.0, 1.0, 0], [-1.0, -1.0, 0]])
    assert ex.marker_yaw(sq) == pytest.approx(0.0)
    c, s_ = math.cos(math.radians(30)), math.sin(math.radians(30))
    R = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])  # 30° toward east about down
    assert ex.marker_yaw(sq @ R.T) == pytest.approx(math.radians(30))


def test_main_writes_a_tlog_and_rejects_a_bad_autopilot(ex, tmp_path, capsys):
    path = str(tmp_path / "main.tlog")
    assert ex.main(["--tlog", path, "--frames", "6"]) == 0
    assert len(read_back(path)) == 6
    assert "6 LANDING_TARGET messages" in capsys.readouterr().out
    with pytest.raises(ValueError, match="autopilot"):
        ex.landing_target(None, None, 0, "inav")
