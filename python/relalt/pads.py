"""Landing pads of several markers: the `DICT:ID:SIDE[@X,Y[,YAW]]` text of `relalt run --marker` and
the pad file of `--pad`, as a dictionary name and a relalt.MarkerPad (pad.hpp has the frame).

The pad frame: origin at the pad's reference point (the landing point), x towards the top of the
prints of markers with yaw 0, y to their right, z down. X, Y are a marker centre's pad coordinates
[m]; YAW its turn about z, x towards y (clockwise seen from above), in DEGREES in the text and the
file (radians in relalt.MarkerPad). Without @ a marker sits at the origin, yaw 0.

Several markers: repeat --marker, or separate them with commas (an item without ':' continues
the previous marker's offset): ``apriltag_36h11:0:0.8@0,0.6,apriltag_36h11:1:0.15@0.2,-0.25,90``.

A pad file (JSON; YAML when PyYAML is installed)::

    {"dictionary": "apriltag_36h11",
     "markers": [{"id": 0, "side": 0.8, "x": 0.0, "y": 0.6},
                 {"id": 1, "side": 0.15, "x": 0.2, "y": -0.25, "yaw_deg": 90}]}

(a marker may name its own "dictionary"; all must be the same). Errors are ValueError naming the
bad part."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import Any, Iterable, List, Optional, Sequence, Tuple

from . import _core


@dataclass(frozen=True)
class PadMarkerSpec:
    """One marker as written: dictionary, id, side [m], centre (x, y) [m], yaw [deg]."""
    dictionary: str
    id: int
    side: float
    x: float = 0.0
    y: float = 0.0
    yaw_deg: float = 0.0


def _number(text: str, what: str, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{where}: {what} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{where}: {what} must be finite, got {text!r}")
    return v


def _dictionary(name: str, where: str) -> str:
    if name.lower() not in _core.marker_dictionaries():
        raise ValueError(f"{where}: unknown dictionary {name!r} (known: {', '.join(_core.marker_dictionaries())})")
    return name.lower()


def _checked(m: PadMarkerSpec, where: str) -> PadMarkerSpec:
    n = _core.marker_dictionary_size(m.dictionary)
    if not 0 <= m.id < n:
        raise ValueError(f"{where}: id {m.id} is not in {m.dictionary} (0..{n - 1})")
    if not (m.side > 0 and math.isfinite(m.side)):
        raise ValueError(f"{where}: SIDE must be > 0 [m], got {m.side!r}")
    return m


def parse_marker_spec(text: str, where: str = "--marker") -> PadMarkerSpec:
    """One ``DICT:ID:SIDE[@X,Y[,YAW]]`` (YAW in degrees)."""
    head, at, offset = text.strip().partition("@")
    parts = head.split(":")
    if len(parts) != 3:
        raise ValueError(f"{where} must be DICT:ID:SIDE[@X,Y[,YAW]] (e.g. apriltag_36h11:3:0.5@0.2,-0.1), got {text!r}")
    name, id_text, side_text = parts
    dictionary = _dictionary(name, where)
    try:
        marker_id = int(id_text)
    except ValueError:
        raise ValueError(f"{where}: ID must be an integer, got {id_text!r}") from None
    side = _number(side_text, "SIDE", where)
    x = y = yaw = 0.0
    if at:
        nums = offset.split(",")
        if len(nums) not in (2, 3):
            raise ValueError(f"{where}: the offset after @ must be X,Y or X,Y,YAW [m, m, deg], got {offset!r}")
        x, y = _number(nums[0], "X", where), _number(nums[1], "Y", where)
        yaw = _number(nums[2], "YAW", where) if len(nums) == 3 else 0.0
    return _checked(PadMarkerSpec(dictionary, marker_id, side, x, y, yaw), where)


def split_marker_specs(text: str) -> List[str]:
    """A comma-separated list of markers: an item without ':' continues the previous marker's
    offset (after its @); any other item starts a marker."""
    out: List[str] = []
    for item in text.split(","):
        s = item.strip()
        if ":" not in s and out and "@" in out[-1]:
            out[-1] += "," + s
        else:
            out.append(s)
    return out


def parse_markers(texts: Iterable[str], where: str = "--marker") -> List[PadMarkerSpec]:
    """Every marker of one or more --marker values (each possibly comma-separated)."""
    return [parse_marker_spec(s, where) for t in texts for s in split_marker_specs(t)]


def _file_marker(row: Any, default_dict: Optional[str], where: str) -> PadMarkerSpec:
    if not isinstance(row, dict):
        raise ValueError(f"{where}: each marker must be a mapping with id, side, x, y[, yaw_deg]")
    unknown = set(row) - {"dictionary", "id", "side", "x", "y", "yaw_deg"}
    if unknown:
        raise ValueError(f"{where}: unknown keys {sorted(unknown)} (id, side, x, y, yaw_deg, dictionary)")
    name = row.get("dictionary", default_dict)
    if name is None:
        raise ValueError(f"{where}: no dictionary (give \"dictionary\" for the pad or the marker)")
    for key in ("id", "side"):
        if key not in row:
            raise ValueError(f"{where}: {key!r} is missing")
    if isinstance(row["id"], bool) or not isinstance(row["id"], int):
        raise ValueError(f"{where}: id must be an integer, got {row['id']!r}")
    vals = {}
    for key in ("side", "x", "y", "yaw_deg"):
        v = row.get(key, 0.0)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{where}: {key} must be a finite number, got {v!r}")
        vals[key] = float(v)
    return _checked(PadMarkerSpec(_dictionary(str(name), where), row["id"], vals["side"], vals["x"], vals["y"],
                                  vals["yaw_deg"]), where)


def load_pad_file(path: str) -> List[PadMarkerSpec]:
    """The markers of a pad file (JSON, or YAML with PyYAML)."""
    where = f"--pad {path}"
    if not os.path.isfile(path):
        raise ValueError(f"{where}: not found")
    with open(path, encoding="utf-8") as f:
        text = f.read()
    if path.lower().endswith((".yaml", ".yml")):
        try:
            import yaml  # type: ignore[import-untyped]
        except ImportError:
            raise ValueError(f"{where}: a YAML pad file needs PyYAML (pip install pyyaml); or write it as JSON") from None
        data = yaml.safe_load(text)
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise ValueError(f"{where}: not valid JSON ({e})") from None
    if not isinstance(data, dict) or not isinstance(data.get("markers"), list) or not data["markers"]:
        raise ValueError(f"{where}: must hold a non-empty \"markers\" list")
    d = data.get("dictionary")
    return [_file_marker(r, d, f"{where}, marker {i}") for i, r in enumerate(data["markers"])]


def make_pad(specs: Sequence[PadMarkerSpec], where: str = "--marker") -> Tuple[str, Any]:
    """(dictionary, relalt.MarkerPad) of the markers: one dictionary, distinct ids, 1..8 markers."""
    if not specs:
        raise ValueError(f"{where}: no marker")
    dicts = sorted({m.dictionary for m in specs})
    if len(dicts) > 1:
        raise ValueError(f"{where}: a pad's markers must all be of one dictionary, got {', '.join(dicts)}")
    ids = [m.id for m in specs]
    if len(set(ids)) != len(ids):
        raise ValueError(f"{where}: each marker of a pad needs its own id, got {ids}")
    if len(specs) > 8:
        raise ValueError(f"{where}: a pad has at most 8 markers, got {len(specs)}")
    pad = _core.MarkerPad([(m.id, m.side, m.x, m.y, math.radians(m.yaw_deg)) for m in specs])
    return dicts[0], pad


def pad_from_args(markers: Optional[Sequence[str]], pad_file: Optional[str]) -> Tuple[str, Any, List[PadMarkerSpec]]:
    """The pad of --marker values and/or a --pad file (their markers together)."""
    specs = (load_pad_file(pad_file) if pad_file else []) + parse_markers(markers or [])
    where = "--pad/--marker" if pad_file and markers else ("--pad" if pad_file else "--marker")
    d, pad = make_pad(specs, where)
    return d, pad, specs
