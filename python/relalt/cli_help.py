"""Help texts of the command line: the modules' docstrings, shown by ``--help``, as plain text
(their reStructuredText markup, ``literal`` and :func:`role`, removed)."""

from __future__ import annotations

import re


def plain(doc: str) -> str:
    """doc without reStructuredText inline markup: ``x`` and :role:`x` (or `~x`) become x."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", doc)
    return re.sub(r"``([^`]+)``", r"\1", text)
