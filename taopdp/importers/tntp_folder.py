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
    folder's README ``## Units``), ``"guess"`` (coordinate ranges only — check it) or
    ``"inferred"`` (:func:`check_units` found the reading that makes coordinates and length column
    agree).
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


def _zones_are_centroids(net_file: Path) -> bool:
    """Whether the header says zones are pure centroids: ``<FIRST THRU NODE>`` above 1 means nodes
    below it (the zones) carry no through traffic, so their links are connectors, not roads."""
    from taopdp.readers.tntp import read_metadata

    meta = read_metadata(net_file)
    try:
        return int(float(meta.get("FIRST THRU NODE", "1"))) > 1 and int(float(meta.get("NUMBER OF ZONES", "0"))) > 0
    except ValueError:
        return False


def find_tntp_files(folder: str | os.PathLike[str]) -> TntpFiles:
    """Find the net and node-coordinate files in a TNTP folder and guess how to read them.

    The net file is the one ``*_net.tntp`` (else the one ``*_network*.tntp`` or ``*_net_*.tntp``,
    case-insensitive, as in Gold Coast's ``Goldcoast_network_2016_01.tntp``); the node file is
    ``*_node.tntp`` or ``*_nodes.tntp`` (else a ``.tntp`` with ``_node`` in its name), or, failing
    that, a ``*.geojson`` point collection. Units come from :data:`KNOWN_TNTP` for the networks shipped in
    ``data/tntp``, else from the README's ``## Units`` section (``Coordinates: ..., feet``,
    ``Distance: miles``), else from the coordinate ranges (``lonlat`` when every x is in
    [-180, 180] and every y in [-90, 90] — planar coordinates near the origin pass this test
    too, so check ``source``; :func:`check_units` cross-checks them). Outside :data:`KNOWN_TNTP`,
    zone connectors are dropped when the header's ``<FIRST THRU NODE>`` is above 1 (zones are
    pure centroids).

    Raises
    ------
    InstanceError
        When the folder, its net file or its node file is missing or ambiguous.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InstanceError(str(folder), "", "not a directory (expected a TNTP network folder)")
    files = sorted(p for p in folder.iterdir() if p.is_file())
    tntp = [p for p in files if p.suffix.lower() == ".tntp"]
    nets = ([p for p in tntp if p.name.lower().endswith("_net.tntp")]
            or [p for p in tntp if any(w in p.stem.lower() for w in ("_network", "_net_"))])
    if len(nets) != 1:
        found = ", ".join(p.name for p in nets) or "none"
        raise InstanceError(str(folder), "net file", f"expected exactly one *_net.tntp, found {found}")
    net = nets[0]
    stem = net.name[: -len("_net.tntp")] if net.name.lower().endswith("_net.tntp") else net.stem
    nodes = ([p for p in tntp if p.name.lower().endswith(("_node.tntp", "_nodes.tntp"))]
             or [p for p in tntp if "_node" in p.stem.lower() and p != net])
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
    drop = _zones_are_centroids(net)
    coord_text = units.get("Coordinates", "")
    if coord_text:
        named = _unit_in(coord_text)
        if named is not None:
            return TntpFiles(net, node, "xy", named, lu, drop, "readme", f"README: Coordinates: {coord_text}")
        if any(w in coord_text.lower() for w in ("wgs", "lat", "lon", "degree")):
            return TntpFiles(net, node, "lonlat", "m", lu, drop, "readme",
                             f"README: Coordinates: {coord_text}")
    xy = read_nodes(node).values()
    lonlat = all(-180 <= x <= 180 and -90 <= y <= 90 for x, y in xy)
    return TntpFiles(net, node, "lonlat" if lonlat else "xy", "m", lu, drop, "guess",
                     "units guessed from coordinate ranges only; check them")


#: Coordinate distance / length column (both in metres) accepted as agreeing: roads are a little
#: longer than the straight line between their ends (ratio a little below 1), and planar
#: projections distort a little; a wrong unit is off by 1.6 (km vs mi) or more.
RATIO_OK = (0.55, 1.4)
_RATIO_CENTRE = 0.9
#: Median edge length (m) a road network plausibly has; used only when no unit is known at all.
PLAUSIBLE_MEDIAN_M = (10.0, 10_000.0)


def _ratios(files: TntpFiles) -> tuple[float | None, float, int, float]:
    """``(lonlat median, xy median, links, median length-column value)`` of coordinate distance /
    length column over the links with both positive (lonlat: metres per length-column unit; xy:
    coordinate units per length-column unit); lonlat ``None`` when coordinates are out of range."""
    import numpy as np

    from taopdp.network import great_circle_m
    from taopdp.readers.tntp import read_links

    links = read_links(files.net_file)
    coords = read_nodes(files.node_file)
    ll, xy, raw = [], [], []
    in_range = all(-180 <= x <= 180 and -90 <= y <= 90 for x, y in coords.values())
    for link in links:
        if link.length <= 0 or link.tail == link.head or link.tail not in coords or link.head not in coords:
            continue
        (ax, ay), (bx, by) = coords[link.tail], coords[link.head]
        d = ((ax - bx) ** 2 + (ay - by) ** 2) ** 0.5
        if d <= 0:
            continue
        xy.append(d / link.length)
        raw.append(link.length)
        if in_range:
            ll.append(great_circle_m(ax, ay, bx, by) / link.length)
    if not xy:
        return None, float("nan"), 0, float("nan")
    return (float(np.median(ll)) if in_range else None), float(np.median(xy)), len(xy), float(np.median(raw))


def check_units(files: TntpFiles, *, crs: str | None = None, coord_unit: str | None = None,
                length_unit: str | None = None, lengths: str = "coords") -> tuple[TntpFiles, str]:
    """Cross-check the coordinate reading against the length column (issue 9).

    Planar coordinates near the origin pass the lon/lat range test of :func:`find_tntp_files`
    (Berlin-Friedrichshain's lie in 0-2.4), and a README may name no unit. For the links with a
    positive length and distinct end points, the median of coordinate distance / length (both in
    metres) must lie in :data:`RATIO_OK`. When the folder's reading fails the test, readings are
    tried in this order: the README's length unit (if it names one) with every coordinate
    reading (``lonlat`` if in range, ``xy`` in m, km, ft, mi), then every length unit too
    (keeping only readings whose median edge is in :data:`PLAUSIBLE_MEDIAN_M`); the first level
    with agreeing readings gives the one closest to a ratio of 0.9. ``crs``, ``coord_unit`` and
    ``length_unit`` given by the caller are kept fixed.

    Returns
    -------
    (files, note)
        ``files`` with the reading to use, and a one-line note saying what was inferred (empty
        when the folder's reading agrees or the check does not apply: a network of
        :data:`KNOWN_TNTP`, coordinates the caller fixed with ``lengths="coords"``, a length unit
        the caller fixed with ``lengths="tntp"``, fewer than 3 comparable links).

    Raises
    ------
    InstanceError
        No reading makes coordinates and length column agree; the message gives the ratios and
        the options that override the check.
    """
    from taopdp.importers.tntp_network import LENGTH_UNITS

    if files.source == "known":
        return files, ""
    if lengths == "coords" and crs is not None and (crs == "lonlat" or coord_unit is not None):
        return files, ""
    if lengths == "tntp" and length_unit is not None:
        return files, ""
    ll, xy, n, raw = _ratios(files)
    if n < 3:
        return files, ""
    cur = (crs or files.crs, coord_unit or files.coord_unit, length_unit or files.length_unit)

    def ratio(reading: tuple[str, str, str]) -> float | None:
        c, cu, lu = reading
        if c == "lonlat":
            return None if ll is None else ll / LENGTH_UNITS[lu]
        return xy * LENGTH_UNITS[cu] / LENGTH_UNITS[lu]

    def ok(reading) -> bool:
        r = ratio(reading)
        return r is not None and RATIO_OK[0] <= r <= RATIO_OK[1]

    def text(reading) -> str:
        c, cu, lu = reading
        r = ratio(reading)
        where = "lon/lat" if c == "lonlat" else f"planar {cu}"
        return f"coordinates {where}, length column in {lu} (ratio {'n/a' if r is None else f'{r:.3g}'})"

    if ok(cur):
        return files, ""
    coord_readings = [(c, cu) for c, cu in ([("lonlat", "m")] + [("xy", u) for u in LENGTH_UNITS])
                      if (crs is None or c == crs) and (coord_unit is None or c == "lonlat" or cu == coord_unit)]
    stated = length_unit or _unit_in(_readme_units(files.net_file.parent).get("Distance", ""))
    levels = []
    if stated:
        levels.append([(c, cu, stated) for c, cu in coord_readings])
    lus = [length_unit] if length_unit else list(LENGTH_UNITS)
    levels.append([(c, cu, lu) for c, cu in coord_readings for lu in lus
                   if PLAUSIBLE_MEDIAN_M[0] <= raw * LENGTH_UNITS[lu] <= PLAUSIBLE_MEDIAN_M[1]])
    import math

    for level in levels:
        good = [r for r in level if ok(r)]
        if good:
            best = min(good, key=lambda r: abs(math.log(ratio(r) / _RATIO_CENTRE)))  # type: ignore[operator]
            c, cu, lu = best
            note = (f"units inferred from {n} links by cross-checking coordinate distances against the length "
                    f"column: {text(best)}; the folder suggested {text(cur)} ({files.source}); override with "
                    f"--crs, --coord-unit, --length-unit")
            return files._replace(crs=c, coord_unit=cu, length_unit=lu, source="inferred", note=note), note
    raise InstanceError(str(files.net_file.parent), "units",
                        f"coordinate distances and the length column disagree under every reading of the units "
                        f"(median coordinate distance / length over {n} links should be "
                        f"{RATIO_OK[0]}-{RATIO_OK[1]}; with {text(cur)}); give them: --crs lonlat, or --crs xy "
                        f"--coord-unit m|km|ft|mi (lengths from coordinates), or --lengths tntp --length-unit "
                        f"m|km|ft|mi")
