"""relalt.replay from Python: RunOptions is `relalt run`'s options (the same names, order and
defaults; a bool field is a flag), and replay() is `relalt run` (the same files)."""

from __future__ import annotations

import argparse
import dataclasses

import pytest

from relalt import cli, replay_args
from relalt.replay import RunOptions, replay

REQUIRED = ["--video", "v", "--telemetry", "t", "--intrinsics", "i"]


def _run_subparser() -> argparse.ArgumentParser:
    # The test may read argparse's internals (the library may not): the parser `relalt run` has.
    p = cli.build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices["run"]


@pytest.mark.parametrize("make", [_run_subparser, replay_args.parser], ids=["relalt run", "replay_args.parser"])
def test_the_fields_are_the_options_of_relalt_run(make):
    p = make()
    actions = [a for a in p._actions if a.dest != "help"]
    fields = dataclasses.fields(RunOptions)
    assert [a.dest for a in actions] == [f.name for f in fields]
    for a, f in zip(actions, fields):
        assert a.option_strings == ["--" + f.name.replace("_", "-")], f.name
        assert (a.nargs == 0) == (f.type == "bool"), f.name  # a flag exactly where the field is a bool
        assert a.required == (f.default is dataclasses.MISSING), f.name
        if not a.required:
            assert a.default == f.default and type(a.default) is type(f.default), f.name
    assert vars(p.parse_args(REQUIRED)) == dataclasses.asdict(RunOptions("v", "t", "i"))


def test_the_two_parsers_say_the_same():
    a, b = _run_subparser(), replay_args.parser()
    assert a.prog == b.prog == "relalt run"
    assert a.format_help() == b.format_help()
    assert type(a) is type(b)


def test_options_of_a_command_line():
    args = cli.build_parser().parse_args(["run"] + REQUIRED + ["--points", "1,2,3,4", "--length", "0.5", "--overlay"])
    o = replay_args.options(args)
    assert o == RunOptions("v", "t", "i", points="1,2,3,4", length=0.5, overlay=True)
    assert replay_args.columns()["pixel-sigma"] == replay_args.columns()["pixel_sigma"] == ("--pixel-sigma", False)
    assert replay_args.columns()["no_plots"] == ("--no-plots", True)


def test_replay_checks_as_relalt_run(tmp_path, capsys):
    o = RunOptions(str(tmp_path / "none.mp4"), str(tmp_path / "t.csv"), str(tmp_path / "k.yaml"),
                   points="1,2,3,4", length=0.5, out=str(tmp_path / "out"))
    with pytest.raises(cli.CliError) as e:
        replay(o)
    assert cli.main(["run", "--video", o.video, "--telemetry", o.telemetry, "--intrinsics", o.intrinsics,
                     "--points", o.points, "--length", "0.5", "--out", o.out]) == 2
    assert capsys.readouterr().err == f"relalt: error: {e.value}\n"
    assert not (tmp_path / "out").exists()
