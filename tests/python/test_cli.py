"""`relalt demo` per scenario at reduced length (fixed seed), pinning the targets; `relalt run`
end to end on an image folder / video + telemetry CSV + calibration YAML written from relalt.sim."""

import csv
import math
import os

import numpy as np
import pytest

import relalt
from relalt import cli


def _demo(name, tmp_path, frames):
    s = cli.demo_scenario(name, str(tmp_path), frames=frames, seed=1, plots=False)
    assert os.path.isfile(tmp_path / name / "frames.csv")
    return s


def test_cli_demo_runs(capsys, tmp_path):
    from relalt.cli import main

    assert main(["demo", "--scenario", "paper-stationary", "--frames", "10", "--no-plots",
                 "--out", str(tmp_path)]) == 0
    assert "altitude error max" in capsys.readouterr().out


def test_demo_paper_stationary(tmp_path):
    s = _demo("paper-stationary", tmp_path, 120)
    assert s.estimated == s.frames
    assert s.get("altitude error max").value <= 2.0
    assert s.get("error of the mean position").value <= 3.0  # mm
    assert s.passed


def test_demo_paper_moving(tmp_path):
    s = _demo("paper-moving", tmp_path, 150)
    assert s.estimated == s.frames
    assert s.get("position error max |x|,|y| filtered").value <= 15.0  # mm, every frame
    assert s.get("velocity RMS filtered / raw").value <= 0.2
    assert s.passed


def test_demo_uav(tmp_path):
    s = _demo("uav", tmp_path, 90)
    assert "aero1.jpg" in s.note and s.note in cli.format_summary(s)  # the real ground photo
    assert s.estimated >= s.frames - 1
    assert s.get("altitude error max").value <= 2.0
    assert s.get("ground elevation error max (after 1 s)").value <= 1.0
    assert s.passed


def test_demo_command_writes_csv_plots_and_summary(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    rc = cli.main(["demo", "--scenario", "paper-moving", "--frames", "20", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "velocity RMS filtered" in out and "altitude error max" in out
    d = tmp_path / "paper-moving"
    for f in ("frames.csv", "top_view.png", "altitude.png", "velocity.png", "summary.txt"):
        assert (d / f).stat().st_size > 0, f
    with open(d / "frames.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 20
    assert set(cli.COLUMNS + cli.TRUTH_COLUMNS) <= set(rows[0])
    assert rc in (0, 1)


# ---- relalt run ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def flight(tmp_path_factory, write_camera_yaml):
    cv2 = pytest.importorskip("cv2")
    d = tmp_path_factory.mktemp("flight")
    sc = relalt.sim.scenario("paper-moving", frames=25, seed=2)
    s = relalt.sim.Simulator(sc)
    (d / "frames").mkdir()
    for f in s:
        cv2.imwrite(str(d / "frames" / f"{f.index:05d}.png"), f.image)
    tel = s.telemetry_table()
    with open(d / "telemetry.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "roll", "pitch", "yaw", "azimuth", "elevation", "north", "east", "down", "altitude"])
        for i in range(len(tel)):
            w.writerow([repr(float(tel.stamp[i])), *map(repr, map(float, tel.euler[i])),
                        repr(float(tel.gimbal_azimuth[i])), repr(float(tel.gimbal_elevation[i])),
                        *map(repr, map(float, tel.camera_ned[i])), repr(float(tel.camera_altitude[i]))])
    write_camera_yaml(d / "camera.yml", sc.camera.intrinsics)
    px = s.truth(0).pixels  # a careful user's sub-pixel click on the two points
    return dict(dir=d, sc=sc, sim=s, points=",".join(repr(float(x)) for x in px.ravel()))


def _run_args(fl, **over):
    d = fl["dir"]
    a = dict(video=str(d / "frames"), telemetry=str(d / "telemetry.csv"), intrinsics=str(d / "camera.yml"),
             length=str(fl["sc"].target.length), points=fl["points"], latency=str(fl["sc"].timing.camera_latency),
             fps=str(fl["sc"].timing.fps), t0=repr(fl["sim"].stamp(0)), out=str(d / "out"))
    a.update(over)
    argv = ["run"]
    for k, v in a.items():
        if v is not None:
            argv += [f"--{k.replace('_', '-')}", v]
    return argv + ["--no-plots"]


def test_run_image_folder_end_to_end(flight, capsys):
    rc = cli.main(_run_args(flight))
    assert rc == 0, capsys.readouterr().err
    with open(flight["dir"] / "out" / "frames.csv") as f:
        rows = list(csv.DictReader(f))
    s = flight["sim"]
    assert len(rows) == len(s)
    tt = s.truths()
    h = np.array([float(r["altitude"]) for r in rows])
    assert np.all(np.abs(h - tt.altitude) / tt.altitude < 0.02)
    assert "with an estimate" in capsys.readouterr().out


def test_run_video_end_to_end(flight, tmp_path, capsys):
    cv2 = pytest.importorskip("cv2")
    s = flight["sim"]
    path = tmp_path / "flight.avi"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), flight["sc"].timing.fps, (640, 480), False)
    if not w.isOpened():
        pytest.skip("cv2 cannot write MJPG here")
    for f in s:
        w.write(f.image)
    w.release()
    src = relalt.FrameSource(str(path))
    assert src.count == len(s) and not src.is_folder
    rc = cli.main(_run_args(flight, video=str(path), fps=None, out=str(tmp_path / "out")))
    assert rc == 0, capsys.readouterr().err
    with open(tmp_path / "out" / "frames.csv") as f:
        rows = list(csv.DictReader(f))
    h = np.array([float(r["altitude"]) if r["altitude"] else np.nan for r in rows])
    tt = s.truths()
    assert np.nanmax(np.abs(h - tt.altitude) / tt.altitude) < 0.03  # JPEG-compressed frames


def test_read_intrinsics(flight, tmp_path):
    K = relalt.read_intrinsics(str(flight["dir"] / "camera.yml"))
    assert K.fx == pytest.approx(flight["sc"].camera.intrinsics.fx)
    bad = tmp_path / "bad.yml"
    bad.write_text("%YAML:1.0\n---\nfoo: 1\n")
    with pytest.raises(ValueError, match="camera_matrix"):
        relalt.read_intrinsics(str(bad))


@pytest.mark.parametrize("case, message", [
    ("missing_video", "not found"),
    ("missing_telemetry", "--telemetry"),
    ("missing_yaml", "--intrinsics"),
    ("bad_column", "north, east, down come together: only east, down"),
    ("bad_value", "is not a number"),
    ("no_overlap", "do not overlap"),
    ("bad_points", "--points"),
])
def test_run_errors_are_one_line(flight, tmp_path, capsys, case, message):
    d = flight["dir"]
    over = {}
    if case == "missing_video":
        over["video"] = str(tmp_path / "nope.mp4")
    elif case == "missing_telemetry":
        over["telemetry"] = str(tmp_path / "nope.csv")
    elif case == "missing_yaml":
        over["intrinsics"] = str(tmp_path / "nope.yml")
    elif case in ("bad_column", "bad_value"):
        text = (d / "telemetry.csv").read_text().splitlines()
        if case == "bad_column":
            text[0] = text[0].replace("north", "nort")
        else:
            text[3] = text[3].replace(",", ",abc,", 1)
        bad = tmp_path / "tel.csv"
        bad.write_text("\n".join(text) + "\n")
        over["telemetry"] = str(bad)
    elif case == "no_overlap":
        over["t0"] = "1000"
    elif case == "bad_points":
        over["points"] = "1,2,3"
    rc = cli.main(_run_args(flight, **over))
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("relalt: error:") and message in err
    assert err.count("\n") == 1
