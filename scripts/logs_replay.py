#!/usr/bin/env python3
"""`relalt run` on one simulated flight from each telemetry input: the telemetry CSV,
a PX4 ULog, an ArduPilot DataFlash log and a MAVLink tlog of the same flight (written by
tests/python/logwriters.py), with --frame-times fps and trigger. Prints |Δh|/h against the
simulator's truth and the largest difference from the CSV run.

  .venv/bin/python scripts/logs_replay.py [--scenario paper-moving|paper-stationary|uav] [--frames N] [--seed S]
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import math
import os
import sys
import tempfile
from typing import Dict, List, Optional

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))  # the tests' helpers
import logwriters as lw  # noqa: E402

import relalt  # noqa: E402
from relalt import cli  # noqa: E402


def _run(argv: List[str]) -> Dict[str, np.ndarray]:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as err:
        rc = cli.main(argv)
    if rc != 0:
        raise SystemExit(f"relalt {' '.join(argv)}: exit {rc}: {err.getvalue().strip()}")
    out = argv[argv.index("--out") + 1]
    with open(os.path.join(out, "frames.csv")) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) if r[k] else math.nan for r in rows]) for k in ("altitude", "capture_time", "status")}


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="paper-moving", choices=relalt.sim.scenario_names())
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--seed", type=int, default=2)
    args = ap.parse_args(argv)
    import cv2

    sc = relalt.sim.scenario(args.scenario, frames=args.frames, seed=args.seed)
    s = relalt.sim.Simulator(sc)
    with tempfile.TemporaryDirectory() as d:
        os.mkdir(os.path.join(d, "frames"))
        for fr in s:
            cv2.imwrite(os.path.join(d, "frames", f"{fr.index:05d}.png"), fr.image)
        f = lw.flight(s)
        f32 = lw.as_float32(f)
        ms = lw.as_float32(lw.flight(s, tick_us=1000))
        ms.capture_us = f.capture_us
        lw.write_telemetry_csv(os.path.join(d, "telemetry.csv"), f)
        gimbal = None if sc.trajectory.gimbal == "fixed" else "earth"
        with open(os.path.join(d, "flight.ulg"), "wb") as out:
            out.write(lw.ulog_of(f32, gimbal=gimbal))
        with open(os.path.join(d, "flight.bin"), "wb") as out:
            out.write(lw.dataflash_of(f, mount=gimbal is not None)[0])
        with open(os.path.join(d, "flight.tlog"), "wb") as out:
            out.write(lw.tlog_of(ms, gimbal=gimbal))
        K = sc.camera.intrinsics
        with open(os.path.join(d, "camera.yml"), "w") as out:
            out.write("%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                      f"   data: [ {K.fx!r}, 0., {K.cx!r}, 0., {K.fy!r}, {K.cy!r}, 0., 0., 1. ]\n"
                      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                      "   data: [ 0., 0., 0., 0., 0. ]\n")
        pts = ",".join(repr(float(x)) for x in s.truth(0).pixels.ravel())
        base = ["run", "--video", os.path.join(d, "frames"), "--intrinsics", os.path.join(d, "camera.yml"),
                "--length", repr(sc.target.length), "--points", pts, "--no-plots"]
        fps_mode = ["--frame-times", "fps", "--fps", repr(sc.timing.fps), "--t0", repr(s.stamp(0) + lw.BOOT),
                    "--latency", repr(sc.timing.camera_latency)]
        trig_mode = ["--frame-times", "trigger", "--latency", "0"]
        truth = s.truths().altitude
        print(f"{args.scenario}, {len(s)} frames, seed {args.seed}: relalt run per telemetry input "
              f"(|dh|/h against the simulator's truth)")
        print(f"{'telemetry':<14} {'frame times':<11} {'estimates':>9} {'max %':>8} {'median %':>9} {'max |h - h_csv| m':>18}")
        ref = None
        for name, mode in (("telemetry.csv", fps_mode), ("flight.ulg", fps_mode), ("flight.ulg", trig_mode),
                           ("flight.bin", fps_mode), ("flight.bin", trig_mode), ("flight.tlog", trig_mode)):
            out = os.path.join(d, f"out-{name}-{mode[1]}")
            r = _run(base + ["--telemetry", os.path.join(d, name), "--out", out] + mode)
            err = np.abs(r["altitude"] - truth) / truth
            if ref is None:
                ref = r["altitude"]
            diff = float(np.nanmax(np.abs(r["altitude"] - ref)))
            print(f"{name:<14} {mode[1]:<11} {int(np.isfinite(r['altitude']).sum()):>9} {100 * np.nanmax(err):>8.3f} "
                  f"{100 * np.nanmedian(err):>9.3f} {diff:>18.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
