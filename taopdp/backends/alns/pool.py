"""Route pool and set-packing recombination of the ALNS (a matheuristic step).

Every route the search builds is kept, once, in a pool per UAV class (UAVs with the same start,
end, speed and budget share routes). Now and then a set-packing MIP over the pool picks the best
plan made of pooled routes (HiGHS, through the restricted master of ``bnp``,
:class:`~taopdp.backends.bnp.master.Master`)::

    max  Σ_r c_r λ_r
    s.t. Σ_{r ∈ class g} λ_r = m_g      one route per UAV (eqs. 2–4)
         Σ_r a_pr λ_r ≤ 1               each undirected pair at most once (eq. 5, PAIR_ONCE)
         Σ_r b_vr λ_r ≤ 1               each non-depot vertex at most once (VERTEX_ONCE)
         λ integer ≥ 0

This is the route recombination of the matheuristics for team orienteering (Ke, Zhai, Li &
Chan 2016; Dang, Guibadj & Moukrim 2013): routes found in different plans are put together in the
best compatible way. It needs an objective that is a sum of per-route values
(:func:`route_valuer`): :class:`~taopdp.formulations.terms.PairProfit` under any sharing rule,
:class:`~taopdp.formulations.terms.VertexPrize` under VERTEX_ONCE (depot prizes are a constant).
Every pooled route is budget-feasible and elementary (the route state keeps eq. 7 and eq. 8), so a
plan of the MIP passes the verifier.
"""

from __future__ import annotations

from itertools import pairwise
from typing import TYPE_CHECKING

import highspy
import numpy as np

from taopdp.backends.bnp.master import Column, Master
from taopdp.backends.heuristic.evaluators import PairProfitEval, RepeatedPairProfitEval, Sum, VertexPrizeEval

if TYPE_CHECKING:
    from collections.abc import Callable

    from taopdp.backends.heuristic.state import Problem

#: most seconds kept for the pool MIP at the end (and given to each MIP), whatever the limit
MIP_RESERVE = 0.1
#: smallest LP weight of a route in the support of the relaxation (:meth:`RoutePool.support`)
SUPPORT_TOL = 1e-6


def route_valuer(objective, pb: Problem) -> Callable[[int, list[int]], float] | None:
    """``value(k, route)`` of a route flown by UAV ``k`` when the objective is a sum of per-route
    values (up to a constant), else ``None``."""
    match objective:
        case Sum(parts=parts):
            fs = [route_valuer(p, pb) for p in parts]
            if any(f is None for f in fs):
                return None
            return lambda k, r: sum(f(k, r) for f in fs if f is not None)
        case PairProfitEval():
            return objective.route_value
        case VertexPrizeEval() if pb.sharing.vertex_once:
            if objective.decay:
                return objective.timed_value
            prize, depot = pb.prize, pb.depot
            return lambda k, r: sum(prize[v] for v in set(r) if not depot[v])
        case RepeatedPairProfitEval() | VertexPrizeEval():
            return None
    raise TypeError(f"no route value for evaluator {type(objective).__name__}")


class RoutePool:
    """Distinct routes per UAV class with their values, and the set-packing MIP over them.

    Parameters
    ----------
    pb
        The static problem.
    value
        Per-route value (:func:`route_valuer`).
    cap
        Most routes per class offered to the MIP (the best by value, and the current plan's).
    """

    def __init__(self, pb: Problem, value: Callable[[int, list[int]], float], cap: int = 4000) -> None:
        self.pb, self.value, self.cap = pb, value, cap
        keys: dict[tuple, int] = {}
        self.cls = [keys.setdefault((u.start, u.end, u.speed, u.length_budget), len(keys)) for u in pb.uavs]
        self.members: list[list[int]] = [[] for _ in keys]
        for k, g in enumerate(self.cls):
            self.members[g].append(k)
        self.routes: list[dict[tuple[int, ...], float]] = [{} for _ in keys]
        self.size_at_solve = -1

    def __len__(self) -> int:
        return sum(len(r) for r in self.routes)

    def add(self, routes: list[list[int]]) -> None:
        """Pool every route of the plan ``routes`` (one per UAV) not pooled yet."""
        for k, r in enumerate(routes):
            self.offer(k, r)

    def offer(self, k: int, r: list[int]) -> bool:
        """Pool route ``r`` of UAV ``k`` (budget-feasible, elementary, within the sharing rule
        on its own) if not pooled yet; ``True`` if it was new."""
        pool = self.routes[self.cls[k]]
        key = tuple(r)
        if key in pool:
            return False
        pool[key] = self.value(k, r)
        return True

    def duals(self, routes: list[list[int]], time_limit: float
              ) -> list[tuple[float, dict[int, float], dict[int, float]]] | None:
        """Per UAV: the convexity dual of its class and the pair and vertex duals of the LP
        relaxation of the set packing over the pool (with the plan ``routes``); ``None`` if the
        LP is not solved within ``time_limit`` seconds."""
        lp, _ = self._master(routes)
        lp.h.setOptionValue("time_limit", max(time_limit, 0.01))
        ok, _, _, y = lp.solve_lp()
        if not ok:
            return None
        sigma, pair_dual, vertex_dual, _ = lp.duals(y)
        return [(sigma[g], pair_dual, vertex_dual) for g in self.cls]

    def support(self, routes: list[list[int]], time_limit: float) -> list[list[tuple[float, list[int]]]] | None:
        """Per UAV class: the pooled routes of positive weight ``λ`` in the LP relaxation of the
        set packing (with the plan ``routes``), as ``(λ, route)``; ``None`` if the LP is not
        solved within ``time_limit`` seconds."""
        lp, cols = self._master(routes)
        lp.h.setOptionValue("time_limit", max(time_limit, 0.01))
        ok, _, x, _ = lp.solve_lp()
        if not ok:
            return None
        out: list[list[tuple[float, list[int]]]] = [[] for _ in self.routes]
        for c, lam in zip(cols, x, strict=True):
            if lam > SUPPORT_TOL:
                out[c.cls].append((lam, list(c.vertices)))
        return out

    def _master(self, routes: list[list[int]]) -> tuple[Master, list[Column]]:
        """The set-packing model over the pool (the best :attr:`cap` routes per class and the
        plan ``routes``, which is the MIP start)."""
        pb = self.pb
        pair_once, vertex_once = pb.sharing.pair_once, pb.sharing.vertex_once
        arc, depot = pb.arc, pb.depot
        cols: list[Column] = []
        for g, pool in enumerate(self.routes):
            chosen = dict(sorted(pool.items(), key=lambda kv: -kv[1])[:self.cap])
            for k in self.members[g]:
                key = tuple(routes[k])
                chosen[key] = pool.get(key, self.value(k, routes[k]))
            for key, val in chosen.items():
                pairs = frozenset(arc[a][b][1] for a, b in pairwise(key)) if pair_once else frozenset()
                visits = frozenset(v for v in key if not depot[v]) if vertex_once else frozenset()
                cols.append(Column(g, (), (), key, val, pairs, visits))
        pair_rows = sorted({p for c in cols for p in c.pairs})
        vertex_rows = sorted({v for c in cols for v in c.visits})
        mip = Master([len(m) for m in self.members], pair_rows, vertex_rows, [], 0.0, artificial=False)
        mip.add(cols)
        start = np.zeros(len(cols))
        index = {(c.cls, c.vertices): i for i, c in enumerate(cols)}
        for k, r in enumerate(routes):
            start[index[self.cls[k], tuple(r)]] += 1.0
        sol = highspy.HighsSolution()
        sol.col_value, sol.value_valid = list(start), True
        mip.h.setSolution(sol)
        return mip, cols

    def solve(self, routes: list[list[int]], time_limit: float) -> tuple[float, list[list[int]]] | None:
        """The best plan of pooled routes (MIP value without constants, routes per UAV), or
        ``None`` (no new route since the last solve, or no plan within ``time_limit``).

        The plan ``routes`` is always offered (and is the MIP start), so the MIP has a plan at
        least as good."""
        if len(self) == self.size_at_solve:
            return None
        self.size_at_solve = len(self)
        mip, cols = self._master(routes)
        got = mip.solve_mip(time_limit)
        if got is None:
            return None
        value, x = got
        free = [list(m) for m in self.members]
        out: list[list[int] | None] = [None] * len(self.pb.uavs)
        for c, v in zip(cols, x, strict=True):
            for _ in range(round(v)):
                out[free[c.cls].pop(0)] = list(c.vertices)
        if any(r is None for r in out):
            return None
        return value, [r for r in out if r is not None]
