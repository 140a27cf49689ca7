"""Graph algorithms shared by importers and backends: shortest travel times and lengths."""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from taopdp.network import RoadNetwork

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix


def _csgraph(net: RoadNetwork) -> tuple[tuple[int, ...], csr_matrix]:
    """``(node ids, sparse matrix)``: ``matrix[a, b]`` is the length (m) of the edge from
    ``ids[a]`` to ``ids[b]``."""
    from scipy.sparse import csr_matrix

    ids = net.node_ids
    pos = {v: k for k, v in enumerate(ids)}
    # zero-length edges would vanish from a sparse matrix: give them a tiny positive length
    data = [max(e.length, 1e-9) for e in net.edges]
    g = csr_matrix((data, ([pos[e.tail] for e in net.edges], [pos[e.head] for e in net.edges])),
                   shape=(len(ids), len(ids)))
    return ids, g


def shortest_lengths(net: RoadNetwork, sources: Sequence[int] | np.ndarray | None = None,
                     ) -> tuple[tuple[int, ...], np.ndarray]:
    """Shortest path lengths (m) along directed edges: ``(node ids, matrix)`` with
    ``matrix[a, b]`` the length from ``ids[a]`` to ``ids[b]`` (``inf`` if unreachable).

    ``sources``: positions (into ``ids``) of the rows to compute; all rows by default.
    """
    from scipy.sparse.csgraph import dijkstra

    ids, g = _csgraph(net)
    return ids, dijkstra(g, directed=True, indices=sources)


def shortest_times(net: RoadNetwork, speed: float, source: int, reverse: bool = False) -> dict[int, float]:
    """Dijkstra: shortest flight time (length / speed) from ``source``, or to it when ``reverse``.

    Vertices that cannot be reached are absent from the result.
    """
    dist = {source: 0.0}
    heap = [(0.0, source)]
    nbrs = net.in_edges if reverse else net.out_edges
    while heap:
        d, v = heapq.heappop(heap)
        if d > dist[v]:
            continue
        for k in nbrs[v]:
            e = net.edges[k]
            u = e.tail if reverse else e.head
            nd = d + e.length / speed
            if nd < dist.get(u, math.inf):
                dist[u] = nd
                heapq.heappush(heap, (nd, u))
    return dist


def all_pairs_lengths(adjacency: Sequence[Sequence[tuple]]) -> list[list[float]]:
    """Shortest lengths between all vertex pairs of a compact graph (one Dijkstra per vertex).

    ``adjacency[a]`` lists the edges out of vertex ``a`` as tuples starting ``(b, length, ...)``;
    the result is ``dist[a][b]`` (``inf`` when ``b`` cannot be reached).
    """
    return [lengths_from(adjacency, s) for s in range(len(adjacency))]


def lengths_from(adjacency: Sequence[Sequence[tuple]], s: int) -> list[float]:
    """Shortest lengths from ``s`` of a compact graph (``adjacency`` as :func:`all_pairs_lengths`'s),
    summed edge by edge from the source, as :func:`shortest_times` does."""
    d = [math.inf] * len(adjacency)
    d[s] = 0.0
    heap = [(0.0, s)]
    while heap:
        dx, x = heapq.heappop(heap)
        if dx > d[x]:
            continue
        for edge in adjacency[x]:
            y, nd = edge[0], dx + edge[1]
            if nd < d[y]:
                d[y] = nd
                heapq.heappush(heap, (nd, y))
    return d
