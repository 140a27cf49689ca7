"""Locating SUMO (binaries, tools, data) and building a working environment for its processes.

SUMO comes from the ``eclipse-sumo`` wheel; ``libsumo`` sets ``SUMO_HOME`` to the wheel's data
directory on import. Tools such as ``duaIterate.py`` call ``$SUMO_HOME/bin/*`` directly, and those
binaries need ``PROJ_DATA``/``PROJ_LIB`` to find ``proj.db`` (``notes/sumo-sioux-falls.md``), so every
SUMO process started here gets :func:`sumo_environ`.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

from taopdp.errors import TaopdpError


class SumoNotFoundError(TaopdpError):
    """SUMO (binary, tool or libsumo) is not installed or cannot be run."""


class SimulationError(TaopdpError):
    """A SUMO process failed, or simulation inputs/outputs are inconsistent."""


@lru_cache(maxsize=1)
def sumo_home() -> Path:
    """Root of the SUMO installation (``bin/``, ``tools/``, ``data/``).

    ``TAOPDP_SUMO_HOME`` overrides the search (used by the tests to simulate a missing SUMO).
    """
    override = os.environ.get("TAOPDP_SUMO_HOME")
    if override:
        home = Path(override)
        if (home / "bin").is_dir() and (home / "tools").is_dir():
            return home
        raise SumoNotFoundError(f"SUMO not found at TAOPDP_SUMO_HOME={override} (no bin/ and tools/ there)")
    candidates = []
    try:
        import sumo  # the eclipse-sumo wheel

        candidates.append(Path(sumo.__file__).resolve().parent)
    except ImportError:
        pass
    if os.environ.get("SUMO_HOME"):
        candidates.append(Path(os.environ["SUMO_HOME"]))
    for home in candidates:
        if (home / "bin").is_dir() and (home / "tools").is_dir():
            return home
    raise SumoNotFoundError(
        "SUMO not found: install it with `pip install eclipse-sumo==1.28.0 libsumo==1.28.0 sumolib==1.28.0` "
        "or set SUMO_HOME to a SUMO installation")


def binary(name: str) -> str:
    """Path of a SUMO binary (``sumo``, ``netconvert``, ``duarouter``, ...)."""
    home_bin = None
    try:
        home_bin = sumo_home() / "bin" / name
    except SumoNotFoundError:
        if os.environ.get("TAOPDP_SUMO_HOME"):
            raise
    if home_bin is not None and home_bin.is_file() and os.access(home_bin, os.X_OK):
        return str(home_bin)
    found = shutil.which(name)
    if found:
        return found
    raise SumoNotFoundError(f"SUMO binary {name!r} not found (looked in $SUMO_HOME/bin and PATH); "
                            "install eclipse-sumo or set SUMO_HOME")


def tool(relpath: str) -> str:
    """Path of a SUMO Python tool, e.g. ``assign/duaIterate.py``."""
    path = sumo_home() / "tools" / relpath
    if not path.is_file():
        raise SumoNotFoundError(f"SUMO tool {relpath!r} not found under {sumo_home() / 'tools'}")
    return str(path)


def sumo_environ(base: dict | None = None) -> dict[str, str]:
    """Environment for SUMO processes: ``SUMO_HOME`` and ``PROJ_DATA``/``PROJ_LIB`` set."""
    env = dict(os.environ if base is None else base)
    home = sumo_home()
    env["SUMO_HOME"] = str(home)
    proj = home / "data" / "proj"
    if proj.is_dir():
        env.setdefault("PROJ_DATA", str(proj))
        env.setdefault("PROJ_LIB", str(proj))
    return env


def configure_process_env() -> None:
    """Apply :func:`sumo_environ` to this process (before importing/starting libsumo)."""
    os.environ.update(sumo_environ())


def import_libsumo():
    """Import libsumo with a clear error if it is missing."""
    try:
        configure_process_env()
        import libsumo
    except ImportError as exc:
        raise SumoNotFoundError(f"libsumo is not importable ({exc}); install libsumo==1.28.0") from None
    return libsumo


@lru_cache(maxsize=1)
def sumo_version() -> str:
    """SUMO version string such as ``"1.28.0"`` (from the ``sumo`` binary)."""
    out = subprocess.run([binary("sumo"), "--version"], capture_output=True, text=True,
                         env=sumo_environ(), timeout=60).stdout
    for line in out.splitlines():
        if line.startswith("Eclipse SUMO sumo"):
            return line.split()[-1].lstrip("v")
    return out.splitlines()[0].strip() if out else "unknown"


def run_checked(cmd: list[str], *, cwd: str | os.PathLike | None = None, what: str = "",
                log: str | os.PathLike | None = None, timeout: float | None = None) -> str:
    """Run a SUMO command; raise :class:`SimulationError` with the tail of its output on failure."""
    try:
        proc = subprocess.run(cmd, cwd=cwd, env=sumo_environ(), capture_output=True, text=True,
                              timeout=timeout)
    except FileNotFoundError:
        raise SumoNotFoundError(f"cannot execute {cmd[0]!r}") from None
    except subprocess.TimeoutExpired:
        raise SimulationError(f"{what or Path(cmd[0]).name} did not finish within {timeout} s") from None
    output = (proc.stdout or "") + (proc.stderr or "")
    if log is not None:
        Path(log).write_text(output)
    if proc.returncode != 0:
        tail = " | ".join(line.strip() for line in output.strip().splitlines()[-4:])
        raise SimulationError(f"{what or Path(cmd[0]).name} failed (exit {proc.returncode}): {tail}")
    return output


PYTHON = sys.executable
