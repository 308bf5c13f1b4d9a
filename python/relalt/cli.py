"""The ``relalt`` command line.

``relalt demo``  runs simulated flights (relalt.sim) through relalt.Pipeline and writes, per
scenario, a per-frame CSV (estimates beside truth), PNG plots like the paper's Figs. 5-9 and a
summary table. With no arguments: the paper's two experiments (paper-stationary, paper-moving) and the
moving one with an AprilTag for a target (paper-moving-marker), into ./relalt-demo.

``relalt run``   replays a real video (or a folder of images) with a telemetry CSV or a flight log
(PX4 .ulg, ArduPilot .bin, MAVLink .tlog), the camera's OpenCV calibration YAML and the
target's length, and writes the same CSV and plots.

``relalt telemetry`` exports a flight log to that telemetry CSV (relalt.cli_telemetry).

``relalt batch`` replays many flights listed in a manifest on Dask (relalt.batch).

Both also write contact.png (where the points were: relalt.plots.contact_sheet) and, with
--overlay, overlay.mp4 (every frame annotated: relalt.plots), made during the main pass.
"""

from __future__ import annotations

import argparse
import re
import sys
from typing import List, Optional, Sequence

from . import _core
from . import batch_cli as _batch_cli
from . import cli_demo as _demo_cli
from . import cli_frame as _frame_cli
from .cli_common import CliError, OneLineParser, _floats, _plt, _warn  # noqa: F401 (relalt.cli.CliError, as before)
from . import cli_help as _help
from . import cli_run as _run_cli
from . import cli_run_io as _run_io
from . import cli_telemetry as _logs_cli
# The commands' modules, and the library under them; these names stay importable from relalt.cli, as before.
from .cli_demo import cmd_demo  # noqa: F401
from .cli_run import cmd_run  # noqa: F401
from .demo import (DEFAULT_OUT, DEMO_SCENARIOS, MARKER, MARKER_SCENARIOS, PAPER_SCENARIOS, SCENARIO_FILTER,  # noqa: F401
                   SCENARIOS, Metric, Summary, demo_scenario, format_summary, pipeline_options, simulate, summarize)
from .figures import write_plots  # noqa: F401
from .replay import (DEG, EXIT_NO_ESTIMATE, RunOptions, _core_tracker_error, _number,  # noqa: F401
                     _run_into, _start_end, _tracker_message, parse_marker, replay)
from .replay_io import TELEMETRY_DOC, read_telemetry_csv, write_csv  # noqa: F401
from .replay_loop import COLUMNS, TRUTH_COLUMNS, Observer, RunPictures, _progress, result_row, run_frames  # noqa: F401


# ---- main -----------------------------------------------------------------------------------------

def _negative_values(argv: Sequence[str]) -> List[str]:
    """`--points -5,10,20,30` as `--points=-5,10,20,30`: argparse takes a value starting with '-'
    that is not a plain number for an option, and refuses."""
    out: List[str] = []
    for tok in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and re.match(r"^-[\d.]", tok):
            out[-1] = f"{out[-1]}={tok}"
        else:
            out.append(tok)
    return out


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="relalt", description=_help.plain(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"relalt {_core.__version__}")
    sub = p.add_subparsers(dest="command")
    _demo_cli.add_parser(sub)
    _run_cli.add_parser(sub)
    _logs_cli.add_parser(sub)
    _batch_cli.add_parser(sub)
    _frame_cli.add_parser(sub)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_negative_values(sys.argv[1:] if argv is None else list(argv)))
    if args.command is None:
        args = parser.parse_args(["demo"])
    try:
        if args.command == "demo":
            return cmd_demo(args)
        if args.command == "run":
            return cmd_run(args)
        if args.command == "telemetry":
            return _logs_cli.cmd_telemetry(args, read_telemetry_csv)
        if args.command == "batch":
            return _batch_cli.cmd_batch(args)
        if args.command == "frame":
            try:
                return _frame_cli.cmd_frame(args, _core, _run_io.Video, CliError)
            except _run_io.RunError as e:
                raise CliError(str(e)) from None
    except CliError as e:
        print(f"relalt: error: {e}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        print(f"relalt: error: {msg}", file=sys.stderr)
        return 2
    parser.error(f"unknown command {args.command}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
