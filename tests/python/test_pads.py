"""Landing pads of several markers from Python: relalt.pads (the --marker text and pad files),
relalt.MarkerPad, estimate_pad against cv2.projectPoints (pip's OpenCV, not the one relalt links),
the simulator's pad target found by find_pad / PadTracker at its truth corners, and errors that
name the argument."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

import relalt
from relalt import pads, sim
from relalt.cli_common import CliError
from relalt.replay import RunOptions, replay

D = "apriltag_36h11"


def test_marker_text_with_offsets_and_commas():
    specs = pads.parse_markers([f"{D}:0:0.8@0,0.6,{D}:1:0.15@0.2,-0.25,90", f"{D}:2:0.15"])
    assert [(m.id, m.side, m.x, m.y, m.yaw_deg) for m in specs] == [
        (0, 0.8, 0.0, 0.6, 0.0), (1, 0.15, 0.2, -0.25, 90.0), (2, 0.15, 0.0, 0.0, 0.0)]
    d, pad = pads.make_pad(specs)
    assert d == D and pad.ids == [0, 1, 2]
    assert pad.yaws[1] == pytest.approx(math.pi / 2)  # degrees in the text, radians in the pad
    np.testing.assert_allclose(pad.centers, [[0, 0.6], [0.2, -0.25], [0, 0]])


@pytest.mark.parametrize("text, words", [
    ("apriltag_36h11:0", "DICT:ID:SIDE"),
    ("nope:0:0.5", "unknown dictionary"),
    ("apriltag_36h11:600:0.5", "id 600 is not in apriltag_36h11"),
    ("apriltag_36h11:1:-0.5", "SIDE must be > 0"),
    ("apriltag_36h11:1:0.5@1", "X,Y or X,Y,YAW"),
    ("apriltag_36h11:1:0.5@1,y", "Y must be a number"),
])
def test_bad_marker_text_is_named(text, words):
    with pytest.raises(ValueError, match=words):
        pads.parse_markers([text])


def test_a_pad_needs_one_dictionary_and_distinct_ids():
    with pytest.raises(ValueError, match="own id"):
        pads.make_pad(pads.parse_markers([f"{D}:1:0.5,{D}:1:0.2@1,0"]))
    with pytest.raises(ValueError, match="one dictionary"):
        pads.make_pad(pads.parse_markers([f"{D}:1:0.5,aruco_4x4_50:2:0.2@1,0"]))
    with pytest.raises(ValueError, match="at most 8"):
        pads.make_pad(pads.parse_markers([",".join(f"{D}:{i}:0.1@{i},0" for i in range(9))]))


def test_pad_file(tmp_path):
    p = tmp_path / "pad.json"
    p.write_text(json.dumps({"dictionary": D, "markers": [
        {"id": 0, "side": 0.8, "x": 0.0, "y": 0.6}, {"id": 1, "side": 0.15, "x": 0.2, "y": -0.25, "yaw_deg": 90}]}))
    d, pad, specs = pads.pad_from_args([f"{D}:2:0.15@-0.2,-0.2"], str(p))
    assert d == D and pad.ids == [0, 1, 2] and specs[1].yaw_deg == 90
    p.write_text(json.dumps({"dictionary": D, "markers": [{"id": 0, "side": 0.8, "yaw": 3}]}))
    with pytest.raises(ValueError, match="unknown keys"):
        pads.load_pad_file(str(p))
    p.write_text(json.dumps({"markers": [{"id": 0, "side": 0.8}]}))
    with pytest.raises(ValueError, match="no dictionary"):
        pads.load_pad_file(str(p))
    p.write_text("{")
    with pytest.raises(ValueError, match="not valid JSON"):
        pads.load_pad_file(str(p))


def test_relalt_run_takes_a_pad_of_one_marker_or_several():
    opts = dict(video="none.mp4", telemetry="none.csv", intrinsics="none.yml")
    # A pad of several markers is checked, then goes on to the files (missing here; the run
    # itself: test_pad_run.py).
    with pytest.raises(CliError, match="--video none.mp4: not found"):
        replay(RunOptions(**opts, marker=f"{D}:0:0.8@0,0.6,{D}:1:0.15@0.2,-0.2"))
    with pytest.raises(CliError, match="--marker finds the target itself"):
        replay(RunOptions(**opts, marker=f"{D}:0:0.8@0,0.6,{D}:1:0.15@0.2,-0.2", length=0.5))
    with pytest.raises(CliError, match="X must be a number"):
        replay(RunOptions(**opts, marker=f"{D}:0:0.8@x,0"))
    # One marker with a place on the pad goes on to the files (which are missing here).
    with pytest.raises(CliError, match="--video none.mp4: not found"):
        replay(RunOptions(**opts, marker=f"{D}:0:0.8@0.1,0"))


def _pose(rng):
    tilt, az, heading = rng.uniform(0, 0.5), rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi)
    z = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), math.cos(tilt)])
    x = np.cross(z, [math.cos(heading), math.sin(heading), 0.3])
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z])


def test_estimate_pad_is_exact_on_cv2_projections():
    # The pad turned by psi and placed at o on the ground (down = 1): every corner projected by
    # cv2.projectPoints with distortion; h, the pad's yaw and origin come back exactly.
    _, pad = pads.make_pad(pads.parse_markers([f"{D}:0:0.8@0,0.75,{D}:1:0.15@0.2,-0.2,30,{D}:2:0.15@-0.2,-0.2"]))
    K = relalt.Intrinsics(900.0, 905.0, 639.5, 359.5, [-0.1, 0.03, 0.0004, -0.0002, 0.0])
    A = np.array([[900.0, 0, 639.5], [0, 905.0, 359.5], [0, 0, 1]])
    rng = np.random.default_rng(4)
    for _ in range(10):
        C_cv, psi, o = _pose(rng), rng.uniform(-math.pi, math.pi), np.r_[rng.uniform(-2, 2, 2), 1.0]
        h = rng.uniform(2, 20)
        p_c = o - h / C_cv[2, 2] * C_cv[2]
        R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
        ned = np.c_[pad.corners.reshape(-1, 2) @ R.T + o[:2], np.full(12, o[2])]
        uv, _ = cv2.projectPoints(ned, cv2.Rodrigues(C_cv)[0], -C_cv @ p_c, A, np.array(K.distortion))
        e = relalt.estimate_pad(pad, uv.reshape(3, 4, 2), K, C_cv, camera_ned=p_c)
        assert e.altitude == pytest.approx(h, rel=1e-9)
        assert math.remainder(e.fit.yaw - psi, 2 * math.pi) == pytest.approx(0, abs=1e-9)
        np.testing.assert_allclose(e.fit.origin_ned, o, atol=1e-8 * h)
        f = relalt.estimate_planar(uv.reshape(-1, 2), pad.corners.reshape(-1, 2), K, C_cv, camera_ned=p_c)
        assert f.n_points == 12 and f.altitude == pytest.approx(h, rel=1e-9)
        # Any marker missing (all NaN): the others still give it.
        c = uv.reshape(3, 4, 2).copy()
        c[0] = np.nan
        e2 = relalt.estimate_pad(pad, c, K, C_cv, camera_ned=p_c)
        assert e2.markers_used == [1, 2] and e2.altitude == pytest.approx(h, rel=1e-9)


def test_the_sims_pad_is_found_at_its_truth():
    sc, pad = sim.with_pad(sim.scenario("paper-stationary", frames=6, seed=5), D,
                           [(0, 4, 4, 4), (5, 1, 40, 6), (9, 1, 40, 22), (11, 1, 14, 40)], cells=50, side=0.6)
    sc.ground.tile = 512
    tracker = relalt.PadTracker(D, pad)
    K = sc.camera.intrinsics
    A = np.array([[K.fx, 0, K.cx], [0, K.fy, K.cy], [0, 0, 1]])
    errors, z = [], []
    for f in sim.Simulator(sc):
        found = tracker.find(f.image)
        assert found.n_found == 4, found.search
        ned = sim.pad_corners_ned(f.truth, pad, 0.6).reshape(-1, 3)
        C = np.asarray(f.truth.C_cv)
        truth, _ = cv2.projectPoints(ned, cv2.Rodrigues(C)[0], -C @ np.asarray(f.truth.camera_ned), A, None)
        errors.append(np.linalg.norm(found.corners.reshape(-1, 2) - truth.reshape(-1, 2), axis=1))
        e = relalt.estimate_pad(pad, found.corners, K, f.truth.C_cv, camera_ned=f.truth.camera_ned, pixel_sigma=0.1)
        assert e.n_markers_used == 4 and e.fit.dof == 2 * 16 - 4
        z.append((e.altitude - f.truth.altitude) / e.altitude_sigma)
    errors = np.concatenate(errors)
    assert errors.mean() < 0.15 and errors.max() < 0.5
    assert np.sqrt(np.mean(np.square(z))) < 3.0
    # The pad's layout: marker 0 is 32 cells of 12 mm.
    assert pad.sides[0] == pytest.approx(0.384)


def test_bad_pad_arguments_are_named():
    with pytest.raises(ValueError, match="distinct"):
        relalt.MarkerPad([(1, 0.5, 0, 0), (1, 0.2, 1, 0)])
    with pytest.raises(ValueError, match="side"):
        relalt.MarkerPad([(1, 0.0, 0, 0)])
    with pytest.raises(TypeError, match="markers"):
        relalt.MarkerPad("apriltag_36h11:1:0.5")
    pad = relalt.MarkerPad([(1, 0.5, 0, 0), (700, 0.2, 1, 0)])
    img = np.zeros((100, 100), np.uint8)
    with pytest.raises(ValueError, match="700 is not in"):
        relalt.find_pad(img, D, pad)
    with pytest.raises(ValueError, match="dictionary"):
        relalt.PadTracker("nope", pad)
    pad = relalt.MarkerPad([(1, 0.5, 0, 0), (2, 0.2, 1, 0)])
    assert relalt.find_pad(img, D, pad).status == relalt.Status.marker_not_found
    K = relalt.Intrinsics(500.0, 500.0, 50.0, 50.0)
    c = np.full((2, 4, 2), np.nan)
    with pytest.raises(ValueError, match="no marker"):
        relalt.estimate_pad(pad, c, K, np.eye(3))
    c[0, 0] = 1.0
    with pytest.raises(ValueError, match="4 finite corners or be all NaN"):
        relalt.estimate_pad(pad, c, K, np.eye(3))
    with pytest.raises(ValueError, match="corners"):
        relalt.estimate_pad(pad, np.zeros((3, 4, 2)), K, np.eye(3))
    with pytest.raises(ValueError, match="pixel_sigma"):
        relalt.estimate_pad(pad, np.zeros((2, 4, 2)), K, np.eye(3), pixel_sigma=-1)
