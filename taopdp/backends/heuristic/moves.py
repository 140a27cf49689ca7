"""Moves as small objects, and the neighbourhoods that find the best one.

A move (:class:`Replace`, :class:`Swap`) knows its key (what the search ranks by), its gain in
objective value and its change in flown length, and applies itself to a
:class:`~taopdp.backends.heuristic.state.RouteState`. Neighbourhoods price candidates with the
objective's delta evaluator (:mod:`taopdp.backends.heuristic.evaluators`):

- :class:`SegmentReplacement`: the sub-path of a route between ``r[p]`` and ``r[q]`` replaced by
  the best other simple path between them (depth-first search with at most ``M`` intermediate
  vertices, pruned by shortest lengths so that the end stays reachable within the budget). With
  ``q = p + 1`` an insertion, with an empty new path a removal; a closed tour may collapse to the
  stay route ``(s,)`` and the stay route may grow into a tour.
- :class:`DenseNodeMoves`: on dense graphs with prize-only objectives (TOP benchmarks), every
  replacement of up to 3 edges by at most one unvisited prize vertex at once (numpy).
- :class:`TwoOpt`: reversal of ``r[p+1..q-1]`` (needs the reverse edges; dense graphs).
- :class:`Exchanges`: swaps of the parts of two routes between two vertices both visit.

Keys: construction ranks by gain per extra metre (``ratio``), local search by gain minus a tiny
tie-break per metre (prefer the shorter flight).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import random

    from taopdp.backends.heuristic.state import RouteState

INF = math.inf


@dataclass
class Replace:
    """Route ``k`` with ``r[p..q]`` replaced by ``seg`` (which starts at r[p] and ends at r[q])."""

    key: float
    gain: float
    dlen: float
    k: int
    p: int
    q: int
    seg: list[int]

    def apply(self, state: RouteState) -> None:
        state.replace(self.k, self.p, self.q, self.seg)


@dataclass
class Swap:
    """Routes ``a`` and ``b`` replaced by ``na`` and ``nb`` (a route exchange)."""

    key: float
    gain: float
    dlen: float
    a: int
    na: list[int]
    b: int
    nb: list[int]

    def apply(self, state: RouteState) -> None:
        state.set_route(self.a, self.na)
        state.set_route(self.b, self.nb)


class SegmentReplacement:
    """Best replacement path of each route segment of at most ``span`` edges.

    The replacement paths found for a segment (the search's offers, in search order) are cached
    and priced again on later calls (:meth:`best`): a cached search stays valid while its route is
    unchanged and no other route changes a counter it read (the routes watch the state,
    :meth:`changed`), so a sweep recomputes only the routes a move touched and the segments of
    other routes near it.

    Parameters
    ----------
    objective
        The delta evaluator of the declaration.
    dfs_cap
        Most search-tree nodes per replacement-path search.
    """

    #: most edges of a replaced segment when :attr:`step` lets chain vertices count for nothing
    MAX_EDGES = 30

    def __init__(self, objective, dfs_cap: int) -> None:
        self.objective, self.dfs_cap = objective, dfs_cap
        self.M, self.span = 1, 1
        #: per vertex, how much it counts towards ``M`` and ``span`` (``None``: 1 each); 0 for the
        #: inner vertices of road chains lets one move replace a whole chain
        self.step: list[int] | None = None
        self._state: RouteState | None = None
        #: route -> (p, q, M, span) -> (loss, offers [(g, e, path, steps)], vertices read, lowest
        #: and highest budget slack for which the search explores the same tree, whether the
        #: values must be priced again)
        self._cache: dict[int, dict[tuple[int, int, int, int], tuple]] = {}
        #: route -> q -> the objective's ``shift`` of its suffix ``r[q..]``
        self._shift: dict[int, dict[int, float]] = {}
        self._pred: list[list[int]] = []
        self._reads_visits = True

    def reset(self) -> None:
        """Forget every cached search (all routes changed)."""
        self._cache.clear()
        self._shift.clear()

    def changed(self, k: int, p: int, q: int, old: list[int], new: list[int]) -> None:
        """Route ``k`` had ``r[p..q]`` = ``old`` replaced by ``new``: drop route ``k``'s searches
        of segments overlapping ``r[p+1..q-1]`` and every search that read a counter or route
        vertex that changed. A search reads the pairs out of the vertices it expanded (a changed
        pair has both ends in ``old`` or ``new``) and, from them, whether a vertex is on its
        route and, if the objective or the sharing rule asks, how many routes visit it (changed
        only for vertices in one of ``old`` and ``new``). The searches of route ``k`` kept are
        checked against its new slack when used; those after the change move with it and have
        their paths priced again (the times shift)."""
        self._shift.pop(k, None)
        own = self._cache.get(k)
        if own is not None:
            shift = len(new) - (q - p + 1)
            kept = {}
            for key, ent in own.items():
                if 0 < key[1] <= p:
                    kept[key] = ent
                elif key[0] >= q and key[1] > key[0]:
                    kept[key[0] + shift, key[1] + shift, key[2], key[3]] = (*ent[:5], True)
            self._cache[k] = kept
        if not self._cache:
            return
        pred = self._pred
        ends = set(old)
        ends.update(new)
        hit = set(ends)
        for v in set(old).symmetric_difference(new):
            hit.update(pred[v])
        for j, entries in self._cache.items():
            h = hit if j == k or self._reads_visits else ends
            gone = [key for key, ent in entries.items() if not h.isdisjoint(ent[2])]
            for key in gone:
                del entries[key]

    def _attach(self, state: RouteState) -> None:
        if self._state is not None and self in self._state.watchers:
            self._state.watchers.remove(self)
        self._state = state
        state.watchers.append(self)
        self.reset()
        pb = state.problem
        self._reads_visits = pb.sharing.vertex_once or getattr(self.objective, "reads_visits", True)
        self._pred = [[] for _ in range(pb.n)]
        for a, out in enumerate(pb.succ):
            for b, _, _ in out:
                self._pred[b].append(a)

    def segments(self, state: RouteState, k: int):
        """``(p, q)`` of every segment of route ``k`` tried."""
        r = state.routes[k]
        n = len(r)
        u = state.problem.uavs[k]
        if n == 1:
            yield 0, 0
            return
        step = self.step
        for p in range(n - 1):
            if step is None:
                for q in range(p + 1, min(n - 1, p + self.span) + 1):
                    yield p, q
                continue
            w = 0
            for q in range(p + 1, min(n - 1, p + self.MAX_EDGES) + 1):
                yield p, q
                w += step[r[q]]
                if w >= self.span:
                    break
        if u.start == u.end and n - 1 > self.span:
            yield 0, n - 1

    def best(self, state: RouteState, k: int, p: int, q: int, ratio: bool, bar: float,
             factor: float = 1.0) -> Replace | None:
        """Best replacement of ``r[p..q]`` with key > ``bar``, or ``None``.

        ``ratio``: key = gain / extra length (only gaining moves), scaled by ``factor`` (noise);
        else key = gain − tie·dlen. Ties go to the first path in search order.
        """
        if state is not self._state:
            self._attach(state)
        entries = self._cache.get(k)
        if entries is None:
            entries = self._cache[k] = {}
        ck = (p, q, self.M, self.span)
        pb = state.problem
        r, cum = state.routes[k], state.cum[k]
        uav = pb.uavs[k]
        lo = cum[q] - cum[p]
        ent = entries.get(ck)
        if ent is not None and not ent[3] <= uav.length_budget - (cum[-1] - lo) < ent[4]:
            ent = None
        if ent is None:
            ent = entries[ck] = self._search(state, k, p, q)
        elif ent[5]:
            ent = entries[ck] = self._reprice(state, k, p, q, ent)
        loss, offers = ent[0], ent[1]
        shifts = self._shift.get(k)
        if shifts is None:
            shifts = self._shift[k] = {}
        dsuf = shifts.get(q)
        if dsuf is None:
            dsuf = shifts[q] = self.objective.shift(state, k, q)
        inv = 1.0 / uav.speed
        su, sv = r[p], r[q]
        tie, eps = pb.tie, pb.eps
        tiny = 1e-9 * uav.length_budget
        best_key = bar                                       # key to beat
        best_seg: tuple[float, float, float, list[int]] | None = None   # (key, gain, dl, segment)
        if su == sv and q > p:          # whole closed tour: may collapse to the stay route
            gain = -loss
            key = factor * 1e18 * (1 + gain) if ratio else gain + tie * lo
            if (not ratio or gain > eps) and key > best_key:
                best_key, best_seg = key, (key, gain, -lo, [su])
        for g, e, seg, _ in offers:
            dl = e - lo
            gain = g - loss - dsuf * dl * inv
            if ratio:
                if gain <= eps:
                    continue
                key = factor * (gain / dl if dl > tiny else 1e18 * (1 + gain))
            else:
                key = gain - tie * dl
            if key > best_key:
                best_key = key
                best_seg = (key, gain, dl, seg)
        if best_seg is None:
            return None
        key, gain, dl, seg = best_seg
        return Replace(key, gain, dl, k, p, q, list(seg))

    def _search(self, state: RouteState, k: int, p: int, q: int) -> tuple:
        """Depth-first search of the replacement paths of ``r[p..q]``: ``(loss, offers, vertices
        read, lowest slack, highest slack, False)``, offers ``(g, e, path, steps)`` in search
        order with ``g`` the value of the new path, ``e`` its length and ``steps`` its
        ``(pair, length so far)``; any slack in ``[lowest, highest)`` gives the same search
        tree."""
        pb, obj = state.problem, self.objective
        r, cum, rp = state.routes[k], state.cum[k], state.rp[k]
        uav = pb.uavs[k]
        su, sv = r[p], r[q]
        lo = cum[q] - cum[p]
        slack = uav.length_budget - (cum[-1] - lo)
        pc, vc, depot = state.pc, state.vc, pb.depot
        pair_once, vertex_once = pb.sharing.pair_once, pb.sharing.vertex_once
        loss = obj.loss(state, k, p, q)
        inner, last = obj.steps(state, k, p)
        # take the old segment out of the counters
        for i in range(p, q):
            pc[rp[i]] -= 1
        interior = r[p + 1:q]
        for v in interior:
            vc[v] -= 1
        blocked = set(r[:p + 1])
        blocked.update(r[q:])
        read = set(r[p:q + 1])
        dv = pb.dist_to[sv]
        arc_x, succ = pb.arc, pb.succ
        M = self.M
        offers: list[tuple[float, float, list[int], tuple]] = []
        path: list[int] = []
        trail: list[tuple[int, float]] = []
        budget = [self.dfs_cap]
        bounds = [-INF, INF]            # slack tests passed at most / failed at least
        step = self.step

        def expand(x: int, e: float, m: int, g: float) -> None:
            budget[0] -= 1
            read.add(x)
            ent = arc_x[x].get(sv)
            if ent is not None and (x != su or su != sv):
                ln, pr = ent
                e2 = e + ln
                c = pc[pr]
                if e2 > slack:
                    if e2 < bounds[1]:
                        bounds[1] = e2
                elif not (pair_once and c):
                    if e2 > bounds[0]:
                        bounds[0] = e2
                    offers.append((last(g, pr, c, e2), e2, [su, *path, sv], (*trail, (pr, e2))))
            if m >= M or budget[0] <= 0:
                return
            for y, ln, pr in succ[x]:
                if y in blocked:
                    continue
                if vertex_once and vc[y] and not depot[y]:
                    continue
                e2 = e + ln
                t = e2 + dv[y]
                if t > slack:
                    if t < bounds[1]:
                        bounds[1] = t
                    continue
                if t > bounds[0]:
                    bounds[0] = t
                c = pc[pr]
                if pair_once and c:
                    continue
                g2 = inner(g, pr, c, y, e2)
                pc[pr] += 1
                vc[y] += 1
                blocked.add(y)
                path.append(y)
                trail.append((pr, e2))
                expand(y, e2, m + 1 if step is None else m + step[y], g2)
                trail.pop()
                path.pop()
                blocked.discard(y)
                vc[y] -= 1
                pc[pr] -= 1
                if budget[0] <= 0:
                    return

        expand(su, 0.0, 0, 0.0)
        # restore the counters
        for v in interior:
            vc[v] += 1
        for i in range(p, q):
            pc[rp[i]] += 1
        return loss, offers, read, bounds[0], bounds[1], False

    def _reprice(self, state: RouteState, k: int, p: int, q: int, ent: tuple) -> tuple:
        """``ent`` (a search of the same segment at other times) with the loss and every path's
        value priced again, step by step as the search prices them."""
        obj = self.objective
        rp, pc, vc = state.rp[k], state.pc, state.vc
        loss = obj.loss(state, k, p, q)
        inner, last = obj.steps(state, k, p)
        for i in range(p, q):
            pc[rp[i]] -= 1
        interior = state.routes[k][p + 1:q]
        for v in interior:
            vc[v] -= 1
        offers = []
        for _, e, seg, steps in ent[1]:
            g = 0.0
            for y, (pr, e2) in zip(seg[1:-1], steps, strict=False):
                g = inner(g, pr, pc[pr], y, e2)
                pc[pr] += 1
                vc[y] += 1
            pr, e2 = steps[-1]
            offers.append((last(g, pr, pc[pr], e2), e, seg, steps))
            for y, (pr, _) in zip(seg[1:-1], steps, strict=False):
                pc[pr] -= 1
                vc[y] -= 1
        for v in interior:
            vc[v] += 1
        for i in range(p, q):
            pc[rp[i]] += 1
        return loss, offers, ent[2], ent[3], ent[4], False


class DenseNodeMoves:
    """:class:`SegmentReplacement` for prize-only objectives on dense graphs, vectorised: every
    segment of up to 3 edges of a route replaced by nothing or one unvisited prize vertex.

    The best move of each route is cached between sweeps while still valid (:meth:`moved`).
    """

    def __init__(self, state: RouteState, prizes: list[float]) -> None:
        pb = state.problem
        n = pb.n
        self.A = np.full((n, n), INF)
        for a in range(n):
            for b, (ln, _) in pb.arc[a].items():
                self.A[a, b] = ln
        self.prize = prizes
        self.prize_arr = np.array(prizes)
        self.cache: dict[int, Replace | None] = {}

    def reset(self) -> None:
        self.cache.clear()

    def free(self, state: RouteState) -> np.ndarray:
        return np.array([y for y in range(state.problem.n) if self.prize[y] > 0 and not state.vc[y]],
                        dtype=int)

    def sweep(self, state: RouteState, ratio: bool, bar: float, rng, noise: float) -> Replace | None:
        """The best cached-or-recomputed move over all routes with key > ``bar``."""
        best, free = None, None
        for k in range(len(state.routes)):
            if k not in self.cache:
                if free is None:
                    free = self.free(state)
                self.cache[k] = self.best(state, k, ratio, -INF, free, rng, noise)
            c = self.cache[k]
            if c is not None and c.key > (bar if best is None else best.key):
                best = c
        return best

    def best(self, state: RouteState, k: int, ratio: bool, bar: float, free, rng, noise: float
             ) -> Replace | None:
        """Best move of route ``k`` with key > ``bar``; ``free``: the unvisited prize vertices."""
        pb = state.problem
        r, cum = state.routes[k], state.cum[k]
        n = len(r)
        if n < 2:
            return None
        room = pb.uavs[k].length_budget - cum[-1]
        ra, ca = np.array(r), np.array(cum)
        A, prize = self.A, self.prize_arr
        lost = np.array([prize[v] if state.vc[v] == 1 else 0.0 for v in r])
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
                    tiny = 1e-9 * pb.uavs[k].length_budget
                    with np.errstate(divide="ignore", invalid="ignore"):
                        key = np.where(dl > tiny, gain / dl, 1e18 * (1 + gain))
                    ok &= gain > pb.eps
                    if gen is not None:
                        key = key * (1 + noise * gen.random(key.shape))
                else:
                    key = gain - pb.tie * dl
                key = np.where(ok, key, -INF)
                j = int(np.argmax(key))
                kbest = float(key.flat[j])
                if kbest > bar and (best is None or kbest > best.key):
                    p, c = divmod(j, key.shape[1])
                    seg = [r[p]] + ([] if cols is None else [int(cols[c])]) + [r[p + s]]
                    best = Replace(kbest, float(gain.flat[j]), float(dl.flat[j]), k, p, p + s, seg)
        return best

    def moved(self, state: RouteState, move: Replace) -> None:
        """Drop the cached moves that ``move`` (about to be applied) invalidates: its route's,
        those inserting a vertex now taken, all if a vertex becomes free."""
        cache = self.cache
        removed, seg = state.routes[move.k][move.p + 1:move.q], move.seg
        if set(removed) - set(seg):
            cache.clear()
            return
        cache.pop(move.k, None)
        taken = set(seg[1:-1])
        for j, c in list(cache.items()):
            if c is not None and taken & set(c.seg[1:-1]):
                del cache[j]

    def two_opt(self, state: RouteState, k: int, bar: float) -> Replace | None:
        """:class:`TwoOpt` when only the length changes (prize-only objectives), vectorised."""
        pb = state.problem
        r, cum = state.routes[k], np.array(state.cum[k])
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
        dl = np.where(valid & (dl <= pb.uavs[k].length_budget - cum[-1]), dl, INF)
        j = int(np.argmin(dl))
        key = -pb.tie * float(dl.flat[j])
        if not key > bar:
            return None
        p, q = divmod(j, n)
        return Replace(key, 0.0, float(dl.flat[j]), k, 0, n - 1, r[:p + 1] + r[q - 1:p:-1] + r[q:])


class TwoOpt:
    """Best reversal of ``r[p+1..q-1]`` of one route (gain by the evaluator's ``rewire``; key as
    a local-search move). The two
    new edges ``(r[p], r[q-1])``, ``(r[p+1], r[q])`` respect the pair-once rule (eq. 5)."""

    def __init__(self, objective, dense: DenseNodeMoves | None = None) -> None:
        self.objective, self.dense = objective, dense

    def best(self, state: RouteState, k: int, bar: float) -> Replace | None:
        r = state.routes[k]
        n = len(r)
        if n < 4:
            return None
        if self.dense is not None:
            return self.dense.two_opt(state, k, bar)
        pb = state.problem
        best: tuple[float, Replace | None] = (bar, None)
        arc = pb.arc
        L = state.cum[k][-1]
        budget = pb.uavs[k].length_budget
        pc, pair_once = state.pc, pb.sharing.pair_once
        for p in range(n - 3):
            for q in range(p + 3, n):
                cand = r[:p + 1] + r[q - 1:p:-1] + r[q:]
                try:
                    ln = sum(arc[a][b][0] for a, b in pairwise(cand))
                except KeyError:
                    continue
                if ln > budget:
                    continue
                # the two new edges must not fly a pair another route flies (eq. 5)
                if pair_once and (pc[arc[r[p]][r[q - 1]][1]] or pc[arc[r[p + 1]][r[q]][1]]):
                    continue
                dl = ln - L
                gain = self.objective.rewire(state, {k: cand})
                key = gain - pb.tie * dl
                if key > best[0]:
                    best = (key, Replace(key, gain, dl, k, 0, n - 1, cand))
        return best[1]


class Exchanges:
    """Swaps of the parts of two routes between two vertices x, y both visit.

    Route a flies x..y, route b flies x..y or y..x (then reversed, which needs the reverse
    edges). The pairs and vertices flown stay the same; times and lengths change.
    """

    def __init__(self, objective) -> None:
        self.objective = objective

    def all(self, state: RouteState):
        """Every feasible swap, as :class:`Swap` moves (key = gain − tie·dlen)."""
        pb = state.problem
        arc, rewire, routes = pb.arc, self.objective.rewire, state.routes
        for a, b in itertools.combinations(range(len(routes)), 2):
            ra, rb = routes[a], routes[b]
            pos_b = {v: i for i, v in enumerate(rb)}
            common = [(i, pos_b[v]) for i, v in enumerate(ra) if v in pos_b]
            if len(common) < 2:
                continue
            base_len = state.cum[a][-1] + state.cum[b][-1]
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
                if not (state.simple(a, na) and state.simple(b, nb)):
                    continue
                try:
                    la = sum(arc[x][y][0] for x, y in pairwise(na))
                    lb = sum(arc[x][y][0] for x, y in pairwise(nb))
                except KeyError:
                    continue
                if la > pb.uavs[a].length_budget or lb > pb.uavs[b].length_budget:
                    continue
                gain = rewire(state, {a: na, b: nb})
                dl = la + lb - base_len
                yield Swap(gain - pb.tie * dl, gain, dl, a, na, b, nb)

    def best(self, state: RouteState) -> Swap | None:
        """The best swap if it improves by more than ``eps``."""
        x = max(self.all(state), key=lambda m: m.key, default=None)
        return x if x is not None and x.key > state.problem.eps else None

    def random(self, state: RouteState, rng: random.Random) -> Swap | None:
        xs = list(self.all(state))
        return rng.choice(xs) if xs else None
