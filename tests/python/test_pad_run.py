"""relalt run with a landing pad of several markers (--marker repeated, --pad FILE): the hand-over
descent of bench/marker_landing.py's pad study (25 m -> 1.2 m, a 0.8 m marker beside the landing
point and two of 0.15 m, rendered over opencv-doc's aero1.jpg with exact corners) written as a
folder of frames with its telemetry CSV, through the command line: h against the truth, no jump
where the markers in the fit change, frames.csv's pad columns against what the truth has in view."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import relalt
from relalt import cli

D = "apriltag_36h11"
FRAMES = 60


@pytest.fixture(scope="module")
def descent(tmp_path_factory, load_by_path, write_camera_yaml):
    cv2 = pytest.importorskip("cv2")
    mod = load_by_path("bench/marker_landing.py", "marker_landing_pad_run")
    d = mod.pad_descent(1, FRAMES)
    out = tmp_path_factory.mktemp("pad_run")
    (out / "frames").mkdir()
    for k, img in enumerate(d.frames):
        cv2.imwrite(str(out / "frames" / f"{k:05d}.png"), img)
    with open(out / "telemetry.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "roll", "pitch", "yaw", "north", "east", "down"])
        for k in range(FRAMES):
            w.writerow([repr(k / mod.DESCENT_FPS), *map(repr, map(float, d.euler_told[k])), *map(repr, map(float, d.p_ned[k]))])
    K = mod.intrinsics(mod.DESCENT_SIZE, mod.DESCENT_HFOV)
    write_camera_yaml(out / "camera.yml", relalt.Intrinsics(K[0, 0], K[1, 1], K[0, 2], K[1, 2]), mod.DESCENT_SIZE)
    markers = [f"{D}:{i}:{side!r}@{x!r},{y!r}" for i, side, x, y in mod.PAD_MARKERS]
    (out / "pad.json").write_text(json.dumps({"dictionary": D, "markers": [
        {"id": i, "side": side, "x": x, "y": y} for i, side, x, y in mod.PAD_MARKERS]}))
    return dict(mod=mod, d=d, dir=out, markers=markers, fps=mod.DESCENT_FPS)


def _argv(fl, out, *target, extra=("--no-plots",), telemetry="telemetry.csv"):
    d = fl["dir"]
    return ["run", "--video", str(d / "frames"), "--telemetry", str(d / telemetry),
            "--intrinsics", str(d / "camera.yml"), "--fps", repr(fl["fps"]), "--attitude-sigma", "0.3",
            "--gimbal-sigma", "0", "--out", str(d / out), *target, *extra]


def _read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    num = lambda r, c: float(r[c]) if r[c] != "" else math.nan
    return rows, {c: np.array([num(r, c) for r in rows]) for c in rows[0] if c != "status_name"}


@pytest.fixture(scope="module")
def pad_run(descent):
    import contextlib
    import io
    buf = io.StringIO()
    argv = _argv(descent, "out", *[a for m in descent["markers"] for a in ("--marker", m)])
    with contextlib.redirect_stdout(buf):
        rc = cli.main(argv)
    assert rc == 0
    rows, cols = _read(descent["dir"] / "out" / "frames.csv")
    return dict(rows=rows, cols=cols, out=buf.getvalue())


def test_the_pad_run_has_h_through_the_hand_over_without_a_jump(descent, pad_run):
    d, cols = descent["d"], pad_run["cols"]
    h = cols["altitude"]
    assert len(h) == FRAMES
    ok = np.isfinite(h)
    rel = np.abs(h - d.h) / d.h
    # h on every frame, within 1 % of the truth (median 0.3 %); the near frames (the big marker
    # not all in view) have it too.
    assert ok.all(), [r["status_name"] for r in pad_run["rows"] if not r["altitude"]]
    assert np.median(rel) < 0.003 and rel.max() < 0.01
    near = ~d.visible[:, 0]
    assert near.sum() >= 5 and ok[near].all()
    # The hand-over, measured as the bench does: the step of h/h_true at the frames where the
    # markers in the fit change, against the steps of the 20 frames either side.
    used = np.nan_to_num(cols["markers_used"]).astype(int)
    r = h / d.h - 1.0
    both = ok[1:] & ok[:-1]
    step = np.full(FRAMES, np.nan)
    step[1:][both] = np.abs(np.diff(r))[both]
    change = np.zeros(FRAMES, bool)
    change[1:] = both & (used[1:] != used[:-1])
    idx = np.flatnonzero(change)
    assert idx.size >= 2 and (used[idx] == 0b110).any()  # the small ones join, the big one leaves
    around = np.zeros(FRAMES, bool)
    for i in idx:
        around[max(1, i - 20):i + 21] = True
    around &= ~change & np.isfinite(step)
    p95, rms = np.percentile(step[around], 95), np.sqrt(np.mean(step[around] ** 2))
    assert step[idx].max() < max(2 * p95, 3 * rms), (step[idx], p95, rms)
    assert "target = the pad's origin" in pad_run["out"] and "changes between frames" in pad_run["out"]


def test_the_pad_columns_say_which_markers_were_used(descent, pad_run):
    d, cols = descent["d"], pad_run["cols"]
    used = cols["markers_used"].astype(int)
    found = cols["markers_found"].astype(int)
    bits = np.array([[(u >> m) & 1 for m in range(3)] for u in used], bool)
    # A marker in the fit is found and in view (all four corners inside the frame) by the truth; a
    # marker in view and at least 30 px a side is in it; the counts agree with the masks.
    assert not (bits & ~d.visible).any()
    big_enough = d.visible & (d.side_px >= 30)
    assert (bits | ~big_enough).all()
    assert (used == found).all()  # every found marker goes into the fit
    assert (cols["n_markers"] == bits.sum(axis=1)).all()
    assert (cols["n_corners"] == 4 * bits.sum(axis=1)).all()
    assert bits[0].tolist() == [True, False, False] and not bits[-1, 0] and bits[-1, 1:].all()
    assert np.isfinite(cols["p_value"]).all() and np.median(cols["p_value"]) > 0.01
    # u1..v4: the first four corners in the fit (the big marker's while it is used).
    first = np.flatnonzero(bits[:, 0])
    err = np.hypot(cols["u1"][first] - d.corners[first, 0, 0, 0], cols["v1"][first] - d.corners[first, 0, 0, 1])
    assert err.max() < 0.5


def test_a_pad_file_is_the_same_pad(descent, pad_run, capsys):
    # --pad pad.json over the first 15 frames: the same h as the --marker list.
    rc = cli.main(_argv(descent, "out-file", "--pad", str(descent["dir"] / "pad.json"), extra=("--end", "1.5", "--no-plots")))
    assert rc == 0, capsys.readouterr().err
    _, cols = _read(descent["dir"] / "out-file" / "frames.csv")
    assert len(cols["altitude"]) == 15
    np.testing.assert_array_equal(cols["altitude"], pad_run["cols"]["altitude"][:15])
    np.testing.assert_array_equal(cols["markers_used"], pad_run["cols"]["markers_used"][:15])


def test_a_pad_run_without_a_position_and_its_pictures(descent, pad_run, capsys):
    # Telemetry without north, east, down (no fix): the same h (it needs no position), no target
    # position; the overlay and the contact sheet are drawn from the pad's corners.
    d = descent["dir"]
    with open(d / "telemetry.csv") as f, open(d / "no-position.csv", "w", newline="") as g:
        w = csv.writer(g)
        for row in csv.reader(f):
            w.writerow(row[:4])
    rc = cli.main(_argv(descent, "out-relative", *[a for m in descent["markers"] for a in ("--marker", m)],
                        extra=("--end", "1.0", "--overlay"), telemetry="no-position.csv"))
    out = capsys.readouterr()
    assert rc == 0, out.err
    _, cols = _read(d / "out-relative" / "frames.csv")
    np.testing.assert_allclose(cols["altitude"], pad_run["cols"]["altitude"][:10], rtol=1e-9)
    assert not np.isfinite(cols["north"]).any() and np.isfinite(cols["rel_north"]).all()
    assert (cols["markers_used"] == 1).all()  # far: the big marker only
    assert (d / "out-relative" / "contact.png").is_file()
    assert any(p.name.startswith("overlay") for p in (d / "out-relative").iterdir())
    # From a later frame (--start): the contact sheet numbers its frames as the video does.
    rc = cli.main(_argv(descent, "out-start", *[a for m in descent["markers"] for a in ("--marker", m)],
                        extra=("--start", "5.0", "--end", "5.5")))
    assert rc == 0, capsys.readouterr().err
    _, cols = _read(d / "out-start" / "frames.csv")
    assert cols["frame"].tolist() == list(range(50, 55)) and (d / "out-start" / "contact.png").is_file()


@pytest.mark.parametrize("target, words", [
    (("--pad", "missing.json"), "--pad missing.json: not found"),
    (("--marker", f"{D}:0:0.8@0,0.75", "--marker", f"aruco_4x4_50:1:0.15@0.2,-0.2"), "--marker: a pad's markers must all be of one dictionary"),
    (("--marker", f"{D}:0:0.8@0,0.75", "--marker", f"{D}:0:0.15@0.2,-0.2"), "--marker: each marker of a pad needs its own id"),
    (("--marker", f"{D}:0:0.8@0,0.75,{D}:1:-0.15@0.2,-0.2"), "--marker: SIDE must be > 0"),
    (("--pad", "PAD", "--points", "1,2,3,4"), "--pad finds the target itself"),
])
def test_bad_pad_arguments_are_one_line_naming_the_argument(descent, capsys, target, words):
    target = tuple(str(descent["dir"] / "pad.json") if a == "PAD" else a for a in target)
    rc = cli.main(_argv(descent, "out-bad", *target))
    err = capsys.readouterr().err
    assert rc == 2 and words in err, err
    assert len(err.strip().splitlines()) == 1


def test_the_overlay_outlines_each_marker_of_a_pad_not_the_gap_between():
    # Two squares 200 px apart as one pad's 8 corners: with outline=4 (what draw_result passes for a
    # pad) nothing is drawn halfway between them; one outline through all 8 (0) crosses the gap.
    img = np.full((240, 400), 128, np.uint8)
    sq = np.array([[0, 0], [40, 0], [40, 40], [0, 40]], float)
    pts = np.vstack([sq + [50, 100], sq + [290, 100]])
    states = [int(relalt.PointState.tracking)] * 8
    apart = relalt.draw_frame(img, pts, states, outline=4)
    joined = relalt.draw_frame(img, pts, states)
    mid = (120, 170)  # (row, column): where the outline through all 8 crosses itself between the squares
    assert (apart[mid] == 128).all() and not (joined[mid] == 128).all()
    assert not (apart[100, 70] == 128).all()  # each square's own outline is drawn


def test_the_overlay_draws_every_corner_of_a_pad_of_three_markers():
    # 12 corners (three markers): each square's outline is drawn, the third's too (a frame's picture
    # held 8 points before), and no number labels crowd them.
    img = np.full((240, 480), 128, np.uint8)
    sq = np.array([[0, 0], [40, 0], [40, 40], [0, 40]], float)
    pts = np.vstack([sq + [40, 100], sq + [200, 100], sq + [360, 100]])
    out = relalt.draw_frame(img, pts, [int(relalt.PointState.tracking)] * 12, outline=4)
    for x0 in (40, 200, 360):
        assert not (out[100, x0 + 20] == 128).all(), x0  # the top edge's middle: the outline
        assert (out[120, x0 + 20] == 128).all(), x0      # the square's centre: untouched
    with pytest.raises(ValueError, match="points"):
        relalt.draw_frame(img, np.zeros((33, 2)), [0] * 33)
