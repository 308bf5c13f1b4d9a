"""The target's latitude, longitude and altitude for ``relalt run``, from its NED position and the
log's geodetic origin of the NED frame (PX4 ref_lat/ref_lon/ref_alt, ArduPilot ORGN, MAVLink
GPS_GLOBAL_ORIGIN), by pymap3d (WGS 84; the 'logs' extra); and ``--geojson``'s target track."""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Optional, Tuple

import numpy as np

#: frames.csv's geodetic columns: the estimate's and the filter's target position.
COLUMNS = ["latitude", "longitude", "target_altitude", "filtered_latitude", "filtered_longitude"]


def add_geodetic(cols: Dict[str, np.ndarray], origin: Optional[Tuple[float, float, float]]) -> bool:
    """Adds COLUMNS (NaN where the NED position is unknown); False (nothing added) without an
    origin or without pymap3d."""
    if origin is None:
        return False
    try:
        import pymap3d
    except ImportError:
        return False
    lat, lon, alt = pymap3d.ned2geodetic(cols["north"], cols["east"], cols["down"], *origin)
    cols["latitude"], cols["longitude"], cols["target_altitude"] = (np.asarray(v, dtype=float) for v in (lat, lon, alt))
    flat, flon, _ = pymap3d.ned2geodetic(cols["filtered_north"], cols["filtered_east"], cols["filtered_down"], *origin)
    cols["filtered_latitude"], cols["filtered_longitude"] = np.asarray(flat, dtype=float), np.asarray(flon, dtype=float)
    return True


def why_not(log: Any, cols: Dict[str, np.ndarray]) -> str:
    if log.origin is None:
        return (f"{os.path.basename(log.source)} has no geodetic origin of its NED frame (PX4 ref_lat/ref_lon, "
                "ArduPilot ORGN, MAVLink GPS_GLOBAL_ORIGIN; a telemetry CSV has none)")
    return "pymap3d is not installed (pip install 'relalt[logs]')"


def write_geojson(path: str, cols: Dict[str, np.ndarray], title: str) -> int:
    """A GeoJSON FeatureCollection: the filtered track as a LineString and each frame's estimate
    as a Point (frame, time, h); coordinates [lon, lat, alt] as GeoJSON orders them. Returns the
    points written."""
    ok = np.isfinite(cols["latitude"]) & np.isfinite(cols["longitude"])
    feats = []
    fok = np.isfinite(cols["filtered_latitude"]) & np.isfinite(cols["filtered_longitude"])
    if fok.sum() >= 2:
        feats.append({"type": "Feature", "properties": {"name": f"{title}: filtered target track"},
                      "geometry": {"type": "LineString", "coordinates": [
                          [float(a), float(b)] for a, b in zip(cols["filtered_longitude"][fok], cols["filtered_latitude"][fok])]}})
    for i in np.flatnonzero(ok):
        feats.append({"type": "Feature",
                      "properties": {"frame": int(cols["frame"][i]), "time": float(cols["time"][i]),
                                     "h": float(cols["altitude"][i])},
                      "geometry": {"type": "Point", "coordinates": [float(cols["longitude"][i]), float(cols["latitude"][i]),
                                                                    float(cols["target_altitude"][i])]}})
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump({"type": "FeatureCollection", "features": feats}, f)
    os.replace(tmp, path)
    return int(ok.sum())
