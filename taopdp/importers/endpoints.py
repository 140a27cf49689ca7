"""Start and end vertices of the UAVs of an imported instance: given as ``start:end`` pairs or
picked as far apart as a flight allows."""

from __future__ import annotations

import numpy as np

from taopdp.errors import InstanceError
from taopdp.graph import _csgraph
from taopdp.network import RoadNetwork


def far_apart_pair(net: RoadNetwork, reach: float, max_nodes: int = 3000, *, n_uavs: int = 0,
                   flight_range: float | None = None, max_tries: int = 2000,
                   max_exact: int = 50) -> tuple[int, int]:
    """Two vertices ``(s, e)`` as far apart as a flight of ``reach`` metres allows.

    Maximises ``min(d(s, e), d(e, s))`` (shortest path lengths along edges, both directions,
    since UAV 1 flies s -> e and UAV 2 e -> s) subject to ``max(d(s, e), d(e, s)) <= reach``;
    ties go to the first pair in node order. Deterministic. Networks of more than ``max_nodes``
    vertices are searched with every k-th vertex as ``s`` only (k = n // max_nodes + 1); the
    distances are computed a block of rows at a time (:data:`RANK_FLOATS`), so a 29,000-vertex
    city ranks its pairs in 0.3 GB instead of 3.6.

    With ``n_uavs >= 1`` the pair must also admit a feasible plan for ``n_uavs`` UAVs (odd ones
    ``s -> e``, even ones ``e -> s``) under eq. 5 (each undirected edge at most once per flight)
    and eq. 8 (route length <= ``flight_range`` metres): candidates are tried in the order above
    and the first one for which :func:`disjoint_routes` finds routes is returned (at most
    ``max_tries`` candidates, of which at most ``max_exact`` go to its integer program — counts,
    not seconds, so the choice is the same on every machine). Without feasible candidates,
    :class:`InstanceError` says why.
    """
    ids, g = _csgraph(net)
    n = len(ids)
    rows = np.arange(0, n, n // max_nodes + 1) if n > max_nodes else np.arange(n)
    best, order = _ranked_pairs(g, rows, reach, max_tries)
    if best <= 0:
        raise InstanceError("", "uavs", f"no two vertices are connected both ways within {reach:.0f} m")
    if n_uavs < 1:
        a, b = divmod(int(order[0]), n)
        return ids[int(rows[a])], ids[b]
    limit = float(flight_range if flight_range is not None else reach)
    # necessary condition, cheap: n_uavs routes sharing no road need n_uavs distinct roads at
    # each end and undirected edge connectivity >= n_uavs between the ends
    pairs = _PairGraph(net, ids)
    roads = _Roads(net)
    tried = exact = 0
    for k in order:
        a, b = divmod(int(k), n)
        s, e = ids[int(rows[a])], ids[b]
        tried += 1
        if n_uavs > 1 and (pairs.degree(s) < n_uavs or pairs.degree(e) < n_uavs or
                           pairs.edge_connectivity(s, e) < n_uavs):
            continue
        # the integer program only for the first max_exact candidates the greedy check cannot settle
        use_exact = exact < max_exact
        if disjoint_routes(net, s, e, n_uavs, limit, roads, exact=use_exact) is not None:
            return s, e
        exact += int(use_exact)
    raise InstanceError("", "uavs", f"none of the {tried} vertex pairs within {reach:.0f} m of each other "
                                    f"admits {n_uavs} routes s->e / e->s that share no road (eq. 5) and each "
                                    f"fit in {limit:.0f} m (eq. 8); give --uavs START:END,... or a larger "
                                    f"--reach/--budget, or fewer --n-uavs")


#: Distances kept at once while the pairs are ranked (rows of ``n`` lengths, both directions).
RANK_FLOATS = 4_000_000


def _ranked_pairs(g, rows: np.ndarray, reach: float, max_tries: int) -> tuple[float, np.ndarray]:
    """The best score and the first ``max_tries`` candidate pairs (flat indices ``a · n + b`` into
    the ``rows × n`` score matrix ``min(d(s, e), d(e, s))`` where ``max(...) <= reach``, else -1;
    a vertex with itself scores -1), by descending score, ties in row-major (node) order. The
    matrix is built a block of rows at a time, keeping each block's first ``max_tries``."""
    from scipy.sparse.csgraph import dijkstra

    n = g.shape[0]
    gt = g.T.tocsr()
    step = max(1, RANK_FLOATS // max(n, 1))
    keys: list[np.ndarray] = []
    vals: list[np.ndarray] = []
    best = -1.0
    for lo in range(0, len(rows), step):
        block = rows[lo:lo + step]
        fwd = dijkstra(g, directed=True, indices=block)                  # d(s, .)
        back = dijkstra(gt, directed=True, indices=block)                # d(., s)
        score = np.where(np.maximum(fwd, back) <= reach, np.minimum(fwd, back), -1.0)
        score[np.arange(len(block)), block] = -1.0
        best = max(best, float(score.max()))
        flat = score.ravel()
        cand = np.flatnonzero(flat > 0)
        if len(cand) > max_tries:  # this block's first max_tries: every score above the cut, ties kept
            cut = np.partition(flat[cand], len(cand) - max_tries)[len(cand) - max_tries]
            cand = cand[flat[cand] >= cut]
        keys.append(cand + lo * n)
        vals.append(flat[cand])
    key, val = np.concatenate(keys), np.concatenate(vals)
    order = np.lexsort((key, -val))[:max_tries]
    return best, key[order]


class _PairGraph:
    """The undirected road graph (a vertex pair is one road): degrees and local edge connectivity
    (unit capacity both ways, SciPy's maximum flow)."""

    def __init__(self, net: RoadNetwork, ids: tuple[int, ...]) -> None:
        from scipy.sparse import csr_matrix

        self.pos = {v: k for k, v in enumerate(ids)}
        und = {(min(a, b), max(a, b)) for a, b in ((self.pos[e.tail], self.pos[e.head]) for e in net.edges)
               if a != b}
        both = np.array([*und, *((b, a) for a, b in und)], dtype=np.int32).reshape(-1, 2)
        n = len(ids)
        self.g = csr_matrix((np.ones(len(both), dtype=np.int32), (both[:, 0], both[:, 1])), shape=(n, n))
        self.deg = np.diff(self.g.indptr)

    def degree(self, v: int) -> int:
        return int(self.deg[self.pos[v]])

    def edge_connectivity(self, s: int, e: int) -> int:
        """Roads ``s`` and ``e`` stay connected after removing any fewer of (Menger: max flow)."""
        from scipy.sparse.csgraph import maximum_flow

        return int(maximum_flow(self.g, self.pos[s], self.pos[e]).flow_value)


class _Roads:
    """The directed road graph of ``net`` as arrays, built once for many :func:`disjoint_routes`
    calls: node ids, the CSR matrix of lengths and its transpose, and the arc list."""

    def __init__(self, net: RoadNetwork) -> None:
        self.ids, self.g = _csgraph(net)
        self.gt = self.g.T.tocsr()
        self.pos = {v: k for k, v in enumerate(self.ids)}
        arcs = sorted({(self.pos[e.tail], self.pos[e.head]): max(e.length, 1e-9) for e in net.edges}.items())
        self.tail = np.array([a for (a, _), _ in arcs], dtype=int)
        self.head = np.array([b for (_, b), _ in arcs], dtype=int)
        self.length = np.array([ln for _, ln in arcs])

    def dist(self, source: int, reverse: bool = False) -> np.ndarray:
        from scipy.sparse.csgraph import dijkstra

        return dijkstra(self.gt if reverse else self.g, directed=True, indices=source)

    def path(self, src: int, dst: int, banned: set[tuple[int, int]]) -> tuple[list[int], float] | None:
        """Shortest ``src -> dst`` path (positions) avoiding the undirected pairs in ``banned``."""
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra

        keep = np.array([(min(a, b), max(a, b)) not in banned for a, b in zip(self.tail, self.head, strict=True)],
                        dtype=bool)
        g = csr_matrix((self.length[keep], (self.tail[keep], self.head[keep])), shape=self.g.shape)
        d, pred = dijkstra(g, directed=True, indices=src, return_predecessors=True)
        if not np.isfinite(d[dst]):
            return None
        out, k = [dst], dst
        while pred[k] >= 0:
            k = int(pred[k])
            out.append(k)
        return out[::-1], float(d[dst])


def disjoint_routes(net: RoadNetwork, start: int, end: int, n_uavs: int, flight_range: float,
                    roads: _Roads | None = None, *, exact: bool = True) -> list[list[int]] | None:
    """Routes for ``n_uavs`` UAVs, odd ones ``start -> end`` and even ones ``end -> start``, that
    share no undirected edge (eq. 5: each pair {i, j} at most once per flight over all UAVs) and
    are each at most ``flight_range`` metres long (eq. 8); ``None`` when none are found.

    First a greedy certificate (one or two UAVs): the shortest route of one direction, then the
    shortest route of the other avoiding its roads, in both orders. Then, if ``exact``, a small
    integer program (HiGHS through :func:`scipy.optimize.milp`) on the arcs that can lie on a
    route within the range: one directed flow per direction (``ceil(n/2)`` units ``start ->
    end``, ``floor(n/2)`` units back), capacity 1 per undirected pair shared by both flows, total
    length of each flow at most its units times ``flight_range``; the flows are decomposed into
    routes and each route is checked against ``flight_range`` (sufficient, not necessary, when a
    direction has two or more UAVs). Edge connectivity below the number of UAVs (a pair joined
    through a single road) makes the program infeasible.
    """
    r = _Roads(net) if roads is None else roads
    if start == end or n_uavs < 1 or start not in r.pos or end not in r.pos:
        return None
    s, e = r.pos[start], r.pos[end]
    n_fwd, n_back = (n_uavs + 1) // 2, n_uavs // 2
    ds, de = r.dist(s), r.dist(e)                        # d(s, .), d(e, .)
    ts, te = r.dist(s, reverse=True), r.dist(e, reverse=True)   # d(., s), d(., e)
    if not ds[e] <= flight_range or (n_back and not de[s] <= flight_range):
        return None
    ids = r.ids
    if n_uavs <= 2:
        legs = [(s, e)] + ([(e, s)] if n_back else [])
        for order in (legs, legs[::-1]):
            banned: set[tuple[int, int]] = set()
            found = []
            for a, b in order:
                got = r.path(a, b, banned)
                if got is None or got[1] > flight_range:
                    break
                found.append((a, got[0]))
                banned |= {(min(x, y), max(x, y)) for x, y in zip(got[0], got[0][1:], strict=False)}
            else:
                found.sort(key=lambda f: f[0] != s)
                return [[ids[k] for k in p] for _, p in found]
    if not exact:
        return None
    return _milp_routes(r, s, e, n_fwd, n_back, flight_range, (ds, te, de, ts))


def _milp_routes(r: _Roads, s: int, e: int, n_fwd: int, n_back: int, flight_range: float,
                 dists: tuple[np.ndarray, ...]) -> list[list[int]] | None:
    """The integer program of :func:`disjoint_routes` on the arcs that fit a route in range."""
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix

    ds, te, de, ts = dists
    flows = [(s, e, n_fwd, ds, te)] + ([(e, s, n_back, de, ts)] if n_back else [])
    var_arc: list[int] = []
    var_flow: list[int] = []
    for f, (_, _, _, d_from, d_to) in enumerate(flows):
        ok = np.flatnonzero(d_from[r.tail] + r.length + d_to[r.head] <= flight_range * (1 + 1e-9))
        var_arc += ok.tolist()
        var_flow += [f] * len(ok)
    nv = len(var_arc)
    if nv == 0:
        return None
    arc = np.array(var_arc)
    flow = np.array(var_flow)
    n_nodes = len(r.ids)
    rows, cols, vals, lo, hi = [], [], [], [], []
    for f, (src, dst, units, _, _) in enumerate(flows):                # conservation per flow
        idx = np.flatnonzero(flow == f)
        rows += (f * n_nodes + r.tail[arc[idx]]).tolist() + (f * n_nodes + r.head[arc[idx]]).tolist()
        cols += idx.tolist() * 2
        vals += [1.0] * len(idx) + [-1.0] * len(idx)
        b = np.zeros(n_nodes)
        b[src], b[dst] = units, -units
        lo += b.tolist()
        hi += b.tolist()
    row = len(flows) * n_nodes
    pair_row: dict[tuple[int, int], int] = {}
    for v, a in enumerate(arc):                                           # eq. 5: one use per pair
        key = (min(r.tail[a], r.head[a]), max(r.tail[a], r.head[a]))
        if key not in pair_row:
            pair_row[key] = row
            row += 1
            lo.append(0.0)
            hi.append(1.0)
        rows.append(pair_row[key])
        cols.append(v)
        vals.append(1.0)
    for f, (_, _, units, _, _) in enumerate(flows):                    # eq. 8, summed over a flow's UAVs
        idx = np.flatnonzero(flow == f)
        rows += [row] * len(idx)
        cols += idx.tolist()
        vals += r.length[arc[idx]].tolist()
        lo.append(0.0)
        hi.append(units * flight_range)
        row += 1
    a_mat = coo_matrix((vals, (rows, cols)), shape=(row, nv)).tocsr()
    res = milp(r.length[arc], constraints=LinearConstraint(a_mat, lo, hi), integrality=np.ones(nv),
               bounds=Bounds(0, 1), options={"time_limit": 30.0})
    if res.status != 0 or res.x is None:
        return None
    routes = []
    for f, (src, dst, units, _, _) in enumerate(flows):
        out: dict[int, list[tuple[int, float]]] = {}
        for x in np.flatnonzero((flow == f) & (res.x > 0.5)):          # x: a variable (arc of flow f) in use
            out.setdefault(int(r.tail[arc[x]]), []).append((int(r.head[arc[x]]), float(r.length[arc[x]])))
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
            routes.append([r.ids[k] for k in path])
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
