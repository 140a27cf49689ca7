"""Start and end vertices of the UAVs of an imported instance: given as ``start:end`` pairs or
picked as far apart as a flight allows."""

from __future__ import annotations

import numpy as np

from taopdp.errors import InstanceError
from taopdp.graph import _csgraph
from taopdp.network import RoadNetwork


def far_apart_pair(net: RoadNetwork, reach: float, max_nodes: int = 3000, *, n_uavs: int = 0,
                   flight_range: float | None = None, max_tries: int = 2000) -> tuple[int, int]:
    """Two vertices ``(s, e)`` as far apart as a flight of ``reach`` metres allows.

    Maximises ``min(d(s, e), d(e, s))`` (shortest path lengths along edges, both directions,
    since UAV 1 flies s -> e and UAV 2 e -> s) subject to ``max(d(s, e), d(e, s)) <= reach``;
    ties go to the first pair in node order. Deterministic. Networks of more than ``max_nodes``
    vertices are searched with every k-th vertex as ``s`` only (k = n // max_nodes + 1), to keep
    memory at ``max_nodes · n`` distances.

    With ``n_uavs >= 1`` the pair must also admit a feasible plan for ``n_uavs`` UAVs (odd ones
    ``s -> e``, even ones ``e -> s``) under eq. 5 (each undirected edge at most once per flight)
    and eq. 8 (route length <= ``flight_range`` metres): candidates are tried in the order above
    and the first one for which :func:`disjoint_routes` finds routes is returned (at most
    ``max_tries`` candidates). Without feasible candidates, :class:`InstanceError` says why.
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
    if n_uavs < 1:
        a, b = np.argwhere(score == best)[0]
        return ids[int(rows[a])], ids[int(b)]
    flat = score.ravel()
    cand = np.flatnonzero(flat > 0)
    # descending score, ties in row-major (node) order, as np.argwhere(score == best)[0] above
    order = cand[np.lexsort((cand, -flat[cand]))]
    limit = float(flight_range if flight_range is not None else reach)
    # necessary condition, cheap: n_uavs routes sharing no road need n_uavs distinct roads at
    # each end and undirected edge connectivity >= n_uavs between the ends
    import networkx as nx

    pairs = nx.Graph()
    pairs.add_edges_from((e.tail, e.head) for e in net.edges)
    tried = 0
    for k in order[:max_tries]:
        a, b = divmod(int(k), n)
        s, e = ids[int(rows[a])], ids[b]
        tried += 1
        if n_uavs > 1 and (pairs.degree(s) < n_uavs or pairs.degree(e) < n_uavs or
                           nx.connectivity.local_edge_connectivity(pairs, s, e, cutoff=n_uavs) < n_uavs):
            continue
        if disjoint_routes(net, s, e, n_uavs, limit) is not None:
            return s, e
    raise InstanceError("", "uavs", f"none of the {tried} vertex pairs within {reach:.0f} m of each other "
                                    f"admits {n_uavs} routes s->e / e->s that share no road (eq. 5) and each "
                                    f"fit in {limit:.0f} m (eq. 8); give --uavs START:END,... or a larger "
                                    f"--reach/--budget, or fewer --n-uavs")


def disjoint_routes(net: RoadNetwork, start: int, end: int, n_uavs: int, flight_range: float,
                    graph=None) -> list[list[int]] | None:
    """Routes for ``n_uavs`` UAVs, odd ones ``start -> end`` and even ones ``end -> start``, that
    share no undirected edge (eq. 5: each pair {i, j} at most once per flight over all UAVs) and
    are each at most ``flight_range`` metres long (eq. 8); ``None`` when there are none.

    A small integer program (HiGHS through :func:`scipy.optimize.milp`): one directed flow per
    direction (``ceil(n/2)`` units ``start -> end``, ``floor(n/2)`` units back), capacity 1 per
    undirected pair shared by both flows, total length of each flow at most its units times
    ``flight_range``, minimum total length. The flows are decomposed into routes and each route is
    checked against ``flight_range``; a decomposition that breaks it counts as no plan (a
    sufficient check when a direction has two or more UAVs). Edge connectivity below the number of
    UAVs (a pair joined through a single road) makes the program infeasible. ``graph`` is unused
    (kept for callers that precompute one).
    """
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix

    del graph
    if start == end or n_uavs < 1:
        return None
    arcs = sorted({(e.tail, e.head): e.length for e in net.edges}.items())
    m = len(arcs)
    pos = {v: k for k, v in enumerate(net.node_ids)}
    if start not in pos or end not in pos:
        return None
    n_fwd, n_back = (n_uavs + 1) // 2, n_uavs // 2
    flows = [(start, end, n_fwd)] + ([(end, start, n_back)] if n_back else [])
    rows, cols, vals, lo, hi = [], [], [], [], []
    r = 0
    for f, (src, dst, units) in enumerate(flows):                  # conservation per flow
        for k, ((i, j), _) in enumerate(arcs):
            rows += [r + pos[i], r + pos[j]]
            cols += [f * m + k] * 2
            vals += [1.0, -1.0]
        b = np.zeros(len(pos))
        b[pos[src]], b[pos[dst]] = units, -units
        lo += list(b)
        hi += list(b)
        r += len(pos)
    pair_row: dict[tuple[int, int], int] = {}
    for f in range(len(flows)):                                      # eq. 5: one use per pair
        for k, ((i, j), _) in enumerate(arcs):
            key = (min(i, j), max(i, j))
            if key not in pair_row:
                pair_row[key] = r
                r += 1
                lo.append(0.0)
                hi.append(1.0)
            rows.append(pair_row[key])
            cols.append(f * m + k)
            vals.append(1.0)
    for f, (_, _, units) in enumerate(flows):                        # eq. 8, summed over a flow's UAVs
        for k, (_, ln) in enumerate(arcs):
            rows.append(r)
            cols.append(f * m + k)
            vals.append(ln)
        lo.append(0.0)
        hi.append(units * flight_range)
        r += 1
    a = coo_matrix((vals, (rows, cols)), shape=(r, len(flows) * m)).tocsr()
    cost = np.tile([ln for _, ln in arcs], len(flows))
    res = milp(cost, constraints=LinearConstraint(a, lo, hi), integrality=np.ones(len(cost)),
               bounds=Bounds(0, 1), options={"time_limit": 30.0})
    if res.status != 0 or res.x is None:
        return None
    routes = []
    for f, (src, dst, units) in enumerate(flows):
        out: dict[int, list[tuple[int, float]]] = {}
        for k, ((i, j), ln) in enumerate(arcs):
            if res.x[f * m + k] > 0.5:
                out.setdefault(i, []).append((j, ln))
        for _ in range(units):
            path, v, length = [src], src, 0.0
            while v != dst:
                if not out.get(v):
                    return None
                j, ln = out[v].pop(0)
                length += ln
                path.append(j)
                v = j
            if length > flight_range * (1 + 1e-9):
                return None
            routes.append(path)
    return routes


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
