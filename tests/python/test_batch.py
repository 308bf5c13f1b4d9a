"""`relalt batch` (relalt.batch) on a LocalCluster on loopback: six simulated flights (video,
telemetry, calibration written by relalt.batch_sim) give, with 1 and 2 workers, what `relalt run`
gives for each, byte for byte; a worker killed mid-flight loses and duplicates nothing; a rerun
computes only what is missing or changed; bad rows are one error each; exit statuses 0, 1, 2."""

import csv
import os
import shutil
import signal
import threading
import time

import distributed  # the test extra has it: a missing Dask is a failure, not a skip
import pytest

from relalt import batch, batch_sim, cli
from relalt.batch_task import DONE, TMP_PREFIX

FRAMES = 20
SCENES = [("paper-moving", 11), ("paper-moving", 12), ("paper-moving", 13), ("paper-stationary", 14),
          ("paper-stationary", 15), ("paper-moving", 16)]


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    d = tmp_path_factory.mktemp("flights")
    rows = []
    for i, (scene, seed) in enumerate(SCENES):
        r = batch_sim.write_flight(str(d / f"f{i}"), scene, frames=FRAMES, seed=seed)
        r["no_plots"] = "0" if i == 0 else "1"  # one flight with its plots and contact sheet, compared too
        rows.append(r)
    batch_sim.write_manifest(str(d / "manifest.csv"), rows)
    return dict(dir=d, rows=rows, manifest=str(d / "manifest.csv"))


def _run_argv(d, r, out):
    """`relalt run` for manifest row r, written by hand (not by the batch's own manifest reader)."""
    argv = ["run", "--video", str(d / r["video"]), "--telemetry", str(d / r["telemetry"]),
            "--intrinsics", str(d / r["intrinsics"]), "--length", r["length"], "--points", r["points"],
            "--latency", r["latency"], "--fps", r["fps"], "--t0", r["t0"], "--out", str(out)]
    return argv + (["--no-plots"] if r["no_plots"] == "1" else [])


@pytest.fixture(scope="module")
def serial(flights, tmp_path_factory):
    """Each flight through `relalt run`, one after the other in this process: the reference."""
    out = tmp_path_factory.mktemp("serial")
    for r in flights["rows"]:
        assert cli.main(_run_argv(flights["dir"], r, out / r["name"])) == 0
    return out


@pytest.fixture(scope="module")
def client():
    with batch.local_cluster(2, dashboard=None) as cluster, distributed.Client(cluster) as c:
        yield c


def _files(d):
    return sorted(f for f in os.listdir(d) if f != DONE)


def _assert_same_as_serial(out, serial, names):
    assert sorted(n for n in os.listdir(out) if n != batch.SUMMARY) == sorted(names)  # no temp folder left
    for n in names:
        assert _files(out / n) == _files(serial / n), n
        for f in _files(serial / n):
            assert (out / n / f).read_bytes() == (serial / n / f).read_bytes(), f"{n}/{f}"


def _summary(out):
    with open(out / batch.SUMMARY, newline="") as f:
        return list(csv.DictReader(f))


def _names(flights):
    return [r["name"] for r in flights["rows"]]


def test_one_worker_cli_equals_run(flights, serial, tmp_path, capsys):
    out = tmp_path / "out"
    rc = cli.main(["batch", flights["manifest"], "--out", str(out), "--workers", "1"])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert "1 worker(s)" in text and "dashboard:" in text and "6 done, 0 skipped" in text
    _assert_same_as_serial(out, serial, _names(flights))
    rows = _summary(out)
    assert [r["name"] for r in rows] == _names(flights) and {r["state"] for r in rows} == {"done"}
    for r in rows:  # the summary's figures are those of the flight's frames.csv
        with open(serial / r["name"] / "frames.csv", newline="") as f:
            h = sorted(float(x["altitude"]) for x in csv.DictReader(f) if x["altitude"])
        assert int(r["frames"]) == FRAMES and int(r["estimated"]) == len(h) == int(r["n_ok"])
        assert float(r["h_min"]) == pytest.approx(h[0], rel=1e-5)
        assert float(r["h_max"]) == pytest.approx(h[-1], rel=1e-5)


def test_two_workers_equal_run(flights, serial, client, tmp_path):
    out = tmp_path / "out"
    rows = batch.run(flights["manifest"], str(out), client=client, frame=False)
    assert [r["name"] for r in rows] == _names(flights) and {r["state"] for r in rows} == {"done"}
    _assert_same_as_serial(out, serial, _names(flights))


def test_worker_killed_mid_flight(flights, serial, client, tmp_path):
    out = tmp_path / "out"
    result = {}
    t = threading.Thread(target=lambda: result.update(rows=batch.run(flights["manifest"], str(out), client=client,
                                                                     frame=False)))
    pids = client.run(os.getpid)
    t.start()
    victim = None
    deadline = time.monotonic() + 60
    while victim is None and time.monotonic() < deadline:
        started = [n[len(TMP_PREFIX):].rsplit("-", 1)[0] for n in os.listdir(out) if n.startswith(TMP_PREFIX)] \
            if out.exists() else []
        for worker, keys in client.processing().items():
            running = [n for n in started if any(str(k).startswith(f"relalt-flight-{n}-") for k in keys)]
            if running:  # its temp folder exists: the worker is inside the flight
                victim = (worker, running[0])
                os.kill(pids[worker], signal.SIGKILL)
                break
        time.sleep(0.005)
    t.join(120)
    assert victim is not None and not t.is_alive()
    rows = result["rows"]
    assert sorted(r["name"] for r in rows) == sorted(_names(flights)) and {r["state"] for r in rows} == {"done"}
    redone = next(r for r in rows if r["name"] == victim[1])
    assert not redone["worker"].endswith(f":{pids[victim[0]]}")  # it was retried, by another process
    _assert_same_as_serial(out, serial, _names(flights))


def test_resume_computes_only_the_rest(flights, serial, client, tmp_path):
    d = tmp_path / "flights"
    shutil.copytree(flights["dir"], d)
    full = str(d / "manifest.csv")
    first = str(d / "first.csv")
    batch_sim.write_manifest(first, flights["rows"][:3])  # a batch interrupted after three flights
    out = tmp_path / "out"
    assert {r["state"] for r in batch.run(first, str(out), client=client, frame=False)} == {"done"}
    (out / "f3").mkdir()  # a folder without batch.json is not a result
    (out / "f3" / "frames.csv").write_text("frame\n0\n")
    resumed = batch.run(full, str(out), client=client, frame=False)
    assert [r["state"] for r in resumed] == ["skipped"] * 3 + ["done"] * 3
    _assert_same_as_serial(out, serial, _names(flights))
    before = {n: os.stat(out / n / "frames.csv").st_mtime_ns for n in _names(flights)}
    tel = d / "f1" / "telemetry.csv"  # a changed input: one telemetry sample edited
    lines = tel.read_text().splitlines()
    cells = lines[5].split(",")
    cells[1] += "1"  # the attitude's last digit: a real change, the file still valid
    lines[5] = ",".join(cells)
    tel.write_text("\n".join(lines) + "\n")
    rows = batch.run(full, str(out), client=client, frame=False)
    assert [r["state"] for r in rows] == ["skipped", "done"] + ["skipped"] * 4
    after = {n: os.stat(out / n / "frames.csv").st_mtime_ns for n in _names(flights)}
    assert [n for n in before if before[n] != after[n]] == ["f1"]
    assert rows[1]["key"] != resumed[1]["key"] and rows[2]["key"] == resumed[2]["key"]


def test_bad_rows_are_one_error_each_exit_1(flights, client, tmp_path, capsys):
    good = dict(flights["rows"][1])
    rows = [good,
            dict(good, name="unknown_option", options="--latnecy 0.1"),
            dict(good, name="no_video", video="nope/video.avi"),
            dict(good, name="bad_value", refine="sideways"),
            dict(good, name="no_target", length="", points=""),
            dict(good)]  # the same name again
    m = flights["dir"] / "bad.csv"  # beside the flights: its relative paths are theirs
    batch_sim.write_manifest(str(m), rows, columns=list(good) + ["refine", "options"])
    with open(m, "a") as f:
        f.write("short_row,f1/video.avi\n")
    out = tmp_path / "out"
    rc = cli.main(["batch", str(m), "--out", str(out), "--scheduler", client.scheduler.address])
    text = capsys.readouterr().out
    assert rc == 1, text
    table = _summary(out)
    s = {r["name"]: r for r in reversed(table)}  # the first f1 (the second is the duplicate)
    assert len(table) == 7
    assert s["f1"]["state"] == "done" and s["f1"]["error"] == ""
    expect = {"unknown_option": "unrecognized arguments: --latnecy 0.1",
              "no_video": "video.avi: not found",
              "bad_value": "invalid choice: 'sideways'",
              "no_target": "give --points and --length",
              "short_row": "line 8 has 2 cells, the header 12"}
    for name, msg in expect.items():
        assert s[name]["state"] == "failed" and msg in s[name]["error"], (name, s[name]["error"])
        assert "\n" not in s[name]["error"] and f"error: {s[name]['error']}" in text
    dup = table[5]
    assert dup["name"] == "f1" and "also the name of line 2's flight" in dup["error"]
    assert "1 done, 0 skipped" in text and "6 failed" in text


@pytest.mark.parametrize("content, message", [
    (None, "manifest not found"),
    ("name,video,telemetry\nf,a.avi,t.csv\n", "missing column(s) intrinsics"),
    ("video,telemetry,intrinsics,latncy\na.avi,t.csv,c.yml,0.1\n", "unknown column 'latncy'"),
    ("video,telemetry,intrinsics,out\na.avi,t.csv,c.yml,o\n", "column 'out' is not allowed"),
    ("video,telemetry,intrinsics\n", "no flights"),
])
def test_unreadable_manifest_exit_2(tmp_path, capsys, content, message):
    m = tmp_path / "m.csv"
    if content is not None:
        m.write_text(content)
    rc = cli.main(["batch", str(m), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("relalt: error:") and message in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()  # refused before anything ran
