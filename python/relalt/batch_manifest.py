"""The ``relalt batch`` manifest: a CSV, one row per flight (docs/batch.md has the full list).

Columns: ``video``, ``telemetry``, ``intrinsics`` (required; a relative path resolves against the
manifest's folder); ``name`` (the flight's output folder DIR/NAME; default: the video's file name
without extension); every other column is a ``relalt run`` option by its long name
(``length``, ``points``, ``latency``, ``refine``, ``pixel_sigma`` or ``pixel-sigma``, ...; an empty
cell: that option's default; a flag such as ``no_plots``: 1/true/yes or 0/false/no/empty); and
``options``: more ``relalt run`` arguments as on a command line (``--refine corner --overlay``).

A column that is not one of those makes the manifest unreadable (a misspelt option would otherwise
be ignored for every flight); a row whose values ``relalt run`` would refuse (an unknown option in
``options``, a bad number, a missing target) gets its own error and is not run.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import os
import shlex
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

from . import replay_args as _run_args

REQUIRED = ("video", "telemetry", "intrinsics")  #: paths, resolved against the manifest's folder
NAME, OPTIONS = "name", "options"
TRUE, FALSE = ("1", "true", "yes", "y", "on"), ("", "0", "false", "no", "n", "off")
#: run options that the batch sets itself
RESERVED = {"out": "the batch writes each flight to DIR/NAME"}


class ManifestError(Exception):
    """The manifest as a whole cannot be read (exit status 2)."""


@dataclass
class Flight:
    """One manifest row: the `relalt run` arguments that replay it (all but --out), or why not."""

    line: int                          #: the row's line in the manifest
    name: str
    argv: List[str] = field(default_factory=list)
    error: str = ""                    #: non-empty: the row is not run


def run_parser() -> argparse.ArgumentParser:
    """The `relalt run` parser (relalt.replay_args), so that a row is checked by exactly what `relalt run` checks."""
    return _run_args.parser()


def parse_args(parser: argparse.ArgumentParser, argv: List[str]) -> Tuple[Optional[argparse.Namespace], str]:
    """(args, "") or (None, argparse's one-line complaint): argparse reports by exiting."""
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            return parser.parse_args(argv), ""
    except SystemExit:
        lines = [x for x in err.getvalue().splitlines() if x.strip()]
        return None, lines[-1].split("error: ", 1)[-1] if lines else "invalid arguments"


def read(path: str) -> List[Flight]:
    """The flights of manifest `path`, in order; ManifestError when it cannot be read at all."""
    if not os.path.isfile(path):
        raise ManifestError(f"manifest not found: {path}")
    base = os.path.dirname(os.path.abspath(path))
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = [h.strip() for h in next(reader, [])]
            rows = [(reader.line_num, r) for r in reader if any(x.strip() for x in r)]
    except (UnicodeDecodeError, csv.Error) as e:
        raise ManifestError(f"{path}: not a CSV manifest ({e})") from None
    parser = run_parser()
    known = _run_args.columns()
    _check_header(path, header, known)
    flights = [_flight(line, dict(zip(header, r)), len(r), len(header), base, parser, known) for line, r in rows]
    if not flights:
        raise ManifestError(f"{path}: no flights (a header row, then one row per flight)")
    seen: Dict[str, int] = {}
    for fl in flights:
        if fl.name in seen and not fl.error:
            fl.error = f"name {fl.name!r} is also the name of line {seen[fl.name]}'s flight (names must be unique)"
        seen.setdefault(fl.name, fl.line)
    return flights


def _check_header(path: str, header: List[str], known: Dict[str, Tuple[str, bool]]) -> None:
    if not any(header):
        raise ManifestError(f"{path}: empty manifest")
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise ManifestError(f"{path}: missing column(s) {', '.join(missing)} (header: {', '.join(header)})")
    for c in header:
        if c in RESERVED:
            raise ManifestError(f"{path}: column {c!r} is not allowed: {RESERVED[c]}")
        if c not in known and c not in (NAME, OPTIONS):
            raise ManifestError(f"{path}: unknown column {c!r}: not a `relalt run` option, nor name or options "
                                "(docs/batch.md)")
    dup = sorted({c for c in header if header.count(c) > 1})
    if dup:
        raise ManifestError(f"{path}: column(s) {', '.join(dup)} given twice")


def _flight(line: int, row: Dict[str, str], cells: int, width: int, base: str,
            parser: argparse.ArgumentParser, known: Dict[str, Tuple[str, bool]]) -> Flight:
    video = row.get("video", "").strip()
    name = row.get(NAME, "").strip() or os.path.splitext(os.path.basename(os.path.normpath(video)))[0]
    fl = Flight(line, name)
    if cells != width:
        fl.error = f"line {line} has {cells} cells, the header {width}"
        return fl
    argv: List[str] = []
    for col, value in row.items():
        value = value.strip()
        if col in REQUIRED:
            if not value:
                fl.error = f"column {col!r} is empty"
                return fl
            value = os.path.join(base, os.path.expanduser(value))  # an absolute path stays as it is
        if col in (NAME, OPTIONS):
            continue
        flag, is_flag = known[col]
        if is_flag:  # a flag: --no-plots, --overlay
            if value.lower() not in TRUE + FALSE:
                fl.error = f"column {col!r}: {value!r} is not a yes/no value (1/0, true/false, yes/no)"
                return fl
            if value.lower() in TRUE:
                argv.append(flag)
        elif value:
            argv.append(f"{flag}={value}")  # '=' so that a value starting with '-' is a value
    try:
        extra = shlex.split(row.get(OPTIONS, ""))
    except ValueError as e:
        fl.error = f"column 'options': {e}"
        return fl
    if any(a == "--out" or a.startswith("--out=") for a in extra):
        fl.error = f"column 'options': --out is not allowed: {RESERVED['out']}"
        return fl
    argv += extra
    if not name or name.startswith(".") or os.sep in name or (os.altsep and os.altsep in name):
        fl.error = f"name {name!r} is not a folder name (no '/', not starting with '.')"
        return fl
    args, err = parse_args(parser, argv)
    if args is None:
        fl.error = err
        return fl
    fl.argv = argv
    return fl
