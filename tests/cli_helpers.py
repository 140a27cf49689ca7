"""Helpers for tests that run the command line in-process (``from cli_helpers import ...`` works
anywhere under ``tests/``: pytest puts ``tests/`` on ``sys.path`` when it loads ``tests/conftest.py``)."""

from __future__ import annotations

import json
import sys

from taopdp.cli import main

__all__ = ["run_main", "strict_loads", "taopdp"]


def run_main(argv: list[str]) -> int:
    """Run the console entry point in-process with ``argv`` and return the exit code a shell would
    see: ``SystemExit(None)`` is 0, an integer is itself, a message is 1."""
    old, sys.argv = sys.argv, ["taopdp", *argv]
    try:
        main()
        return 0
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = old


def taopdp(argv: list[str], capsys) -> tuple[int, str, str]:
    """:func:`run_main` with its output captured by pytest's ``capsys``: exit code, stdout, stderr."""
    code = run_main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def strict_loads(text: str):
    """``json.loads`` that refuses ``NaN``/``Infinity`` (Python's reader accepts them)."""

    def refuse(const):
        raise ValueError(f"not strict JSON: {const}")

    return json.loads(text, parse_constant=refuse)
