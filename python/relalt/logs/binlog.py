"""A vectorised reader of ArduPilot DataFlash (.bin) logs: only the message types asked for are
decoded, all at once with numpy (pymavlink's DFReader decodes every message in Python, 10–20 s
for a 300 s flight; tests/python check this reader against DFReader message by message).

The format (ArduPilot's LogStructure.h, as DFReader reads it): messages ``A3 95 type payload``,
each type's length, name, field formats and column names given by an FMT message (type 128)
before its first use. Fields are little-endian; ``c C e E`` are hundredths and ``L`` 1e-7
degrees (the values here are scaled so, as DFReader's are).

A file cut short is read up to its last complete message; bytes that are not a message (a
damaged stretch) are skipped up to the next ``A3 95`` with a known type, as DFReader does, and
counted: the reader says both, and fails only when there is no FMT at all.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Iterable, List, Optional

import numpy as np

HEAD = b"\xa3\x95"
FMT_TYPE = 0x80

#: format character → (numpy dtype, scale) as DFReader decodes it.
DTYPES = {"a": ("<i2", 32, None), "b": ("i1", 1, None), "B": ("u1", 1, None), "g": ("<f2", 1, None),
          "h": ("<i2", 1, None), "H": ("<u2", 1, None), "i": ("<i4", 1, None), "I": ("<u4", 1, None),
          "f": ("<f4", 1, None), "d": ("<f8", 1, None), "n": ("S4", 1, None), "N": ("S16", 1, None),
          "Z": ("S64", 1, None), "c": ("<i2", 1, 0.01), "C": ("<u2", 1, 0.01), "e": ("<i4", 1, 0.01),
          "E": ("<u4", 1, 0.01), "L": ("<i4", 1, 1e-7), "M": ("i1", 1, None), "q": ("<i8", 1, None),
          "Q": ("<u8", 1, None)}


@dataclass
class Format:
    type: int
    length: int  #: with the 3-byte header
    name: str
    fmt: str
    columns: List[str]

    def dtype(self) -> Optional[np.dtype]:
        """The payload's numpy dtype; None for a format character DFReader does not know either."""
        parts = []
        for c, col in zip(self.fmt, self.columns):
            if c not in DTYPES:
                return None
            dt, n, _ = DTYPES[c]
            parts.append((col, dt, (n,)) if n > 1 else (col, dt))
        try:
            d = np.dtype(parts)
        except (TypeError, ValueError):  # duplicate or empty column names
            return None
        return d if d.itemsize == self.length - 3 else None


@dataclass
class BinLog:
    """What was read: the formats, each wanted type's offsets, and how the file ends."""

    data: np.ndarray                        #: the file (uint8)
    formats: Dict[int, Format]
    offsets: Dict[int, List[int]] = field(default_factory=dict)
    counts: Dict[int, int] = field(default_factory=dict)   #: messages per type (all types)
    cut_at: int = -1                        #: byte where an incomplete last message starts (-1: none)
    skipped_bytes: int = 0
    skipped_runs: int = 0
    first_skip: int = -1                    #: byte of the first damaged stretch

    def names(self) -> Dict[str, int]:
        return {f.name: t for t, f in self.formats.items()}

    def _records(self, name: str) -> Optional[np.ndarray]:
        """The messages `name` as a numpy record array (stored values); None if none."""
        t = self.names().get(name)
        if t is None or not self.offsets.get(t):
            return None
        f = self.formats[t]
        dt = f.dtype()
        if dt is None:
            return None
        offs = np.asarray(self.offsets[t], dtype=np.int64)
        raw = self.data[offs[:, None] + 3 + np.arange(f.length - 3)]
        return raw.view(dt).reshape(-1)

    def strings(self, name: str, column: str) -> Optional[List[str]]:
        """A text column (``n N Z``) of the messages `name`, NUL padding removed; None if absent."""
        rec = self._records(name)
        if rec is None or column not in rec.dtype.names or rec.dtype[column].kind != "S":
            return None
        return [v.rstrip(b"\0").decode("ascii", "replace") for v in rec[column].tolist()]

    def columns(self, name: str, wanted: Optional[Iterable[str]] = None) -> Optional[Dict[str, np.ndarray]]:
        """The messages `name` as {column: float64 array} (scaled as DFReader does; only
        `wanted` columns, those present); None if the log has none of them."""
        rec = self._records(name)
        if rec is None:
            return None
        dt = rec.dtype
        f = self.formats[self.names()[name]]
        scale = {col: DTYPES[c][2] for c, col in zip(f.fmt, f.columns)}
        out: Dict[str, np.ndarray] = {}
        for col in (f.columns if wanted is None else [w for w in wanted if w in dt.names]):
            if dt[col].kind in "SU" or dt[col].shape:
                continue
            v = rec[col].astype(np.float64)
            out[col] = v * scale[col] if scale[col] is not None else v
        return out


def _fmt(data: bytes, o: int) -> Optional[Format]:
    try:
        t, length = data[o + 3], data[o + 4]
        name = data[o + 5:o + 9].rstrip(b"\0").decode("ascii")
        fmt = data[o + 9:o + 25].rstrip(b"\0").decode("ascii")
        cols = data[o + 25:o + 89].rstrip(b"\0").decode("ascii").split(",")
    except (IndexError, UnicodeDecodeError):
        return None
    return Format(t, length, name, fmt, cols) if length >= 3 else None


def scan(raw: bytes, wanted: Optional[Iterable[str]]) -> BinLog:
    """Walks the messages of a DataFlash file, keeping the offsets of the `wanted` types (None: all)."""
    formats: Dict[int, Format] = {FMT_TYPE: Format(FMT_TYPE, 89, "FMT", "BBnNZ", ["Type", "Length", "Name", "Format", "Columns"])}
    lengths = {FMT_TYPE: 89}
    want = None if wanted is None else set(wanted)
    log = BinLog(np.frombuffer(raw, dtype=np.uint8), formats)
    keep: Dict[int, List[int]] = {}
    counts: Dict[int, int] = {}
    n, o = len(raw), 0
    seen_fmt = False
    while o + 3 <= n:
        t = raw[o + 2]
        length = lengths.get(t) if raw[o] == 0xA3 and raw[o + 1] == 0x95 else None
        if length is None:  # not a message: skip to the next header with a known type, as DFReader
            start = o
            o = raw.find(HEAD, o + 1)
            while o != -1 and o + 2 < n and raw[o + 2] not in lengths:
                o = raw.find(HEAD, o + 1)
            if o == -1 or o + 2 >= n:
                o = n
            if seen_fmt:
                log.skipped_bytes += o - start
                log.skipped_runs += 1
                if log.first_skip < 0:
                    log.first_skip = start
            continue
        if o + length > n:
            log.cut_at = o
            break
        if t == FMT_TYPE:
            f = _fmt(raw, o)
            if f is not None and f.type != FMT_TYPE:
                formats[f.type] = f
                lengths[f.type] = f.length
                if want is None or f.name in want:
                    keep.setdefault(f.type, [])
            seen_fmt = True
        else:
            lst = keep.get(t)
            if lst is not None:
                lst.append(o)
        counts[t] = counts.get(t, 0) + 1
        o += length
    if o + 3 > n and o < n and log.cut_at < 0:
        log.cut_at = o  # 1 or 2 bytes of a header
    log.offsets, log.counts = keep, counts
    return log
