"""TNTP network reader (``*_net.tntp`` + node coordinates as ``*_node.tntp`` or GeoJSON).

Format: see the TransportationNetworks collection (``data/tntp/SOURCE.md``). Header lines
``<KEY> value`` end at ``<END OF METADATA>``; data rows are tab/space separated and end in ``;``;
``~`` starts a comment.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from taopdp.errors import InstanceError


@dataclass(frozen=True)
class TntpLink:
    tail: int
    head: int
    capacity: float
    length: float          # in the file's own unit
    free_flow_time: float


def _rows(path: Path):
    """Yield ``(line_number, fields)`` of the data rows after the metadata block."""
    in_data = False
    has_meta = "<END OF METADATA>" in path.read_text(errors="replace")
    for no, raw in enumerate(path.read_text(errors="replace").splitlines(), 1):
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


def read_links(path: str | Path) -> list[TntpLink]:
    """Read the links of a ``*_net.tntp`` file."""
    path = Path(path)
    if not path.is_file():
        raise InstanceError(str(path), "", "file not found")
    links = []
    for no, f in _rows(path):
        if len(f) < 5:
            raise InstanceError(str(path), f"line {no}", f"expected at least 5 columns, got {len(f)}")
        try:
            links.append(TntpLink(int(f[0]), int(f[1]), float(f[2]), float(f[3]), float(f[4])))
        except ValueError:
            raise InstanceError(str(path), f"line {no}", f"not a link row: {' '.join(f)!r}") from None
    if not links:
        raise InstanceError(str(path), "", "no links found")
    return links


def read_nodes(path: str | Path) -> dict[int, tuple[float, float]]:
    """Node coordinates from a ``*_node.tntp`` table (``node x y``) or a GeoJSON point collection
    whose features carry an ``id`` property."""
    path = Path(path)
    if not path.is_file():
        raise InstanceError(str(path), "", "file not found")
    if path.suffix in (".geojson", ".json"):
        try:
            data = json.loads(path.read_text())
            return {int(ft["properties"]["id"]): (float(ft["geometry"]["coordinates"][0]),
                                                  float(ft["geometry"]["coordinates"][1]))
                    for ft in data["features"]}
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise InstanceError(str(path), "features", f"not a GeoJSON point collection with ids ({exc})") from None
    out = {}
    for no, raw in enumerate(path.read_text(errors="replace").splitlines(), 1):
        f = raw.split(";")[0].split()
        if len(f) < 3:
            continue
        try:
            out[int(f[0])] = (float(f[1]), float(f[2]))
        except ValueError:
            if no == 1:
                continue          # header row
            raise InstanceError(str(path), f"line {no}", f"not a node row: {raw.strip()!r}") from None
    if not out:
        raise InstanceError(str(path), "", "no node coordinates found")
    return out


def read_od(path: str | Path) -> dict[tuple[int, int], float]:
    """OD demand from a ``*_trips.tntp`` file: ``Origin o`` blocks of ``d : value;`` pairs."""
    path = Path(path)
    if not path.is_file():
        raise InstanceError(str(path), "", "file not found")
    od: dict[tuple[int, int], float] = {}
    origin = None
    for no, raw in enumerate(path.read_text(errors="replace").splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("<") or line.startswith("~"):
            continue
        if line.lower().startswith("origin"):
            origin = int(line.split()[1])
            continue
        if origin is None:
            continue
        for item in line.split(";"):
            if ":" in item:
                d, v = item.split(":")
                try:
                    val = float(v)
                except ValueError:
                    raise InstanceError(str(path), f"line {no}", f"bad demand value {v.strip()!r}") from None
                if val > 0 and int(d) != origin:
                    od[origin, int(d)] = val
    return od
