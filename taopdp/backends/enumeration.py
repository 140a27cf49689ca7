"""Exact solver by path enumeration + set packing (backend ``enum``).

1. For each UAV, a depth-first search lists every budget-feasible simple path from its start to
   its end vertex (every closed tour, plus the stay route ``(s,)``, when start == end). A branch
   is cut as soon as the time flown plus the shortest time from the current vertex to the end
   (Dijkstra from the end on the reversed graph) exceeds the budget. The budget test at the end
   vertex is the verifier's: the flight time, summed edge by edge in route order as
   :func:`taopdp.formulations.base.walk` does, must not exceed ``budget · (1 + BUDGET_TOL)``.
   UAVs with the same start, end, speed and budget share one enumeration.
2. Each path gets a value and a bitmask (a Python int used as a bit set):

   - ``taop`` / ``taop-dp``: the value is separable per path, Σ (w_ij + w_ji) − (d_ij + d_ji)·z
     with z the arrival time at j along that path (eq. 1); the mask holds the undirected pairs
     it traverses, and eq. 5 (each pair at most once over all UAVs) makes the plan a *set
     packing*: one path per UAV, masks pairwise disjoint. Paths with the same mask are dominated
     by the best of them, so only that one is kept.
   - ``top``: every UAV visits its own start and end, so the depot prizes are a constant; the
     value of a path is the prize of its non-depot vertices, and the mask holds those vertices
     (each visited by at most one UAV).
   - ``otop-rv``: not separable (w q^β is concave in the visit count q). The standalone value of
     a path, Σ (w_ij + w_ji)·(0.5·m)^β over its pairs (m = 1, or 2 for an out-and-back tour
     s → j → s), bounds its contribution to any plan from above, because
     f(a + b) ≤ f(a) + f(b) for the concave f(q) = (q/2)^β with f(0) = 0; the search computes
     exact marginal gains from the pair counts.

3. A depth-first branch-and-bound picks one path per UAV, UAVs in the instance's order, each UAV's
   paths by decreasing value. Pair-once / vertex-once formulations: the paths still open to each
   UAV are a bit set over its sorted list (conflict bit sets per path computed once, cached), so the
   best open path of every later UAV is a lowest-bit lookup; a branch is cut when ``value so far
   + this path + Σ best open path of each later UAV`` cannot beat the incumbent. For two UAVs this
   is the sorted pairing (each path of the first UAV meets its best compatible partner in O(1)).
   otop-rv: exact marginal gains of all paths of a UAV from the pair counts (one matrix-vector
   product); Σ W f(q) is submodular, so every later UAV's best gain *now* bounds what it can add.
   Identical UAVs take paths in non-decreasing list order (symmetry).

Everything is deterministic (DFS in edge order, stable sorts). The search respects
``time_limit``: it returns the incumbent with ``TIME_LIMIT`` and a valid upper bound. Networks
whose path count exceeds :attr:`EnumBackend.MAX_PATHS` (complete graphs of TOP benchmarks, long
budgets) are refused with ``ERROR`` and a message pointing to ``cpsat``.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from taopdp.backends.base import Backend, RawSolution
from taopdp.formulations.base import BUDGET_TOL
from taopdp.plan import Plan, Route, TerminationCondition

if TYPE_CHECKING:
    from taopdp.formulations.base import Formulation
    from taopdp.instance import UAV, Instance
    from taopdp.plan import SolveOptions

#: Relative slack on the *pruning* test only (Dijkstra sums times in another order than the route).
_PRUNE_SLACK = 1e-9


class _TooManyPaths(Exception):
    pass


class _OutOfTime(Exception):
    pass


@dataclass
class PathSet:
    """The candidate paths of one UAV, sorted by value (decreasing)."""

    vertices: list[tuple[int, ...]] = field(default_factory=list)
    values: list[float] = field(default_factory=list)
    masks: list[int] = field(default_factory=list)      # pairs (arc-based) or non-depot vertices (top)
    doubles: list[int] = field(default_factory=list)    # pairs traversed twice (out-and-back tour)
    enumerated: int = 0                                 # paths found before dominance filtering

    def __len__(self) -> int:
        return len(self.values)


def shortest_times(instance: Instance, uav: UAV, source: int, reverse: bool) -> dict[int, float]:
    """Dijkstra: shortest flight time from ``source`` (or to it, when ``reverse``)."""
    net = instance.network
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
            nd = d + e.length / uav.speed
            if nd < dist.get(u, math.inf):
                dist[u] = nd
                heapq.heappush(heap, (nd, u))
    return dist


class EnumBackend(Backend):
    """Exact: enumerate every budget-feasible path per UAV, then branch-and-bound set packing."""

    name = "enum"
    summary = "exact path enumeration (DFS with shortest-path pruning) + branch-and-bound set packing"
    formulations = frozenset({"taop-dp", "taop", "otop-rv", "top"})
    exact = True

    #: Refuse (``ERROR``) when one UAV has more budget-feasible paths than this.
    MAX_PATHS = 2_000_000
    #: Check the clock every this many DFS steps / search nodes.
    _CLOCK_EVERY = 4096

    # -- public helpers ------------------------------------------------------------------------
    def paths(self, instance: Instance, formulation: Formulation, uav: UAV,
              deadline: float = math.inf) -> PathSet:
        """All candidate paths of ``uav`` with values and masks (see the module docstring)."""
        return self._enumerate(instance, formulation, uav, deadline)

    # -- enumeration ---------------------------------------------------------------------------
    def _enumerate(self, instance: Instance, formulation: Formulation, uav: UAV, deadline: float) -> PathSet:
        net = instance.network
        kind = formulation.name
        s, e = uav.start, uav.end
        closed = s == e
        limit = uav.budget * (1 + BUDGET_TOL)
        prune = limit * (1 + _PRUNE_SLACK)
        to_end = shortest_times(instance, uav, e, reverse=True)
        from_start = shortest_times(instance, uav, s, reverse=False)
        # vertices that can lie on some feasible route
        alive = {v for v in net.node_ids
                 if from_start.get(v, math.inf) + to_end.get(v, math.inf) <= prune}

        pair_once = formulation.pair_once
        decreasing = kind == "taop-dp"
        node_based = not formulation.arc_based
        depots = {u.start for u in instance.uavs} | {u.end for u in instance.uavs}
        w, d = instance.weights, instance.decay_ratios
        beta = getattr(formulation, "beta", 1.0)
        f1 = 0.5 ** beta
        # compact bit index of each undirected pair / non-depot vertex
        pair_bit: dict[int, int] = {}
        for p in net.pair_id:
            pair_bit.setdefault(p, len(pair_bit))
        vertex_bit = {v: i for i, v in enumerate(sorted(v for v in net.node_ids if v not in depots))}
        prizes = instance.prizes

        # adjacency: (head, dt, W, D, bit, prize gain, bit of head)
        adj: dict[int, list[tuple]] = {v: [] for v in net.node_ids}
        for k, ed in enumerate(net.edges):
            if ed.tail not in alive or ed.head not in alive:
                continue
            if ed.head == s and not closed:
                continue
            if ed.tail == e and not closed:
                continue
            dt = ed.length / uav.speed
            if from_start[ed.tail] + dt + to_end[ed.head] > prune:
                continue
            r = net.reverse[k]
            wij = w[k] + (w[r] if r is not None else 0.0)
            dij = d[k] + (d[r] if r is not None else 0.0)
            hb = vertex_bit.get(ed.head)
            hbit = 0 if hb is None else 1 << hb
            hprize = prizes.get(ed.head, 0.0) if hb is not None else 0.0
            adj[ed.tail].append((ed.head, dt, wij, dij, 1 << pair_bit[net.pair_id[k]], hprize, hbit))

        best: dict[tuple[int, int], tuple[float, tuple[int, ...]]] = {}
        count = 0
        steps = 0
        max_paths = self.MAX_PATHS
        clock_every = self._CLOCK_EVERY
        on_path = {v: False for v in net.node_ids}
        path = [s]
        on_path[s] = True

        def record(val: float, mask: int, dbl: int) -> None:
            nonlocal count
            count += 1
            if count > max_paths:
                raise _TooManyPaths
            key = (mask, dbl)
            old = best.get(key)
            if old is None or val > old[0]:
                best[key] = (val, tuple(path))

        def dfs(v: int, t: float, val: float, mask: int, dbl: int) -> None:
            nonlocal steps
            steps += 1
            if steps % clock_every == 0 and time.perf_counter() > deadline:
                raise _OutOfTime
            for j, dt, wij, dij, bit, hprize, hbit in adj[v]:
                t2 = t + dt
                if j == e:
                    if t2 > limit:
                        continue
                    if node_based:
                        v2, m2, b2 = val, mask, 0
                    elif mask & bit:             # only the out-and-back tour s -> j -> s
                        if pair_once:
                            continue
                        v2, m2, b2 = val + wij * (1.0 - f1), mask, dbl | bit
                    elif decreasing:
                        v2, m2, b2 = val + wij - dij * t2, mask | bit, dbl
                    elif pair_once:
                        v2, m2, b2 = val + wij, mask | bit, dbl
                    else:
                        v2, m2, b2 = val + wij * f1, mask | bit, dbl
                    path.append(j)
                    record(v2, m2, b2)
                    path.pop()
                    continue
                if on_path[j] or t2 + to_end[j] > prune:
                    continue
                if node_based:
                    v2, m2 = val + hprize, mask | hbit
                elif decreasing:
                    v2, m2 = val + wij - dij * t2, mask | bit
                elif pair_once:
                    v2, m2 = val + wij, mask | bit
                else:
                    v2, m2 = val + wij * f1, mask | bit
                on_path[j] = True
                path.append(j)
                dfs(j, t2, v2, m2, dbl)
                path.pop()
                on_path[j] = False

        if closed:
            record(0.0, 0, 0)                    # stay at s
        if s in alive:
            dfs(s, 0.0, 0.0, 0, 0)
        ps = PathSet(enumerated=count)
        # stable sort: equal values keep DFS order (deterministic)
        for (mask, dbl), (val, vs) in sorted(best.items(), key=lambda kv: -kv[1][0]):
            ps.vertices.append(vs)
            ps.values.append(val)
            ps.masks.append(mask)
            ps.doubles.append(dbl)
        return ps

    # -- search --------------------------------------------------------------------------------
    def _solve(self, instance: Instance, formulation: Formulation, options: SolveOptions) -> RawSolution:
        t0 = time.perf_counter()
        deadline = t0 + options.time_limit if options.time_limit is not None else math.inf
        uavs = list(instance.uavs)
        if not uavs:
            return RawSolution(TerminationCondition.OPTIMAL, Plan(()), bound=0.0, solver_objective=0.0)
        cache: dict[tuple, PathSet] = {}
        sets: list[PathSet] = []
        try:
            for u in uavs:
                key = (u.start, u.end, u.speed, u.budget)
                if key not in cache:
                    cache[key] = self._enumerate(instance, formulation, u, deadline)
                sets.append(cache[key])
        except _TooManyPaths:
            return RawSolution(
                TerminationCondition.ERROR,
                message=f"enum: more than MAX_PATHS = {self.MAX_PATHS:,} budget-feasible paths for one UAV; "
                        f"path enumeration does not scale to this network/budget — use backend 'cpsat'")
        except _OutOfTime:
            return RawSolution(TerminationCondition.TIME_LIMIT,
                               message="enum: time limit reached while enumerating paths (no plan)")
        t_enum = time.perf_counter() - t0
        counts = ", ".join(f"{u.id}: {p.enumerated}/{len(p)}" for u, p in zip(uavs, sets, strict=True))
        log = [f"enum: {len(cache)} distinct UAV setting(s); paths per UAV (enumerated / kept after "
               f"dominance): {counts}",
               f"enum: enumeration {t_enum:.3f} s"]
        empty = [u.id for u, p in zip(uavs, sets, strict=True) if not len(p)]
        if empty:
            return RawSolution(TerminationCondition.INFEASIBLE, log="\n".join(log),
                               message=f"enum: no budget-feasible route for UAV(s) {', '.join(empty)}")

        # identical UAVs (same path set object) take paths in non-decreasing index order
        same_as_prev = [k > 0 and sets[k] is sets[k - 1] for k in range(len(sets))]
        constant = 0.0
        if not formulation.arc_based:
            depots = {u.start for u in uavs} | {u.end for u in uavs}
            constant = sum(instance.prizes.get(v, 0.0) for v in depots)
        if formulation.pair_once or not formulation.arc_based:
            search = _PackingSearch(sets, same_as_prev, deadline, options.gap, self._CLOCK_EVERY)
        else:
            beta = getattr(formulation, "beta", 1.0)
            weights = self._pair_weights(instance)
            search = _ConcaveSearch(sets, same_as_prev, deadline, options.gap, self._CLOCK_EVERY,
                                    beta, weights)
        search.run()
        log.append(f"enum: search {search.nodes} nodes, {time.perf_counter() - t0 - t_enum:.3f} s")
        if search.choice is None:
            if search.timed_out:
                return RawSolution(TerminationCondition.TIME_LIMIT, log="\n".join(log),
                                   bound=search.bound + constant,
                                   message="enum: time limit reached before a plan was found")
            return RawSolution(TerminationCondition.INFEASIBLE, log="\n".join(log),
                               message="enum: the UAVs' paths cannot be combined into a plan "
                                       "(every combination breaks the visit rule)")
        plan = Plan(tuple(Route(u.id, sets[k].vertices[i])
                          for k, (u, i) in enumerate(zip(uavs, search.choice, strict=True))))
        term = TerminationCondition.TIME_LIMIT if search.timed_out else TerminationCondition.OPTIMAL
        return RawSolution(term, plan, bound=search.bound + constant,
                           solver_objective=search.best + constant, log="\n".join(log))

    @staticmethod
    def _pair_weights(instance: Instance) -> list[float]:
        """w_ij + w_ji per compact pair bit (same bit numbering as :meth:`_enumerate`)."""
        net = instance.network
        bits: dict[int, int] = {}
        out: list[float] = []
        for k, p in enumerate(net.pair_id):
            if p not in bits:
                bits[p] = len(bits)
                r = net.reverse[k]
                out.append(instance.weights[k] + (instance.weights[r] if r is not None else 0.0))
        return out


class _Search:
    """Shared depth-first branch-and-bound over UAVs (one path each)."""

    def __init__(self, sets: list[PathSet], same_as_prev: list[bool], deadline: float,
                 gap: float | None, clock_every: int) -> None:
        self.sets = sets
        self.same = same_as_prev
        self.deadline = deadline
        self.gap = gap or 0.0
        self.clock_every = clock_every
        self.K = len(sets)
        # rest[k] = Σ_{l >= k} best value of UAV l (upper bound on what UAVs k.. can add)
        self.rest = [0.0] * (self.K + 1)
        for k in range(self.K - 1, -1, -1):
            self.rest[k] = self.rest[k + 1] + sets[k].values[0]
        self.best = -math.inf
        self.choice: list[int] | None = None
        self.chosen = [0] * self.K
        self.nodes = 0
        self.timed_out = False
        self.top_index = 0
        self.bound = self.rest[0]

    def threshold(self) -> float:
        """Prune a branch whose bound is ≤ this (incumbent, widened by the requested gap)."""
        b = self.best
        return b + self.gap * abs(b) if math.isfinite(b) else b

    def tick(self) -> None:
        self.nodes += 1
        if self.nodes % self.clock_every == 0 and time.perf_counter() > self.deadline:
            raise _OutOfTime

    def run(self) -> None:
        try:
            self._root()
            # finished: nothing pruned could beat threshold()
            self.bound = max(self.best, self.threshold()) if self.choice is not None else -math.inf
        except _OutOfTime:
            self.timed_out = True
            v0 = self.sets[0].values
            rest_bound = v0[self.top_index] + self.rest[1] if self.top_index < len(v0) else -math.inf
            self.bound = max(self.threshold(), rest_bound)

    def _improve(self, value: float) -> None:
        self.best = value
        self.choice = list(self.chosen)

    def _root(self) -> None:
        """Search the whole tree (raises :class:`_OutOfTime` at the deadline)."""
        raise NotImplementedError


class _PackingSearch(_Search):
    """Separable values, masks pairwise disjoint.

    The paths still open to a UAV are a bit set over its sorted path list (bit i = path i), so the
    best path of a UAV compatible with the choices so far is the lowest set bit. ``conflicts(l, r)
    [i]`` is the set of UAV r's paths that share a pair (vertex) with path i of UAV l.
    """

    #: cache the conflict bit sets when Σ n_l · n_r stays below this many bits (else recompute)
    CACHE_BITS = 400_000_000

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        # by_bit[k][b]: paths of UAV k that use pair (vertex) b
        self.by_bit: list[dict[int, int]] = []
        memo: dict[int, dict[int, int]] = {}
        for ps in self.sets:
            if id(ps) not in memo:
                d: dict[int, int] = {}
                for i, m in enumerate(ps.masks):
                    while m:
                        low = m & -m
                        d[low] = d.get(low, 0) | (1 << i)
                        m ^= low
                memo[id(ps)] = d
            self.by_bit.append(memo[id(ps)])
        self.full = [(1 << len(ps)) - 1 for ps in self.sets]
        n = [len(ps) for ps in self.sets]
        total = sum(n[l_] * n[r] for l_ in range(self.K) for r in range(l_ + 1, self.K))
        self.cache: dict[tuple[int, int], list[int | None]] | None = {} if total <= self.CACHE_BITS else None

    def conflict(self, level: int, r: int, i: int) -> int:
        cache = self.cache
        if cache is not None:
            row = cache.get((level, r))
            if row is None:
                row = cache[level, r] = [None] * len(self.sets[level])
            c = row[i]
            if c is not None:
                return c
        c = 0
        by_bit = self.by_bit[r]
        m = self.sets[level].masks[i]
        while m:
            low = m & -m
            c |= by_bit.get(low, 0)
            m ^= low
        if cache is not None:
            row[i] = c
        return c

    def _root(self) -> None:
        self._search(0, 0.0, list(self.full), 0)

    def _search(self, level: int, acc: float, allowed: list[int], start: int) -> None:
        """Route UAVs ``level..`` given the value ``acc`` so far and each UAV's open paths."""
        vals = self.sets[level].values
        K = self.K
        x = allowed[level] & ~((1 << start) - 1)
        if level == K - 1:                       # last UAV: its best open path
            if x:
                i = (x & -x).bit_length() - 1
                if acc + vals[i] > self.threshold():
                    self.chosen[level] = i
                    self._improve(acc + vals[i])
            return
        later = range(level + 1, K)
        # static part of the bound: each later UAV's best open path, ignoring this level's choice
        rest0 = 0.0
        for r in later:
            a = allowed[r]
            if not a:
                return
            rest0 += self.sets[r].values[(a & -a).bit_length() - 1]
        next_same = self.same[level + 1]
        while x:
            low = x & -x
            x ^= low
            i = low.bit_length() - 1
            v = vals[i]
            thr = self.threshold()
            if acc + v + rest0 <= thr:
                break
            if level == 0:
                self.top_index = i
            self.tick()
            child = list(allowed)
            rest = 0.0
            for r in later:
                a = allowed[r] & ~self.conflict(level, r, i)
                if not a:
                    break
                child[r] = a
                rest += self.sets[r].values[(a & -a).bit_length() - 1]
            else:
                if acc + v + rest <= thr:
                    continue
                self.chosen[level] = i
                self._search(level + 1, acc + v, child, i if next_same else 0)


class _ConcaveSearch(_Search):
    """otop-rv: exact marginal gains from the pair counts; F = Σ W_p f(q_p) is submodular (f
    concave), so each UAV's best marginal gain *now* bounds what it can add after later choices.

    Gains of all paths of a UAV at once: standalone − M1 · pen1(q) − M2 · pen2(q), with M1 / M2
    the path × pair incidence of single / double traversals and pen_m(q) = W (f(q) + f(m) − f(q + m)).
    """

    def __init__(self, sets, same_as_prev, deadline, gap, clock_every, beta: float, weights: list[float]):
        import numpy as np

        super().__init__(sets, same_as_prev, deadline, gap, clock_every)
        self.np = np
        n_pairs = len(weights)
        self.w = np.asarray(weights, dtype=float)
        self.f = np.array([(0.5 * q) ** beta for q in range(2 * self.K + 3)])
        self.counts = np.zeros(n_pairs, dtype=np.int64)
        memo: dict[int, tuple] = {}
        self.mats = []
        for ps in sets:
            if id(ps) not in memo:
                m1 = np.zeros((len(ps), n_pairs))
                m2 = np.zeros((len(ps), n_pairs))
                for i, (mask, dbl) in enumerate(zip(ps.masks, ps.doubles, strict=True)):
                    x = mask
                    while x:
                        low = x & -x
                        x ^= low
                        (m2 if dbl & low else m1)[i, low.bit_length() - 1] = 1.0
                memo[id(ps)] = (m1, m2 if any(ps.doubles) else None, np.asarray(ps.values, dtype=float))
            self.mats.append(memo[id(ps)])

    def gains(self, level: int):
        m1, m2, sv = self.mats[level]
        c, f, w = self.counts, self.f, self.w
        g = sv - m1 @ (w * (f[c] + f[1] - f[c + 1]))
        if m2 is not None:
            g -= m2 @ (w * (f[c] + f[2] - f[c + 2]))
        return g

    def _root(self) -> None:
        self._rec(0, 0.0, 0)

    def _rec(self, level: int, acc: float, start: int) -> None:
        """Route UAVs ``level..`` given the value ``acc`` so far (pair counts in ``self.counts``)."""
        np = self.np
        K = self.K
        g = self.gains(level)
        if start:
            g[:start] = -np.inf
        if level == K - 1:                      # last UAV: its best marginal gain
            i = int(np.argmax(g))
            self.tick()
            if acc + float(g[i]) > self.threshold():
                self.chosen[level] = i
                self._improve(acc + float(g[i]))
            return
        # bound: best current gain of every later UAV (submodularity)
        rest = 0.0
        for r in range(level + 1, K):
            rest += float(self.gains(r).max())
        if acc + float(g.max()) + rest <= self.threshold():
            return
        order = np.argsort(-g, kind="stable")
        next_same = self.same[level + 1]
        m1, m2, _ = self.mats[level]
        for i in order.tolist():
            gi = float(g[i])
            if acc + gi + rest <= self.threshold():
                break
            if level == 0:
                self.top_index = i
            self.tick()
            self.chosen[level] = i
            delta = (m1[i] if m2 is None else m1[i] + 2 * m2[i]).astype(np.int64)
            self.counts += delta
            self._rec(level + 1, acc + gi, i if next_same else 0)
            self.counts -= delta
