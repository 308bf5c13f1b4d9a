"""``relalt run``: its arguments (relalt.replay_args: one per RunOptions field) and the command
(relalt.replay does the work)."""

from __future__ import annotations

import argparse
from typing import Any

from . import replay_args as _replay_args
from .replay import replay


def add_parser(sub: Any) -> None:
    r = sub.add_parser("run", help=_replay_args.HELP, **_replay_args.PARSER)
    _replay_args.add_arguments(r)


def cmd_run(args: argparse.Namespace) -> int:
    """relalt run (relalt.cli's docstring): the parsed options, replayed by relalt.replay."""
    return replay(_replay_args.options(args)).exit_status
