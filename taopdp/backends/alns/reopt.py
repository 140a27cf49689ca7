"""Single-route re-optimisation: the best routes of one UAV with the other routes fixed.

With every route but route ``k`` fixed, the best route ``k`` is an elementary ``s_k → e_k`` path
within the budget (eqs. 7, 8) that avoids what the others hold under the sharing rule (eq. 5 for
pairs, vertex-once for vertices) and maximises the declaration's terms. That is the pricing problem
of ``bnp`` at zero duals, with the arcs the other routes block closed
(:class:`~taopdp.backends.bnp.pricing.Pricer`, Boussier, Feillet & Gendreau 2007): the labelling
returns the best such paths, exactly (``width=None``; elementary by DSSR) or heuristically (at most
``width`` labels per vertex on elementary paths).

Only for objectives whose terms the pricing network compiles
(:data:`~taopdp.backends.bnp.network.COMPILERS`: pair profits and vertex prizes, with or without
decay); :func:`route_optimiser` returns ``None`` otherwise.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING

import numpy as np

from taopdp.backends.bnp.network import COMPILERS, PricingNetwork
from taopdp.backends.bnp.pricing import RC_EPS, OutOfTime, Pricer

if TYPE_CHECKING:
    import random

    from taopdp.backends.alns.operators import Touched
    from taopdp.backends.alns.pool import RoutePool
    from taopdp.backends.bnp.completion import CompletionBound
    from taopdp.backends.heuristic.search import Search
    from taopdp.backends.heuristic.state import Problem, RouteState
    from taopdp.backends.problem import ProblemData

#: labels per vertex of the heuristic labelling (bnp's first heuristic width)
WIDTH = 3


class _ZeroDualPricer(Pricer):
    """:class:`~taopdp.backends.bnp.pricing.Pricer` whose completion bound is built once, at zero
    duals with no arc closed: closing arcs, and the set-packing duals (``≥ 0``, so arc values only
    fall), lower what a route can collect, so it stays a valid bound at every call (half the
    labelling time on Anaheim was its rebuild)."""

    _zero_dual_bound: CompletionBound | None = None

    def completion(self, alpha: list[float], banned: frozenset[int]) -> CompletionBound:
        if self._zero_dual_bound is None:
            self._zero_dual_bound = super().completion(alpha, frozenset())
        return self._zero_dual_bound


class RouteOptimiser:
    """Labelling of one UAV's best routes against the other routes of a route state.

    Parameters
    ----------
    data
        The solve's problem data (pricing networks per UAV).
    pb
        The heuristic's static problem (compact vertex and pair indices).
    """

    def __init__(self, data: ProblemData, pb: Problem, exact_cap: float) -> None:
        self.pb, self.exact_cap = pb, exact_cap
        #: whether the exact labelling still runs (until one run outlasts ``exact_cap``)
        self.exact = exact_cap > 0
        idx = {v: i for i, v in enumerate(pb.ids)}
        pair_once = pb.sharing.pair_once
        self.nets: list[PricingNetwork] = []
        self.pricers: list[Pricer] = []
        #: per UAV and arc: its compact pair and compact head vertex
        self.arc_pair: list[np.ndarray] = []
        self.arc_head: list[np.ndarray] = []
        self.arc_vertex: list[list[int]] = []
        shared: dict[tuple, tuple[PricingNetwork, Pricer]] = {}
        for b in data.uavs:
            u = b.uav
            key = (u.start, u.end, u.speed, u.budget)
            if key not in shared:
                net = PricingNetwork.build(data, b)
                shared[key] = (net, _ZeroDualPricer(net, pair_once, group_by_pair=pair_once))
            net, pricer = shared[key]
            self.nets.append(net)
            self.pricers.append(pricer)
            self.arc_pair.append(np.array([data.pair_index[e] for e in net.edge], dtype=np.int64))
            self.arc_vertex.append([idx[h] for h in net.head])
            self.arc_head.append(np.array(self.arc_vertex[-1], dtype=np.int64))

    def banned(self, state: RouteState, k: int) -> frozenset[int]:
        """Arcs of UAV ``k`` that the other routes block (their pairs under PAIR_ONCE, their
        non-depot vertices under VERTEX_ONCE)."""
        pb = self.pb
        others = [r for j, r in enumerate(state.routes) if j != k]
        mask = np.zeros(len(self.arc_pair[k]), dtype=bool)
        if pb.sharing.pair_once:
            pairs = [pr for j, rp in enumerate(state.rp) if j != k for pr in rp]
            if pairs:
                mask |= np.isin(self.arc_pair[k], pairs)
        if pb.sharing.vertex_once:
            verts = [v for r in others for v in r if not pb.depot[v]]
            if verts:
                mask |= np.isin(self.arc_head[k], verts)
        return frozenset(np.flatnonzero(mask).tolist())

    def best_routes(self, state: RouteState, k: int, deadline: float, columns: int = 30) -> list[list[int]]:
        """Up to ``2·columns`` best routes of UAV ``k`` (compact vertex lists, best first) that
        fit the other routes of ``state`` and the search's budget; ``[]`` when none has a
        positive value or the deadline passes (see :meth:`priced`)."""
        return self.priced(k, self.nets[k].value, 0.0, self.banned(state, k), deadline, columns)

    def reduced_routes(self, k: int, duals: tuple[float, dict[int, float], dict[int, float]],
                       deadline: float, columns: int = 30) -> list[list[int]]:
        """Routes of UAV ``k`` of positive reduced profit at the set-packing duals ``duals``
        (its convexity dual, pair duals, vertex duals; :meth:`~.pool.RoutePool.duals`), no arc
        closed: the column generation step of ``bnp`` (Boussier, Feillet & Gendreau 2007)."""
        sigma, pair_dual, vertex_dual = duals
        pairs, heads = self.arc_pair[k].tolist(), self.arc_vertex[k]
        alpha = [v - pair_dual.get(p, 0.0) - vertex_dual.get(h, 0.0)
                 for v, p, h in zip(self.nets[k].value, pairs, heads, strict=True)]
        return self.priced(k, alpha, sigma, frozenset(), deadline, columns, first=True)

    def priced(self, k: int, alpha: list[float], sigma: float, banned: frozenset[int], deadline: float,
               columns: int, first: bool = False) -> list[list[int]]:
        """The routes of UAV ``k`` of reduced profit above ``sigma`` at arc values ``alpha``
        (at most the pricing's), arcs ``banned`` closed, within the search's budget, best first.

        The exact labelling runs while it ends within ``exact_cap`` seconds (the first time it
        does not switches it off for good); it is ``bnp``'s ng-route relaxation with DSSR, whose
        columns are the elementary paths among the best relaxed ones, and without ``first`` it
        runs again (the ng-sets grown) until its best column is worth its bound on every
        elementary route. The heuristic labelling (:data:`WIDTH` labels per vertex, elementary
        paths) runs when the exact one does not or found nothing; with ``first`` (column
        generation) it runs first and the exact one only when it found nothing. (On the recorded
        Anaheim flights one heuristic run, plain Python, took about twice the time of one run of
        the compiled exact labelling: 24 against 13 ms.)"""
        pb = self.pb
        u = pb.uavs[k]
        pricer = self.pricers[k]
        found: dict[tuple[int, ...], float] = {}
        exact_first = self.exact and not first
        for width in ((None, WIDTH) if exact_first else (WIDTH, None)):
            if width is None and (not self.exact or (first and found)):
                continue
            if width is not None and exact_first and found:
                continue
            until = deadline if width is not None else min(deadline, time.perf_counter() + self.exact_cap)
            try:
                while True:
                    got = pricer.price(alpha, sigma, banned, until, width, max_columns=columns)
                    for arcs, rc in got.columns:
                        found[arcs] = rc
                    # exact: again (the ng-sets grew) until the best elementary route is proven
                    if width is not None or first or not got.columns or got.columns[0][1] >= got.best - RC_EPS:
                        break
            except OutOfTime:
                if width is not None:
                    break
                self.exact = False
        verts = self.arc_vertex[k]
        out = []
        for arcs in sorted(found, key=lambda a: -found[a]):
            r = [u.start, *(verts[a] for a in arcs)]
            if pb.length(r) <= u.length_budget:
                out.append(r)
        return out

def route_optimiser(data: ProblemData, pb: Problem, exact_cap: float) -> RouteOptimiser | None:
    """A :class:`RouteOptimiser` when the pricing network compiles every term of the
    declaration, else ``None``."""
    if not all(type(t) in COMPILERS for t in data.declaration.objective):
        return None
    return RouteOptimiser(data, pb, exact_cap)


def generate(pool: RoutePool, opt: RouteOptimiser, routes: list[list[int]], rounds: int,
             deadline: float) -> int:
    """Column generation over the pool: up to ``rounds`` rounds of the LP duals of the set
    packing (:meth:`~.pool.RoutePool.duals`), then per UAV the routes of positive reduced profit
    (:meth:`RouteOptimiser.reduced_routes`) pooled; stops when a round adds none. Returns how
    many routes were added."""
    added = 0
    for _ in range(rounds):
        if time.perf_counter() > deadline:
            break
        duals = pool.duals(routes, deadline - time.perf_counter())
        if duals is None:
            break
        new = sum(pool.offer(k, r) for k, d in enumerate(duals) for r in opt.reduced_routes(k, d, deadline))
        if not new:
            break
        added += new
    return added


def descend(search: Search, opt: RouteOptimiser, pool: RoutePool, deadline: float) -> bool:
    """Block coordinate ascent: each route in turn replaced by its best route against the others
    (:meth:`RouteOptimiser.best_routes`, every route found pooled), then the local search of
    ``search``, until a pass over all routes gains nothing; ``True`` if anything was gained."""
    state, pb, value = search.state, search.problem, pool.value
    gained = False
    while time.perf_counter() < deadline:
        better = False
        for k in range(len(state.routes)):
            cols = opt.best_routes(state, k, deadline)
            for r in cols:
                pool.offer(k, r)
            if cols and value(k, cols[0]) > value(k, state.routes[k]) + pb.eps:
                state.set_route(k, cols[0])
                better = True
        if not better:
            break
        gained = True
        search.improve(False, deadline)
    return gained


def rebuild(state: RouteState, opt: RouteOptimiser, pool: RoutePool, order: list[int], choice: int,
            deadline: float, rng: random.Random) -> None:
    """In ``order``, each route replaced by one of its ``choice`` best routes against the others
    (drawn by ``rng``; every route found is pooled); a route with none found stays."""
    for k in order:
        cols = opt.best_routes(state, k, deadline)
        for r in cols:
            pool.offer(k, r)
        if cols:
            state.set_route(k, cols[rng.randrange(min(choice, len(cols)))])


@dataclass(frozen=True)
class Reoptimise:
    """Destroy-and-rebuild operator: ``drop`` random routes reset to shortest start–end paths
    (their pairs and vertices freed), then a random route and the dropped ones, in random order,
    each replaced by one of its ``choice`` best routes against the others (drawn at random)."""

    opt: RouteOptimiser
    pool: RoutePool
    drop: int
    choice: int
    deadline: float

    def __call__(self, search: Search, rng: random.Random) -> Touched | None:
        state = search.state
        m = len(state.routes)
        drop = rng.sample(range(m), min(self.drop, m - 1))
        saved = state.copy_routes()
        for j in drop:
            if not state.reset_to_shortest(j):
                state.set_routes(saved)
                return None
        rest = [k for k in range(m) if k not in drop]
        order = [rng.choice(rest), *drop]
        rng.shuffle(order)
        rebuild(state, self.opt, self.pool, order, self.choice, self.deadline, rng)
        return dict.fromkeys(order)


@dataclass(frozen=True)
class Restart:
    """A randomised restart (GRASP, Feo & Resende 1995) as a destroy-and-rebuild operator: every
    route back to the start plan, then in random order each replaced by one of its ``choice``
    best routes against the others, then :func:`descend`. Leaves nothing to repair."""

    opt: RouteOptimiser
    pool: RoutePool
    start: list[list[int]]
    choice: int
    deadline: float

    def __call__(self, search: Search, rng: random.Random) -> Touched | None:
        state = search.state
        state.set_routes(self.start)
        order = list(range(len(state.routes)))
        rng.shuffle(order)
        rebuild(state, self.opt, self.pool, order, self.choice, self.deadline, rng)
        descend(search, self.opt, self.pool, self.deadline)
        return {}


def _draw(weighted: list[tuple[float, list[int]]], rng: random.Random) -> list[int]:
    """One route of ``weighted`` (``(weight, route)``), drawn with probability ∝ its weight."""
    x = rng.random() * sum(w for w, _ in weighted)
    for w, r in weighted:
        x -= w
        if x < 0:
            return r
    return weighted[-1][1]


@dataclass(frozen=True)
class Rounding(Restart):
    """A restart by randomised rounding of the pool's LP relaxation (Raghavan & Thompson 1987)
    as a destroy-and-rebuild operator. The LP of the set packing over the pool, with the current
    plan, is solved (:meth:`~.pool.RoutePool.support`); every route goes back to the start plan;
    then, in random order, each UAV takes a route of its class's LP support, drawn with
    probability ∝ ``λ`` among those that keep the sharing rule with the routes taken before it
    (pairs under PAIR_ONCE, vertices under VERTEX_ONCE), or, when none does, one of its
    ``choice`` best routes against the others (the shortest route that keeps the rule when it
    finds none). Each UAV's route keeps the rule with the routes taken before it, and those taken
    after it keep it with its route, so the plan does. A UAV left without any route that keeps
    the rule goes first in the next try (at most one try per UAV). Then local search and
    :func:`descend`. When the LP's solution is the current plan, rounding would only rebuild it:
    the :class:`Restart` it extends instead (anaheim-fleet10, 10 UAVs at 5 s: 129.15 with rounding alone,
    135.85 with the GRASP restart). Leaves nothing to repair; ``None`` (plan unchanged) if the LP
    is not solved in time or every try left a UAV without a route."""

    def __call__(self, search: Search, rng: random.Random) -> Touched | None:
        state = search.state
        support = self.pool.support(state.routes, self.deadline - time.perf_counter())
        if support is None:
            return None
        current = [sorted(tuple(state.routes[k]) for k in m) for m in self.pool.members]
        if all(sorted(tuple(r) for _, r in s) == c for s, c in zip(support, current, strict=True)):
            return super().__call__(search, rng)
        saved = state.copy_routes()
        order = list(range(len(state.routes)))
        rng.shuffle(order)
        for _ in order:
            stuck = self._round(search, support, order, rng)
            if stuck is None:
                search.improve(False, self.deadline)
                descend(search, self.opt, self.pool, self.deadline)
                return {}
            order.remove(stuck)
            order.insert(0, stuck)
        state.set_routes(saved)
        return None

    def _round(self, search: Search, support: list[list[tuple[float, list[int]]]], order: list[int],
               rng: random.Random) -> int | None:
        """One rounding in ``order`` from the start plan; the UAV left without a route, or ``None``."""
        state, pb = search.state, search.problem
        state.set_routes(self.start)
        pair_once, vertex_once = pb.sharing.pair_once, pb.sharing.vertex_once
        pairs: set[int] = set()
        verts: set[int] = set()
        for k in order:
            fit = [(lam, r) for lam, r in support[self.pool.cls[k]]
                   if not (pair_once and pairs.intersection(pb.arc[a][b][1] for a, b in pairwise(r)))
                   and not (vertex_once and verts.intersection(v for v in r if not pb.depot[v]))]
            if fit:
                state.set_route(k, _draw(fit, rng))
            else:
                rebuild(state, self.opt, self.pool, [k], self.choice, self.deadline, rng)
                if state.conflicts(k) and not state.reset_to_shortest(k):
                    return k
            if pair_once:
                pairs.update(state.rp[k])
            if vertex_once:
                verts.update(v for v in state.routes[k] if not pb.depot[v])
        return None
