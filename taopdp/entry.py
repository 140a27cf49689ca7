"""The ``taopdp`` console script: a Ctrl-C while the program is still loading is an interrupt too.

Importing :mod:`taopdp.cli` (typer, rich, numpy, the registries) takes a few tenths of a second; a
Ctrl-C in that window would otherwise end in Python's traceback. This module imports nothing of
taopdp before the guard is in place.
"""

from __future__ import annotations

import sys


def main() -> None:
    """Load the CLI and run it; Ctrl-C while loading: one line ``interrupted``, exit 130."""
    try:
        from taopdp import cli

        cli.AS_PROGRAM = True
        cli.main()                 # handles Ctrl-C itself once it runs; this catches what comes before
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(130)
