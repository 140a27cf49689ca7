"""Heuristic backend ``greedy``: best-ratio construction + iterated local search (ILS).

The main move is a **segment replacement**: the sub-path of one route between two of its vertices
``r[p]`` and ``r[q]`` is replaced by the best other simple path between them (depth-first search
with at most ``M`` intermediate vertices, pruned by all-pairs shortest path lengths so that the
end stays reachable within the budget). With ``q = p + 1`` this is an insertion, with an empty
new path a removal, and in general it reroutes, reorders and shortens. On a closed tour
(start = end) the whole tour may collapse to the stay route ``(s,)``, and the stay route may grow
into a tour. Further moves: swapping the parts of two routes between two shared vertices
(:meth:`Search.exchanges`, arc formulations) and, on dense graphs (complete graphs of the TOP
benchmarks, where insert / remove / replace-one-vertex moves are vectorised with numpy), 2-opt.

1. Start: per UAV the shortest path from start to end (avoiding edge pairs / vertices the UAVs
   before it took, where the formulation forbids sharing them); ``(s,)`` when start = end.
2. Construction: apply the move with the best gain per extra flight length until none gains.
3. Local search: apply the move with the best gain (ties: shorter flight) until none improves;
   for TAOP-DP a small neighbourhood first, then a large one (variable neighbourhood descent).
4. ILS: perturb (:meth:`Search.ruin`), rebuild by a randomised 2 and by 3, accept by threshold
   acceptance, keep the best plan. Stops after ``iterations`` rounds, ``patience`` rounds without
   a new best plan, or ``options.time_limit`` seconds (then ``TIME_LIMIT``).

Objective values in the search are computed incrementally from the formulation's parameters
(``taop-dp``/``taop``: pair value ``w_ij + w_ji`` minus ``(d_ij + d_ji)·z``; ``otop-rv``:
``(w_ij + w_ji)(0.5·count)^β``; ``top``: vertex prizes once); the tests check them against
``formulation.evaluate``, which also decides which plan is the best one. The random generator is
``random.Random(options.seed)``: same seed, same plan (unless the time limit cuts the search).

Infeasible instances — some UAV cannot reach its end vertex within its budget even alone — are
reported as :attr:`TerminationCondition.INFEASIBLE`; that is a proof (shortest path > budget).
If every UAV can reach its end but no joint start plan respecting the sharing rules is found, the
result is ``COMPLETED`` with no plan (not a proof).
"""

from __future__ import annotations

import heapq
import itertools
import math
import random
import time
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING

import numpy as np

from taopdp.backends.base import Backend, RawSolution
from taopdp.formulations.otop_rv import OtopRV
from taopdp.formulations.taop_dp import TaopDP
from taopdp.formulations.top import Top
from taopdp.plan import Plan, Route, SolveOptions, TerminationCondition

if TYPE_CHECKING:
    from taopdp.formulations.base import Formulation
    from taopdp.instance import Instance

INF = math.inf
#: Relative slack on the budget used by the search; far inside the verifier's tolerance (1e-6).
BUDGET_EPS = 1e-9
ARC, OTOP, NODE = "arc", "otop", "node"
#: Randomised construction in the ILS: each gain/length ratio is scaled by U[1, 1 + NOISE).
NOISE = 0.5
#: Threshold acceptance in the ILS: a rebuilt plan is kept if it is at most ACCEPT·|best| worse
#: than the current one (the threshold falls linearly to 0 over the rounds).
ACCEPT = 0.02


class GreedyBackend(Backend):
    """Constructive heuristic + iterated local search; no optimality proof, no bound.

    Parameters
    ----------
    iterations
        ILS rounds (ruin and rebuild) after the first local optimum.
    patience
        Stop after this many rounds without a new best plan.
    max_interior
        Most intermediate vertices of a replacement path. Default from the graph's mean
        out-degree ``g``: ``min(6, log 3000 / log g)`` (6 on Sioux Falls, 1 on complete graphs);
        TAOP-DP first uses ``min(4, log 300 / log g)``. Setting it (or ``max_span``) fixes one
        neighbourhood.
    max_span
        Most edges of the route segment that is replaced; default ``min(max_interior + 2, 5)``
        (3 for the small TAOP-DP neighbourhood).
    dfs_cap
        Most search-tree nodes per replacement-path search (bounds the cost on large graphs).
    """

    name = "greedy"
    summary = "best-ratio construction + iterated local search (segment replacement); no bound"
    formulations = frozenset({"taop-dp", "taop", "otop-rv", "top"})
    exact = False

    def __init__(self, iterations: int = 200, patience: int = 60, max_interior: int | None = None,
                 max_span: int | None = None, dfs_cap: int = 4000) -> None:
        self.iterations = iterations
        self.patience = patience
        self.max_interior = max_interior
        self.max_span = max_span
        self.dfs_cap = dfs_cap

    def version(self) -> str:
        return "1"

    def _solve(self, instance: Instance, formulation: Formulation, options: SolveOptions) -> RawSolution:
        t0 = time.perf_counter()
        deadline = t0 + options.time_limit if options.time_limit is not None else INF
        search = Search(instance, formulation, max_interior=self.max_interior, max_span=self.max_span,
                        dfs_cap=self.dfs_cap)
        unreachable = search.unreachable_uavs()
        if unreachable:
            msg = "; ".join(f"UAV {u!r}: shortest path {d:.1f} m > budget {b:.1f} m" if math.isfinite(d)
                            else f"UAV {u!r}: end vertex unreachable" for u, d, b in unreachable)
            return RawSolution(TerminationCondition.INFEASIBLE, message=f"infeasible: {msg}")
        if not search.initial():
            return RawSolution(TerminationCondition.COMPLETED,
                               message="no feasible start plan found (infeasibility not proven)")
        rng = random.Random(options.seed)
        best_plan, best_value, log, timed_out = search.run(
            rng, self.iterations, self.patience, deadline, formulation)
        term = TerminationCondition.TIME_LIMIT if timed_out else TerminationCondition.COMPLETED
        log.append(f"best {best_value:.6f} after {time.perf_counter() - t0:.3f} s")
        return RawSolution(term, plan=best_plan, solver_objective=best_value, log="\n".join(log))


@dataclass(frozen=True)
class _Uav:
    id: str
    start: int          # compact vertex index
    end: int
    speed: float
    length_budget: float   # metres (budget · speed, with BUDGET_EPS)


def _formulation_kind(formulation: Formulation) -> str:
    if isinstance(formulation, OtopRV):
        return OTOP
    if isinstance(formulation, Top):
        return NODE
    if isinstance(formulation, TaopDP):
        return ARC
    raise ValueError(f"greedy backend cannot handle formulation {formulation.name!r}")


def _all_pairs(n: int, succ: list[list[tuple[int, float, int]]]) -> list[list[float]]:
    """Shortest path lengths between all vertex pairs (Dijkstra from every vertex)."""
    out = []
    for s in range(n):
        d = [INF] * n
        d[s] = 0.0
        heap = [(0.0, s)]
        while heap:
            dx, x = heapq.heappop(heap)
            if dx > d[x]:
                continue
            for y, ln, _ in succ[x]:
                if dx + ln < d[y]:
                    d[y] = dx + ln
                    heapq.heappush(heap, (d[y], y))
        out.append(d)
    return out


class Search:
    """Search state over compact vertex indices; one route (vertex index list) per UAV."""

    def __init__(self, instance: Instance, formulation: Formulation, *, max_interior: int | None = None,
                 max_span: int | None = None, dfs_cap: int = 4000) -> None:
        net = instance.network
        self.instance, self.formulation = instance, formulation
        self.kind = _formulation_kind(formulation)
        self.ids = list(net.node_ids)
        idx = {v: i for i, v in enumerate(self.ids)}
        self.n = n = len(self.ids)
        pair_index: dict[int, int] = {}
        for p in net.pair_id:
            pair_index.setdefault(p, len(pair_index))
        self.n_pairs = len(pair_index)
        self.succ: list[list[tuple[int, float, int]]] = [[] for _ in range(n)]
        self.arc: list[dict[int, tuple[float, int]]] = [{} for _ in range(n)]
        w, d = instance.weights, instance.decay_ratios
        self.W = [0.0] * self.n_pairs    # w_ij + w_ji of a pair
        self.D = [0.0] * self.n_pairs    # d_ij + d_ji of a pair
        for k, e in enumerate(net.edges):
            pr = pair_index[net.pair_id[k]]
            r = net.reverse[k]
            self.W[pr] = w[k] + (w[r] if r is not None else 0.0)
            self.D[pr] = d[k] + (d[r] if r is not None else 0.0)
            a, b = idx[e.tail], idx[e.head]
            self.succ[a].append((b, e.length, pr))
            self.arc[a][b] = (e.length, pr)
        self.decreasing = self.kind == ARC and bool(getattr(formulation, "decreasing", True))
        self.pair_once = bool(formulation.pair_once)
        self.vertex_once = bool(formulation.vertex_once)
        self.prize = [float(instance.prizes.get(v, 0.0)) for v in self.ids]
        self.uavs = [_Uav(u.id, idx[u.start], idx[u.end], u.speed, u.budget * u.speed * (1 + BUDGET_EPS))
                     for u in instance.uavs]
        self.depot = [False] * n
        for u in self.uavs:
            self.depot[u.start] = self.depot[u.end] = True
        beta = float(getattr(formulation, "beta", 1.0))
        self.gtab = [(0.5 * c) ** beta for c in range(2 * len(self.uavs) + 3)]
        self.dist = _all_pairs(n, self.succ)
        self.dist_to = [list(col) for col in zip(*self.dist, strict=True)] if n else []
        avg_deg = max(1.5, sum(len(s) for s in self.succ) / max(n, 1))
        # neighbourhood sizes (max interior vertices, max segment edges) from the graph density.
        # TAOP-DP: a small neighbourhood, and a large one at each small local optimum (variable
        # neighbourhood descent); the others (whose routes fill the budget): the large one only.
        log_deg = math.log(avg_deg)
        small = max(1, min(4, int(math.log(300) / log_deg)))
        large = max(small, min(6, int(math.log(3000) / log_deg)))
        self.levels = [(large, min(5, large + 2))]
        if self.decreasing:
            self.levels.insert(0, (small, min(3, small + 2)))
        if max_interior is not None or max_span is not None:
            m = max_interior if max_interior is not None else large
            self.levels = [(m, max_span if max_span is not None else min(5, m + 2))]
        self.levels = list(dict.fromkeys(self.levels))
        self.M, self.span = self.levels[0]
        self.dense = avg_deg > 8
        self.dfs_cap = dfs_cap
        self._dense_cache: dict[int, tuple | None] = {}
        if self.kind == NODE and self.dense:
            # dense node-based graphs (TOP benchmarks): vectorised insert / remove / replace
            self.A = np.full((n, n), INF)
            for a in range(n):
                for b, (ln, _) in self.arc[a].items():
                    self.A[a, b] = ln
            self.prize_arr = np.array(self.prize)
        # length/value scales: a tiny preference for shorter flights breaks ties between equal gains
        vmax = max([abs(x) for x in self.W] + [abs(x) for x in self.prize] + [1e-12])
        lmax = max([u.length_budget for u in self.uavs] + [1e-12])
        self.eps = 1e-9 * vmax
        self.tie = 1e-7 * vmax / lmax
        self.routes: list[list[int]] = []
        self.pc = [0] * self.n_pairs      # traversals of each pair, all routes
        self.vc = [0] * n                 # routes visiting each vertex

    # -- feasibility of the instance and a first plan ------------------------------------------
    def unreachable_uavs(self) -> list[tuple[str, float, float]]:
        out = []
        for u in self.uavs:
            if u.start != u.end and self.dist[u.start][u.end] > u.length_budget:
                out.append((u.id, self.dist[u.start][u.end], u.length_budget / (1 + BUDGET_EPS)))
        return out

    def _shortest(self, s: int, e: int, banned_pairs: set[int], banned_vertices: set[int],
                  mult: list[float] | None = None, vmult: list[float] | None = None) -> list[int] | None:
        """Dijkstra ``s -> e``; edge cost = length (· ``mult[pair]`` · ``vmult[head]`` if given)."""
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
                if mult is not None:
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

    def initial(self) -> bool:
        """Shortest-path start plan that respects the sharing rules; ``False`` if none found."""
        ks = list(range(len(self.uavs)))
        for order in itertools.islice(itertools.permutations(ks), 24):
            routes: dict[int, list[int]] = {}
            pairs: set[int] = set()
            verts: set[int] = set()
            for k in order:
                u = self.uavs[k]
                if u.start == u.end:
                    routes[k] = [u.start]
                    continue
                path = self._shortest(u.start, u.end, pairs if self.pair_once else set(),
                                      verts if self.vertex_once else set())
                if path is None or self._length(path) > u.length_budget:
                    break
                routes[k] = path
                if self.pair_once:
                    pairs.update(self.arc[a][b][1] for a, b in pairwise(path))
                if self.vertex_once:
                    verts.update(v for v in path if not self.depot[v])
            else:
                self.set_routes([routes[k] for k in ks])
                return True
        routes = self._negotiate() if len(self.uavs) > 1 else None
        if routes is None:
            return False
        self.set_routes(routes)
        return True

    def _negotiate(self, rounds: int = 60) -> list[list[int]] | None:
        """Routes that share nothing they may not share, by negotiated congestion (PathFinder,
        McMurchie & Ebeling 1995): shortest paths with costs growing on contested pairs/vertices."""
        hist, hist_v = [1.0] * self.n_pairs, [1.0] * self.n
        use, use_v = [0] * self.n_pairs, [0] * self.n
        paths: list[list[int]] = [[u.start] for u in self.uavs]
        pf = 0.5

        def count(path: list[int], sign: int) -> None:
            if self.pair_once:
                for a, b in pairwise(path):
                    use[self.arc[a][b][1]] += sign
            if self.vertex_once:
                for v in set(path):
                    if not self.depot[v]:
                        use_v[v] += sign

        for _ in range(rounds):
            for k, u in enumerate(self.uavs):
                if u.start == u.end:
                    continue
                count(paths[k], -1)
                mult = [h * (1 + pf * c) for h, c in zip(hist, use, strict=True)]
                vmult = [h * (1 + pf * c) for h, c in zip(hist_v, use_v, strict=True)]
                paths[k] = self._shortest(u.start, u.end, set(), set(), mult, vmult) or [u.start]
                count(paths[k], +1)
            over = [pr for pr in range(self.n_pairs) if use[pr] > 1]
            over_v = [v for v in range(self.n) if use_v[v] > 1]
            fits = all(len(p) > 1 or u.start == u.end for p, u in zip(paths, self.uavs, strict=True)) \
                and all(self._length(p) <= u.length_budget for p, u in zip(paths, self.uavs, strict=True))
            if not over and not over_v and fits:
                return paths
            for pr in over:
                hist[pr] += 1.0
            for v in over_v:
                hist_v[v] += 1.0
            pf *= 1.5
        return None

    # -- state -----------------------------------------------------------------------------------
    def _length(self, r: list[int]) -> float:
        return sum(self.arc[a][b][0] for a, b in pairwise(r))

    def set_routes(self, routes: list[list[int]]) -> None:
        self.routes = [list(r) for r in routes]
        self.pc = [0] * self.n_pairs
        self.vc = [0] * self.n
        self.cum: list[list[float]] = []
        self.rp: list[list[int]] = []
        for k in range(len(self.routes)):
            self.cum.append([])
            self.rp.append([])
            self._index_route(k, +1)

    def _index_route(self, k: int, sign: int) -> None:
        r = self.routes[k]
        if sign > 0:
            cum, rp = [0.0], []
            for a, b in pairwise(r):
                ln, pr = self.arc[a][b]
                cum.append(cum[-1] + ln)
                rp.append(pr)
            self.cum[k], self.rp[k] = cum, rp
        for pr in self.rp[k]:
            self.pc[pr] += sign
        for v in set(r):
            self.vc[v] += sign

    def replace(self, k: int, p: int, q: int, seg: list[int]) -> None:
        """Route ``k`` with ``r[p..q]`` replaced by ``seg`` (which starts at r[p], ends at r[q])."""
        self._index_route(k, -1)
        r = self.routes[k]
        self.routes[k] = r[:p] + seg + r[q + 1:]
        self._index_route(k, +1)

    def value(self) -> float:
        """Objective of the current routes (equals ``formulation.evaluate`` of :meth:`plan`)."""
        if self.kind == ARC:
            return sum(self.route_value(k) for k in range(len(self.routes)))
        if self.kind == OTOP:
            return sum(self.W[p] * self.gtab[c] for p, c in enumerate(self.pc) if c)
        return sum(self.prize[v] for v in range(self.n) if self.vc[v])

    def route_value(self, k: int) -> float:
        inv = 1.0 / self.uavs[k].speed
        cum, total = self.cum[k], 0.0
        for i, pr in enumerate(self.rp[k]):
            total += self.W[pr] - (self.D[pr] * cum[i + 1] * inv if self.decreasing else 0.0)
        return total

    def total_length(self) -> float:
        return sum(c[-1] for c in self.cum)

    def plan(self) -> Plan:
        return Plan(tuple(Route(u.id, tuple(self.ids[v] for v in r))
                          for u, r in zip(self.uavs, self.routes, strict=True)))

    # -- the segment-replacement neighbourhood -------------------------------------------------
    def segments(self, k: int):
        r = self.routes[k]
        n = len(r)
        u = self.uavs[k]
        if n == 1:
            yield 0, 0
            return
        for p in range(n - 1):
            for q in range(p + 1, min(n - 1, p + self.span) + 1):
                yield p, q
        if u.start == u.end and n - 1 > self.span:
            yield 0, n - 1

    def best_segment(self, k: int, p: int, q: int, ratio: bool, bar: float, factor: float = 1.0):
        """Best replacement of ``r[p..q]`` by key; ``(key, gain, dlen, seg)`` or ``None``.

        ``ratio``: key = gain / extra length (only gaining moves); else key = gain − tie·dlen.
        Only candidates with key > ``bar`` are returned. ``factor`` scales ratio keys (noise).
        """
        r, cum, rp = self.routes[k], self.cum[k], self.rp[k]
        uav = self.uavs[k]
        inv = 1.0 / uav.speed
        su, sv = r[p], r[q]
        lo = cum[q] - cum[p]
        slack = uav.length_budget - (cum[-1] - lo)
        tp = cum[p]
        pc, vc, W, D, gt, prize = self.pc, self.vc, self.W, self.D, self.gtab, self.prize
        kind, dec, pair_once, vertex_once, depot = self.kind, self.decreasing, self.pair_once, \
            self.vertex_once, self.depot
        # take the old segment out of the counters and price it
        loss, dsuf = 0.0, 0.0
        for i in range(p, q):
            pr = rp[i]
            if kind == ARC:
                loss += W[pr] - (D[pr] * cum[i + 1] * inv if dec else 0.0)
            elif kind == OTOP:
                loss += W[pr] * (gt[pc[pr]] - gt[pc[pr] - 1])
            pc[pr] -= 1
        interior = r[p + 1:q]
        for v in interior:
            vc[v] -= 1
            if kind == NODE and vc[v] == 0:
                loss += prize[v]
        if dec:
            dsuf = sum(D[pr] for pr in rp[q:])
        blocked = set(r[:p + 1])
        blocked.update(r[q:])
        dv = self.dist_to[sv]
        arc_x = self.arc
        tie, eps, M = self.tie, self.eps, self.M
        best = [bar, None]
        path: list[int] = []
        budget = [self.dfs_cap]

        def offer(g: float, e: float) -> None:
            dl = e - lo
            gain = g - loss - dsuf * dl * inv
            if ratio:
                if gain <= eps:
                    return
                key = factor * (gain / dl if dl > 1e-9 * uav.length_budget else 1e18 * (1 + gain))
            else:
                key = gain - tie * dl
            if key > best[0]:
                best[0] = key
                best[1] = (key, gain, dl, [su, *path, sv])

        def expand(x: int, e: float, m: int, g: float) -> None:
            budget[0] -= 1
            ent = arc_x[x].get(sv)
            if ent is not None and (x != su or su != sv):
                ln, pr = ent
                e2 = e + ln
                c = pc[pr]
                if e2 <= slack and not (pair_once and c):
                    if kind == ARC:
                        offer(g + W[pr] - (D[pr] * (tp + e2) * inv if dec else 0.0), e2)
                    elif kind == OTOP:
                        offer(g + W[pr] * (gt[c + 1] - gt[c]), e2)
                    else:
                        offer(g, e2)
            if m >= M or budget[0] <= 0:
                return
            for y, ln, pr in self.succ[x]:
                if y in blocked:
                    continue
                if vertex_once and vc[y] and not depot[y]:
                    continue
                e2 = e + ln
                if e2 + dv[y] > slack:
                    continue
                c = pc[pr]
                if pair_once and c:
                    continue
                if kind == ARC:
                    g2 = g + W[pr] - (D[pr] * (tp + e2) * inv if dec else 0.0)
                elif kind == OTOP:
                    g2 = g + W[pr] * (gt[c + 1] - gt[c])
                else:
                    g2 = g + (prize[y] if not vc[y] else 0.0)
                pc[pr] += 1
                vc[y] += 1
                blocked.add(y)
                path.append(y)
                expand(y, e2, m + 1, g2)
                path.pop()
                blocked.discard(y)
                vc[y] -= 1
                pc[pr] -= 1
                if budget[0] <= 0:
                    return

        if su == sv and q > p:          # whole closed tour: may collapse to the stay route
            gain = -loss
            key = factor * 1e18 * (1 + gain) if ratio else gain + tie * lo
            if (not ratio or gain > eps) and key > best[0]:
                best[0], best[1] = key, (key, gain, -lo, [su])
        expand(su, 0.0, 0, 0.0)
        # restore the counters
        for v in interior:
            vc[v] += 1
        for i in range(p, q):
            pc[rp[i]] += 1
        return best[1]

    def dense_node_best(self, k: int, ratio: bool, bar: float, free, rng, noise: float):
        """:meth:`best_segment` over all segments of route ``k`` of up to 3 edges, replaced by at
        most one unvisited prize vertex (numpy; dense node-based graphs)."""
        r, cum = self.routes[k], self.cum[k]
        n = len(r)
        if n < 2:
            return None
        room = self.uavs[k].length_budget - cum[-1]
        ra, ca = np.array(r), np.array(cum)
        A, prize = self.A, self.prize_arr
        lost = np.array([prize[v] if self.vc[v] == 1 else 0.0 for v in r])
        gen = np.random.default_rng(rng.getrandbits(32)) if (rng is not None and noise and ratio) else None
        best = None
        for s in range(1, min(3, n - 1) + 1):
            u, v = ra[:n - s], ra[s:]
            lo = ca[s:] - ca[:n - s]
            loss = np.zeros(n - s)
            for i in range(1, s):
                loss += lost[i:n - s + i]
            options = []
            if s >= 2:                                   # remove the interior
                options.append((A[u, v][:, None] - lo[:, None], -loss[:, None], None))
            if len(free):                                # put one free vertex instead
                e = A[u][:, free] + A[free][:, v].T
                options.append((e - lo[:, None], prize[free][None, :] - loss[:, None], free))
            for dl, gain, cols in options:
                gain = np.broadcast_to(gain, dl.shape)
                ok = dl <= room
                if ratio:
                    tiny = 1e-9 * self.uavs[k].length_budget
                    with np.errstate(divide="ignore", invalid="ignore"):
                        key = np.where(dl > tiny, gain / dl, 1e18 * (1 + gain))
                    ok &= gain > self.eps
                    if gen is not None:
                        key = key * (1 + noise * gen.random(key.shape))
                else:
                    key = gain - self.tie * dl
                key = np.where(ok, key, -INF)
                j = int(np.argmax(key))
                kbest = float(key.flat[j])
                if kbest > bar and (best is None or kbest > best[0][0]):
                    p, c = divmod(j, key.shape[1])
                    seg = [r[p]] + ([] if cols is None else [int(cols[c])]) + [r[p + s]]
                    best = ((kbest, float(gain.flat[j]), float(dl.flat[j]), seg), (k, p, p + s))
        return best

    def two_opt(self, k: int, bar: float):
        """Best reversal of ``r[p+1..q-1]`` (needs the reversed edges); ``(key, gain, dlen, p, q)``."""
        r = self.routes[k]
        n = len(r)
        if n < 4:
            return None
        if self.kind == NODE:
            return self._two_opt_node(k, bar)
        base = self.route_value(k) if self.kind == ARC else 0.0
        best = (bar, None)
        arc = self.arc
        L = self.cum[k][-1]
        budget = self.uavs[k].length_budget
        for p in range(n - 3):
            for q in range(p + 3, n):
                cand = r[:p + 1] + r[q - 1:p:-1] + r[q:]
                try:
                    ln = sum(arc[a][b][0] for a, b in pairwise(cand))
                except KeyError:
                    continue
                if ln > budget:
                    continue
                dl = ln - L
                gain = (self._value_of(k, cand) - base) if self.kind == ARC else 0.0
                key = gain - self.tie * dl
                if key > best[0]:
                    best = (key, (key, gain, dl, cand))
        return best[1]

    def exchanges(self):
        """Swaps of the parts of two routes between two vertices x, y both visit.

        Route a flies x..y, route b flies x..y or y..x (then reversed, which needs the reverse
        edges). The pairs flown stay the same; times and lengths change. Yields
        ``(gain, dlen, a, new route a, b, new route b)`` for every feasible swap.
        """
        arc = self.arc
        for a, b in itertools.combinations(range(len(self.routes)), 2):
            ra, rb = self.routes[a], self.routes[b]
            pos_b = {v: i for i, v in enumerate(rb)}
            common = [(i, pos_b[v]) for i, v in enumerate(ra) if v in pos_b]
            if len(common) < 2:
                continue
            base = self.route_value(a) + self.route_value(b) if self.kind == ARC else 0.0
            base_len = self.cum[a][-1] + self.cum[b][-1]
            for (i, bi), (j, bj) in itertools.combinations(common, 2):
                if j - i < 2 and abs(bj - bi) < 2:
                    continue
                seg_a = ra[i:j + 1]
                seg_b = rb[bi:bj + 1] if bi < bj else rb[bj:bi + 1][::-1]
                if seg_a == seg_b:
                    continue
                na = ra[:i] + seg_b + ra[j + 1:]
                lo, hi = min(bi, bj), max(bi, bj)
                nb = rb[:lo] + (seg_a if bi < bj else seg_a[::-1]) + rb[hi + 1:]
                if not (self._simple(a, na) and self._simple(b, nb)):
                    continue
                try:
                    la = sum(arc[x][y][0] for x, y in pairwise(na))
                    lb = sum(arc[x][y][0] for x, y in pairwise(nb))
                except KeyError:
                    continue
                if la > self.uavs[a].length_budget or lb > self.uavs[b].length_budget:
                    continue
                gain = (self._value_of(a, na) + self._value_of(b, nb) - base) if self.kind == ARC else 0.0
                yield gain, la + lb - base_len, a, na, b, nb

    def apply_exchange(self, x) -> None:
        _, _, a, na, b, nb = x
        self.replace(a, 0, len(self.routes[a]) - 1, na)
        self.replace(b, 0, len(self.routes[b]) - 1, nb)

    def _simple(self, k: int, r: list[int]) -> bool:
        u = self.uavs[k]
        inner = r[:-1] if len(r) > 1 and u.start == u.end else r
        return len(set(inner)) == len(inner)

    def _two_opt_node(self, k: int, bar: float):
        """:meth:`two_opt` when only the length changes (node prizes), vectorised."""
        r, cum = self.routes[k], np.array(self.cum[k])
        n = len(r)
        ra = np.array(r)
        A = self.A
        back = np.concatenate(([0.0], np.cumsum(A[ra[1:], ra[:-1]])))   # reversed edges
        P = np.arange(n)[:, None]
        Q = np.arange(n)[None, :]
        valid = Q >= P + 3
        Pc, Qc = np.minimum(P, n - 2), np.clip(Q, 1, n - 1)
        with np.errstate(invalid="ignore"):
            new = A[ra[Pc], ra[Qc - 1]] + (back[Qc - 1] - back[np.minimum(Pc + 1, n - 1)]) \
                + A[ra[np.minimum(Pc + 1, n - 1)], ra[Qc]]
            dl = new - (cum[Qc] - cum[Pc])
        dl = np.where(valid & (dl <= self.uavs[k].length_budget - cum[-1]), dl, INF)
        j = int(np.argmin(dl))
        key = -self.tie * float(dl.flat[j])
        if not key > bar:
            return None
        p, q = divmod(j, n)
        return (key, 0.0, float(dl.flat[j]), r[:p + 1] + r[q - 1:p:-1] + r[q:])

    def _value_of(self, k: int, r: list[int]) -> float:
        inv = 1.0 / self.uavs[k].speed
        t, total = 0.0, 0.0
        for a, b in pairwise(r):
            ln, pr = self.arc[a][b]
            t += ln
            total += self.W[pr] - (self.D[pr] * t * inv if self.decreasing else 0.0)
        return total

    # -- search phases ---------------------------------------------------------------------------
    def sweep(self, ratio: bool, rng: random.Random | None = None, noise: float = 0.0):
        """The best move of the current neighbourhood, or ``None``.

        ``ratio``: best gain per extra length (construction), else best gain (local search), with
        2-opt (dense graphs) and route :meth:`exchanges` when no segment replacement improves.
        With ``rng`` and ``noise`` each ratio is scaled by a random factor in ``[1, 1 + noise)``.
        """
        best, where = None, None
        bar = 0.0 if ratio else self.eps
        if self.kind == NODE and self.dense:
            free = None
            for k in range(len(self.routes)):
                if k not in self._dense_cache:      # per-route best, kept while still valid
                    if free is None:
                        free = np.array([y for y in range(self.n) if self.prize[y] > 0 and not self.vc[y]],
                                        dtype=int)
                    self._dense_cache[k] = self.dense_node_best(k, ratio, -INF, free, rng, noise)
                c = self._dense_cache[k]
                if c is not None and c[0][0] > (bar if best is None else best[0]):
                    best, where = c[0], c[1]
        else:
            for k in range(len(self.routes)):
                for p, q in self.segments(k):
                    f = 1.0 + noise * rng.random() if rng is not None else 1.0
                    c = self.best_segment(k, p, q, ratio, bar if best is None else best[0], f)
                    if c is not None:
                        best, where = c, (k, p, q)
        if best is None and not ratio and self.dense:
            for k in range(len(self.routes)):
                c = self.two_opt(k, bar if best is None else best[0])
                if c is not None:
                    best, where = c, (k, 0, len(self.routes[k]) - 1)
        if best is not None:
            return ("segment", *where, best[3])
        if not ratio and len(self.routes) > 1 and self.kind != NODE:
            x = max(self.exchanges(), key=lambda c: c[0] - self.tie * c[1], default=None)
            if x is not None and x[0] - self.tie * x[1] > self.eps:
                return ("exchange", x)
        return None

    def improve(self, ratio: bool, deadline: float, rng: random.Random | None = None,
                noise: float = 0.0) -> bool:
        """Apply best moves until none gains; ``False`` if the deadline passed.

        Local search (``ratio`` false) uses the small neighbourhood and, at its local optima, the
        large one (variable neighbourhood descent).
        """
        self._dense_cache: dict[int, tuple | None] = {}
        while True:
            if time.perf_counter() > deadline:
                return False
            move = self.sweep(ratio, rng, noise)
            if move is None and not ratio and len(self.levels) > 1:
                self.M, self.span = self.levels[-1]
                move = self.sweep(False)
                self.M, self.span = self.levels[0]
            if move is None:
                return True
            if move[0] == "exchange":
                self.apply_exchange(move[1])
            else:
                _, k, p, q, seg = move
                self._forget(k, self.routes[k][p + 1:q], seg)
                self.replace(k, p, q, seg)

    def _forget(self, k: int, removed: list[int], seg: list[int]) -> None:
        """Drop the cached dense-graph moves that replacing ``removed`` by ``seg`` in route ``k``
        invalidates: route k's, those inserting a vertex now taken, all if a vertex became free."""
        cache = self._dense_cache
        if set(removed) - set(seg):
            cache.clear()
            return
        cache.pop(k, None)
        taken = set(seg[1:-1])
        for j, c in list(cache.items()):
            if c is not None and taken & set(c[0][3][1:-1]):
                del cache[j]

    def ruin(self, rng: random.Random) -> None:
        """1–3 random perturbations (on dense graphs :meth:`_shake` instead), each one of

        - reroute a random segment by a shortest path avoiding one of its edge pairs;
        - the same ignoring what the other UAVs use, then reroute each UAV it conflicts with by a
          shortest path avoiding everything the others use (undone if that fails; needed when
          two UAVs must trade edges, e.g. both leave a vertex of degree 2);
        - (arc formulations, several UAVs) a random :meth:`exchanges` swap.
        """
        if self.dense:
            self._shake(rng)
            return
        shared = len(self.routes) > 1 and (self.pair_once or self.vertex_once)
        for _ in range(rng.randint(1, 3)):
            x = rng.random()
            if len(self.routes) > 1 and self.kind != NODE and x < 0.25:
                xs = list(self.exchanges())
                if xs:
                    self.apply_exchange(rng.choice(xs))
                    continue
            ks = [k for k, r in enumerate(self.routes) if len(r) >= 2]
            if not ks:
                return
            k = rng.choice(ks)
            r, rp = self.routes[k], self.rp[k]
            n = len(r)
            p = rng.randrange(n - 1)
            q = rng.randint(p + 1, min(n - 1, p + self.span + 2))
            if r[p] == r[q]:                     # the whole closed tour: stay instead
                self.replace(k, p, q, [r[p]])
                continue
            eject = shared and x > 0.75
            seg = self._reroute(k, p, q, rng.choice(rp[p:q]), respect_others=not eject)
            if seg is None:
                continue
            if not eject:
                self.replace(k, p, q, seg)
                continue
            saved = [list(r) for r in self.routes]
            self.replace(k, p, q, seg)
            for j in range(len(self.routes)):
                if j != k and self._conflicts(j):
                    u = self.uavs[j]
                    if u.start == u.end:
                        self.replace(j, 0, len(self.routes[j]) - 1, [u.start])
                        continue
                    self._index_route(j, -1)
                    new = self._shortest(u.start, u.end, *self._taken())
                    self._index_route(j, +1)
                    if new is None or self._length(new) > u.length_budget:
                        self.set_routes(saved)
                        break
                    self.replace(j, 0, len(self.routes[j]) - 1, new)

    def _shake(self, rng: random.Random) -> None:
        """Dense graphs: cut a random block of consecutive vertices (up to half the route) out of
        each route, or of one, joining its ends directly (as the ILS of Vansteenwegen et al. 2009)."""
        ks = [k for k, r in enumerate(self.routes) if len(r) >= 3]
        if not ks:
            return
        chosen = ks if rng.random() < 0.5 else [rng.choice(ks)]
        for k in chosen:
            r = self.routes[k]
            size = rng.randint(1, max(1, (len(r) - 2) // 2))
            p = rng.randrange(len(r) - 1 - size)
            q = p + size + 1
            if r[q] in self.arc[r[p]] or r[p] == r[q]:
                self.replace(k, p, q, [r[p]] if r[p] == r[q] else [r[p], r[q]])

    def _taken(self) -> tuple[set[int], set[int]]:
        """Edge pairs and vertices that a route may not use because other routes use them."""
        pairs = {pr for pr in range(self.n_pairs) if self.pc[pr]} if self.pair_once else set()
        verts = ({v for v in range(self.n) if self.vc[v] and not self.depot[v]} if self.vertex_once
                 else set())
        return pairs, verts

    def _conflicts(self, j: int) -> bool:
        """Whether route ``j`` shares a pair or vertex with another route against the rules."""
        if self.pair_once and any(self.pc[pr] > 1 for pr in self.rp[j]):
            return True
        return self.vertex_once and any(self.vc[v] > 1 and not self.depot[v] for v in self.routes[j])

    def _reroute(self, k: int, p: int, q: int, cut: int, respect_others: bool) -> list[int] | None:
        """Shortest path r[p] -> r[q] avoiding the rest of route ``k`` and edge pair ``cut``
        (and, if ``respect_others``, what the other routes use); ``None`` if none fits."""
        r = self.routes[k]
        su, sv = r[p], r[q]
        banned_v = (set(r[:p]) | set(r[q + 1:])) - {su, sv}
        banned_p = set(self.rp[k][:p] + self.rp[k][q:]) if self.pair_once else set()
        if respect_others:
            self._index_route(k, -1)
            pairs, verts = self._taken()
            self._index_route(k, +1)
            banned_p |= pairs
            banned_v |= verts - {su, sv}
        banned_p.add(cut)
        seg = self._shortest(su, sv, banned_p, banned_v)
        if seg is None:
            return None
        new_len = self.cum[k][-1] - (self.cum[k][q] - self.cum[k][p]) + self._length(seg)
        return seg if new_len <= self.uavs[k].length_budget else None

    def run(self, rng: random.Random, iterations: int, patience: int, deadline: float,
            formulation: Formulation):
        log = []
        ok = self.improve(True, deadline) and self.improve(False, deadline)
        cur_routes, cur_val = [list(r) for r in self.routes], self.value()
        best_plan = self.plan()
        best_val = formulation.evaluate(self.instance, best_plan)
        log.append(f"local optimum {best_val:.6f}")
        scale = max(abs(best_val), 1e-9)
        stale = rounds = 0
        for it in range(iterations):
            if not ok or stale >= patience:
                break
            rounds += 1
            self.ruin(rng)
            ok = self.improve(True, deadline, rng, NOISE) and self.improve(False, deadline)
            val = self.value()
            if val > best_val + self.eps:
                plan = self.plan()
                true_val = formulation.evaluate(self.instance, plan)
                if true_val > best_val + self.eps:
                    best_plan, best_val, stale = plan, true_val, 0
                    log.append(f"iteration {it}: {best_val:.6f}")
                    scale = max(abs(best_val), 1e-9)
                else:
                    stale += 1
            else:
                stale += 1
            threshold = ACCEPT * scale * (1 - it / max(iterations, 1))
            if val >= cur_val - threshold:
                cur_routes, cur_val = [list(r) for r in self.routes], val
            else:
                self.set_routes(cur_routes)
        log.append(f"{rounds} ILS rounds")
        return best_plan, best_val, log, not ok
