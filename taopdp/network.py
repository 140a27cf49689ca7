"""Road network: vertices with coordinates and directed edges with lengths in metres.

The network is frozen problem data. Edges are addressed by their position (``0 .. m-1``) in
:attr:`RoadNetwork.edges`; the reverse edge of ``(i, j)`` is ``(j, i)`` when it exists, which is
what the paper's "visiting (i, j) also observes (j, i)" rule (eq. 1, eq. 5) needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

EARTH_RADIUS_M = 6_371_000.0


@dataclass(frozen=True)
class Node:
    """A vertex. ``x``/``y`` are longitude/latitude (degrees) or planar metres, see
    :attr:`RoadNetwork.crs`."""

    id: int
    x: float
    y: float


@dataclass(frozen=True)
class Edge:
    """A directed edge ``tail -> head`` of ``length`` metres."""

    id: str
    tail: int
    head: int
    length: float
    lanes: int = 1
    capacity: float | None = None


def great_circle_m(lon1: float, lat1: float, lon2: float, lat2: float) -> float:
    """Haversine distance in metres on a sphere of radius :data:`EARTH_RADIUS_M`."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    h = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * EARTH_RADIUS_M * math.asin(math.sqrt(h))


@dataclass(frozen=True)
class RoadNetwork:
    """Directed road network.

    Parameters
    ----------
    nodes
        Vertices, ids unique.
    edges
        Directed edges, ids unique, at most one edge per ordered pair of vertices, no self-loops.
    crs
        ``"lonlat"`` (x = longitude, y = latitude, degrees) or ``"xy"`` (planar metres).
    """

    nodes: tuple[Node, ...]
    edges: tuple[Edge, ...]
    crs: str = "lonlat"
    #: (tail, head) -> edge position, set by __post_init__
    _index: dict[tuple[int, int], int] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.crs not in ("lonlat", "xy"):
            raise ValueError(f"crs must be 'lonlat' or 'xy', got {self.crs!r}")
        node_ids = {n.id for n in self.nodes}
        if len(node_ids) != len(self.nodes):
            raise ValueError("duplicate node ids")
        pairs: dict[tuple[int, int], int] = {}
        ids: set[str] = set()
        for k, e in enumerate(self.edges):
            if e.id in ids:
                raise ValueError(f"duplicate edge id {e.id!r}")
            ids.add(e.id)
            for end in (e.tail, e.head):
                if end not in node_ids:
                    raise ValueError(f"edge {e.id!r} refers to unknown node {end}")
            if e.tail == e.head:
                raise ValueError(f"edge {e.id!r} is a self-loop at node {e.tail}")
            if not (e.length >= 0 and math.isfinite(e.length)):
                raise ValueError(f"edge {e.id!r} has invalid length {e.length!r}")
            if (e.tail, e.head) in pairs:
                raise ValueError(f"edge {e.id!r} duplicates edge {self.edges[pairs[e.tail, e.head]].id!r}")
            pairs[e.tail, e.head] = k
        object.__setattr__(self, "_index", pairs)

    # -- lookups -------------------------------------------------------------------------------
    @property
    def n_edges(self) -> int:
        return len(self.edges)

    @cached_property
    def node_ids(self) -> tuple[int, ...]:
        return tuple(n.id for n in self.nodes)

    @cached_property
    def node_by_id(self) -> dict[int, Node]:
        return {n.id: n for n in self.nodes}

    @cached_property
    def edge_by_id(self) -> dict[str, int]:
        return {e.id: k for k, e in enumerate(self.edges)}

    def edge_index(self, tail: int, head: int) -> int | None:
        """Position of edge ``tail -> head``, or ``None`` if there is no such edge."""
        return self._index.get((tail, head))

    @cached_property
    def reverse(self) -> tuple[int | None, ...]:
        """``reverse[k]`` is the position of the edge opposite to edge ``k`` (or ``None``)."""
        return tuple(self._index.get((e.head, e.tail)) for e in self.edges)

    @cached_property
    def out_edges(self) -> dict[int, tuple[int, ...]]:
        out: dict[int, list[int]] = {n: [] for n in self.node_ids}
        for k, e in enumerate(self.edges):
            out[e.tail].append(k)
        return {n: tuple(v) for n, v in out.items()}

    @cached_property
    def in_edges(self) -> dict[int, tuple[int, ...]]:
        inc: dict[int, list[int]] = {n: [] for n in self.node_ids}
        for k, e in enumerate(self.edges):
            inc[e.head].append(k)
        return {n: tuple(v) for n, v in inc.items()}

    @cached_property
    def pair_id(self) -> tuple[int, ...]:
        """Undirected pair of each edge: ``pair_id[k] == pair_id[reverse[k]]`` (eq. 5)."""
        out = []
        for k, r in enumerate(self.reverse):
            out.append(k if r is None else min(k, r))
        return tuple(out)

    def distance(self, a: int, b: int) -> float:
        """Straight-line distance in metres between two vertices (great circle for lon/lat)."""
        na, nb = self.node_by_id[a], self.node_by_id[b]
        if self.crs == "lonlat":
            return great_circle_m(na.x, na.y, nb.x, nb.y)
        return math.hypot(na.x - nb.x, na.y - nb.y)
