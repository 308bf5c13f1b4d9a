"""relalt run --marker (no clicks: the marker is found, tracked, re-detected) and relalt demo's marker
run, on a simulated flight with an AprilTag target and exact truth."""

import csv

import numpy as np
import pytest

import relalt
from relalt import cli


@pytest.fixture(scope="module")
def marker_flight(tmp_path_factory, write_camera_yaml):
    cv2 = pytest.importorskip("cv2")
    d = tmp_path_factory.mktemp("marker_flight")
    sc = relalt.sim.with_marker(relalt.sim.scenario("paper-moving", frames=20, seed=2), "apriltag_36h11", id=3)
    s = relalt.sim.Simulator(sc)
    (d / "frames").mkdir()
    for f in s:
        cv2.imwrite(str(d / "frames" / f"{f.index:05d}.png"), f.image)
    tel = s.telemetry_table()
    with open(d / "telemetry.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "qw", "qx", "qy", "qz", "azimuth", "elevation", "north", "east", "down", "altitude"])
        for i in range(len(tel)):
            w.writerow([repr(float(tel.stamp[i])), *map(repr, map(float, tel.q_vb[i])),
                        repr(float(tel.gimbal_azimuth[i])), repr(float(tel.gimbal_elevation[i])),
                        *map(repr, map(float, tel.camera_ned[i])), repr(float(tel.camera_altitude[i]))])
    write_camera_yaml(d / "camera.yml", sc.camera.intrinsics)
    return dict(dir=d, sc=sc, sim=s)


def _args(fl, marker, **over):
    d = fl["dir"]
    a = dict(video=str(d / "frames"), telemetry=str(d / "telemetry.csv"), intrinsics=str(d / "camera.yml"),
             marker=marker, latency=str(fl["sc"].timing.camera_latency), fps=str(fl["sc"].timing.fps),
             t0=repr(fl["sim"].stamp(0)), out=str(d / "out"), redetect_every="5")
    a.update(over)
    argv = ["run"]
    for k, v in a.items():
        if v is not None:
            argv += [f"--{k.replace('_', '-')}", v]
    return argv + ["--no-plots"]


def test_run_marker_without_clicks(marker_flight, capsys):
    side = marker_flight["sc"].target.length
    rc = cli.main(_args(marker_flight, f"apriltag_36h11:3:{side!r}"))
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "marker apriltag_36h11:3" in out.out and "found first in frame 0" in out.out
    with open(marker_flight["dir"] / "out" / "frames.csv") as f:
        rows = list(csv.DictReader(f))
    tt = marker_flight["sim"].truths()
    assert len(rows) == len(tt.altitude)
    h = np.array([float(r["altitude"]) if r["altitude"] else np.nan for r in rows])
    est = np.isfinite(h)
    assert est.sum() >= 17
    assert np.nanmax(np.abs(h - tt.altitude) / tt.altitude) < 0.02
    detected = [int(r["detected"]) for r in rows]
    assert detected[0] == 1 and detected[5] == 1 and sum(detected) >= 4  # the start, then every 5 frames
    p = np.array([float(r["p_value"]) for r in rows])[est]
    assert np.all((p >= 1e-3) & (p <= 1))  # the gate let only consistent frames through


def test_run_marker_absent_is_an_error_and_writes_nothing(marker_flight, tmp_path, capsys):
    out = tmp_path / "out"
    rc = cli.main(_args(marker_flight, "apriltag_36h11:4:0.125", out=str(out)))  # the flight shows id 3
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "marker apriltag_36h11:4 was not found in any of the 20 frames" in err[0]
    assert not (out / "frames.csv").exists()


@pytest.mark.parametrize("over, message", [
    (dict(marker="apriltag_36h11:3"), "--marker must be DICT:ID:SIDE"),
    (dict(marker="nonsense:3:0.1"), "--marker: unknown dictionary 'nonsense'"),
    (dict(marker="apriltag_36h11:x:0.1"), "ID must be an integer"),
    (dict(marker="apriltag_36h11:587:0.1"), "id 587 is not in apriltag_36h11 (0..586)"),
    (dict(marker="apriltag_36h11:3:-1"), "SIDE must be > 0"),
    (dict(marker="apriltag_36h11:3:0.1", points="1,2,3,4"), "give it without --points and --length"),
    (dict(marker=None), "give --points and --length"),
])
def test_run_marker_errors_are_one_line(marker_flight, tmp_path, capsys, over, message):
    over.setdefault("out", str(tmp_path / "out"))
    marker = over.pop("marker")
    rc = cli.main(_args(marker_flight, marker, **over))
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_demo_marker_run_beside_the_two_point_run(tmp_path, capsys):
    rc = cli.main(["demo", "--scenario", "paper-moving-marker", "--frames", "30", "--no-plots", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "paper-moving-marker: 30 frames" in out
    with open(tmp_path / "paper-moving-marker" / "frames.csv") as f:
        rows = list(csv.DictReader(f))
    e = [abs(float(r["altitude"]) / float(r["true_altitude"]) - 1) for r in rows if r["altitude"]]
    # Tracked marker corners drift within a few frames (the chi-square gate then drops the frame and
    # the next one re-detects): ~85 % of the frames have an estimate.
    assert len(e) >= 24 and max(e) < 0.02
    assert int(rows[0]["detected"]) == 1
    assert cli.DEMO_SCENARIOS[-1] == "paper-moving-marker"  # the default demo shows it
