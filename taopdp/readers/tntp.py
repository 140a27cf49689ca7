"""TNTP network reader (``*_net.tntp`` + node coordinates as ``*_node.tntp`` or GeoJSON).

Format: see the TransportationNetworks collection (``data/tntp/SOURCE.md``). Header lines
``<KEY> value`` end at ``<END OF METADATA>``; data rows are tab/space separated and end in ``;``;
``~`` starts a comment.

Each ``parse_*`` function turns the text of one file into plain data; ``src`` names the file in
error messages. Each ``read_*`` function reads a file and calls its ``parse_*``.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from taopdp.errors import InstanceError


@dataclass(frozen=True)
class TntpLink:
    """One row of a ``*_net.tntp`` file."""

    tail: int
    head: int
    capacity: float
    length: float          # in the file's own unit
    free_flow_time: float


def _read(path: str | os.PathLike[str]) -> str:
    """Text of ``path``; :class:`InstanceError` when it is missing or unreadable."""
    path = Path(path)
    if not path.is_file():
        raise InstanceError(str(path), "", "file not found")
    try:
        return path.read_text(errors="replace")
    except OSError as exc:
        raise InstanceError(str(path), "", f"cannot read file ({exc.__class__.__name__})") from None


def _rows(text: str) -> Iterator[tuple[int, list[str]]]:
    """Yield ``(line_number, fields)`` of the data rows after the metadata block."""
    in_data = False
    has_meta = "<END OF METADATA>" in text
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not in_data:
            if "<END OF METADATA>" in line or not has_meta:
                in_data = True
                if has_meta:
                    continue
            else:
                continue
        if not line or line.startswith("~") or line.startswith("<"):
            continue
        line = line.split(";")[0].strip()
        if line:
            yield no, line.split()


def parse_links(text: str, src: str = "<text>") -> list[TntpLink]:
    """The links of a ``*_net.tntp`` file's text."""
    links = []
    for no, f in _rows(text):
        if len(f) < 5:
            raise InstanceError(src, f"line {no}", f"expected at least 5 columns, got {len(f)}")
        try:
            links.append(TntpLink(int(f[0]), int(f[1]), float(f[2]), float(f[3]), float(f[4])))
        except ValueError:
            raise InstanceError(src, f"line {no}", f"not a link row: {' '.join(f)!r}") from None
    if not links:
        raise InstanceError(src, "", "no links found")
    return links


def read_links(path: str | os.PathLike[str]) -> list[TntpLink]:
    """Read the links of a ``*_net.tntp`` file."""
    return parse_links(_read(path), str(path))


def parse_metadata(text: str) -> dict[str, str]:
    """``<KEY> value`` header lines of a TNTP file's text, up to ``<END OF METADATA>``; keys in
    upper case."""
    out: dict[str, str] = {}
    for line in text.splitlines():
        m = re.match(r"\s*<([^>]+)>\s*(.*)", line)
        if not m:
            continue
        if m.group(1).strip().upper() == "END OF METADATA":
            break
        out[m.group(1).strip().upper()] = m.group(2).strip()
    return out


def read_metadata(path: str | os.PathLike[str]) -> dict[str, str]:
    """Read the header of a TNTP file (see :func:`parse_metadata`)."""
    return parse_metadata(_read(path))


def parse_node_table(text: str, src: str = "<text>") -> dict[int, tuple[float, float]]:
    """Node coordinates ``{node: (x, y)}`` from a ``*_node.tntp`` table (``node x y``, an optional
    header row)."""
    out = {}
    for no, raw in enumerate(text.splitlines(), 1):
        f = raw.split(";")[0].split()
        if len(f) < 3:
            continue
        try:
            out[int(f[0])] = (float(f[1]), float(f[2]))
        except ValueError:
            if no == 1:
                continue          # header row
            raise InstanceError(src, f"line {no}", f"not a node row: {raw.strip()!r}") from None
    if not out:
        raise InstanceError(src, "", "no node coordinates found")
    return out


def parse_node_geojson(text: str, src: str = "<text>") -> dict[int, tuple[float, float]]:
    """Node coordinates ``{node: (x, y)}`` from a GeoJSON point collection whose features carry an
    ``id`` property."""
    try:
        data = json.loads(text)
        return {int(ft["properties"]["id"]): (float(ft["geometry"]["coordinates"][0]),
                                              float(ft["geometry"]["coordinates"][1]))
                for ft in data["features"]}
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InstanceError(src, "features", f"not a GeoJSON point collection with ids ({exc})") from None


def read_nodes(path: str | os.PathLike[str]) -> dict[int, tuple[float, float]]:
    """Node coordinates from a ``*_node.tntp`` table or, for ``.geojson``/``.json`` files, a
    GeoJSON point collection."""
    text = _read(path)
    if Path(path).suffix in (".geojson", ".json"):
        return parse_node_geojson(text, str(path))
    return parse_node_table(text, str(path))


def parse_od(text: str, src: str = "<text>") -> dict[tuple[int, int], float]:
    """OD demand ``{(origin, destination): trips}`` (positive, off-diagonal) from the text of a
    ``*_trips.tntp`` file: ``Origin o`` blocks of ``d : value;`` pairs."""
    od: dict[tuple[int, int], float] = {}
    origin = None
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("<") or line.startswith("~"):
            continue
        if line.lower().startswith("origin"):
            try:
                origin = int(line.split()[1])
            except (IndexError, ValueError):
                raise InstanceError(src, f"line {no}", f"expected 'Origin <node>', got {line!r}") from None
            continue
        if origin is None:
            continue
        for item in line.split(";"):
            if ":" in item:
                try:
                    d, v = item.split(":")
                    dest, val = int(d), float(v)
                except ValueError:
                    raise InstanceError(src, f"line {no}", f"bad demand entry {item.strip()!r}") from None
                if val > 0 and dest != origin:
                    od[origin, dest] = val
    return od


def read_od(path: str | os.PathLike[str]) -> dict[tuple[int, int], float]:
    """Read the OD demand of a ``*_trips.tntp`` file (see :func:`parse_od`)."""
    return parse_od(_read(path), str(path))


def parse_units_section(text: str) -> dict[str, str]:
    """``{key: value}`` of the ``key: value`` lines under a TNTP README's ``## Units`` heading
    (e.g. ``{"Distance": "miles", "Coordinates": "State Plane, feet"}``)."""
    out: dict[str, str] = {}
    in_units = False
    for line in text.splitlines():
        if line.startswith("#"):
            in_units = line.strip("# ").lower() == "units"
            continue
        if in_units and ":" in line:
            key, _, value = line.partition(":")
            if value.strip():
                out[key.strip()] = value.strip()
    return out
