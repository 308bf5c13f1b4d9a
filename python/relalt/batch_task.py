"""One flight of a batch, as a worker runs it: `relalt run`'s own code (relalt.replay) into a temporary
folder, then renamed to DIR/NAME, so that DIR/NAME is either absent, an older complete result, or the
new complete result — never half written. DIR/NAME/batch.json, written last into the temporary
folder, holds the content key of what made it (inputs, options, relalt version): a rerun whose key
matches skips the flight.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import shutil
import socket
import time
import uuid
from typing import Any, Dict, List

import numpy as np

from . import _core
from .batch_manifest import parse_args, run_parser
from .cli_common import CliError
from .replay import replay
from .replay_args import options as run_options

DONE = "batch.json"
TMP_PREFIX = ".tmp-"
#: bumped when the outputs of the same inputs change for a reason the key does not see
FORMAT = 1
STATUS_NAMES = list(_core.PipelineStatus.__members__)
INPUTS = ("video", "telemetry", "intrinsics")


def _digest_file(h: Any, path: str) -> None:
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)


def digest(path: str) -> str:
    """sha256 of a file, or of a folder's files (names and contents, sorted); 'missing' if absent
    (then `relalt run` says so)."""
    h = hashlib.sha256()
    if os.path.isdir(path):
        for name in sorted(os.listdir(path)):
            p = os.path.join(path, name)
            if os.path.isfile(p):
                h.update(name.encode() + b"\0")
                _digest_file(h, p)
    elif os.path.isfile(path):
        _digest_file(h, path)
    else:
        return "missing"
    return h.hexdigest()


def content_key(args: Any) -> str:
    """What the outputs are a function of: the inputs' contents, every parsed option (so that
    --latency 0.05 and --latency 5e-2 agree) but the output folder, and relalt's version."""
    opts = {k: v for k, v in sorted(vars(args).items()) if k not in INPUTS + ("out",)}
    doc = {"format": FORMAT, "relalt": _core.__version__, "options": opts,
           "inputs": {k: digest(getattr(args, k)) for k in INPUTS}}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()


def record(name: str, state: str, **kw: Any) -> Dict[str, Any]:
    """A summary row (every key present, so that a table of them is rectangular)."""
    r: Dict[str, Any] = {"name": name, "state": state, "error": "", "frames": 0, "estimated": 0,
                         "h_median": math.nan, "h_min": math.nan, "h_max": math.nan}
    r.update({f"n_{s}": 0 for s in STATUS_NAMES})
    r.update({"seconds": math.nan, "worker": "", "key": ""})
    r.update(kw)
    return r


def summarize(frames_csv: str) -> Dict[str, Any]:
    """The summary figures of a `relalt run` frames.csv."""
    with open(frames_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    h = np.array([float(r["altitude"]) for r in rows if r["altitude"]], dtype=float)
    out: Dict[str, Any] = {"frames": len(rows), "estimated": int(h.size)}
    if h.size:
        out.update(h_median=float(np.median(h)), h_min=float(h.min()), h_max=float(h.max()))
    st = [int(r["status"]) for r in rows]
    for s in STATUS_NAMES:
        out[f"n_{s}"] = st.count(int(_core.PipelineStatus.__members__[s]))
    return out


def _publish(tmp: str, final: str) -> None:
    """tmp becomes final; an older final is moved aside first (a rename cannot replace a folder)
    and removed after."""
    old = None
    if os.path.exists(final):
        old = f"{os.path.dirname(final)}{os.sep}{TMP_PREFIX}old-{os.path.basename(final)}-{uuid.uuid4().hex[:8]}"
        os.rename(final, old)
    os.rename(tmp, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _first_line(e: BaseException) -> str:
    msg = str(e).splitlines()[0] if str(e) else ""
    user = isinstance(e, (CliError, ValueError, OSError))
    return msg if user and msg else f"{type(e).__name__}: {msg}".rstrip(": ")


def run_flight(name: str, argv: List[str], out: str) -> Dict[str, Any]:
    """Replays one flight (`relalt run` argv without --out) into out/name; its summary record.
    Never raises for a flight's own problem: the record's state is 'failed' and error says why."""
    worker = f"{socket.gethostname()}:{os.getpid()}"
    t0 = time.perf_counter()
    args, err = parse_args(run_parser(), argv)
    if args is None:
        return record(name, "failed", error=err, worker=worker)
    final = os.path.join(out, name)
    key = content_key(args)
    try:
        with open(os.path.join(final, DONE)) as f:
            done = json.load(f)
        if done.get("key") == key:
            return dict(done["record"], state="skipped", seconds=time.perf_counter() - t0, worker=worker)
    except (OSError, ValueError, KeyError, TypeError):
        pass  # no complete result of these inputs: compute it
    tmp = os.path.join(out, f"{TMP_PREFIX}{name}-{uuid.uuid4().hex[:8]}")
    options = run_options(args)
    options.out = tmp
    log = io.StringIO()
    try:
        # One flight per process at a time (threads_per_worker=1): swapping sys.stdout is safe.
        with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            replay(options)
        rec = record(name, "done", **summarize(os.path.join(tmp, "frames.csv")), key=key)
        rec.update(seconds=time.perf_counter() - t0, worker=worker)
        with open(os.path.join(tmp, DONE), "w") as f:
            json.dump({"key": key, "record": rec, "argv": argv, "log": log.getvalue()}, f, indent=1)
        _publish(tmp, final)
        return rec
    except Exception as e:  # a flight's failure, whatever it is, is its row's error: the others go on
        shutil.rmtree(tmp, ignore_errors=True)
        return record(name, "failed", error=_first_line(e), seconds=time.perf_counter() - t0, worker=worker, key=key)
