"""The ``relalt batch`` command line (relalt.batch does the work; Dask is imported only when it runs)."""

from __future__ import annotations

import argparse
from typing import Any


def add_parser(sub: Any) -> None:
    from . import batch_manifest
    from . import cli_help as _help
    b = sub.add_parser("batch", help="replay many flights (a manifest CSV) on Dask: one `relalt run` per flight",
                       description="Replays every flight of a manifest as `relalt run` does, on a local Dask "
                                   "cluster or on --scheduler's; prints a summary table; a rerun skips the flights "
                                   "whose outputs are complete and of the same inputs (content hash).",
                       epilog=_help.plain(batch_manifest.__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    b.add_argument("manifest", help="manifest CSV: one row per flight (docs/batch.md)")
    b.add_argument("--out", required=True, help="output folder: DIR/NAME per flight, DIR/summary.csv")
    b.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:8786); default: a local cluster")
    b.add_argument("--workers", type=int, default=None,
                   help="local cluster: worker processes (default: one per core), one thread each")


def cmd_batch(args: argparse.Namespace) -> int:
    from . import batch
    from .cli_common import CliError
    try:
        return batch.main(args)
    except batch.ManifestError as e:
        raise CliError(str(e)) from None
