"""Simulated flights on disk, as an operator would have them: a video, a
telemetry CSV, the camera's calibration YAML, the truth, and a ``relalt batch`` manifest listing
them. The tests and bench/batch_bench.py make their batches with it (relalt.sim renders them).
"""

from __future__ import annotations

import csv
import os
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from . import _core
from . import sim as _sim
from .logs.common import Telemetry, write_csv as _write_telemetry


def write_camera_yaml(path: str, K: Any, size: Sequence[int]) -> None:
    """An OpenCV calibration YAML (what `relalt run --intrinsics` reads), every number exact."""
    d = K.distortion
    with open(path, "w") as f:
        f.write("%YAML:1.0\n---\n"
                f"image_width: {int(size[0])}\nimage_height: {int(size[1])}\n"
                "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                f"   data: [ {K.fx!r}, 0., {K.cx!r}, 0., {K.fy!r}, {K.cy!r}, 0., 0., 1. ]\n"
                "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                f"   data: [ {', '.join(repr(float(x)) for x in d)} ]\n")


def write_flight(folder: str, scenario: str = "paper-moving", frames: int = 30, seed: int = 1) -> Dict[str, str]:
    """Renders scenario `scenario` (a relalt.sim preset) into `folder`: video.avi (MJPG), telemetry.csv
    (the camera's position and the gimbal angles, so no lever arms), camera.yml, truth.csv (frame,
    true altitude, the two true pixels). Returns the manifest row that replays it (relative paths:
    the manifest goes in the folder's parent), with the careful user's click (the exact truth)."""
    sc = _sim.scenario(scenario, frames=int(frames), seed=int(seed))
    s = _sim.Simulator(sc)
    os.makedirs(folder, exist_ok=True)
    # A real video file, so that a replay pays the decode as it would on a flight's footage.
    vw = _core.OverlayWriter(os.path.join(folder, "video"), sc.timing.fps, (sc.camera.width, sc.camera.height),
                            codecs=("MJPG",), png_fallback=False)
    for f in s:
        vw.write(f.image)
    vw.close()
    tel = s.telemetry_table()
    _write_telemetry(os.path.join(folder, "telemetry.csv"), Telemetry(
        t=np.asarray(tel.stamp), quaternion=np.asarray(tel.q_vb), azimuth=np.asarray(tel.gimbal_azimuth),
        elevation=np.asarray(tel.gimbal_elevation), position_ned=np.asarray(tel.camera_ned),
        altitude=np.asarray(tel.camera_altitude)))
    write_camera_yaml(os.path.join(folder, "camera.yml"), sc.camera.intrinsics,
                      (sc.camera.width, sc.camera.height))
    tt = s.truths()
    with open(os.path.join(folder, "truth.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "true_altitude", "true_u1", "true_v1", "true_u2", "true_v2"])
        for k in range(len(tt)):
            w.writerow([k, repr(float(tt.altitude[k])), *(repr(float(x)) for x in np.ravel(tt.pixels[k]))])
    name = os.path.basename(os.path.normpath(folder))
    return {"name": name, "video": f"{name}/{os.path.basename(vw.path)}", "telemetry": f"{name}/telemetry.csv",
            "intrinsics": f"{name}/camera.yml", "length": repr(float(sc.target.length)),
            "points": ",".join(repr(float(x)) for x in np.ravel(s.truth(0).pixels)),
            "latency": repr(float(sc.timing.camera_latency)), "fps": repr(float(sc.timing.fps)),
            "t0": repr(float(s.stamp(0)))}


def write_manifest(path: str, rows: List[Dict[str, str]], columns: Optional[Sequence[str]] = None) -> None:
    """A manifest CSV of `rows` (columns: `columns`, or every key in the order first seen)."""
    cols = list(columns) if columns is not None else list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
