"""Branch-and-bound over the UAVs' path sets: one path per UAV, best plan value.

:class:`PackingSearch`: separable path values, conflict masks pairwise disjoint (set packing).
:class:`ConcaveSearch`: RepeatedPairProfit with repeatable pairs (eq. 16) and/or vertex prizes
collected once from shared vertices: exact marginal gains from the pair / vertex counts, bounds
from submodularity; optional conflict masks (the sharing rule).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

from taopdp.backends.enumeration.paths import OutOfTime

if TYPE_CHECKING:
    from collections.abc import Callable

    from taopdp.backends.enumeration.paths import PathSet


class Search:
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
            raise OutOfTime

    def run(self) -> None:
        try:
            self._root()
            # finished: nothing pruned could beat threshold()
            self.bound = max(self.best, self.threshold()) if self.choice is not None else -math.inf
        except OutOfTime:
            self.timed_out = True
            v0 = self.sets[0].values
            rest_bound = v0[self.top_index] + self.rest[1] if self.top_index < len(v0) else -math.inf
            self.bound = max(self.threshold(), rest_bound)

    def _improve(self, value: float) -> None:
        self.best = value
        self.choice = list(self.chosen)

    def _root(self) -> None:
        """Search the whole tree (raises :class:`OutOfTime` at the deadline)."""
        raise NotImplementedError


class PackingSearch(Search):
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
        row: list[int | None] | None = None                 # set iff the cache is on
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
        if row is not None:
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


class ConcaveSearch(Search):
    """Pair / vertex counts: exact marginal gains of every path from the counts of the choices so far.

    F = Σ_p W_p f(q_p) (f concave, eq. 16) + Σ_v p_v min(q_v, 1) (vertex prizes collected once,
    p_v >= 0) plus separable path values is submodular, so each UAV's best marginal gain *now*
    bounds what it can add after later choices. Gains of all paths of a
    UAV at once: standalone − M1 · pen1(q) − M2 · pen2(q), with M1 / M2 the path × pair incidence
    of single / double traversals and pen_m(q) = W (f(q) + f(m) − f(q + m)); covered vertices
subtract their prize (the standalone value holds it). With conflict masks
    (vertex-once sharing) the paths that share a bit with a chosen path are closed (gain −∞).
    """

    def __init__(self, sets: list[PathSet], same_as_prev: list[bool], deadline: float, gap: float | None,
                 clock_every: int, f: Callable[[int], float] | None, weights: list[float],
                 cover: list[float] | None) -> None:
        import numpy as np

        super().__init__(sets, same_as_prev, deadline, gap, clock_every)
        self.np = np
        n_pairs = len(weights)
        self.w = np.asarray(weights, dtype=float)
        self.f = None if f is None else np.array([f(q) for q in range(2 * self.K + 3)])
        self.counts = np.zeros(n_pairs, dtype=np.int64)
        self.p = None if cover is None else np.asarray(cover, dtype=float)
        self.covered = np.zeros(len(cover or ()), dtype=np.int64)
        self.used = 0                           # conflict bits of the chosen paths
        memo: dict[int, tuple] = {}
        self.mats = []
        for ps in sets:
            if id(ps) not in memo:
                m1 = np.zeros((len(ps), n_pairs))
                m2 = np.zeros((len(ps), n_pairs))
                mv = np.zeros((len(ps), len(self.covered)))
                for i, (mask, dbl) in enumerate(zip(ps.bits, ps.doubles, strict=True)):
                    x = mask
                    while x:
                        low = x & -x
                        x ^= low
                        b = low.bit_length() - 1
                        if b >= n_pairs:
                            if self.p is not None:
                                mv[i, b - n_pairs] = 1.0
                        else:
                            (m2 if dbl & low else m1)[i, b] = 1.0
                memo[id(ps)] = (m1, m2 if any(ps.doubles) else None, mv, np.asarray(ps.values, dtype=float))
            self.mats.append(memo[id(ps)])

    def gains(self, level: int):
        m1, m2, mv, sv = self.mats[level]
        g = sv.copy()
        if self.f is not None:
            c, f, w = self.counts, self.f, self.w
            g -= m1 @ (w * (f[c] + f[1] - f[c + 1]))
            if m2 is not None:
                g -= m2 @ (w * (f[c] + f[2] - f[c + 2]))
        if self.p is not None:                   # prizes of vertices already covered
            g -= mv @ (self.p * (self.covered > 0))
        if self.used:
            used = self.used
            g[[i for i, m in enumerate(self.sets[level].masks) if m & used]] = -self.np.inf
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
        m1, m2, mv, _ = self.mats[level]
        masks = self.sets[level].masks
        used = self.used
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
            self.covered += mv[i].astype(np.int64)
            self.used = used | masks[i]
            self._rec(level + 1, acc + gi, i if next_same else 0)
            self.counts -= delta
            self.covered -= mv[i].astype(np.int64)
        self.used = used
