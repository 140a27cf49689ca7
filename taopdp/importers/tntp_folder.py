"""Finding the files of a TNTP network folder and their units (unit sniffing)."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import NamedTuple

from taopdp.errors import InstanceError
from taopdp.readers.tntp import parse_units_section, read_nodes


class TntpFiles(NamedTuple):
    """What :func:`find_tntp_files` found in a TNTP folder and how to read it.

    The first four fields are the arguments :func:`~taopdp.importers.instance_from_tntp` needs
    most; the others are its defaults for this network. ``source`` says where the units come
    from: ``"known"`` (the table :data:`KNOWN_TNTP`, checked by hand), ``"readme"`` (the
    folder's README ``## Units``) or ``"guess"`` (coordinate ranges only — check it).
    """

    net_file: Path
    node_file: Path
    crs: str
    coord_unit: str
    length_unit: str = "mi"
    drop_connectors: bool = False
    source: str = "guess"
    note: str = ""


#: Per-network knowledge, keyed by the net file's name without ``_net.tntp``:
#: ``(crs, coord_unit, length_unit, drop_connectors, note)``.
KNOWN_TNTP: dict[str, tuple[str, str, str, bool, str]] = {
    "SiouxFalls": ("lonlat", "m", "mi", False,
                   "node file in longitude/latitude; every node is a zone, so no link is a connector; "
                   "the length column equals the free-flow time (README), so use lengths='coords'"),
    "friedrichshain-center": ("xy", "mi", "m", True,
                              "README gives no units; coordinates are planar with an arbitrary origin and "
                              "1 unit ~ 1 mile: length column (m) / coordinate distance has median 1601 "
                              "(IQR 1595-1606) over the 339 road links; 184 zero-length centroid "
                              "connectors (zones 1-23)"),
    "Anaheim": ("lonlat", "m", "ft", True,
                "anaheim_nodes.geojson in longitude/latitude; length column in feet; zones 1-38 are "
                "pure centroids whose 118 connectors have placeholder lengths (1320/2640/5280 ft)"),
    "ChicagoSketch": ("xy", "ft", "mi", True,
                      "node file in Illinois State Plane (NAD27 East, EPSG:26771) feet; length column in "
                      "miles (= 0.967 x coordinate distance on every link); zones 1-387 are pure "
                      "centroids with 774 connectors (0 free-flow time)"),
}

_UNIT_WORDS = {"feet": "ft", "foot": "ft", "ft": "ft", "miles": "mi", "mile": "mi", "mi": "mi",
               "meters": "m", "metres": "m", "meter": "m", "metre": "m", "m": "m",
               "kilometers": "km", "kilometres": "km", "km": "km"}


def _readme_units(folder: Path) -> dict[str, str]:
    """``{"Distance": unit, "Coordinates": text}`` from the folder's README ``## Units`` section."""
    readme = next((p for p in sorted(folder.iterdir()) if p.name.lower().startswith("readme")), None)
    return {} if readme is None else parse_units_section(readme.read_text(errors="replace"))


def _unit_in(text: str) -> str | None:
    """The first length unit named in ``text`` (``"ft"``, ``"mi"``, ``"m"``, ``"km"``), if any."""
    for word in re.findall(r"[a-z]+", text.lower()):
        if word in _UNIT_WORDS:
            return _UNIT_WORDS[word]
    return None


def find_tntp_files(folder: str | os.PathLike[str]) -> TntpFiles:
    """Find the net and node-coordinate files in a TNTP folder and guess how to read them.

    The net file is the one ``*_net.tntp``; the node file is ``*_node.tntp`` or, failing that, a
    ``*.geojson`` point collection. Units come from :data:`KNOWN_TNTP` for the networks shipped in
    ``data/tntp``, else from the README's ``## Units`` section (``Coordinates: ..., feet``,
    ``Distance: miles``), else from the coordinate ranges (``lonlat`` when every x is in
    [-180, 180] and every y in [-90, 90] — planar coordinates near the origin pass this test
    too, so check ``source``).

    Raises
    ------
    InstanceError
        When the folder, its net file or its node file is missing or ambiguous.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InstanceError(str(folder), "", "not a directory (expected a TNTP network folder)")
    files = sorted(p for p in folder.iterdir() if p.is_file())
    nets = [p for p in files if p.name.lower().endswith("_net.tntp")]
    if len(nets) != 1:
        found = ", ".join(p.name for p in nets) or "none"
        raise InstanceError(str(folder), "net file", f"expected exactly one *_net.tntp, found {found}")
    net = nets[0]
    stem = net.name[: -len("_net.tntp")]
    nodes = [p for p in files if p.name.lower().endswith("_node.tntp")]
    if not nodes:
        nodes = [p for p in files if p.suffix.lower() == ".geojson" and "node" in p.name.lower()] or \
                [p for p in files if p.suffix.lower() == ".geojson"]
    if len(nodes) != 1:
        found = ", ".join(p.name for p in nodes) or "none"
        raise InstanceError(str(folder), "node file",
                            f"expected one *_node.tntp or node *.geojson with coordinates, found {found}")
    node = nodes[0]
    if stem in KNOWN_TNTP:
        crs, cu, lu, drop, note = KNOWN_TNTP[stem]
        return TntpFiles(net, node, crs, cu, lu, drop, "known", note)
    units = _readme_units(folder)
    lu = _unit_in(units.get("Distance", "")) or "mi"
    coord_text = units.get("Coordinates", "")
    if coord_text:
        named = _unit_in(coord_text)
        if named is not None:
            return TntpFiles(net, node, "xy", named, lu, False, "readme", f"README: Coordinates: {coord_text}")
        if any(w in coord_text.lower() for w in ("wgs", "lat", "lon", "degree")):
            return TntpFiles(net, node, "lonlat", "m", lu, False, "readme",
                             f"README: Coordinates: {coord_text}")
    xy = read_nodes(node).values()
    lonlat = all(-180 <= x <= 180 and -90 <= y <= 90 for x, y in xy)
    return TntpFiles(net, node, "lonlat" if lonlat else "xy", "m", lu, False, "guess",
                     "units guessed from coordinate ranges only; check them")
