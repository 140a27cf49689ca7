"""Output paths are checked before any work starts, and written whole or not at all.

Every command that writes checks its output paths first (:func:`check_file`, :func:`check_folder`)
so that a wrong path fails in one line (exit 2) before minutes of solving, never after. ``-``
means standard output where a command writes one file (:data:`STDOUT`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from taopdp.errors import TaopdpError

#: The path that means "standard output".
STDOUT = "-"


class OutputPathError(TaopdpError):
    """An output path that cannot be written (names the option and the path)."""


def _writable_folder(folder: Path, option: str, path: Path) -> None:
    probe = folder
    while not probe.exists():                    # the nearest existing ancestor must be a writable folder
        probe = probe.parent
    if not probe.is_dir():
        raise OutputPathError(f"{option}: {path}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputPathError(f"{option}: {path}: folder {probe} is not writable")


def check_file(path: str | os.PathLike[str] | None, option: str, *, stdout: bool = False) -> None:
    """Refuse a file output that cannot be written: a folder, a read-only file or folder, a file
    where a folder is needed, or ``-`` where standard output makes no sense."""
    if path is None:
        return
    if str(path) == STDOUT:
        if stdout:
            return
        raise OutputPathError(f"{option}: '-' (standard output) is not possible here; give a file name")
    p = Path(path)
    if p.is_dir():
        raise OutputPathError(f"{option}: {p} is a folder; give a file name")
    if p.exists() and not os.access(p, os.W_OK):
        raise OutputPathError(f"{option}: {p} is not writable")
    _writable_folder(p.parent if str(p.parent) else Path("."), option, p)


def check_folder(path: str | os.PathLike[str] | None, option: str) -> None:
    """Refuse a folder output that cannot be created or written (an existing file, read-only)."""
    if path is None:
        return
    if str(path) == STDOUT:
        raise OutputPathError(f"{option}: '-' (standard output) is not possible here; give a folder")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputPathError(f"{option}: {p} is a file; give a folder")
    _writable_folder(p, option, p)


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically (a temporary file renamed into place), or to standard
    output when ``path`` is ``-``."""
    if str(path) == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    from taopdp.instance import atomic_write_text

    atomic_write_text(path, text)
