"""``relalt telemetry LOG --info``: what a log holds (each topic or message: count, rate, time
span), and what relalt would take from it, with the position's validity over time — the first
command to run on a new log."""

from __future__ import annotations

import os
from typing import Dict, List, Tuple

import numpy as np

from .common import LogError, valid_spans


def _row(name: str, t: np.ndarray, n: int) -> Tuple[str, int, float, float, float]:
    t = t[np.isfinite(t) & (t > 0)] if t is not None else np.zeros(0)  # a zero time stamp is one never set
    if t.size >= 2 and t[-1] > t[0]:
        return name, n, (t.size - 1) / (t[-1] - t[0]), float(t[0]), float(t[-1])
    return name, n, float("nan"), float(t[0]) if t.size else float("nan"), float(t[-1]) if t.size else float("nan")


def _ulog_rows(path: str) -> List[Tuple[str, int, float, float, float]]:
    from .common import require
    pyulog = require("pyulog", "PX4 ULog files")
    import contextlib
    import io
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            u = pyulog.ULog(path)
        except Exception as e:
            raise LogError(f"{os.path.basename(path)}: not a readable ULog file ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    rows = []
    for d in sorted(u.data_list, key=lambda d: (d.name, d.multi_id)):
        name = d.name + (f" (multi_id {d.multi_id})" if d.multi_id else "")
        ts = d.data.get("timestamp")
        rows.append(_row(name, None if ts is None else ts / 1e6, len(ts) if ts is not None else 0))
    return rows


def _dataflash_rows(path: str) -> List[Tuple[str, int, float, float, float]]:
    from . import binlog
    from .dataflash import _time
    with open(path, "rb") as f:
        raw = f.read()
    log = binlog.scan(raw, None)
    rows = []
    for t, fm in sorted(log.formats.items(), key=lambda x: x[1].name):
        if not log.counts.get(t) or fm.name == "FMT":
            continue
        c = log.columns(fm.name, ["TimeUS", "TimeMS", "I", "C"]) if t in log.offsets else None
        tt = _time(c) if c else None
        inst = None if not c else c.get("I", c.get("C"))  # a mount's, a sensor's instance; an EKF core
        kinds = np.unique(inst[np.isfinite(inst)]) if inst is not None and tt is not None else []
        if len(kinds) > 1:  # each instance its own row, as a ULog's multi_id
            col = "I" if "I" in c else "C"
            rows.extend(_row(f"{fm.name} ({col} = {int(k)})", tt[inst == k], int((inst == k).sum())) for k in kinds)
        else:
            rows.append(_row(fm.name, tt, log.counts[t]))
    return rows


def _tlog_rows(path: str) -> List[Tuple[str, int, float, float, float]]:
    from . import mavlog
    mav = mavlog.dialect()
    with open(path, "rb") as f:
        raw = f.read()
    log = mavlog.scan(raw)
    names = {cls.id: cls.msgname for cls in mav.mavlink_map.values()}
    rows = []
    for mid in np.unique(log.msgid):
        sel = log.msgid == mid
        rows.append(_row(names.get(int(mid), f"unknown id {int(mid)}") + " (receive time)",
                         log.recv_us[sel] / 1e6, int(sel.sum())))
    return sorted(rows)


def describe(path: str, fmt: str) -> Tuple[List[str], Dict[str, int]]:
    """The lines of --info for a ulog, dataflash or tlog file, and the counts (topics, messages)."""
    rows = {"ulog": _ulog_rows, "dataflash": _dataflash_rows, "tlog": _tlog_rows}[fmt](path)
    total = sum(r[1] for r in rows)
    what = "topics" if fmt == "ulog" else "message types"
    kinds = len({r[0].split(" (")[0] for r in rows})  # (instances are rows of their own)
    lines = [f"{os.path.basename(path)} ({fmt}, {os.path.getsize(path)} bytes): {kinds} {what}, {total} messages"]
    w = max([len(r[0]) for r in rows] + [10])
    lines.append(f"  {'name':<{w}} {'count':>8} {'rate [Hz]':>10}  time span [s]")
    for name, n, rate, t0, t1 in rows:
        span = f"{t0:.3f}..{t1:.3f}" if np.isfinite(t0) else "-"
        lines.append(f"  {name:<{w}} {n:>8} {rate:>10.1f}  {span}" if np.isfinite(rate) else
                     f"  {name:<{w}} {n:>8} {'-':>10}  {span}")
    return lines, {"rows": len(rows), "messages": total}


def usage_lines(tel) -> List[str]:
    """What relalt takes from the log (the reader's notes) and the position's validity over time."""
    lines = ["relalt would use:"] + [f"  {n}" for n in tel.notes]
    ok = tel.position_valid
    if ok.all():
        lines.append(f"  position valid throughout ({tel.t[0]:.3f}..{tel.t[-1]:.3f} s)")
    elif not ok.any():
        lines.append("  position valid: never (h still works: attitude and gimbal are enough)")
    else:
        spans = valid_spans(tel.t, ok)
        lines.append(f"  position valid in {100.0 * ok.mean():.0f} % of the samples: "
                     + ", ".join(f"{a:.3f}..{b:.3f} s" for a, b in spans[:8]) + (" ..." if len(spans) > 8 else ""))
    lines.append(f"  geodetic origin: {'lat %.7f, lon %.7f, alt %.2f m' % tel.origin if tel.origin else 'none (no latitude/longitude for the target)'}")
    return lines
