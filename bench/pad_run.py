"""The landing pad's hand-over through the command line: bench/marker_landing.py's pad descent
(25 m → 1.2 m over a 0.8 m marker and two of 0.15 m) written as PNG frames, a telemetry CSV and a
camera file, run by `relalt run` with the pad's --marker list, frames.csv measured against the
truth as marker_landing.py's pad study measures its own loop.

    python bench/pad_run.py [--seeds 1,2,3] [--frames 200]
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import marker_landing as m  # noqa: E402


def run_seed(seed: int, frames: int, work: str) -> None:
    out = os.path.join(work, f"s{seed}_{frames}")
    run = out + "/run"
    os.makedirs(out + "/frames", exist_ok=True)
    d = m.pad_descent(seed, frames)
    for k, img in enumerate(d.frames):
        cv2.imwrite(f"{out}/frames/{k:05d}.png", img)
    with open(out + "/telemetry.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "roll", "pitch", "yaw", "north", "east", "down"])
        for k in range(frames):
            w.writerow([repr(k / m.DESCENT_FPS), *map(repr, map(float, d.euler_told[k])), *map(repr, map(float, d.p_ned[k]))])
    K = m.intrinsics(m.DESCENT_SIZE, m.DESCENT_HFOV)
    with open(out + "/camera.yml", "w") as f:
        f.write("%YAML:1.0\n---\nimage_width: 1280\nimage_height: 720\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                f"   data: [ {float(K[0,0])!r}, 0., {float(K[0,2])!r}, 0., {float(K[1,1])!r}, {float(K[1,2])!r}, 0., 0., 1. ]\n"
                "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n")
    argv = [sys.executable, "-m", "relalt", "run", "--video", out + "/frames", "--telemetry", out + "/telemetry.csv",
            "--intrinsics", out + "/camera.yml", "--fps", "10", "--attitude-sigma", "0.3", "--gimbal-sigma", "0",
            "--out", run, "--no-plots"]
    for i, side, x, y in m.PAD_MARKERS:
        argv += ["--marker", f"apriltag_36h11:{i}:{side!r}@{x!r},{y!r}"]
    print(" ".join(argv))
    t0 = time.time()
    r = subprocess.run(argv, capture_output=True, text=True)
    print(r.stdout, r.stderr, f"wall {time.time() - t0:.1f} s")
    rows = list(csv.DictReader(open(run + "/frames.csv")))
    h = np.array([float(x["altitude"]) if x["altitude"] else np.nan for x in rows])
    used = np.array([int(x["markers_used"]) if x["markers_used"] else 0 for x in rows])
    ok = np.isfinite(h)
    rel = np.abs(h - d.h) / d.h
    print(f"frames with h {ok.sum()}/{frames}; |dh|/h median {100*np.median(rel[ok]):.3f} % p95 {100*np.percentile(rel[ok],95):.3f} % max {100*rel[ok].max():.3f} %")
    for name, sel in m.pad_phases(d).items():
        e = rel[sel & ok]
        print(f"  {name}: {int((sel&ok).sum())}/{int(sel.sum())}, median {100*np.median(e):.3f} % p95 {100*np.percentile(e,95):.3f} %" if e.size else f"  {name}: 0/{int(sel.sum())}")
    rr = h / d.h - 1.0
    both = ok[1:] & ok[:-1]
    step = np.full(frames, np.nan); step[1:][both] = np.abs(np.diff(rr))[both]
    change = np.zeros(frames, bool); change[1:] = both & (used[1:] != used[:-1])
    idx = np.flatnonzero(change)
    near = np.zeros(frames, bool)
    for i in idx: near[max(0, i-20):i+21] = True
    near &= ~change & np.isfinite(step)
    print("changes at frames", idx.tolist(), "sets", [(int(used[i-1]), int(used[i])) for i in idx])
    print(f"hand-over step max {100*np.nanmax(step[idx]):.3f} %, neighbours p95 {100*np.percentile(step[near],95):.3f} % rms {100*np.sqrt(np.mean(step[near]**2)):.3f} %")
    sig = np.array([float(x["altitude_sigma"]) if x["altitude_sigma"] else np.nan for x in rows])
    print(f"rms(err/sigma) {np.sqrt(np.nanmean(((h-d.h)/sig)**2)):.2f}; p_value median {np.nanmedian([float(x['p_value']) if x['p_value'] else np.nan for x in rows]):.3g}")
    status = {}
    for x in rows: status[x["status_name"]] = status.get(x["status_name"], 0) + 1
    print("statuses", status)

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--frames", type=int, default=200)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="relalt-pad-run-") as work:
        for seed in (int(s) for s in a.seeds.split(",")):
            print(f"## seed {seed}")
            run_seed(seed, a.frames, work)


if __name__ == "__main__":
    main()
