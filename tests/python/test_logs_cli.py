"""`relalt run --telemetry LOG` and `relalt telemetry` on a simulated flight (exact truth) with
its logs written here (tests/python/logwriters.py): a ULog replays exactly as the CSV of the
same numbers, a DataFlash log with --frame-times trigger as accurately; a gap and a log that
starts after the video give per-frame statuses; bad input is one line, exit 2, nothing written."""

import csv
import math
import os
import sys

import numpy as np
import pytest

import relalt
from relalt import cli
from relalt.logs import common as C

import logwriters as lw  # tests/python (pytest pythonpath)

pytest.importorskip("pyulog")
pytest.importorskip("pymavlink")


OK = int(relalt.PipelineStatus.ok)
NO_TELEMETRY = int(relalt.PipelineStatus.no_telemetry)


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    cv2 = pytest.importorskip("cv2")
    d = tmp_path_factory.mktemp("logflight")
    sc = relalt.sim.scenario("paper-moving", frames=12, seed=2)
    s = relalt.sim.Simulator(sc)
    (d / "frames").mkdir()
    for fr in s:
        cv2.imwrite(str(d / "frames" / f"{fr.index:05d}.png"), fr.image)
    f = lw.flight(s)
    f32 = lw.as_float32(f)
    lw.write_telemetry_csv(d / "telemetry.csv", f32, gimbal=False)  # the ULog's numbers, nadir mount
    (d / "flight.ulg").write_bytes(lw.ulog_of(f32))
    # A test shot 2 s before the video: the log's trigger 0; the video's frame 0 is trigger 1.
    shot = lw.Flight(f.t_us, f.quaternion, f.euler, f.azimuth, f.elevation, f.position, f.altitude,
                     np.concatenate([[f.capture_us[0] - 2_000_000], f.capture_us]))
    (d / "flight.bin").write_bytes(lw.dataflash_of(shot)[0])
    # The log starts after frame 1 was captured and has a 0.6 s hole around frames 5..9.
    t = f.t_us / 1e6
    cap = f.capture_us / 1e6
    hole = ((t > cap[5] - 0.07) & (t < cap[9] + 0.07)) | (t < cap[1] + 0.02)
    (d / "gappy.ulg").write_bytes(lw.ulog_of(f32, skip=hole))
    with open(d / "camera.yml", "w") as out:
        K = sc.camera.intrinsics
        out.write("%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                  "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                  f"   data: [ {K.fx!r}, 0., {K.cx!r}, 0., {K.fy!r}, {K.cy!r}, 0., 0., 1. ]\n"
                  "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                  "   data: [ 0., 0., 0., 0., 0. ]\n")
    px = s.truth(0).pixels
    return dict(dir=d, sc=sc, sim=s, flight=f, points=",".join(repr(float(x)) for x in px.ravel()))


def _argv(fl, out, telemetry, **over):
    """relalt run's arguments for the flight with `telemetry` (a file in its folder, or a path)."""
    d = fl["dir"]
    a = dict(video=str(d / "frames"), telemetry=str(d / telemetry), intrinsics=str(d / "camera.yml"),
             length=repr(fl["sc"].target.length), points=fl["points"], latency=repr(fl["sc"].timing.camera_latency),
             fps=repr(fl["sc"].timing.fps), t0=repr(fl["sim"].stamp(0) + lw.BOOT), out=str(out))
    a.update(over)
    argv = ["run"]
    for k, v in a.items():
        if v is not None:
            argv += [f"--{k.replace('_', '-')}", v]
    return argv + ["--no-plots"]


def _rows(out):
    with open(out / "frames.csv") as f:
        return list(csv.DictReader(f))


def _col(rows, name):
    return np.array([float(r[name]) if r[name] else np.nan for r in rows])


@pytest.fixture(scope="module")
def csv_run(flight, tmp_path_factory):
    out = tmp_path_factory.mktemp("csvrun")
    assert cli.main(_argv(flight, out, "telemetry.csv")) == 0
    return _rows(out)


def test_a_ulog_replays_as_its_csv(flight, csv_run, tmp_path, capsys):
    rc = cli.main(_argv(flight, tmp_path, "flight.ulg"))
    out = capsys.readouterr().out
    assert rc == 0
    rows = _rows(tmp_path)
    assert rows == csv_run  # every column of every frame, as written
    tt = flight["sim"].truths()
    h = _col(rows, "altitude")
    assert np.all(np.abs(h - tt.altitude) / tt.altitude < 0.02)
    assert "telemetry: flight.ulg (ulog): 165 samples" in out


def test_a_dataflash_log_with_trigger_times(flight, csv_run, tmp_path, capsys):
    rc = cli.main(_argv(flight, tmp_path, "flight.bin", frame_times="trigger", first_trigger="1", latency="0",
                        fps=None, t0=None))
    assert rc == 0, capsys.readouterr().err
    rows = _rows(tmp_path)
    s, tt = flight["sim"], flight["sim"].truths()
    # Frame k's capture time is its trigger's: the simulator's capture time (with its 4 ms jitter).
    cap = _col(rows, "capture_time")
    assert np.allclose(cap, [s.capture_time(k) + lw.BOOT for k in range(len(s))], rtol=0, atol=1e-6)
    assert np.all(_col(rows, "status") == OK)
    err = np.abs(_col(rows, "altitude") - tt.altitude) / tt.altitude
    err_csv = np.abs(_col(csv_run, "altitude") - tt.altitude) / tt.altitude
    assert err.max() < 0.02
    assert err.max() <= err_csv.max() + 1e-3  # centidegree attitude; exact capture times instead of k/fps


def test_a_gap_and_a_late_log_give_per_frame_statuses(flight, tmp_path, capsys):
    rc = cli.main(_argv(flight, tmp_path, "gappy.ulg"))
    err = capsys.readouterr().err
    assert rc == 0
    st = _col(_rows(tmp_path), "status").astype(int)
    assert st[:2].tolist() == [NO_TELEMETRY] * 2  # captured before the log starts
    assert st[5:10].tolist() == [NO_TELEMETRY] * 5  # in the gap
    assert np.all(st[[2, 3, 10, 11]] == OK)
    assert "1 gap(s) longer than 0.5 s" in err and "2 frame(s) captured before the telemetry starts" in err


def test_telemetry_export_is_what_run_reads(flight, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    d = flight["dir"]
    out = tmp_path / "tel.csv"
    rc = cli.main(["telemetry", str(d / "flight.bin"), "-o", str(out), "--triggers", str(tmp_path / "trig.csv"),
                   "--plot"])
    text = capsys.readouterr().out
    assert rc == 0
    tel = relalt.logs.read(str(d / "flight.bin"))
    back = cli.read_telemetry_csv(str(out))
    assert np.array_equal(back["t"], tel.t)
    assert np.allclose(C.dcm_from_quat(back["quaternion"]), C.dcm_from_quat(tel.quaternion), rtol=0, atol=1e-15)
    assert np.array_equal(back["down"], tel.position_ned[:, 2]) and np.array_equal(back["altitude"], tel.altitude)
    with open(tmp_path / "trig.csv") as f:
        trig = [float(r["t"]) for r in csv.DictReader(f)]
    assert trig == tel.triggers.tolist() and len(trig) == 13
    assert (tmp_path / "tel.png").stat().st_size > 10_000
    assert "flight.bin (dataflash): 165 samples" in text and "capture times: CAM (13)" in text
    rc = cli.main(["telemetry", str(d / "flight.ulg"), "-o", str(tmp_path / "e.csv"), "--euler"])
    assert rc == 0
    with open(tmp_path / "e.csv") as f:
        assert f.readline().startswith("t,roll,pitch,yaw,azimuth,elevation,north,east,down")


def _bad(flight, tmp_path, name, data):
    p = tmp_path / name
    p.write_bytes(data)
    return str(p)


@pytest.mark.parametrize("case, message", [
    ("cut_before_attitude", "no attitude"),
    ("unknown_extension", "unknown telemetry file extension '.log'"),
    ("no_attitude", "no attitude: the log has no ATT message"),
    ("fewer_triggers", "12 frames but 10 trigger(s) from --first-trigger 3 on (13 in flight.bin)"),
    ("csv_triggers", "--frame-times trigger needs a flight log"),
    ("no_triggers", "no camera capture/trigger messages"),
    ("missing_extra", "relalt[logs]"),
])
def test_run_bad_input_is_one_line(flight, tmp_path, capsys, monkeypatch, case, message):
    d = flight["dir"]
    over = {}
    data = (d / "flight.bin").read_bytes()
    if case == "cut_before_attitude":  # only the formats are left: nothing usable
        over["telemetry"] = _bad(flight, tmp_path, "f.bin", data[:180])  # FMT of FMT and of ATT, 2 bytes of ATT
    elif case == "unknown_extension":
        over["telemetry"] = _bad(flight, tmp_path, "f.log", data)
    elif case == "no_attitude":
        w = lw.DataFlashWriter()
        for i in range(20):
            w.write("XKF1", 100_000_000 + 10_000 * i, 0, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.3, 0, 0, 0, 0)
        over["telemetry"] = _bad(flight, tmp_path, "f.bin", w.bytes())
    elif case == "fewer_triggers":
        over.update(telemetry=str(d / "flight.bin"), frame_times="trigger", first_trigger="3")
    elif case == "csv_triggers":
        over.update(telemetry=str(d / "telemetry.csv"), frame_times="trigger")
    elif case == "no_triggers":
        f = lw.as_float32(flight["flight"])
        f.capture_us = f.capture_us[:0]
        over.update(telemetry=_bad(flight, tmp_path, "f.ulg", lw.ulog_of(f)), frame_times="trigger")
    elif case == "missing_extra":  # (a .bin needs neither: relalt reads DataFlash itself)
        monkeypatch.setitem(sys.modules, "pyulog", None)
        over["telemetry"] = str(d / "flight.ulg")
    out = tmp_path / "out"
    rc = cli.main(_argv(flight, out, over.pop("telemetry", "flight.bin"), **over))
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("relalt: error:") and message in err, err
    assert err.count("\n") == 1
    assert not out.exists()  # nothing written


@pytest.mark.parametrize("case, message", [
    ("cut_before_attitude", "f.ulg"), ("unknown_format", "unknown telemetry file extension"), ("bad_mount", "--mount (azimuth,elevation [deg]) must be 2"),
    ("log_is_a_folder", "a folder, not a telemetry file"), ("out_is_a_folder", "a folder, not a CSV file"),
    ("ulog_as_tlog", "f.tlog: not a tlog")])
def test_telemetry_bad_input_writes_nothing(flight, tmp_path, capsys, case, message):
    d = flight["dir"]
    log = str(d / "flight.ulg")
    extra = []
    if case == "log_is_a_folder":
        log = str(tmp_path / "dir.ulg")
        os.mkdir(log)
    elif case == "out_is_a_folder":
        os.mkdir(tmp_path / "tel.csv")
    elif case == "ulog_as_tlog":
        log = _bad(flight, tmp_path, "f.tlog", (d / "flight.ulg").read_bytes())
    elif case == "cut_before_attitude":
        log = _bad(flight, tmp_path, "f.ulg", (d / "flight.ulg").read_bytes()[:200])
    elif case == "unknown_format":
        log = _bad(flight, tmp_path, "f.dat", b"x")
    else:
        extra = ["--mount", "0"]
    rc = cli.main(["telemetry", log, "-o", str(tmp_path / "tel.csv"), "--plot"] + extra)
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("relalt: error:") and err.count("\n") == 1
    assert message in err and "Errno" not in err, err
    assert (tmp_path / "tel.csv").is_dir() if case == "out_is_a_folder" else not (tmp_path / "tel.csv").exists()
    assert not (tmp_path / "tel.png").exists()


def test_first_trigger_before_the_log(flight):
    """Negative --first-trigger: the video started before the first logged trigger; those frames
    have stamps before the telemetry (no_telemetry), in order, and no time in the output."""
    from relalt import cli_telemetry
    tel = relalt.logs.read(str(flight["dir"] / "flight.ulg"))
    args = cli.build_parser().parse_args(["run", "--video", "v", "--telemetry", "t", "--intrinsics", "i",
                                          "--length", "1", "--points", "1,2,3,4", "--frame-times", "trigger",
                                          "--first-trigger", "-2"])
    times = cli_telemetry.frame_times(args, tel, 12, None)
    stamps = [times.stamp(k) for k in range(12)]
    assert times.untimed == 2 and np.all(np.diff(stamps) > 0)
    assert stamps[0] < stamps[1] < tel.t[0] and stamps[2:] == tel.triggers[:10].tolist()
    assert times.fps == pytest.approx(1 / np.median(np.diff(tel.triggers)))


@pytest.fixture(scope="module")
def gimbal_flight(tmp_path_factory):
    """A UAV whose gimbal tracks a car (azimuth and elevation varying), logged by ArduPilot with
    its mount messages (MNT, two mounts, the camera's the first) and the camera's CAM."""
    cv2 = pytest.importorskip("cv2")
    d = tmp_path_factory.mktemp("gimbalflight")
    sc = relalt.sim.scenario("uav", frames=12, seed=3)
    sc.trajectory.yaw = 1.0
    s = relalt.sim.Simulator(sc)
    (d / "frames").mkdir()
    for fr in s:
        cv2.imwrite(str(d / "frames" / f"{fr.index:05d}.png"), fr.image)
        h, w = fr.image.shape[:2]
    f = lw.flight(s)
    data, held = lw.dataflash_mounts(f, "D", second="forward", mount_types=(6, 1))
    (d / "flight.bin").write_bytes(data)
    with open(d / "camera.yml", "w") as out:
        K = sc.camera.intrinsics
        out.write(f"%YAML:1.0\n---\nimage_width: {w}\nimage_height: {h}\n"
                  "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                  f"   data: [ {K.fx!r}, 0., {K.cx!r}, 0., {K.fy!r}, {K.cy!r}, 0., 0., 1. ]\n"
                  "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                  "   data: [ 0., 0., 0., 0., 0. ]\n")
    px = s.truth(0).pixels
    return dict(dir=d, sc=sc, sim=s, flight=f, points=",".join(repr(float(x)) for x in px.ravel()))


def test_a_run_through_an_ardupilot_log_uses_its_gimbal(gimbal_flight, tmp_path, capsys):
    """relalt run on the DataFlash log: the camera's attitude from MNT (the first mount), so h
    is right on every frame; the same run ignoring the gimbal (--gimbal fixed: a nadir camera)
    is not, which shows the gimbal was used."""
    fl = gimbal_flight
    args = dict(frame_times="trigger", latency="0", fps=None, t0=None)
    rc = cli.main(_argv(fl, tmp_path / "mnt", "flight.bin", **args))
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "gimbal: MNT.Roll/Pitch/YawE" in out.out + out.err
    tt = fl["sim"].truths()
    rows = _rows(tmp_path / "mnt")
    assert np.all(_col(rows, "status") == OK)
    err = np.abs(_col(rows, "altitude") - tt.altitude) / tt.altitude
    assert err.max() < 0.02, err
    rc = cli.main(_argv(fl, tmp_path / "fixed", "flight.bin", gimbal="fixed", **args))
    capsys.readouterr()
    assert rc == 0
    assert np.all(np.abs(_col(_rows(tmp_path / "fixed"), "altitude") - tt.altitude) / tt.altitude > 0.05)
