"""The instance library: the instances shipped inside the package (``taopdp/data/instances``),
by name.

Every command that takes an instance file also takes a library name: :func:`resolve` turns a
command-line argument into a file, trying it as a path first::

    >>> from taopdp import library
    >>> library.names()
    ('anaheim', 'berlin-friedrichshain', 'chicago-sketch', 'sioux', 'sioux-gv', 'sioux-gv-c1800')
    >>> library.load("sioux").uavs[0].start
    4

In a checkout, ``instances/NAME.json`` is a link to the same file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from taopdp.errors import TaopdpError
from taopdp.instance import Instance, load_instance
from taopdp.resources import data_path


class UnknownInstanceError(TaopdpError):
    """A name that is neither an existing file nor a shipped instance."""


@dataclass(frozen=True)
class Entry:
    """One shipped instance as ``taopdp instances`` lists it."""

    name: str
    nodes: int
    edges: int
    uavs: int
    description: str


def _folder() -> Path:
    return data_path("instances")


def names() -> tuple[str, ...]:
    """Names of the shipped instances, sorted (the file names without ``.json``)."""
    return tuple(sorted(p.stem for p in _folder().glob("*.json")))


def _unknown(name: str, problem: str) -> UnknownInstanceError:
    return UnknownInstanceError(f"{name}: {problem} (known: {', '.join(names())}; see `taopdp instances`)")


def path(name: str) -> Path:
    """The file of the shipped instance ``name``.

    Raises
    ------
    UnknownInstanceError
        When no shipped instance has that name; the message lists the names.
    """
    if name not in names():
        raise _unknown(name, "not a shipped instance")
    return _folder() / f"{name}.json"


def load(name: str) -> Instance:
    """The shipped instance ``name`` (see :func:`names`)."""
    return load_instance(path(name))


def resolve(arg: str | os.PathLike[str]) -> Path:
    """The instance file a command-line argument means: ``arg`` itself when it is an existing
    path, else the shipped instance of that name.

    Raises
    ------
    UnknownInstanceError
        When ``arg`` is neither; the one-line message lists the shipped names.
    """
    p = Path(arg)
    if p.exists():
        return p
    if str(arg) not in names():
        raise _unknown(str(arg), "no such file, and not a shipped instance name")
    return path(str(arg))


def entries() -> list[Entry]:
    """Every shipped instance with its size (loads each one)."""
    out = []
    for name in names():
        inst = load(name)
        out.append(Entry(name, len(inst.network.nodes), inst.network.n_edges, len(inst.uavs), inst.description))
    return out
