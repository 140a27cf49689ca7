"""TNTP network reader (``*_net.tntp`` + node coordinates as ``*_node.tntp`` or GeoJSON).

Format: see the TransportationNetworks collection (``data/tntp/SOURCE.md``). Header lines
``<KEY> value`` end at ``<END OF METADATA>``; data rows are tab/space separated and end in ``;``;
``~`` starts a comment.

Each ``parse_*`` function turns the text of one file into plain data; ``src`` names the file in
error messages. Each ``read_*`` function reads a file and calls its ``parse_*``.
"""

from __future__ import annotations

import json
import math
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


def _header_count(meta: dict[str, str], key: str, src: str) -> int | None:
    """The integer of header line ``<key>``, ``None`` when absent."""
    if key not in meta:
        return None
    try:
        n = int(float(meta[key]))
    except ValueError:
        raise InstanceError(src, f"<{key}>", f"not an integer: {meta[key]!r}") from None
    if n < 0:
        raise InstanceError(src, f"<{key}>", f"must be >= 0, got {n}")
    return n


def parse_links(text: str, src: str = "<text>") -> list[TntpLink]:
    """The links of a ``*_net.tntp`` file's text.

    Refuses a file that was cut short (issue 9): a row with fewer columns than the first row, a
    row without the ``;`` terminator when the other rows have one, a non-finite or negative
    number, and a link count that differs from the header's ``<NUMBER OF LINKS>`` (or more
    distinct nodes than ``<NUMBER OF NODES>``). Each message names the file and the line.
    """
    lines = text.splitlines()
    rows = list(_rows(text))
    if not rows:
        announced = parse_metadata(text).get("NUMBER OF LINKS")
        raise InstanceError(src, "", "no links found" + (f" although the header announces {announced} "
                                                          "(<NUMBER OF LINKS>; file truncated?)" if announced else ""))
    width = len(rows[0][1])
    terminated = [";" in lines[no - 1] for no, _ in rows]
    want_semicolon = terminated[0] or sum(terminated) * 2 > len(rows)
    links = []
    for (no, f), semi in zip(rows, terminated, strict=True):
        if len(f) < 5:
            raise InstanceError(src, f"line {no}", f"expected at least 5 columns (tail head capacity length "
                                                   f"free-flow-time), got {len(f)}: {' '.join(f)!r}"
                                                   + (" (file truncated?)" if no == rows[-1][0] else ""))
        if len(f) < width:
            raise InstanceError(src, f"line {no}", f"row has {len(f)} columns, the first row {width} "
                                                   f"(file truncated?): {' '.join(f)!r}")
        if want_semicolon and not semi:
            raise InstanceError(src, f"line {no}", f"row does not end in ';' like the others (file "
                                                   f"truncated?): {' '.join(f)!r}")
        try:
            link = TntpLink(int(f[0]), int(f[1]), float(f[2]), float(f[3]), float(f[4]))
        except ValueError:
            raise InstanceError(src, f"line {no}", f"not a link row: {' '.join(f)!r}") from None
        for what, v in (("capacity", link.capacity), ("length", link.length),
                        ("free-flow time", link.free_flow_time)):
            if not (math.isfinite(v) and v >= 0):
                raise InstanceError(src, f"line {no}", f"{what} must be a finite number >= 0, got {v!r}")
        links.append(link)
    meta = parse_metadata(text)
    n_links = _header_count(meta, "NUMBER OF LINKS", src)
    if n_links is not None and n_links != len(links):
        where = f"line {rows[-1][0]}" if len(links) < n_links else "<NUMBER OF LINKS>"
        raise InstanceError(src, where, f"the header announces {n_links} links (<NUMBER OF LINKS>) but "
                                        f"{len(links)} link rows were read"
                                        + (f", the last on line {rows[-1][0]} (file truncated?)"
                                           if len(links) < n_links else ""))
    n_nodes = _header_count(meta, "NUMBER OF NODES", src)
    used = {v for link in links for v in (link.tail, link.head)}
    if n_nodes is not None and len(used) > n_nodes:
        raise InstanceError(src, "<NUMBER OF NODES>", f"the header announces {n_nodes} nodes but the links "
                                                      f"use {len(used)} distinct nodes")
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
    out: dict[int, tuple[float, float]] = {}
    lines = text.splitlines()
    semis = [";" in raw for raw in lines if raw.strip()]
    want_semicolon = len(semis) > 1 and sum(semis) * 2 > len(semis)     # most rows end in ';'
    for no, raw in enumerate(lines, 1):
        f = raw.split(";")[0].split()
        if not f or f[0].startswith("~"):
            continue
        try:
            node, x, y = int(f[0]), float(f[1]), float(f[2])
        except (ValueError, IndexError):
            if no == 1 or (not out and not f[0].lstrip("-").isdigit()):
                continue          # header row
            raise InstanceError(src, f"line {no}", f"not a node row 'node x y': {raw.strip()!r}"
                                + (" (file truncated?)" if no == len(lines) else "")) from None
        if want_semicolon and ";" not in raw:
            raise InstanceError(src, f"line {no}", f"row does not end in ';' like the others (file "
                                                   f"truncated?): {raw.strip()!r}")
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InstanceError(src, f"line {no}", f"coordinates must be finite, got {raw.strip()!r}")
        if node in out:
            raise InstanceError(src, f"line {no}", f"node {node} listed twice")
        out[node] = (x, y)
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
