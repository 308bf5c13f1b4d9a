"""The contact sheet (by default) and the overlay video (--overlay) of `relalt demo` and
`relalt run`, on the demo scenarios and on a real image sequence (ViSP's cube/: a black cube face
with 12 white dots, 80 frames 384×288); relalt.plots from Python draws the same pictures.

Every picture is checked where it matters: the pixel at each point drawn (the frames.csv
position, or its place in a crop) carries the marker's colour, so a mark in the wrong place
fails; the overlay opens with cv2.VideoCapture with the input's frame count and rate; writing it
changes no number in frames.csv."""

import csv
import os

import numpy as np
import pytest

import relalt
from relalt import cli, figures, plots

cv2 = pytest.importorskip("cv2")

CUBE = "/usr/share/visp-images-data/ViSP-images/cube"
C = plots.COLOURS
STATE_COLOUR = {0: C["tracking"], 1: C["lost"], 2: C["reacquired"]}
# mp4v needs ffmpeg: the wheel's OpenCV has only its own MJPEG writer (docs/wheel.md), where the
# overlay's codecs (plots.VIDEO_CODECS) fall back to MJPG .avi.
OVERLAY, CODEC = (("overlay.mp4", "mp4v") if "FFMPEG" in relalt._core.opencv_info()["video_writers"]
                  else ("overlay.avi", "MJPG"))


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def _video_frames(path):
    cap = cv2.VideoCapture(str(path))
    assert cap.isOpened(), path
    out = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        out.append(f)
    return out, cap.get(cv2.CAP_PROP_FPS)


def _near_colour(img, u, v, colour, tol=60):
    """Some pixel within 1 px of (u, v) is within `tol` of `colour` per channel (lossy video)."""
    x, y = int(round(u)), int(round(v))
    win = img[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2].astype(int)
    return bool((np.abs(win - np.array(colour)).max(axis=2) <= tol).any())


def _check_overlay_video(path, table, n, fps):
    frames, got_fps = _video_frames(path)
    assert len(frames) == n
    assert got_fps == pytest.approx(fps, rel=1e-3)
    # The circle's centre pixel at every point's position carries its state's colour. One pixel
    # survives the codec only approximately, so the ring is checked too (radius = min side / 60, ≥ 6).
    h, w = frames[0].shape[:2]
    radius = max(6, round(min(w, h) / 60))
    hits = total = 0
    for k in range(0, n, max(1, n // 10)):
        for j in (1, 2):
            u, v = table[f"u{j}"][k], table[f"v{j}"][k]
            col = STATE_COLOUR[int(table[f"state{j}"][k])]
            if not (radius < u < w - radius - 1 and radius < v < h - radius - 1):
                continue
            total += 1
            ring = [_near_colour(frames[k], u + du, v + dv, col)
                    for du, dv in ((radius, 0), (-radius, 0), (0, radius), (0, -radius))]
            hits += sum(ring) >= 3
    assert total > 0 and hits == total, f"{hits} of {total} points have their marker in the video"


def _check_sheet_marks(sheet, table, clicks):
    """The contact sheet's marks are at the table's positions: the header (frame 0, 1:1 or shrunk)
    and every crop (crop pixel = (p − (round(p) − r))·zoom + (zoom − 1)/2)."""
    img = sheet.image
    hx, hy = sheet.header[:2]
    s = sheet.header_scale

    def shown(p):
        return hx + (p[0] + 0.5) * s - 0.5, hy + (p[1] + 0.5) * s - 0.5

    def pix(x, y):
        return tuple(int(c) for c in img[int(round(y)), int(round(x))])

    for j in (1, 2):
        p = (table[f"u{j}"][0], table[f"v{j}"][0])
        assert pix(*shown(p)) == STATE_COLOUR[int(table[f"state{j}"][0])]
        c = clicks[j - 1]
        if np.hypot(c[0] - p[0], c[1] - p[1]) * s >= 1.5:  # else the tracked mark covers the click's pixel
            assert pix(*shown(c)) == C["click"]
    r, z = 15, 4
    for k, crops in zip(sheet.frames, sheet.crops):
        for j in (1, 2):
            x, y, w, h = crops[j - 1]
            assert w == h == (2 * r + 1) * z
            p = np.array([table[f"u{j}"][k], table[f"v{j}"][k]])
            q = (p - (np.round(p) - r)) * z + (z - 1) / 2
            assert pix(x + q[0], y + q[1]) == STATE_COLOUR[int(table[f"state{j}"][k])], (k, j)


# ---- the demo scenarios -------------------------------------------------------------------------

@pytest.mark.parametrize("name, frames", [("paper-stationary", 24), ("paper-moving", 24), ("uav", 12)])
def test_demo_writes_contact_sheet_and_overlay(tmp_path, name, frames):
    s = cli.demo_scenario(name, str(tmp_path), frames=frames, seed=1, plots=False, overlay=True)
    d = tmp_path / name
    assert not (d / "contact.png").exists()  # --no-plots: CSV only, as documented
    table = plots.read_table(str(d / "frames.csv"))
    sc = relalt.sim.scenario(name, frames=frames, seed=1)
    _check_overlay_video(d / OVERLAY, table, s.frames, sc.timing.fps)

    s2 = cli.demo_scenario(name, str(tmp_path / "b"), frames=frames, seed=1, plots=True)
    sheet_png = cv2.imread(str(tmp_path / "b" / name / "contact.png"), cv2.IMREAD_COLOR)
    assert sheet_png is not None and s2.frames == s.frames
    # The CLI's sheet is relalt.plots.contact_sheet's from the same frames and the CSV.
    sim = relalt.sim.Simulator(sc)
    all_frames = [np.array(f.image) for f in sim]
    clicks = np.asarray(sim.truth(0).pixels)  # the demo's clicks: the exact target points
    sheet = plots.contact_sheet(all_frames, table, clicks=clicks)
    assert sheet.frames == plots.contact_indices(frames)
    np.testing.assert_array_equal(sheet_png, sheet.image)
    _check_sheet_marks(sheet, table, clicks)


def test_overlay_changes_no_number_in_frames_csv(tmp_path):
    cli.demo_scenario("paper-moving", str(tmp_path / "a"), frames=15, seed=3, plots=False)
    cli.demo_scenario("paper-moving", str(tmp_path / "b"), frames=15, seed=3, plots=False, overlay=True)
    a = (tmp_path / "a" / "paper-moving" / "frames.csv").read_bytes()
    b = (tmp_path / "b" / "paper-moving" / "frames.csv").read_bytes()
    assert a == b
    assert (tmp_path / "b" / "paper-moving" / OVERLAY).stat().st_size > 0


def test_demo_command_overlay_flag(tmp_path, capsys):
    rc = cli.main(["demo", "--scenario", "paper-stationary", "--frames", "6", "--out", str(tmp_path),
                   "--overlay", "--no-plots"])
    assert rc in (0, 1)
    assert "overlay" in capsys.readouterr().out
    frames, _ = _video_frames(tmp_path / "paper-stationary" / OVERLAY)
    assert len(frames) == 6


# ---- a real image folder: ViSP's cube/ ----------------------------------------------------------

def _dot_centres(img):
    """The cube face's white dots: small bright blobs on black (area 20-60 px, dark around)."""
    n, lab, stats, cent = cv2.connectedComponentsWithStats((img > 128).astype(np.uint8))
    dots = []
    for i in range(1, n):
        x, y, w, h, a = stats[i]
        if not (20 <= a <= 60 and w <= 9 and h <= 9):
            continue
        ring = img[max(y - 4, 0):y + h + 4, max(x - 4, 0):x + w + 4].astype(float)
        inside = lab[max(y - 4, 0):y + h + 4, max(x - 4, 0):x + w + 4] == i
        if ring[~inside].mean() < 80:
            dots.append(cent[i])
    return np.array(dots)


@pytest.fixture(scope="module")
def cube(tmp_path_factory):
    if not os.path.isdir(CUBE):
        pytest.fail(f"{CUBE} is missing: install Debian's visp-images-data")
    d = tmp_path_factory.mktemp("cube")
    files = sorted(f for f in os.listdir(CUBE) if f.endswith(".pgm"))
    first = cv2.imread(os.path.join(CUBE, files[0]), cv2.IMREAD_GRAYSCALE)
    dots = _dot_centres(first)
    assert len(dots) == 12, dots  # the face's 12 dots
    # Two dots far apart (a diagonal of the face), clicked at their nearest pixel.
    i, j = np.unravel_index(np.argmax(np.linalg.norm(dots[:, None] - dots[None], axis=2)), (12, 12))
    clicks = np.round(dots[[i, j]])
    fps = 25.0
    with open(d / "telemetry.csv", "w", newline="") as f:  # a fixed camera looking down, 1 m up
        w = csv.writer(f)
        w.writerow(["t", "roll", "pitch", "yaw", "north", "east", "down"])
        for k in range(len(files) + 2):
            w.writerow([k / fps - 0.04, 0, 0, 0, 0, 0, -1.0])
    (d / "camera.yml").write_text(
        "%YAML:1.0\n---\nimage_width: 384\nimage_height: 288\n"
        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
        "   data: [ 600., 0., 191.5, 0., 600., 143.5, 0., 0., 1. ]\n"
        "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n")
    return dict(dir=d, n=len(files), fps=fps, clicks=clicks, first=first)


def _cube_run(cube, out, *extra):
    c = cube["clicks"]
    argv = ["run", "--video", CUBE, "--telemetry", str(cube["dir"] / "telemetry.csv"),
            "--intrinsics", str(cube["dir"] / "camera.yml"), "--length", "0.05",
            "--points", ",".join(f"{x:g}" for x in c.ravel()), "--fps", str(cube["fps"]), "--out", str(out),
            *extra]
    return cli.main(argv)


def test_run_real_folder_writes_contact_sheet_by_default_and_overlay_on_request(cube, tmp_path, capsys):
    assert _cube_run(cube, tmp_path / "plain") == 0, capsys.readouterr().err
    assert (tmp_path / "plain" / "contact.png").stat().st_size > 0
    assert not (tmp_path / "plain" / OVERLAY).exists()
    assert _cube_run(cube, tmp_path / "ov", "--overlay") == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "contact.png" in out and OVERLAY in out

    # Writing the overlay changed nothing in frames.csv.
    assert (tmp_path / "plain" / "frames.csv").read_bytes() == (tmp_path / "ov" / "frames.csv").read_bytes()
    table = plots.read_table(str(tmp_path / "ov" / "frames.csv"))
    assert len(table["frame"]) == cube["n"]
    _check_overlay_video(tmp_path / "ov" / OVERLAY, table, cube["n"], cube["fps"])

    # The contact sheet is plots.contact_sheet's, marks where frames.csv says.
    src = relalt.FrameSource(CUBE)
    frames = [src.read() for _ in range(cube["n"])]
    sheet = plots.contact_sheet(frames, table, clicks=cube["clicks"])
    np.testing.assert_array_equal(cv2.imread(str(tmp_path / "ov" / "contact.png"), cv2.IMREAD_COLOR), sheet.image)
    _check_sheet_marks(sheet, table, cube["clicks"])
    assert len(sheet.frames) == plots.CONTACT_FRAMES and sheet.frames[-1] == cube["n"] - 1


def test_run_without_matplotlib_or_encoder_writes_what_it_can(cube, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(figures, "_plt", lambda: None)  # as if matplotlib were not installed (relalt.figures)
    monkeypatch.setattr(plots, "VIDEO_CODECS", ("ZZZZ",))  # a codec no build has
    assert _cube_run(cube, tmp_path, "--overlay") == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2, err  # one line for each thing it could not do
    assert "matplotlib is not installed" in err[0]
    assert err[1].startswith("relalt: no video encoder opened (tried ZZZZ)") and "PNG" in err[1]
    assert (tmp_path / "contact.png").stat().st_size > 0 and (tmp_path / "frames.csv").exists()
    assert not list(tmp_path.glob("*_view.png"))
    pngs = sorted((tmp_path / "overlay").glob("*.png"))
    assert len(pngs) == cube["n"]
    table = plots.read_table(str(tmp_path / "frames.csv"))
    last = cv2.imread(str(pngs[-1]), cv2.IMREAD_COLOR)  # lossless: the centre pixel exactly
    k = cube["n"] - 1
    for j in (1, 2):
        u, v = table[f"u{j}"][k], table[f"v{j}"][k]
        assert tuple(last[int(round(v)), int(round(u))]) == STATE_COLOUR[int(table[f"state{j}"][k])]


def test_overlay_stops_cleanly_when_the_frames_change_size(cube, tmp_path, capsys):
    d = tmp_path / "frames"
    d.mkdir()
    for k in range(6):
        cv2.imwrite(str(d / f"{k:03d}.png"), cv2.imread(os.path.join(CUBE, f"image.{k:04d}.pgm"), cv2.IMREAD_GRAYSCALE))
    cv2.imwrite(str(d / "006.png"), cv2.resize(cube["first"], (192, 144)))
    c = cube["clicks"]
    rc = cli.main(["run", "--video", str(d), "--telemetry", str(cube["dir"] / "telemetry.csv"),
                   "--intrinsics", str(cube["dir"] / "camera.yml"), "--length", "0.05",
                   "--points", ",".join(f"{x:g}" for x in c.ravel()), "--fps", "25", "--out", str(tmp_path / "o"),
                   "--overlay", "--no-plots"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "the overlay stops at frame 6" in err and err.count("\n") == 1
    assert len(_rows(tmp_path / "o" / "frames.csv")) == 7
    frames, _ = _video_frames(tmp_path / "o" / OVERLAY)
    assert len(frames) == 6  # what was written before is kept


# ---- relalt.plots from Python ---------------------------------------------------------------------

def test_plots_overlay_and_sheet_from_a_table(cube, tmp_path):
    assert _cube_run(cube, tmp_path / "run", "--no-plots") == 0
    table = plots.read_table(str(tmp_path / "run" / "frames.csv"))
    src = relalt.FrameSource(CUBE)
    frames = [src.read() for _ in range(cube["n"])]
    w = plots.write_overlay(frames, table, str(tmp_path / "nb"), fps=cube["fps"], clicks=cube["clicks"])
    assert w.output == "video" and w.codec == CODEC and w.frames == cube["n"]
    _check_overlay_video(w.path, table, cube["n"], cube["fps"])
    # A FrameKeeper that did not know the length keeps a spread of frames and the last one.
    keeper = plots.FrameKeeper(None, count=5)
    for k, f in enumerate(frames):
        keeper.offer(k, f)
    kept = sorted(keeper.frames)
    assert kept[0] == 0 and kept[-1] == cube["n"] - 1 and len(kept) <= 11
    sheet = plots.contact_sheet(keeper.frames, table, str(tmp_path / "s.png"), clicks=cube["clicks"], count=5)
    assert len(sheet.frames) == 5 and sheet.frames[0] == 0
    assert os.path.getsize(tmp_path / "s.png") > 0
    _check_sheet_marks(sheet, table, cube["clicks"])
    # The offset click → tracked is written in the legend and beside the points; check the number.
    d = np.hypot(table["u1"][0] - cube["clicks"][0][0], table["v1"][0] - cube["clicks"][0][1])
    assert d < 15  # the tracker refines within seed_radius (10 px) plus sub-pixel
    with pytest.raises(ValueError, match="clicks belong to frame 0"):
        plots.contact_sheet({5: frames[5]}, table, clicks=cube["clicks"])
    with pytest.raises(ValueError, match="missing column"):
        plots.contact_sheet(frames, {"frame": table["frame"]})


def test_status_text_of_a_pipeline_result():
    p = relalt.Pipeline(relalt.Intrinsics(500, 500, 320, 240), 1.0)
    r = p.start(0.0, _corners(), [[83, 84], [284, 183]])  # near two squares' corners; no telemetry pushed
    assert relalt.status_text(r) == "no_telemetry: stale_telemetry"
    img = plots.draw_result(_corners(), r)
    assert img.shape == (480, 640, 3)
    for j in range(2):
        u, v = r.points[j]
        assert tuple(img[int(round(v)), int(round(u))]) == C["tracking"]


def _corners():
    img = np.zeros((480, 640), np.uint8)
    img[80:120, 80:120] = 255
    img[180:220, 280:320] = 255
    return img
