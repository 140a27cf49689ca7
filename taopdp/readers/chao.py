"""Orienteering benchmark readers: Chao, Golden & Wasil (1996) TOP and Tsiligirides (1984) OP.

Both formats are plain text, one point per line ``x y score`` (tab or space separated; CRLF is
fine). They differ in the header and in which point is the end:

``top`` (``data/benchmarks/top_chao1996/TOP_format_README.txt``)
    three header lines ``n N``, ``m M``, ``tmax T`` (N points including start and end, M paths,
    time budget T per path), then N point lines. The **first** point is the start, the **last**
    point is the end.
``op`` (``data/benchmarks/op_tsiligirides1984/OP_format_README.txt``)
    one header line ``Tmax P`` (P = number of paths, 1 for the Tsiligirides sets), then the point
    lines. The **first** point is the start, the **second** point is the end.

Distances are Euclidean and, as in the literature that reports optima for these sets, *not*
rounded: double-precision ``hypot``. A route is feasible when its length is ``<= tmax``; some
published values need a route whose length is exactly ``tmax`` (see the benchmark SOURCE.md),
so any check must allow float noise at equality (:data:`taopdp.formulations.base.BUDGET_TOL`).

``parse_*`` functions turn a file's text into plain data (:class:`OrienteeringData`), ``read_*``
functions read a file and parse it; :func:`taopdp.importers.instance_from_chao` turns the data
into an :class:`~taopdp.instance.Instance`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

from taopdp.errors import InstanceError

#: header keys of the TOP format, in file order
_TOP_HEADER = ("n", "m", "tmax")


@dataclass(frozen=True)
class OrienteeringData:
    """One orienteering benchmark instance as read from its file.

    ``points[k]`` is ``(x, y, score)`` of file row ``k`` (0-based); ``start``/``end`` index into
    ``points``.
    """

    name: str
    fmt: str                                   # "top" or "op"
    points: tuple[tuple[float, float, float], ...]
    vehicles: int
    tmax: float
    start: int
    end: int

    def distance(self, a: int, b: int) -> float:
        """Unrounded Euclidean distance between points ``a`` and ``b`` (0-based)."""
        pa, pb = self.points[a], self.points[b]
        return math.hypot(pa[0] - pb[0], pa[1] - pb[1])

    def reachable_bound(self, tol: float = 1e-9) -> float:
        """UB0: total score of the points ``i`` with ``d(start, i) + d(i, end) <= tmax + tol``.

        No route can collect a point outside this set, so a value equal to UB0 is optimal.
        """
        return sum(p[2] for i, p in enumerate(self.points)
                   if i not in (self.start, self.end)
                   and self.distance(self.start, i) + self.distance(i, self.end) <= self.tmax + tol)


def _read(path: Path) -> str:
    """Text of ``path``; :class:`InstanceError` when it is missing or unreadable."""
    src = str(path)
    if not path.is_file():
        raise InstanceError(src, "", "file not found" if not path.exists() else "not a regular file")
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InstanceError(src, "", f"cannot read file ({exc.__class__.__name__})") from None


def _lines(text: str, src: str) -> list[tuple[int, list[str]]]:
    """Non-blank lines as ``(line_number, fields)``."""
    rows = [(no, raw.split()) for no, raw in enumerate(text.splitlines(), 1) if raw.strip()]
    if not rows:
        raise InstanceError(src, "", "empty file (expected an orienteering instance)")
    return rows


def _number(src: str, where: str, text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InstanceError(src, where, f"{what}: expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise InstanceError(src, where, f"{what}: must be finite, got {text!r}")
    return v


def _count(src: str, where: str, text: str, what: str, minimum: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise InstanceError(src, where, f"{what}: expected an integer, got {text!r}") from None
    if v < minimum:
        raise InstanceError(src, where, f"{what}: must be >= {minimum}, got {v}")
    return v


def _points(src: str, rows: list[tuple[int, list[str]]]) -> tuple[tuple[float, float, float], ...]:
    pts = []
    for no, f in rows:
        where = f"line {no}"
        if len(f) != 3:
            raise InstanceError(src, where, f"expected 3 columns 'x y score', got {len(f)}: {' '.join(f)!r}")
        x = _number(src, where, f[0], "x")
        y = _number(src, where, f[1], "y")
        s = _number(src, where, f[2], "score")
        if s < 0:
            raise InstanceError(src, where, f"score: must be >= 0, got {f[2]!r}")
        pts.append((x, y, s))
    return tuple(pts)


def _detect(rows: list[tuple[int, list[str]]], src: str) -> str:
    no, first = rows[0]
    if first and first[0].lower() == "n":
        return "top"
    if len(first) == 2:
        return "op"
    raise InstanceError(src, f"line {no}",
                        f"unrecognised header {' '.join(first)!r} (expected 'n N' (TOP) or 'Tmax P' (OP))")


def detect_format(path: str | os.PathLike[str]) -> str:
    """``"top"`` if the file starts with an ``n N`` line, ``"op"`` if with two numbers."""
    path = Path(path)
    return _detect(_lines(_read(path), str(path)), str(path))


def parse_top(text: str, name: str = "top", src: str = "<text>") -> OrienteeringData:
    """A Chao et al. TOP instance from its text (header ``n N`` / ``m M`` / ``tmax T``; start
    first, end last). ``name`` becomes :attr:`OrienteeringData.name`; ``src`` names the file in
    error messages."""
    rows = _lines(text, src)
    if len(rows) < 3:
        raise InstanceError(src, "header",
                            f"expected 3 header lines 'n N', 'm M', 'tmax T', got {len(rows)} line(s)")
    values = {}
    for (no, f), key in zip(rows[:3], _TOP_HEADER, strict=True):
        if len(f) != 2 or f[0].lower() != key:
            raise InstanceError(src, f"line {no}",
                                f"expected header line '{key} <value>', got {' '.join(f)!r}")
        values[key] = f[1]
    n = _count(src, f"line {rows[0][0]}", values["n"], "n (number of points)", 2)
    m = _count(src, f"line {rows[1][0]}", values["m"], "m (number of paths)", 1)
    tmax = _number(src, f"line {rows[2][0]}", values["tmax"], "tmax")
    if tmax <= 0:
        raise InstanceError(src, f"line {rows[2][0]}", f"tmax: must be > 0, got {values['tmax']!r}")
    pts = _points(src, rows[3:])
    if len(pts) != n:
        raise InstanceError(src, "n", f"header says {n} points, file has {len(pts)} point lines")
    return OrienteeringData(name, "top", pts, m, tmax, 0, n - 1)


def parse_op(text: str, name: str = "op", src: str = "<text>") -> OrienteeringData:
    """A Tsiligirides OP instance from its text (header ``Tmax P``; start first, end second);
    ``name`` and ``src`` as in :func:`parse_top`."""
    rows = _lines(text, src)
    no, head = rows[0]
    if len(head) != 2:
        raise InstanceError(src, f"line {no}", f"expected header line 'Tmax P', got {' '.join(head)!r}")
    tmax = _number(src, f"line {no}", head[0], "Tmax")
    if tmax <= 0:
        raise InstanceError(src, f"line {no}", f"Tmax: must be > 0, got {head[0]!r}")
    paths = _count(src, f"line {no}", head[1], "P (number of paths)", 1)
    pts = _points(src, rows[1:])
    if len(pts) < 2:
        raise InstanceError(src, "points", f"need at least a start and an end point, got {len(pts)}")
    return OrienteeringData(name, "op", pts, paths, tmax, 0, 1)


def parse_orienteering(text: str, fmt: str | None = None, name: str = "instance",
                       src: str = "<text>") -> OrienteeringData:
    """A TOP or OP instance from its text; ``fmt`` is ``"top"``, ``"op"`` or ``None`` (detect it
    from the header); ``name`` and ``src`` as in :func:`parse_top`."""
    fmt = fmt or _detect(_lines(text, src), src)
    if fmt == "top":
        return parse_top(text, name, src)
    if fmt == "op":
        return parse_op(text, name, src)
    raise InstanceError(src, "format", f"expected 'top' or 'op', got {fmt!r}")


def read_top(path: str | os.PathLike[str]) -> OrienteeringData:
    """Read a Chao et al. TOP file (see :func:`parse_top`); the name is the file name without
    ``.txt``."""
    path = Path(path)
    return parse_top(_read(path), path.stem, str(path))


def read_op(path: str | os.PathLike[str]) -> OrienteeringData:
    """Read a Tsiligirides OP file (see :func:`parse_op`); the name is the file name without
    ``.txt``."""
    path = Path(path)
    return parse_op(_read(path), path.stem, str(path))


def read_orienteering(path: str | os.PathLike[str], fmt: str | None = None) -> OrienteeringData:
    """Read a TOP or OP file (see :func:`parse_orienteering`)."""
    path = Path(path)
    return parse_orienteering(_read(path), fmt, path.stem, str(path))
