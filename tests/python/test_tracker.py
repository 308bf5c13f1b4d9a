"""relalt.Tracker from Python: sequences made by warping a real photograph (Debian opencv-doc)
with known homographies (cv2.warpPerspective), so every frame has exact ground truth; numpy
images passed without copying; bad arrays and options raise TypeError/ValueError."""

from __future__ import annotations

import math
import os

import cv2
import numpy as np
import pytest

import relalt

DATA = os.environ.get("RELALT_OPENCV_DATA_DIR", "/usr/share/doc/opencv-doc/examples/data")
SIZE = (640, 480)  # (width, height)


@pytest.fixture(scope="module")
def photo():
    img = cv2.imread(os.path.join(DATA, "graf1.png"), cv2.IMREAD_COLOR)
    if img is None:
        pytest.fail(f"install Debian's opencv-doc: {DATA}/graf1.png")
    return img


def homography(k: int, photo_shape) -> np.ndarray:
    """Photo → frame k: peak 12 px/frame translation, ±2.3° rotation, ±4 % scale, about the centre."""
    h, w = photo_shape[:2]
    a = 12.0 / 0.19
    tx, ty = a * math.sin(0.19 * k), 0.6 * a * math.sin(0.133 * k + 1.0)
    th, s = 0.04 * math.sin(0.1 * k), 1.0 + 0.04 * math.sin(0.13 * k)
    Tc = np.array([[1, 0, SIZE[0] / 2 + tx], [0, 1, SIZE[1] / 2 + ty], [0, 0, 1]])
    R = np.array([[s * math.cos(th), -s * math.sin(th), 0], [s * math.sin(th), s * math.cos(th), 0], [0, 0, 1]])
    Tp = np.array([[1, 0, -w / 2], [0, 1, -h / 2], [0, 0, 1]])
    return Tc @ R @ Tp


def render(photo, H):
    return cv2.warpPerspective(photo, H, SIZE, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101)


def apply(H, pts):
    p = np.c_[pts, np.ones(len(pts))] @ H.T
    return p[:, :2] / p[:, 2:]


@pytest.fixture(scope="module")
def sequence(photo):
    Hs = [homography(k, photo.shape) for k in range(40)]
    return Hs, [render(photo, H) for H in Hs]


def seeds(frame, rng):
    """Two strong corners 110/100 px inside the frame, at least 120 px apart, jittered by ≤ 2 px."""
    g = frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    c = cv2.goodFeaturesToTrack(g, 60, 0.01, 40).reshape(-1, 2)
    c = c[(c[:, 0] > 110) & (c[:, 0] < SIZE[0] - 110) & (c[:, 1] > 100) & (c[:, 1] < SIZE[1] - 100)]
    rng.shuffle(c)
    for j in range(1, len(c)):
        if np.linalg.norm(c[j] - c[0]) >= 120:
            return np.array([c[0], c[j]], dtype=np.float64)  # clicked on the corners
    pytest.fail("not enough corners")


@pytest.mark.parametrize("colour", [True, False], ids=["bgr", "grey"])
def test_tracks_a_warped_real_photo_within_a_tenth_of_a_pixel(sequence, rng, colour):
    Hs, frames = sequence
    if not colour:
        frames = [cv2.cvtColor(f, cv2.COLOR_BGR2GRAY) for f in frames]
    p0 = seeds(frames[0], rng)
    t = relalt.Tracker()
    r = t.init(frames[0], p0)
    assert r.status == relalt.TrackStatus.ok and t.initialized
    assert r.states == (relalt.PointState.tracking, relalt.PointState.tracking)
    assert np.array_equal(r.points, p0)  # the default tracks the points as given
    assert np.array_equal(r.refine_offsets, np.zeros((2, 2)))
    assert np.all(r.trackability > 1e-3) and np.all((r.isotropy > 0.05) & (r.isotropy <= 1))
    X = apply(np.linalg.inv(Hs[0]), r.points)
    errors, fastest, last = [], 0.0, r.points
    for H, f in zip(Hs[1:], frames[1:]):
        r = t.update(f)
        truth = apply(H, X)
        assert r.states == (relalt.PointState.tracking,) * 2, r
        assert r.causes == (relalt.LossCause.none,) * 2
        assert r.points.shape == (2, 2) and r.points.dtype == np.float64
        assert r.fb_error.shape == (2,) and np.all(r.fb_error <= 0.5)
        assert np.all(r.quality >= 0.6) and np.all(r.quality <= 1.0)
        assert r.both_measured
        errors.append(np.linalg.norm(r.points - truth, axis=1))
        fastest = max(fastest, float(np.max(np.linalg.norm(truth - last, axis=1))))
        last = truth
    errors = np.array(errors)
    assert fastest >= 12.0, "the sequence must exercise fast motion"
    assert errors.mean() <= 0.1, errors.mean()
    assert errors.max() <= 0.5


def test_views_are_used_without_copying_and_equal_contiguous_frames(sequence, rng):
    """A view into a larger array (row stride ≠ width), a read-only buffer and an (H, W, 1)
    array track exactly like the contiguous grey frame."""
    _, frames = sequence
    grey = [cv2.cvtColor(f, cv2.COLOR_BGR2GRAY) for f in frames[:10]]
    p0 = seeds(grey[0], rng)
    canvas = np.zeros((SIZE[1] + 30, SIZE[0] + 50), np.uint8)

    def as_view(g):
        canvas[11:11 + SIZE[1], 17:17 + SIZE[0]] = g
        v = canvas[11:11 + SIZE[1], 17:17 + SIZE[0]]
        assert not v.flags.c_contiguous
        return v

    def read_only(g):
        b = np.frombuffer(g.tobytes(), np.uint8).reshape(g.shape)
        assert not b.flags.writeable
        return b

    variants = [lambda g: g, as_view, read_only, lambda g: g[:, :, None]]
    tracks = []
    for make in variants:
        t = relalt.Tracker()
        out = [t.init(make(grey[0]), p0).points]
        out += [t.update(make(g)).points for g in grey[1:]]
        tracks.append(np.array(out))
    for other in tracks[1:]:
        np.testing.assert_array_equal(other, tracks[0])


def test_lost_when_covered_then_reacquired(sequence, rng):
    Hs, frames = sequence
    p0 = seeds(frames[0], rng)
    t = relalt.Tracker()
    r = t.init(frames[0], p0)
    X = apply(np.linalg.inv(Hs[0]), r.points)
    for k in range(1, 20):
        f = frames[k]
        a = apply(Hs[k], X)[0]
        if 8 <= k < 12:  # a grey square over point 0
            f = f.copy()
            u, v = int(round(a[0])), int(round(a[1]))
            f[v - 30:v + 31, u - 30:u + 31] = (90, 120, 140)
        r = t.update(f)
        if k < 8:
            assert r.states[0] == relalt.PointState.tracking
        elif k < 12:
            assert r.states[0] == relalt.PointState.lost, (k, r)
            assert r.causes[0] != relalt.LossCause.none
            assert math.isnan(r.fb_error[0]) or r.fb_error[0] > 0.5 or r.causes[0] != relalt.LossCause.fb_error
        assert r.states[1] == relalt.PointState.tracking
        if k == 12:
            assert r.states[0] == relalt.PointState.reacquired, r
        if r.states[0] != relalt.PointState.lost:
            assert np.linalg.norm(r.points[0] - a) <= 0.5, (k, r)
    assert r.states[0] == relalt.PointState.tracking


def test_untrackable_point_raises_naming_it_and_is_not_moved(photo):
    frame = render(photo, homography(0, photo.shape))
    flat = np.full_like(frame, 128)
    frame[100:300, 100:300] = 128  # a flat square in a textured frame
    t = relalt.Tracker()
    with pytest.raises(relalt.TrackerError, match=r"point 0 \(u=200, v=200\) cannot be tracked: its patch is flat") as e:
        t.init(frame, [[200, 200], [450, 300]])
    assert isinstance(e.value, ValueError)
    assert e.value.status == relalt.TrackStatus.untrackable_seed
    assert e.value.result.causes[0] == relalt.LossCause.low_texture
    assert e.value.result.states == (relalt.PointState.lost, relalt.PointState.lost)
    assert np.array_equal(e.value.result.points[0], [200, 200])
    assert not t.initialized
    with pytest.raises(relalt.TrackerError, match="point 0 .* and point 1"):
        t.init(flat, [[200, 200], [450, 300]])


def test_straight_edge_is_refused_with_a_suggestion():
    img = np.full((240, 320), 40, np.uint8)
    img[:130, 100:] = 210
    img = cv2.GaussianBlur(img, (5, 5), 1.0)
    t = relalt.Tracker()
    with pytest.raises(relalt.TrackerError, match=r"point 0 \(u=99.5, v=113\) cannot be tracked: its patch is a "
                       r"straight edge.*aperture.*the most trackable spot within 10 px is \(u=") as e:
        t.init(img, [[99.5, 113.0], [99.5, 129.5]])
    assert e.value.result.causes[0] == relalt.LossCause.edge
    s = e.value.result.suggestions[0]
    assert np.all(np.isfinite(s)) and np.linalg.norm(s - [99.5, 113.0]) <= 10
    assert np.all(np.isnan(e.value.result.suggestions[1]))
    assert relalt.Tracker().init(img, [s, [99.5, 129.5]]).status == relalt.TrackStatus.ok


@pytest.mark.parametrize("refine", ["corner", relalt.Refine.corner])
def test_corner_refinement_is_explicit_and_reported(refine):
    img = np.full((240, 320), 30, np.uint8)
    img[80:170, 100:220] = 220
    img = cv2.GaussianBlur(img, (5, 5), 1.0)
    seeds = np.array([[100.5, 78.6], [218.5, 170.7]])  # ~1 px from the corners (99.5, 79.5), (219.5, 169.5)
    r = relalt.Tracker(refine=refine).init(img, seeds)
    assert np.abs(r.points - [[99.5, 79.5], [219.5, 169.5]]).max() <= 0.25
    assert np.allclose(r.refine_offsets, r.points - seeds, atol=0, rtol=0)
    assert relalt.Tracker(refine=refine).options.refine == "corner"
    with pytest.raises(relalt.TrackerError, match=r"refine='corner' found no corner within seed_radius=2 px"):
        relalt.Tracker(refine="corner").init(img, [[104.0, 84.0], [219.5, 169.5]])


def bar_end_image() -> np.ndarray:
    """A bright rectangle (its corner (99.5, 79.5)) and the end of a 6 px bar: two corners,
    (249.5, 199.5) and (249.5, 205.5), within reach of a click at the end's middle."""
    img = np.full((240, 320), 30, np.uint8)
    img[80:170, 100:220] = 220
    img[200:206, 250:290] = 220
    return cv2.GaussianBlur(img, (5, 5), 1.0)


def test_two_corners_are_refused_with_both_in_the_message():
    with pytest.raises(relalt.TrackerError) as e:
        relalt.Tracker(refine="corner").init(bar_end_image(), [[100.5, 78.6], [249.5, 202.5]])
    r = e.value.result
    assert r.causes[1] == relalt.LossCause.ambiguous_corner
    c = r.corner_candidates[1]
    truth = np.array([[249.5, 199.5], [249.5, 205.5]])
    assert np.abs(np.sort(c[:, 1]) - truth[:, 1]).max() <= 0.5 and np.abs(c[:, 0] - 249.5).max() <= 0.5
    assert np.all(np.isnan(r.corner_candidates[0]))
    msg = str(e.value)
    for u, v in c:  # both candidates, as %g prints them
        assert f"(u={u:g}, v={v:g})" in msg
    assert msg.startswith("init: point 1 (u=249.5, v=202.5): refine='corner' found two corners")
    # A candidate passed as the point, as the message says: tracked.
    assert relalt.Tracker().init(bar_end_image(), [[100.5, 78.6], c[0]]).status == relalt.TrackStatus.ok


def test_blob_refinement_finds_the_dot_centre():
    img = np.full((200, 300), 60, np.uint8)
    yy, xx = np.mgrid[0:200, 0:300]
    for cx, cy in ((80.3, 90.6), (210.7, 120.2)):  # supersampled discs of radius 5
        sub = np.zeros_like(img, dtype=float)
        for dy in np.linspace(-0.4375, 0.4375, 8):
            for dx in np.linspace(-0.4375, 0.4375, 8):
                sub += ((xx + dx - cx) ** 2 + (yy + dy - cy) ** 2 <= 25) / 64
        img = np.clip(img + sub * 170, 0, 255).astype(np.uint8)
    r = relalt.Tracker(refine="blob").init(img, [[82.0, 89.0], [209.0, 122.0]])
    assert np.abs(r.points - [[80.3, 90.6], [210.7, 120.2]]).max() <= 0.03
    assert np.allclose(r.refine_offsets, r.points - [[82.0, 89.0], [209.0, 122.0]])
    with pytest.raises(relalt.TrackerError, match=r"refine='blob' found no closed bright or dark blob"):
        relalt.Tracker(refine="blob").init(img, [[150.0, 30.0], [209.0, 122.0]])


@pytest.mark.parametrize("bad, exc, match", [
    ("sharp", ValueError, r"refine must be 'none', 'corner' or 'blob', got 'sharp'"),
    (2, TypeError, r"refine must be 'none', 'corner', 'blob' or a relalt.Refine"),
])
def test_bad_refine_raises_naming_it(bad, exc, match):
    with pytest.raises(exc, match=match):
        relalt.Tracker(refine=bad)


def test_update_errors(sequence, rng):
    _, frames = sequence
    t = relalt.Tracker()
    with pytest.raises(RuntimeError, match="init"):
        t.update(frames[0])
    t.init(frames[0], seeds(frames[0], rng))
    with pytest.raises(ValueError, match="image: its size changed"):
        t.update(frames[1][:-1])
    with pytest.raises(ValueError, match="image: its size changed"):
        t.update(cv2.cvtColor(frames[1], cv2.COLOR_BGR2GRAY)[:, :-2])
    r = t.update(frames[1])  # the track survives the errors
    assert r.both_measured
    t.reset()
    assert not t.initialized
    with pytest.raises(RuntimeError):
        t.update(frames[2])


GOOD = np.zeros((48, 64), np.uint8)


@pytest.mark.parametrize(
    "image, exc, match",
    [
        (GOOD.astype(np.float32), TypeError, "image must have dtype uint8, got float32"),
        (GOOD.astype(np.uint16), TypeError, "dtype uint8"),
        (GOOD.astype(bool), TypeError, "dtype uint8"),
        (GOOD.tolist(), TypeError, "image must be a numpy uint8 array, got list"),
        (None, TypeError, "image must be a numpy uint8 array"),
        (np.zeros((48, 64, 4), np.uint8), ValueError, r"image must have shape \(H, W\), \(H, W, 1\) or \(H, W, 3\)"),
        (np.zeros((48, 64, 2), np.uint8), ValueError, "image must have shape"),
        (np.zeros(64, np.uint8), ValueError, "image must have shape"),
        (np.zeros((2, 48, 64, 3), np.uint8), ValueError, "image must have shape"),
        (np.zeros((0, 64), np.uint8), ValueError, "image is empty"),
        (np.zeros((48, 128), np.uint8)[:, ::2], ValueError, "ascontiguousarray"),
        (np.zeros((48, 64, 3), np.uint8)[:, ::-1], ValueError, "ascontiguousarray"),
        (np.zeros((48, 64, 3), np.uint8)[:, :, ::-1], ValueError, "ascontiguousarray"),
        (np.zeros((64, 48), np.uint8).T, ValueError, "ascontiguousarray"),
    ],
)
def test_bad_images_raise(image, exc, match):
    t = relalt.Tracker()
    with pytest.raises(exc, match=match):
        t.init(image, [[10, 10], [30, 30]])
    with pytest.raises(exc, match=match):
        t.update(image)


@pytest.mark.parametrize(
    "points, exc, match",
    [
        ([[1, 2], [3, 4], [5, 6]], ValueError, r"points must have shape \(2, 2\)"),
        ([1, 2, 3, 4], ValueError, r"points must have shape \(2, 2\)"),
        ([[np.nan, 2], [3, 4]], ValueError, "points contains NaN"),
        ([[1, 2], [3, np.inf]], ValueError, "points contains NaN"),
        ("ab", TypeError, "points"),
        ([[1, 2], [64, 4]], ValueError, r"point 1 \(u=64, v=4\) is outside the image \(64 × 48\)"),
        ([[-0.5, 2], [3, 4]], ValueError, "point 0 .* outside the image"),
    ],
)
def test_bad_points_raise(points, exc, match):
    with pytest.raises(exc, match=match):
        relalt.Tracker().init(GOOD, points)


def test_options():
    defaults = relalt.TrackerOptions()
    t = relalt.Tracker()
    assert t.options == defaults
    assert defaults.window == 21 and defaults.max_level == 2 and defaults.fb_threshold == 0.5
    assert defaults.refine == "none" and defaults.seed_radius == 2.0 and defaults.predict is True
    t = relalt.Tracker(window=15, max_level=3, fb_threshold=1.0, search_radius=40, predict=False)
    o = t.options
    assert (o.window, o.max_level, o.fb_threshold, o.search_radius, o.predict) == (15, 3, 1.0, 40.0, False)
    assert relalt.Tracker(**o._asdict()).options == o
    assert t.roi_size == 2 * math.ceil(20 + (15 // 2 + 2) * 2**3)
    assert "window=15" in repr(o)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(windw=21), TypeError, "unexpected keyword argument 'windw'"),
        (dict(window=20), ValueError, "window must be odd"),
        (dict(window=21.0), TypeError, "window must be an int"),
        (dict(window=True), TypeError, "window must be an int"),
        (dict(max_level=-1), ValueError, "max_level"),
        (dict(fb_threshold=0), ValueError, "fb_threshold must be > 0"),
        (dict(fb_threshold=float("nan")), ValueError, "fb_threshold must be finite"),
        (dict(fb_threshold="1"), TypeError, "fb_threshold"),
        (dict(predict=1), TypeError, "predict must be a bool"),
        (dict(reacquire_threshold=1.5), ValueError, "reacquire_threshold"),
        (dict(template_size=61, max_level=0), ValueError, "template_size"),
    ],
)
def test_bad_options_raise(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        relalt.Tracker(**kwargs)
    with pytest.raises(exc, match=match.replace("Tracker", "TrackerOptions")):
        relalt.TrackerOptions(**kwargs)


def test_enums_and_repr(sequence, rng):
    assert relalt.PointState.lost == 1 and relalt.TrackStatus.ok == 0
    assert relalt.LossCause.fb_error.name == "fb_error"
    _, frames = sequence
    r = relalt.Tracker().init(frames[0], seeds(frames[0], rng))
    assert "status=ok" in repr(r) and "tracking" in repr(r)


def test_stub_defaults_match_the_options():
    """The keyword defaults in the generated stub (relalt/_core/__init__.pyi) are the C++ defaults."""
    import ast
    import pathlib

    stub = ast.parse((pathlib.Path(relalt.__file__).parent / "_core" / "__init__.pyi").read_text())
    classes = {c.name: c for c in stub.body if isinstance(c, ast.ClassDef)}
    for cls in ("TrackerOptions", "Tracker"):
        init = next(f for f in classes[cls].body if isinstance(f, ast.FunctionDef) and f.name == "__init__")
        a = init.args
        written = {p.arg: ast.literal_eval(d) for p, d in zip(a.kwonlyargs, a.kw_defaults)}
        assert written == relalt.TrackerOptions()._asdict(), cls
        assert not a.args[1:] and not a.kwarg, cls  # keyword-only, every one named