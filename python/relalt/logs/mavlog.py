"""A vectorised reader of MAVLink telemetry logs (.tlog: each packet after the ground station's
8-byte big-endian receive time [µs]): the packets are framed in one pass, then only the message
types asked for are checked (CRC, as MAVLink defines it, with each message's CRC_EXTRA) and
decoded, all at once with numpy; the message layouts are pymavlink's (its dialect 'all').
pymavlink's own mavlogfile decodes every packet in Python (10–20 s for a 300 s flight; tests
check this reader against it message by message).

A file cut short is read up to its last complete packet; a damaged packet (bad CRC, or bytes
that do not frame as packets) is skipped, the reader resynchronising on the next packet start
that frames, and counted. Both are said; an error comes only when nothing usable remains.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from .common import require

V1, V2 = 0xFE, 0xFD
_STRUCT_DTYPE = {"b": "i1", "B": "u1", "h": "<i2", "H": "<u2", "i": "<i4", "I": "<u4", "q": "<i8", "Q": "<u8",
                 "f": "<f4", "d": "<f8", "c": "S1", "s": "S"}


def dialect() -> Any:
    """pymavlink's 'all' MAVLink 2 dialect (every message id the autopilots send)."""
    os.environ.setdefault("MAVLINK20", "1")
    return require("pymavlink.dialects.v20.all", "MAVLink tlogs")


def _dtype(cls: Any) -> np.dtype:
    """The wire layout of a pymavlink message class as a numpy dtype (fields in wire order)."""
    toks = re.findall(r"(\d*)([a-zA-Z?])", cls.unpacker.format.lstrip("<"))
    parts = []
    for (count, ch), name, alen in zip(toks, cls.ordered_fieldnames, cls.array_lengths):
        n = int(count) if count else 1
        if ch == "s":
            parts.append((name, f"S{n}"))
        elif n > 1:
            parts.append((name, _STRUCT_DTYPE[ch], (n,)))
        else:
            parts.append((name, _STRUCT_DTYPE[ch]))
    return np.dtype(parts)


def _crc(rows: np.ndarray, extra: int) -> np.ndarray:
    """MAVLink's CRC-16/MCRF4XX of each row (uint8 (n, k)) followed by the CRC_EXTRA byte."""
    crc = np.full(rows.shape[0], 0xFFFF, dtype=np.uint32)
    cols = list(rows.T.astype(np.uint32)) + [np.full(rows.shape[0], extra, dtype=np.uint32)]
    for b in cols:
        tmp = (b ^ (crc & 0xFF)) & 0xFF
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


@dataclass
class TLog:
    """The framed packets of a tlog (parallel arrays) and how the file ends."""

    data: np.ndarray
    start: np.ndarray      #: offset of each packet's magic byte
    version: np.ndarray    #: 1 or 2
    length: np.ndarray     #: payload length as sent
    msgid: np.ndarray
    sysid: np.ndarray
    compid: np.ndarray
    recv_us: np.ndarray    #: the ground station's receive time [µs, UNIX]
    cut_at: int = -1
    skipped_bytes: int = 0
    skipped_runs: int = 0
    first_skip: int = -1
    bad_crc: Dict[str, int] = field(default_factory=dict)

    def messages(self, name: str, mav: Any, sysid: Optional[int] = None) -> Optional[Dict[str, np.ndarray]]:
        """{field: array} of the valid (CRC-checked) packets of message `name` (pymavlink's
        units: raw integers as sent), plus 'sysid'/'compid'; None when there are none."""
        cls = getattr(mav, f"MAVLink_{name.lower()}_message", None)
        if cls is None:
            return None
        sel = self.msgid == cls.id
        if sysid is not None:
            sel &= self.sysid == sysid
        idx = np.flatnonzero(sel)
        if idx.size == 0:
            return None
        dt = _dtype(cls)
        size = dt.itemsize
        payload = np.zeros((idx.size, size), dtype=np.uint8)
        ok = np.zeros(idx.size, dtype=bool)
        for v in (1, 2):
            hdr = 6 if v == 1 else 10
            for ln in np.unique(self.length[idx][self.version[idx] == v]):
                g = np.flatnonzero((self.version[idx] == v) & (self.length[idx] == ln))
                st = self.start[idx[g]]
                body = self.data[st[:, None] + 1 + np.arange(hdr - 1 + ln)]  # length byte .. payload
                crc_at = st + hdr + ln
                got = self.data[crc_at].astype(np.uint32) | (self.data[crc_at + 1].astype(np.uint32) << 8)
                good = (_crc(body, cls.crc_extra) == got) & (ln <= size)
                ok[g] = good
                n = min(int(ln), size)
                payload[g[:, None], np.arange(n)] = body[:, hdr - 1:hdr - 1 + n]  # MAVLink 2 drops trailing zeros
        bad = int((~ok).sum())
        if bad:
            self.bad_crc[name] = bad
        if not ok.any():
            return None
        rec = payload[ok].copy().view(dt).reshape(-1)
        out = {f: rec[f] for f in dt.names}
        out["sysid"], out["compid"] = self.sysid[idx[ok]], self.compid[idx[ok]]
        out["recv_us"] = self.recv_us[idx[ok]]
        return out


def scan(raw: bytes) -> TLog:
    """Frames the packets of a tlog in one pass. A packet counts as framed when the next record
    starts with a packet's magic byte too (or the file ends): a damaged length byte then loses
    only that packet."""
    n = len(raw)
    starts: List[int] = []
    o = 0
    cut, skipped, runs, first = -1, 0, 0, -1
    while o + 9 <= n:
        m = raw[o + 8]
        total = -1
        if m == V2 and o + 10 <= n:
            total = 12 + raw[o + 9] + (13 if raw[o + 10] & 1 else 0)
        elif m == V1:
            total = 8 + raw[o + 9]
        if total > 0:
            nxt = o + 8 + total
            if nxt == n or (nxt + 9 <= n and raw[nxt + 8] in (V1, V2)):
                starts.append(o + 8)
                o = nxt
                continue
            if nxt > n:  # the last record runs past the end: a cut (unless it is damage right before the end)
                cut = o
                break
            if nxt + 9 > n:  # a few bytes after it that cannot be a record: the file ends inside the next one
                starts.append(o + 8)
                cut = nxt
                break
        # Not a packet that frames: skip to the next magic byte that could start a record.
        start = o
        q = [i for i in (raw.find(b"\xfd", o + 9), raw.find(b"\xfe", o + 9)) if i >= 0]
        o = min(q) - 8 if q else n
        skipped += o - start
        runs += 1
        if first < 0:
            first = start
    if cut < 0 and o < n and o + 9 > n and starts:
        cut = o
    st = np.asarray(starts, dtype=np.int64)
    data = np.frombuffer(raw, dtype=np.uint8)
    v2 = data[st] == V2 if st.size else np.zeros(0, dtype=bool)
    length = data[st + 1].astype(np.int64) if st.size else np.zeros(0, dtype=np.int64)
    sysid = np.where(v2, data[np.minimum(st + 5, n - 1)], data[np.minimum(st + 3, n - 1)]).astype(np.int64) if st.size else np.zeros(0, np.int64)
    compid = np.where(v2, data[np.minimum(st + 6, n - 1)], data[np.minimum(st + 4, n - 1)]).astype(np.int64) if st.size else np.zeros(0, np.int64)
    if st.size:
        id2 = (data[np.minimum(st + 7, n - 1)].astype(np.int64) | (data[np.minimum(st + 8, n - 1)].astype(np.int64) << 8)
               | (data[np.minimum(st + 9, n - 1)].astype(np.int64) << 16))
        msgid = np.where(v2, id2, data[np.minimum(st + 5, n - 1)].astype(np.int64))
        recv = data[(st - 8)[:, None] + np.arange(8)].copy().view(">u8").reshape(-1).astype(np.float64)
    else:
        msgid, recv = np.zeros(0, np.int64), np.zeros(0)
    return TLog(data, st, np.where(v2, 2, 1), length, msgid, sysid, compid, recv, cut, skipped, runs, first)
