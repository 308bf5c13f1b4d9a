"""`relalt --help` and each command's --help: plain text (no reStructuredText markup left from the
docstrings they show) and the noise options' defaults given."""

from __future__ import annotations

import contextlib
import io
import re

import pytest

from relalt import cli, cli_help


def help_of(*argv):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as e:
        cli.main([*argv, "--help"])
    assert e.value.code == 0
    return out.getvalue()


@pytest.mark.parametrize("argv", [(), ("demo",), ("run",), ("telemetry",), ("batch",)])
def test_help_has_no_restructuredtext_markup(argv):
    text = help_of(*argv)
    assert not re.search(r"``|:(func|data|class|mod|meth):`", text), text


def test_run_help_gives_the_sigma_defaults():
    text = " ".join(help_of("run").split())
    # --pixel-sigma has no number: by default each point's own covariance, from the tracker.
    assert re.search(r"--pixel-sigma [A-Z_]+ [^(]*\(default: each point's own covariance, frame by frame, from the "
                     r"tracker's evidence", text)
    for option, default in [("--attitude-sigma", "0.3"), ("--gimbal-sigma", "0.1"),
                            ("--position-sigma", "0.5"), ("--altitude-sigma", "0.5"), ("--accel-psd", "0.05")]:
        assert re.search(re.escape(option) + r" [A-Z_]+ [^-]*\(default: " + re.escape(default) + r"\)", text), option


def test_plain_removes_the_markup():
    assert cli_help.plain("``relalt run`` and :func:`contact_sheet`, :data:`~relalt.COLOURS`") == \
        "relalt run and contact_sheet, relalt.COLOURS"
