"""Start and end vertices of the UAVs of an imported instance: given as ``start:end`` pairs or
picked as far apart as a flight allows."""

from __future__ import annotations

import numpy as np

from taopdp.errors import InstanceError
from taopdp.graph import _csgraph
from taopdp.network import RoadNetwork


def far_apart_pair(net: RoadNetwork, reach: float, max_nodes: int = 3000) -> tuple[int, int]:
    """Two vertices ``(s, e)`` as far apart as a flight of ``reach`` metres allows.

    Maximises ``min(d(s, e), d(e, s))`` (shortest path lengths along edges, both directions,
    since UAV 1 flies s -> e and UAV 2 e -> s) subject to ``max(d(s, e), d(e, s)) <= reach``;
    ties go to the first pair in node order. Deterministic. Networks of more than ``max_nodes``
    vertices are searched with every k-th vertex as ``s`` only (k = n // max_nodes + 1), to keep
    memory at ``max_nodes · n`` distances.
    """
    from scipy.sparse.csgraph import dijkstra

    ids, g = _csgraph(net)
    n = len(ids)
    rows = np.arange(0, n, n // max_nodes + 1) if n > max_nodes else np.arange(n)
    fwd = dijkstra(g, directed=True, indices=rows)                 # d(s, .)
    back = dijkstra(g.T.tocsr(), directed=True, indices=rows)      # d(., s)
    both = np.minimum(fwd, back)
    worst = np.maximum(fwd, back)
    score = np.where(worst <= reach, both, -1.0)
    score[np.arange(len(rows)), rows] = -1.0
    best = score.max()
    if best <= 0:
        raise InstanceError("", "uavs", f"no two vertices are connected both ways within {reach:.0f} m")
    a, b = np.argwhere(score == best)[0]
    return ids[int(rows[a])], ids[int(b)]


def parse_uavs(spec: str) -> list[tuple[int, int]]:
    """``"4:22,22:4"`` -> ``[(4, 22), (22, 4)]`` (one ``start:end`` per UAV)."""
    out = []
    for item in spec.replace(" ", "").split(","):
        if not item:
            continue
        try:
            s, e = item.split(":")
            out.append((int(s), int(e)))
        except ValueError:
            raise InstanceError("", "uavs",
                                f"expected 'start:end[,...]' with vertex ids, got {spec!r}") from None
    if not out:
        raise InstanceError("", "uavs", f"no UAV in {spec!r}")
    return out
