"""TNTP files -> :class:`~taopdp.network.RoadNetwork`: coordinates and lengths in metres, lane
counts from capacity, zone connectors."""

from __future__ import annotations

import os

from taopdp.errors import InstanceError
from taopdp.network import Edge, Node, RoadNetwork, great_circle_m
from taopdp.readers.tntp import read_links, read_nodes

#: Metres per unit of the units TNTP files use.
LENGTH_UNITS = {"m": 1.0, "km": 1000.0, "ft": 0.3048, "mi": 1609.344}


def lanes_from_capacity(capacity: float) -> int:
    """Lane count from TNTP capacity (veh/h): < 7,500 → 1, < 15,000 → 2, else 3."""
    return 1 if capacity < 7500 else 2 if capacity < 15000 else 3


def network_from_tntp(net_file: str | os.PathLike[str], node_file: str | os.PathLike[str], *, crs: str = "lonlat",
                      coord_unit: str = "m", lengths: str = "coords", length_unit: str = "mi",
                      drop_zero_length: bool = True) -> RoadNetwork:
    """Road network from TNTP files.

    Parameters
    ----------
    crs
        ``"lonlat"`` when the node file holds longitude/latitude, ``"xy"`` for planar coordinates
        in ``coord_unit`` (converted to metres).
    lengths
        ``"coords"``: edge length = great-circle (lonlat) or Euclidean (xy) distance of its end
        nodes; ``"tntp"``: the file's length column in ``length_unit``.
    drop_zero_length
        Skip links of zero length (centroid connectors in some TNTP files) — a UAV cannot fly them.
        A link counts as zero-length when its length column is 0, whatever ``lengths`` says
        (Berlin-Friedrichshain's 184 connectors have length 0 but distinct end coordinates).
    """
    if crs not in ("lonlat", "xy"):
        raise InstanceError("", "crs", f"expected 'lonlat' or 'xy', got {crs!r}")
    for name, unit in (("coord_unit", coord_unit), ("length_unit", length_unit)):
        if unit not in LENGTH_UNITS:
            raise InstanceError("", name, f"unknown unit {unit!r}; choose one of {', '.join(LENGTH_UNITS)}")
    if lengths not in ("coords", "tntp"):
        raise InstanceError("", "lengths", f"expected 'coords' or 'tntp', got {lengths!r}")
    links = read_links(net_file)
    coords = read_nodes(node_file)
    scale = LENGTH_UNITS[coord_unit] if crs == "xy" else 1.0
    used = sorted({v for link in links for v in (link.tail, link.head)})
    missing = [v for v in used if v not in coords]
    if missing:
        raise InstanceError(str(node_file), "", f"no coordinates for node {missing[0]} used in {net_file}")
    nodes = tuple(Node(v, coords[v][0] * scale, coords[v][1] * scale) for v in used)
    by_id = {n.id: n for n in nodes}
    edges: list[Edge] = []
    seen: dict[tuple[int, int], int] = {}
    for link in links:
        if link.tail == link.head:
            continue
        a, b = by_id[link.tail], by_id[link.head]
        if lengths == "coords":
            length = (great_circle_m(a.x, a.y, b.x, b.y) if crs == "lonlat"
                      else ((a.x - b.x) ** 2 + (a.y - b.y) ** 2) ** 0.5)
        else:
            length = link.length * LENGTH_UNITS[length_unit]
        # the file's zero length marks a centroid connector even when the coordinates give it one
        if drop_zero_length and (length <= 0 or link.length <= 0):
            continue
        key = (link.tail, link.head)
        edge = Edge(f"{link.tail}-{link.head}", link.tail, link.head, length,
                    lanes_from_capacity(link.capacity), link.capacity)
        if key in seen:      # parallel links: keep the shorter one
            if length < edges[seen[key]].length:
                edges[seen[key]] = edge
            continue
        seen[key] = len(edges)
        edges.append(edge)
    keep = {v for e in edges for v in (e.tail, e.head)}
    return RoadNetwork(tuple(n for n in nodes if n.id in keep), tuple(edges), crs)


def drop_zone_connectors(net: RoadNetwork, n_zones: int) -> RoadNetwork:
    """``net`` without the links that touch a zone (centroid) node ``1..n_zones``, and without
    nodes left with no link. Only for networks whose zones are pure centroids."""
    edges = tuple(e for e in net.edges if e.tail > n_zones and e.head > n_zones)
    keep = {v for e in edges for v in (e.tail, e.head)}
    return RoadNetwork(tuple(n for n in net.nodes if n.id in keep), edges, net.crs)
