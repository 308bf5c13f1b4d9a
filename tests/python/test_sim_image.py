"""relalt.sim, what the image shows, from Python: target styles, the uav ground photograph and
its note, the degradations' fields (validation naming the field), exposure times, the drift's
gain and offset. The pixel-exact oracles (cv::projectPoints, sub-renders, imencode/imdecode,
cv::warpPerspective) are in tests/cpp/test_sim_image.cpp; here they are checked through the
Python surface with cv2."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from relalt import sim


def quiet(sc: sim.Scenario) -> sim.Scenario:
    sc.noise = sim.NoiseSpec()
    sc.timing.frame_jitter = 0.0
    return sc


def test_styles():
    t = sim.TargetSpec()
    assert t.style == "checker"
    for name in ("dots", "car", "checker"):
        t.style = name
        assert t.style == name
    with pytest.raises(ValueError, match="style must be one of 'checker', 'dots', 'car'"):
        t.style = "bus"
    assert sim.scenario("uav").target.style == "car"
    assert sim.scenario("paper-stationary").target.style == "checker"


def test_uav_ground_is_the_aerial_photograph_and_the_note_says_so():
    sc = sim.scenario("uav")
    assert "aero1.jpg" in sc.note and "\n" not in sc.note
    assert sc.ground.image.shape == (480, 640, 3)
    assert sc.ground.image_gsd == 0.1 and sc.ground.image_mirror
    assert sim.scenario("paper-moving").note == ""
    # The photograph is under the camera: the rendered ground correlates with it warped by the
    # header's convention, (col, row) at (north, east) = (-row, col) * gsd, mirror-tiled.
    sc = quiet(sc)
    sc.timing.frames = 3
    s = sim.Simulator(sc)
    t = s.truth(2)
    img = s.render_truth(t)
    g = cv2.cvtColor(sc.ground.image, cv2.COLOR_BGR2GRAY)
    mosaic = np.vstack([np.hstack([g, g[:, ::-1]]), np.hstack([g[::-1], g[::-1, ::-1]])])
    gsd = sc.ground.image_gsd
    A = np.array([[0, -gsd, -t.camera_ned[0]], [gsd, 0, -t.camera_ned[1]], [0, 0, sc.plane_down - t.camera_ned[2]]])
    K = sc.camera.intrinsics
    H = np.array([[K.fx, 0, K.cx], [0, K.fy, K.cy], [0, 0, 1]]) @ t.C_cv @ A
    want = cv2.warpPerspective(mosaic, H / H[2, 2], (img.shape[1], img.shape[0]), flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_WRAP)
    # Compare away from the road (ground east within its band, by the inverse homography) and
    # the car.
    v, u = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    q = np.linalg.inv(H) @ np.stack([u.ravel(), v.ravel(), np.ones(u.size)])
    east = (q[0] / q[2] * gsd).reshape(img.shape)
    period = mosaic.shape[1] * gsd
    off = np.remainder(east - sc.ground.road.east + 0.5 * period, period) - 0.5 * period
    road = np.abs(off) < 0.5 * sc.ground.road.width + 0.5
    car = np.hypot(u - t.pixels[:, 0].mean(), v - t.pixels[:, 1].mean()) < 200
    keep = ~road & ~car
    assert keep.mean() > 0.5
    diff = np.abs(img.astype(int) - want.astype(int))[keep]
    assert diff.mean() < 1.0
    # ... where the photo without its mirror tiling (wrapped) would not match the view.
    wrapped = cv2.warpPerspective(np.tile(g, (2, 2)), H / H[2, 2], (img.shape[1], img.shape[0]),
                                  flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
    assert np.abs(img.astype(int) - wrapped.astype(int))[keep].mean() > 5.0


def test_ground_image_round_trips_with_its_channels():
    g = sim.GroundSpec()
    bgr = np.random.default_rng(3).integers(0, 256, (20, 30, 3), dtype=np.uint8)
    g.image = bgr
    np.testing.assert_array_equal(g.image, bgr)  # a BGR photo reads back as (H, W, 3)
    g.image = bgr[:, :, 1]
    np.testing.assert_array_equal(g.image, bgr[:, :, 1])
    g.image = None
    assert g.image is None


@pytest.mark.parametrize("part, field, value", [
    ("noise", "exposure", -1e-3),
    ("noise", "exposure", 0.5),           # longer than a frame interval (30 fps)
    ("noise", "exposure_samples", 65),
    ("noise", "gain_drift", 1.0),
    ("noise", "offset_drift", -2.0),
    ("noise", "drift_hz", 0.0),
    ("noise", "jpeg_quality", 101),
    ("noise", "jpeg_quality", -1),
    ("target", "dot_gray", 300),
])
def test_new_fields_are_validated_naming_the_field(part, field, value):
    sc = sim.scenario("uav", frames=3)
    setattr(getattr(sc, part), field, value)
    with pytest.raises(ValueError, match=f"{part}.{field}"):
        sc.validate()
    with pytest.raises(ValueError, match=f"{part}.{field}"):
        sim.Simulator(sc)


def test_dots_need_a_visible_disc():
    sc = sim.scenario("paper-stationary", frames=3)
    sc.target.style = "dots"
    sc.target.dot_gray = sc.target.plate_gray
    with pytest.raises(ValueError, match="target.dot_gray"):
        sc.validate()


def test_exposure_times_are_centred_on_the_capture_time():
    sc = quiet(sim.scenario("paper-moving", frames=5, seed=3))
    sc.noise.exposure = 0.03
    sc.noise.exposure_samples = 3
    s = sim.Simulator(sc)
    for k in range(5):
        t = s.capture_time(k)
        np.testing.assert_allclose(s.exposure_times(k), [t - 0.01, t, t + 0.01], atol=1e-12)
        assert s[k].truth.time == t  # the truth is the mid-exposure pose
    # Motion blur is the mean of the sub-renders (within rounding).
    mean = np.mean([s.render_truth(s.truth_at(x)).astype(float) for x in s.exposure_times(2)], axis=0)
    assert np.abs(s.image(2) - mean).max() <= 0.5 + 1e-6
    sc.noise.exposure = 0.0
    assert sim.Simulator(sc).exposure_times(2) == [s.capture_time(2)]


def test_drift_gain_and_offset_are_in_the_truth_and_the_image():
    sc = quiet(sim.scenario("paper-stationary", frames=200, seed=4))
    base = sim.Simulator(sc.copy())
    sc.noise.gain_drift, sc.noise.offset_drift, sc.noise.drift_hz = 0.2, 6.0, 0.3
    s = sim.Simulator(sc)
    g = np.array([s.truth(k).gain for k in range(200)])
    o = np.array([s.truth(k).offset for k in range(200)])
    assert g.min() >= 0.8 and g.max() <= 1.2 and np.ptp(g) > 0.15
    assert o.min() >= -6 and o.max() <= 6 and np.ptp(o) > 4
    k = int(np.argmax(np.abs(g - 1)))
    want = np.clip(g[k] * base.image(k).astype(float) + o[k], 0, 255)
    assert np.abs(s.image(k) - want).max() <= 0.5 + 1e-6


def test_jpeg_frames_carry_block_artefacts():
    sc = sim.scenario("paper-moving", frames=2, seed=1)
    raw = sim.Simulator(sc.copy()).image(1)
    sc.noise.jpeg_quality = 30
    img = sim.Simulator(sc).image(1)
    # cv2's own codec (the wheel's libjpeg) on the same input: the same kind of result.
    ok, buf = cv2.imencode(".jpg", raw, [cv2.IMWRITE_JPEG_QUALITY, 30])
    ref = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    err, ref_err = np.abs(img.astype(int) - raw).mean(), np.abs(ref.astype(int) - raw).mean()
    assert err > 1.0 and err == pytest.approx(ref_err, rel=0.1)
    assert np.abs(img.astype(int) - ref).mean() < 0.2 * err
