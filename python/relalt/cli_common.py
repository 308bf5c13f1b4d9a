"""What every command of the command line shares: the user error (one line, exit status 2), a
warning line, a list of numbers from an option, matplotlib if installed, the parser whose
complaints are one line (OneLineParser). A leaf: it imports no other relalt module, so the
commands' modules import it and not relalt.cli."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any, List


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def _warn(msg: str) -> None:
    print(f"relalt: {msg}", file=sys.stderr)


def _floats(text: str, n: int, what: str) -> List[float]:
    try:
        v = [float(x) for x in text.replace(" ", "").split(",")]
    except ValueError:
        raise CliError(f"{what} must be {n} comma-separated numbers, got {text!r}") from None
    if len(v) != n or not all(math.isfinite(x) for x in v):
        raise CliError(f"{what} must be {n} comma-separated finite numbers, got {text!r}")
    return v


def _plt() -> Any:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    return plt


class OneLineParser(argparse.ArgumentParser):
    """argparse whose complaints are one line (`relalt: error: …`, exit 2) naming the option,
    not a usage dump; the subcommands' parsers are of this class too."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"relalt: error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)
