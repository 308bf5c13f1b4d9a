"""`relalt run` never misleads: h on every frame of a flight without a valid position (and the
absolute columns empty, with the reason said), only this run's files in the output folder, the
calibration's image size checked, the absence of an estimate an exit status, statuses named,
the video's problems said in relalt's words, points numbered from 1 and every bad value named
as typed — and nothing written when a run fails before its first frame."""

import csv
import os

import re

import numpy as np
import pytest

import relalt
from relalt import cli

import logwriters as lw  # tests/python (pytest pythonpath)

pytest.importorskip("pyulog")
pytest.importorskip("pymavlink")
cv2 = pytest.importorskip("cv2")


GEO_ORIGIN = (47.3977419, 8.5455937, 488.0)  # PX4 SITL's home (pyulog's sample logs)


@pytest.fixture(scope="module")
def flight(tmp_path_factory, write_camera_yaml):
    d = tmp_path_factory.mktemp("misleads")
    sc = relalt.sim.scenario("paper-moving", frames=12, seed=2)
    s = relalt.sim.Simulator(sc)
    (d / "frames").mkdir()
    for fr in s:
        cv2.imwrite(str(d / "frames" / f"{fr.index:05d}.png"), fr.image)
    f = lw.as_float32(lw.flight(s))
    n = len(f.t_us)
    (d / "valid.ulg").write_bytes(lw.ulog_of(f))
    (d / "invalid.ulg").write_bytes(lw.ulog_of(f, invalid=np.ones(n, dtype=bool)))
    cap = f.capture_us / 1e6
    half = f.t < (cap[5] + cap[6]) / 2  # no position until between frames 5 and 6
    (d / "half.ulg").write_bytes(lw.ulog_of(f, invalid=half))
    # With the NED frame's geodetic origin (PX4's ref_lat/ref_lon/ref_alt, xy_global).
    w = lw.ULogWriter(start_us=int(f.t_us[0]) - 1000)
    w.topic("vehicle_local_position", [("uint64_t", "timestamp"), ("uint64_t", "timestamp_sample"), ("float", "x"),
                                       ("float", "y"), ("float", "z"), ("double", "ref_lat"), ("double", "ref_lon"),
                                       ("float", "ref_alt"), ("bool", "xy_valid"), ("bool", "z_valid"),
                                       ("bool", "xy_global"), ("bool", "z_global")])
    for i in range(n):
        ts = int(f.t_us[i])
        w.write("vehicle_attitude", ts, ts, f.quaternion[i], [0.0] * 4, 0)
        w.write("vehicle_local_position", ts, ts, *f.position[i], *GEO_ORIGIN, True, True, True, True)
    (d / "geo.ulg").write_bytes(w.bytes())
    write_camera_yaml(d / "camera.yml", sc.camera.intrinsics)
    px = s.truth(0).pixels
    return dict(dir=d, sc=sc, sim=s, flight=f, points=",".join(repr(float(x)) for x in px.ravel()))


def _argv(fl, out, telemetry="valid.ulg", plots=False, **over):
    d = fl["dir"]
    a = dict(video=str(d / "frames"), telemetry=str(d / telemetry), intrinsics=str(d / "camera.yml"),
             length=repr(fl["sc"].target.length), points=fl["points"], latency=repr(fl["sc"].timing.camera_latency),
             fps=repr(fl["sc"].timing.fps), t0=repr(fl["sim"].stamp(0) + lw.BOOT), out=str(out))
    a.update(over)
    argv = ["run"]
    for k, v in a.items():
        if v is not None:
            argv += [f"--{k.replace('_', '-')}", v]
    return argv + ([] if plots else ["--no-plots"])


def _rows(out):
    with open(out / "frames.csv") as f:
        return list(csv.DictReader(f))


def _cut_mjpeg_avi(flight, tmp_path):
    """The flight's frames as an MJPEG AVI written by cv2, cut at 60 % of its bytes (as a power-off
    leaves it: its header still announces every frame)."""
    path = tmp_path / "v.avi"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), flight["sc"].timing.fps, (640, 480), False)
    if not w.isOpened():
        pytest.skip("cv2 cannot write MJPG here")
    for fr in flight["sim"]:
        w.write(fr.image)
    w.release()
    data = path.read_bytes()
    path.write_bytes(data[:len(data) * 6 // 10])
    return path


def _cut_avi_unreadable_here(path, flight, tmp_path, capfd):
    """True (after checking what the user gets) where this build's OpenCV has no ffmpeg (the
    wheel): its own MJPEG reader needs the AVI's index, which a file cut short has lost, so the
    run must stop before its first frame with one line naming the file, and write nothing."""
    if "FFMPEG" in relalt._core.opencv_info()["video_readers"]:
        return False
    rc = cli.main(_argv(flight, tmp_path / "out", video=str(path), fps=None))
    _, err = capfd.readouterr()
    assert rc != 0 and err.strip().count("\n") == 0, err
    assert str(path) in err and "cut short or damaged" in err, err
    assert not (tmp_path / "out").exists()
    with pytest.raises(ValueError, match="cut short or damaged"):
        relalt.FrameSource(str(path))
    return True


def _col(rows, name):
    return np.array([float(r[name]) if r[name] else np.nan for r in rows])


@pytest.fixture(scope="module")
def valid_run(flight, tmp_path_factory):
    out = tmp_path_factory.mktemp("valid") / "out"
    assert cli.main(_argv(flight, out)) == 0
    return _rows(out)


# ---- h without a position -------------------------------------------------------------------------

def test_no_valid_position_still_gives_h_on_every_frame(flight, valid_run, tmp_path, capsys):
    """xy_valid false throughout (no GPS fix): h, sigma and the target relative to the camera on
    every frame, equal to the run with a position (h needs none); absolute columns empty; why said."""
    out = tmp_path / "out"
    assert cli.main(_argv(flight, out, "invalid.ulg")) == 0
    said = capsys.readouterr().out
    rows = _rows(out)
    h, h_ref = _col(rows, "altitude"), _col(valid_run, "altitude")
    assert np.all(np.isfinite(h)) and len(h) == len(flight["sim"])
    assert np.allclose(h, h_ref, rtol=1e-9, atol=0)
    assert np.allclose(_col(rows, "altitude_sigma"), _col(valid_run, "altitude_sigma"), rtol=1e-6)
    for c in ("north", "east", "down"):
        rel_ref = _col(valid_run, c) - _col(valid_run, f"camera_{c}")
        assert np.allclose(_col(rows, f"rel_{c}"), rel_ref, rtol=0, atol=1e-6)
        assert np.all(np.isnan(_col(rows, c))) and np.all(np.isnan(_col(rows, f"camera_{c}")))
    # The ground elevation is of a place: none without the horizontal position (the valid run has it).
    for c in ("ground_raw", "ground_elevation", "ground_sigma"):
        assert np.all(np.isnan(_col(rows, c))) and np.isfinite(_col(valid_run, c)).sum() >= 10
    # The velocity relative to the UAV: the target's minus the UAV's (the flight's truth).
    assert np.all(np.isfinite(_col(rows, "rel_v_north")[2:]))
    assert "0 of 12 frames with an estimate" in said and "xy_valid" in said


def test_position_valid_part_of_the_flight_is_used_where_valid(flight, valid_run, tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(_argv(flight, out, "half.ulg")) == 0
    rows = _rows(out)
    assert np.all(np.isfinite(_col(rows, "altitude")))
    north, ref = _col(rows, "north"), _col(valid_run, "north")
    have = np.isfinite(north)
    assert not have[:5].any() and have[7:].all()  # empty before the position is valid, there after
    assert np.allclose(north[have], ref[have], rtol=0, atol=1e-9)  # the same estimate where valid
    assert np.allclose(_col(rows, "camera_north")[have], _col(valid_run, "camera_north")[have], atol=1e-9)
    ground = _col(rows, "ground_raw")
    assert np.all(np.isnan(ground[:5])) and np.allclose(ground[have], _col(valid_run, "ground_raw")[have], atol=1e-9)
    assert "position valid in" in capsys.readouterr().out


def test_a_csv_without_position_columns(flight, valid_run, tmp_path, capsys):
    f = flight["flight"]
    p = tmp_path / "att.csv"
    with open(p, "w") as out:
        out.write("t,qw,qx,qy,qz\n")
        for i in range(len(f.t_us)):
            out.write(",".join(repr(float(x)) for x in [f.t_us[i] / 1e6, *f.quaternion[i]]) + "\n")
    assert cli.main(_argv(flight, tmp_path / "out", telemetry=str(p))) == 0
    rows = _rows(tmp_path / "out")
    assert np.allclose(_col(rows, "altitude"), _col(valid_run, "altitude"), rtol=1e-9)
    assert "has no north, east, down" in capsys.readouterr().out


# ---- the output folder ----------------------------------------------------------------------------

def test_a_rerun_leaves_only_its_own_files(flight, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    for stale in ("contact.png", "top_view.png", "frames.csv"):
        (out / stale).write_text("the previous run")
    assert cli.main(_argv(flight, out)) == 0
    assert sorted(os.listdir(out)) == ["frames.csv"]  # --no-plots: the old plots are gone
    assert "the previous run" not in (out / "frames.csv").read_text()
    assert "previous run" in capsys.readouterr().out
    assert [x for x in os.listdir(tmp_path) if x.startswith(".tmp")] == []


def test_a_folder_of_other_files_is_refused(flight, tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    assert cli.main(_argv(flight, out)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "notes.txt" in err and "not a relalt run" in err
    assert os.listdir(out) == ["notes.txt"]


@pytest.mark.parametrize("case, over, message", [
    ("out_is_a_file", {}, "is a file, not a folder"),
    ("fps_zero", {"fps": "0"}, "--fps 0: must be a positive finite number"),
    ("t0_nan", {"t0": "nan"}, "--t0 nan: must be a finite number"),
    ("same_points", {"points": "300,200,300,200"}, "--points 300,200,300,200: point 1 and point 2 are the same pixel"),
    ("negative_points", {"points": "-5,10,20,30"}, "--points -5,10,20,30: outside the 640x480 image"),
    ("bad_length", {"length": "-1"}, "--length -1: must be a positive finite number"),
    ("empty_video", {}, "an empty file"),
    ("text_video", {}, "not a video"),
    ("calibration_size", {}, "a calibration of 320x240 images, the video's are 640x480"),
])
def test_bad_input_is_one_line_naming_it_and_nothing_is_written(flight, tmp_path, capfd, case, over, message):
    out = tmp_path / "out"
    if case == "out_is_a_file":
        out.write_text("x")
    if case == "empty_video":
        (tmp_path / "v.mp4").write_bytes(b"")
        over = {"video": str(tmp_path / "v.mp4")}
    if case == "text_video":
        (tmp_path / "v.mp4").write_text("this is not a video\n" * 50)
        over = {"video": str(tmp_path / "v.mp4")}
    if case == "calibration_size":
        (tmp_path / "small.yml").write_text((flight["dir"] / "camera.yml").read_text()
                                            .replace("image_width: 640", "image_width: 320")
                                            .replace("image_height: 480", "image_height: 240"))
        over = {"intrinsics": str(tmp_path / "small.yml")}
    rc = cli.main(_argv(flight, out, **over))
    o, err = capfd.readouterr()  # capfd: what OpenCV prints from C counts too
    assert rc == 2
    assert err.startswith("relalt: error:") and message in err, err
    assert err.count("\n") == 1, err
    assert out.is_file() if case == "out_is_a_file" else not out.exists()
    assert [x for x in os.listdir(tmp_path) if x.startswith(".tmp")] == []


def test_a_video_whose_codec_has_no_decoder_is_said(flight, tmp_path, capfd):
    """An AVI whose FourCC no decoder knows (as a camera's own codec on a build without it):
    OpenCV's FFmpeg backend logs that it found no decoder; the run says that in its one line,
    OpenCV's own lines silenced, and writes nothing."""
    if "FFMPEG" not in relalt._core.opencv_info()["video_readers"]:
        pytest.skip("this OpenCV has no FFmpeg backend (its own MJPEG reader tells no codecs apart)")
    path = tmp_path / "v.avi"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), flight["sc"].timing.fps, (640, 480), False)
    if not w.isOpened():
        pytest.skip("cv2 cannot write MJPG here")
    for fr in flight["sim"]:
        w.write(fr.image)
    w.release()
    path.write_bytes(path.read_bytes().replace(b"MJPG", b"ZZZZ"))  # the stream header's and the format's FourCC
    rc = cli.main(_argv(flight, tmp_path / "out", video=str(path), fps=None))
    _, err = capfd.readouterr()
    assert rc == 2 and err.count("\n") == 1, err
    assert err.startswith(f"relalt: error: --video {path}: no decoder for its codec"), err
    assert not (tmp_path / "out").exists()


def test_scale_intrinsics_and_missing_distortion(flight, valid_run, tmp_path, capsys):
    """A calibration of the same camera at 320x240 (focal length and centre halved), scaled to
    the 640x480 video, gives the h of the 640x480 calibration; a YAML without distortion is said."""
    K = flight["sc"].camera.intrinsics
    (tmp_path / "small.yml").write_text(
        "%YAML:1.0\n---\nimage_width: 320\nimage_height: 240\n"
        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
        f"   data: [ {K.fx / 2!r}, 0., {(K.cx + 0.5) / 2 - 0.5!r}, 0., {K.fy / 2!r}, {(K.cy + 0.5) / 2 - 0.5!r}, 0., 0., 1. ]\n")
    assert cli.main(_argv(flight, tmp_path / "out", intrinsics=str(tmp_path / "small.yml")) + ["--scale-intrinsics"]) == 0
    err = capsys.readouterr().err
    assert "no distortion_coefficients" in err and "scaled by 2 x 2" in err
    assert np.allclose(_col(_rows(tmp_path / "out"), "altitude"), _col(valid_run, "altitude"), rtol=1e-9)


# ---- results and statuses -------------------------------------------------------------------------

def test_status_names_beside_the_numbers(valid_run):
    for r in valid_run:
        assert r["status_name"] == relalt.PipelineStatus(int(r["status"])).name


def test_no_estimate_on_any_frame_exits_3(flight, tmp_path, capsys):
    """The camera looking up (--mount 0,-90): every ray is above the horizon, no frame gets an
    estimate; the run says so and exits 3 (frames.csv holds each frame's status)."""
    out = tmp_path / "out"
    rc = cli.main(_argv(flight, out, mount="0,-90"))
    err = capsys.readouterr().err
    assert rc == cli.EXIT_NO_ESTIMATE == 3
    assert "no frame got an estimate" in err
    rows = _rows(out)
    assert {r["status_name"] for r in rows} == {"estimate_failed"}


def test_points_numbered_from_1_without_python_hints(flight, tmp_path, capsys):
    """Flat frames: neither point can be tracked; the refusal names them point 1 and point 2."""
    d = tmp_path / "flat"
    d.mkdir()
    for k in range(3):
        cv2.imwrite(str(d / f"{k:05d}.png"), np.full((480, 640), 128, np.uint8))
    rc = cli.main(_argv(flight, tmp_path / "out", video=str(d), points="100,100,300,300"))
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert "point 1 (u=100" in err and "point 2 (u=300" in err
    assert "point 0" not in err and "TrackerError" not in err
    assert not (tmp_path / "out").exists()


def test_two_corners_named_with_their_pixels_point_numbered_from_1(flight, tmp_path, capsys):
    """--refine corner at the end of a 6 px bar (two corners within reach): the refusal names
    point 2 and both corners' pixels, and says the option by its command-line name."""
    d = tmp_path / "bar"
    d.mkdir()
    img = np.full((480, 640), 30, np.uint8)
    img[80:170, 100:220] = 220
    img[200:206, 250:290] = 220
    img = cv2.GaussianBlur(img, (5, 5), 1.0)
    for k in range(3):
        cv2.imwrite(str(d / f"{k:05d}.png"), img)
    rc = cli.main(_argv(flight, tmp_path / "out", video=str(d), points="100.5,78.6,249.5,202.5") + ["--refine", "corner"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert "point 2 (u=249.5, v=202.5): refine='corner' found two corners" in err
    pix = [float(x) for x in re.findall(r"at \(u=([\d.]+), v=([\d.]+)\) and \(u=([\d.]+), v=([\d.]+)\)", err)[0]]
    assert sorted(round(v) for v in pix[1::2]) == [200, 205] and all(abs(u - 249.5) <= 0.5 for u in pix[0::2])
    assert "--refine none" in err and "refine='none'" not in err and "point 0" not in err
    assert not (tmp_path / "out").exists()


def test_a_video_that_ends_early_is_said(flight, tmp_path, capfd):
    s = flight["sim"]
    path = _cut_mjpeg_avi(flight, tmp_path)
    if _cut_avi_unreadable_here(path, flight, tmp_path, capfd):
        return
    announced = relalt.FrameSource(str(path)).count
    rc = cli.main(_argv(flight, tmp_path / "out", video=str(path), fps=None))
    _, err = capfd.readouterr()
    rows = _rows(tmp_path / "out")
    assert len(rows) < announced
    assert f"ended after {len(rows)} of the {announced} frames" in err
    assert rc in (0, 3)


def test_argparse_errors_are_one_line(flight, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["run", "--video", "v"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and err.startswith("relalt: error:")
    assert "usage:" not in err


# ---- latitude, longitude, GeoJSON -----------------------------------------------------------------

def test_target_latitude_longitude_and_geojson(flight, valid_run, tmp_path, capsys):
    """frames.csv's latitude/longitude are the NED estimate about the log's origin: checked against
    the ellipsoid's local radii (WGS 84; an independent first-order formula, exact to ~1e-9 deg over
    metres); target.geojson holds the same points, [lon, lat] as GeoJSON orders them."""
    import json
    import math
    out = tmp_path / "out"
    assert cli.main(_argv(flight, out, "geo.ulg") + ["--geojson"]) == 0
    rows = _rows(out)
    north, east = _col(rows, "north"), _col(rows, "east")
    assert np.allclose(north, _col(valid_run, "north"), atol=1e-9)
    a, e2 = 6378137.0, 6.69437999014e-3
    phi = math.radians(GEO_ORIGIN[0])
    m = a * (1 - e2) / (1 - e2 * math.sin(phi) ** 2) ** 1.5   # meridian radius
    nr = a / math.sqrt(1 - e2 * math.sin(phi) ** 2)          # prime vertical radius
    lat = GEO_ORIGIN[0] + np.degrees(north / m)
    lon = GEO_ORIGIN[1] + np.degrees(east / (nr * math.cos(phi)))
    assert np.allclose(_col(rows, "latitude"), lat, rtol=0, atol=1e-8)
    assert np.allclose(_col(rows, "longitude"), lon, rtol=0, atol=1e-8)
    assert np.allclose(_col(rows, "target_altitude"), GEO_ORIGIN[2] - _col(rows, "down"), atol=1e-3)
    g = json.loads((out / "target.geojson").read_text())
    pts = [x for x in g["features"] if x["geometry"]["type"] == "Point"]
    assert len(pts) == len(rows)
    assert np.allclose([p["geometry"]["coordinates"][:2] for p in pts], np.stack([lon, lat], 1), atol=1e-8)
    assert any(x["geometry"]["type"] == "LineString" for x in g["features"])


def test_geojson_without_an_origin_is_said(flight, tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(_argv(flight, out, "valid.ulg") + ["--geojson"]) == 0
    err = capsys.readouterr().err
    assert "--geojson: no target track" in err and "no geodetic origin" in err
    assert not (out / "target.geojson").exists()
    assert "latitude" not in _rows(out)[0]


# ---- telemetry --info -----------------------------------------------------------------------------

def test_telemetry_info_lists_the_log_and_what_is_used(flight, capsys):
    pyulog = pytest.importorskip("pyulog")
    path = str(flight["dir"] / "half.ulg")
    assert cli.main(["telemetry", path, "--info"]) == 0
    said = capsys.readouterr().out
    u = pyulog.ULog(path)
    for d in u.data_list:  # every topic with pyulog's count
        line = [x for x in said.splitlines() if x.strip().startswith(d.name + " ")]
        assert line and int(line[0].split()[1]) == len(d.data["timestamp"])
    assert "relalt would use:" in said and "attitude: vehicle_attitude.q" in said
    assert "position valid in" in said


def test_a_run_on_a_real_px4_log_without_gps_gives_h_on_every_frame(flight, tmp_path, capsys):
    """PX4's own ULog of a bench flight on an FMUv4-Pro (no GPS fix: xy_valid false throughout),
    the simulated frames placed 1 s into it: h on every frame, the absolute columns empty and
    the reason said."""
    import lzma
    src = os.path.join(os.path.dirname(__file__), "..", "data", "logs", "sample_appended_multiple.ulg.xz")
    log = tmp_path / "real.ulg"
    with lzma.open(src) as f:
        log.write_bytes(f.read())
    out = tmp_path / "out"
    assert cli.main(_argv(flight, out, str(log), t0="14.0")) == 0
    said = capsys.readouterr().out
    rows = _rows(out)
    assert len(rows) == len(flight["sim"])
    assert np.all(np.isfinite(_col(rows, "altitude"))) and np.all(np.isfinite(_col(rows, "rel_north")))
    assert np.all(np.isnan(_col(rows, "north")))
    assert "xy_valid/z_valid false in 95 of 95 samples" in said


def test_a_header_that_overstates_the_frames_does_not_refuse_a_trigger_run(flight, tmp_path, capfd):
    """A cut MJPEG file whose header still announces all 12 frames, with exactly as many capture
    messages left (from --first-trigger on) as it really holds: the run goes through, says the
    header overstates, and gives every frame its trigger's time."""
    s = flight["sim"]
    path = _cut_mjpeg_avi(flight, tmp_path)
    if _cut_avi_unreadable_here(path, flight, tmp_path, capfd):
        return
    src = relalt.FrameSource(str(path))
    announced, held = src.count, 0
    while src.read() is not None:
        held += 1
    assert held < announced == len(s)
    first = len(s) - held  # the triggers left from there on: exactly the frames the file holds
    rc = cli.main(_argv(flight, tmp_path / "out", video=str(path), fps=None, t0=None, frame_times="trigger",
                        first_trigger=str(first)))
    _, err = capfd.readouterr()
    assert rc == 0, err
    assert f"announces {announced} frames" in err
    rows = _rows(tmp_path / "out")
    tel = relalt.logs.read(str(flight["dir"] / "valid.ulg"))
    assert len(rows) == held
    assert np.allclose(_col(rows, "time"), tel.triggers[first:first + held], rtol=0, atol=1e-6)
