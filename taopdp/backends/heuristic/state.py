"""Route state of the heuristic: the problem in compact indices and the routes being searched.

:class:`Problem` is built once per solve from :class:`~taopdp.backends.problem.ProblemData`:
vertices renumbered ``0 .. n − 1`` (network order), undirected pairs numbered as
``ProblemData.pair_index``, edge lengths in metres and the all-pairs shortest *lengths*
(:func:`taopdp.graph.all_pairs_lengths`, so a time is a length over the speed); above
:data:`EAGER_VERTICES` vertices each row is computed when the search first reads it
(:class:`LazyRows`). The search
measures budgets in metres, ``T_k · speed_k · (1 + BUDGET_EPS)`` (eq. 8 with a slack far inside
the verifier's ``BUDGET_TOL``). :class:`RouteState` holds one vertex list per UAV with the counters
every move and evaluator reads: traversals per pair (eq. 5 / eq. 20), routes per vertex, cumulative
lengths along each route (arrival times are ``cum / speed``, eq. 11) and each route's pairs.
"""

from __future__ import annotations

import heapq
import math
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING

from taopdp import graph
from taopdp.plan import Plan, Route

if TYPE_CHECKING:
    from taopdp.backends.problem import ProblemData

INF = math.inf
#: Relative slack on the budget used by the search; far inside the verifier's tolerance (1e-6).
BUDGET_EPS = 1e-9
#: Networks with more vertices get their shortest-length rows on demand (:class:`LazyRows`): the
#: n² lengths of a 3,700-vertex city are 14 M floats, of a 29,000-vertex one 840 M.
EAGER_VERTICES = 1500
#: Shortest-length floats the on-demand rows keep at most (least recently read rows go first).
ROW_FLOATS = 50_000_000


class LazyRows:
    """``rows[x]``: the row ``x`` of a shortest-length matrix, computed by ``row(x)`` when first
    read and kept while at most :data:`ROW_FLOATS` floats are (least recently read first out).

    A row is a list of ``n`` lengths, exactly what the all-pairs matrix holds there.
    """

    def __init__(self, n: int, row: Callable[[int], list[float]]) -> None:
        self._n, self._row = n, row
        self._keep = max(64, ROW_FLOATS // max(n, 1))
        self._rows: OrderedDict[int, list[float]] = OrderedDict()

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, x: int) -> list[float]:
        rows = self._rows
        r = rows.get(x)
        if r is None:
            if not 0 <= x < self._n:
                raise IndexError(x)
            r = rows[x] = self._row(x)
            if len(rows) > self._keep:
                rows.popitem(last=False)
        else:
            rows.move_to_end(x)
        return r


@dataclass(frozen=True)
class Uav:
    """One UAV in compact indices; ``length_budget`` = T · speed · (1 + :data:`BUDGET_EPS`) metres."""

    id: str
    start: int
    end: int
    speed: float
    length_budget: float


class Problem:
    """Static data of one solve in compact vertex and pair indices.

    Attributes
    ----------
    succ, arc
        Out-edges ``(head, length, pair)`` per vertex, and ``arc[a][b] = (length, pair)``.
    W, D
        ``w_ij + w_ji`` and ``d_ij + d_ji`` per pair (eq. 1), from ``instance.pair_weights`` /
        ``pair_decays``.
    prize, depot
        Vertex prizes and whether a vertex is some UAV's start or end.
    dist, dist_to
        ``dist[x][y]`` and ``dist_to[y][x]``: shortest length from ``x`` to ``y`` (lists of rows,
        or :class:`LazyRows` above :data:`EAGER_VERTICES` vertices).
    eps, tie
        Smallest gain that counts, and the value of one metre in tie-breaks (prefer shorter).
    """

    def __init__(self, data: ProblemData) -> None:
        inst = data.instance
        net = inst.network
        self.instance, self.sharing = inst, data.declaration.sharing
        self.ids = list(net.node_ids)
        idx = {v: i for i, v in enumerate(self.ids)}
        self.n = n = len(self.ids)
        self.n_pairs = data.n_pairs
        self.succ: list[list[tuple[int, float, int]]] = [[] for _ in range(n)]
        self.arc: list[dict[int, tuple[float, int]]] = [{} for _ in range(n)]
        self.W = [0.0] * self.n_pairs
        self.D = [0.0] * self.n_pairs
        for k, e in enumerate(net.edges):
            pr = data.pair_index[k]
            self.W[pr], self.D[pr] = inst.pair_weights[k], inst.pair_decays[k]
            a, b = idx[e.tail], idx[e.head]
            self.succ[a].append((b, e.length, pr))
            self.arc[a][b] = (e.length, pr)
        self.prize = [float(inst.prizes.get(v, 0.0)) for v in self.ids]
        self.uavs = [Uav(u.id, idx[u.start], idx[u.end], u.speed, u.budget * u.speed * (1 + BUDGET_EPS))
                     for u in inst.uavs]
        self.depot = [v in inst.depots for v in self.ids]
        self.dist: list[list[float]] | LazyRows
        self.dist_to: list[list[float]] | LazyRows
        if n <= EAGER_VERTICES:
            self.dist = dist = self.all_pairs()
            self.dist_to = [list(col) for col in zip(*dist, strict=True)] if n else []
        else:
            self.dist = LazyRows(n, self.lengths_from)
            self.dist_to = LazyRows(n, self.lengths_to)
        self.avg_degree = max(1.5, sum(len(s) for s in self.succ) / max(n, 1))
        self.dense = self.avg_degree > 8
        vmax = max([abs(x) for x in self.W] + [abs(x) for x in self.prize] + [1e-12])
        lmax = max([u.length_budget for u in self.uavs] + [1e-12])
        self.eps = 1e-9 * vmax
        self.tie = 1e-7 * vmax / lmax

    def all_pairs(self) -> list[list[float]]:
        """``dist[x][y]``: shortest length from ``x`` to ``y`` (one Dijkstra per vertex)."""
        return graph.all_pairs_lengths(self.succ)

    def lengths_from(self, x: int) -> list[float]:
        """Row ``x`` of :meth:`all_pairs`: shortest lengths from ``x`` (one Dijkstra)."""
        return graph.lengths_from(self.succ, x)

    def lengths_to(self, v: int) -> list[float]:
        """Shortest lengths from every vertex to ``v`` (one Dijkstra on the reversed edges)."""
        if not hasattr(self, "_pred"):
            self._pred: list[list[tuple[int, float]]] = [[] for _ in range(self.n)]
            for a, out in enumerate(self.succ):
                for b, ln, _ in out:
                    self._pred[b].append((a, ln))
        return graph.lengths_from(self._pred, v)

    def unreachable_uavs(self) -> list[tuple[str, float, float]]:
        """``(uav, shortest length, budget in metres)`` of every UAV that cannot reach its end."""
        return [(u.id, self.dist[u.start][u.end], u.length_budget / (1 + BUDGET_EPS))
                for u in self.uavs if u.start != u.end and self.dist[u.start][u.end] > u.length_budget]

    def length(self, r: list[int]) -> float:
        return sum(self.arc[a][b][0] for a, b in pairwise(r))

    def shortest(self, s: int, e: int, banned_pairs: set[int], banned_vertices: set[int],
                 mult: list[float] | None = None, vmult: list[float] | None = None) -> list[int] | None:
        """Path ``s -> e`` avoiding banned pairs and vertices (Dijkstra; edge cost = length, or
        length · ``mult[pair]`` · ``vmult[head]`` if given, both or neither); ``None`` if there is none."""
        if (mult is None) != (vmult is None):
            raise ValueError("shortest: give both mult and vmult, or neither")
        d = {s: 0.0}
        prev: dict[int, int] = {}
        heap = [(0.0, s)]
        while heap:
            dx, x = heapq.heappop(heap)
            if x == e:
                break
            if dx > d[x]:
                continue
            for y, ln, pr in self.succ[x]:
                if pr in banned_pairs or (y in banned_vertices and y != e):
                    continue
                if mult is not None and vmult is not None:
                    ln = ln * mult[pr] * vmult[y]
                if dx + ln < d.get(y, INF):
                    d[y] = dx + ln
                    prev[y] = x
                    heapq.heappush(heap, (d[y], y))
        if e not in d:
            return None
        path = [e]
        while path[-1] != s:
            path.append(prev[path[-1]])
        return path[::-1]


class RouteState:
    """One route (compact vertex list) per UAV and the counters derived from them.

    ``pc[pair]``: traversals of the pair by all routes; ``vc[v]``: routes visiting ``v``;
    ``cum[k][i]``: length flown by route ``k`` up to its ``i``-th vertex; ``rp[k][i]``: pair of its
    ``i``-th edge. ``watchers`` (objects with ``changed(k, p, q, old, new)`` and ``reset()``, e.g. the
    cache of :class:`~taopdp.backends.heuristic.moves.SegmentReplacement`) hear of every change:
    ``r[p..q]`` (``old``) of route ``k`` replaced by ``new``.
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.routes: list[list[int]] = []
        self.pc = [0] * problem.n_pairs
        self.vc = [0] * problem.n
        self.cum: list[list[float]] = []
        self.rp: list[list[int]] = []
        self.watchers: list = []

    def set_routes(self, routes: list[list[int]]) -> None:
        """Set all routes; when the number of routes stays, only the routes that differ are
        replaced (same counters as a rebuild)."""
        if len(routes) == len(self.routes) and self.routes:
            for k, r in enumerate(routes):
                if r != self.routes[k]:
                    self.set_route(k, list(r))
            return
        for w in self.watchers:
            w.reset()
        self.routes = [list(r) for r in routes]
        self.pc = [0] * self.problem.n_pairs
        self.vc = [0] * self.problem.n
        self.cum, self.rp = [], []
        for k in range(len(self.routes)):
            self.cum.append([])
            self.rp.append([])
            self.index_route(k, +1)

    def copy_routes(self) -> list[list[int]]:
        return [list(r) for r in self.routes]

    def index_route(self, k: int, sign: int) -> None:
        """Add (``sign`` = +1, recomputing ``cum``/``rp``) or remove route ``k`` from the counters."""
        r = self.routes[k]
        if sign > 0:
            arc = self.problem.arc
            cum, rp = [0.0], []
            for a, b in pairwise(r):
                ln, pr = arc[a][b]
                cum.append(cum[-1] + ln)
                rp.append(pr)
            self.cum[k], self.rp[k] = cum, rp
        for pr in self.rp[k]:
            self.pc[pr] += sign
        for v in set(r):
            self.vc[v] += sign

    def replace(self, k: int, p: int, q: int, seg: list[int]) -> None:
        """Route ``k`` with ``r[p..q]`` replaced by ``seg`` (which starts at r[p], ends at r[q])."""
        self.index_route(k, -1)
        r = self.routes[k]
        self.routes[k] = r[:p] + seg + r[q + 1:]
        self.index_route(k, +1)
        for w in self.watchers:
            w.changed(k, p, q, r[p:q + 1], seg)

    def set_route(self, k: int, r: list[int]) -> None:
        self.replace(k, 0, len(self.routes[k]) - 1, r)

    def simple(self, k: int, r: list[int]) -> bool:
        """Whether ``r`` visits no vertex twice (a closed tour's end repeats its start)."""
        u = self.problem.uavs[k]
        inner = r[:-1] if len(r) > 1 and u.start == u.end else r
        return len(set(inner)) == len(inner)

    def taken(self) -> tuple[set[int], set[int]]:
        """Pairs and vertices that a route may not use because other routes use them (eq. 5 /
        vertex-once); call with the route itself taken out of the counters."""
        pb = self.problem
        pairs = {pr for pr in range(pb.n_pairs) if self.pc[pr]} if pb.sharing.pair_once else set()
        verts = ({v for v in range(pb.n) if self.vc[v] and not pb.depot[v]} if pb.sharing.vertex_once
                 else set())
        return pairs, verts

    def reset_to_shortest(self, k: int) -> bool:
        """Set route ``k`` to the shortest start–end path that respects the other routes (the stay
        route of a closed tour); ``False``, with route ``k`` unchanged, when none fits the budget."""
        pb = self.problem
        u = pb.uavs[k]
        if u.start == u.end:
            self.set_route(k, [u.start])
            return True
        self.index_route(k, -1)
        path = pb.shortest(u.start, u.end, *self.taken())
        self.index_route(k, +1)
        if path is None or pb.length(path) > u.length_budget:
            return False
        self.set_route(k, path)
        return True

    def conflicts(self, j: int) -> bool:
        """Whether route ``j`` shares a pair or vertex with another route against the rules."""
        pb = self.problem
        if pb.sharing.pair_once and any(self.pc[pr] > 1 for pr in self.rp[j]):
            return True
        return pb.sharing.vertex_once and any(self.vc[v] > 1 and not pb.depot[v] for v in self.routes[j])

    def plan(self) -> Plan:
        ids = self.problem.ids
        return Plan(tuple(Route(u.id, tuple(ids[v] for v in r))
                          for u, r in zip(self.problem.uavs, self.routes, strict=True)))

