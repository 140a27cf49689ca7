"""One unit convention for time options (issue 9): seconds unless the option's name gives the
unit (``--start-min``, ``--hours``); every time option's help names its unit; the old minute
spellings of ``mfd --start`` and ``experiment --first/--spacing`` are gone (they would now read
as seconds)."""

from __future__ import annotations

import re

import pytest
import typer

from taopdp.cli import app

#: option-name words that denote a time
TIME_WORDS = ("start", "first", "spacing", "time-limit", "decay", "budget", "horizon", "hours", "period",
              "skip-hours", "rerouting-period")


def _commands(cmd, prefix: str = ""):
    if hasattr(cmd, "commands"):          # a group (typer ships its own click)
        for name, sub in cmd.commands.items():
            yield from _commands(sub, f"{prefix} {name}".strip())
    else:
        yield prefix, cmd


def _time_options():
    root = typer.main.get_command(app)
    for name, cmd in _commands(root):
        for p in cmd.params:
            if getattr(p, "param_type_name", "") != "option":
                continue
            long = max(p.opts, key=len).lstrip("-")
            if any(long == w or long.startswith(w + "-") or long.endswith("-" + w) for w in TIME_WORDS):
                yield name, long, p.help or ""


def test_time_options_found():
    names = {(c, o) for c, o, _ in _time_options()}
    assert {("run", "start"), ("mfd", "start-min"), ("experiment", "first-min"),
            ("experiment", "spacing-min"), ("simulate run", "hours")} <= names


@pytest.mark.parametrize(("command", "option", "help_text"), list(_time_options()))
def test_unit_in_name_or_seconds_in_help(command, option, help_text):
    if option.endswith("-min"):
        assert re.search(r"\bminutes?\b|\bmin\b", help_text), (command, option, help_text)
    elif option.endswith("hours"):
        assert "hour" in help_text.lower() or not help_text, (command, option, help_text)
    else:
        assert re.search(r"\bs\b|\bseconds?\b", help_text), (command, option, help_text)


@pytest.mark.parametrize("argv", [["mfd", "--start", "5"], ["experiment", "--first", "5"],
                                  ["experiment", "--spacing", "5"]])
def test_old_minute_spellings_are_gone(argv):
    from typer.testing import CliRunner

    res = CliRunner().invoke(app, argv)
    assert res.exit_code == 2 and "No such option" in res.output
