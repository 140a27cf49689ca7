"""Delta evaluators: one per objective term type, summed for a declaration with several terms.

Every evaluator prices what the moves need on a :class:`~taopdp.backends.heuristic.state.RouteState`
(lengths ``e`` in metres; a UAV at speed ``v`` arrives after ``e / v`` seconds, eq. 11):

``value(state)``
    The term's value of the current routes (the term's ``route_values`` summed).
``loss(state, k, p, q)``
    Value lost when the segment ``r[p..q]`` of route ``k`` is taken out (its edges and interior
    vertices); called before the counters are decremented.
``shift(state, k, q)``
    Value lost per metre of delay of the suffix ``r[q..]`` (decaying terms; 0 otherwise): a new
    segment ``dl`` metres longer than the old one costs ``shift · dl / v``.
``steps(state, k, p)``
    Two closures pricing a replacement path grown from ``r[p]`` with the counters of the rest of
    the plan: ``inner(g, pair, count, y, e)`` enters interior vertex ``y`` over ``pair`` (``count``
    traversals elsewhere), ``e`` metres after ``r[p]``; ``last(g, pair, count, e)`` closes the
    path at ``r[q]``. Both return the accumulated gain ``g`` plus the step's value.
``rewire(state, changes)``
    Gain of replacing whole routes at once (``changes``: UAV index -> new route; 2-opt, route
    exchanges).
``reads_visits``
    Whether ``loss`` or ``steps`` read how many routes visit a vertex (``state.vc``).
``prizes``
    For prize-only terms without time dependence, the prize list the vectorised dense moves use;
    ``None`` otherwise.

:func:`compile_objective` dispatches on the term type (:data:`EVALUATORS`), never on a
formulation; :class:`Sum` adds the evaluators of several terms.
"""

from __future__ import annotations

from itertools import pairwise
from typing import TYPE_CHECKING

from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, VertexPrize

if TYPE_CHECKING:
    from collections.abc import Callable

    from taopdp.backends.heuristic.state import Problem, RouteState
    from taopdp.formulations.model import Declaration
    from taopdp.formulations.terms import Term


class PairProfitEval:
    """:class:`PairProfit`: each traversal of a pair worth ``W − D·z`` with ``z`` the finish
    time of the edge (eq. 1); ``W`` without decay (TAOP)."""

    prizes = None
    reads_visits = False

    def __init__(self, term: PairProfit, pb: Problem) -> None:
        self.decay, self.W, self.D, self.pb = term.decay, pb.W, pb.D, pb
        self.time_dependent = term.decay

    def value(self, state: RouteState) -> float:
        return sum(self.route_value(k, r) for k, r in enumerate(state.routes))

    def loss(self, state: RouteState, k: int, p: int, q: int) -> float:
        inv = 1.0 / self.pb.uavs[k].speed
        cum, rp, W, D, loss = state.cum[k], state.rp[k], self.W, self.D, 0.0
        for i in range(p, q):
            pr = rp[i]
            loss += W[pr] - (D[pr] * cum[i + 1] * inv if self.decay else 0.0)
        return loss

    def shift(self, state: RouteState, k: int, q: int) -> float:
        return sum(self.D[pr] for pr in state.rp[k][q:]) if self.decay else 0.0

    def steps(self, state: RouteState, k: int, p: int) -> tuple[Callable, Callable]:
        W, D = self.W, self.D
        if not self.decay:
            def inner(g, pr, c, y, e):
                return g + W[pr]

            def last(g, pr, c, e):
                return g + W[pr]
            return inner, last
        tp, inv = state.cum[k][p], 1.0 / self.pb.uavs[k].speed

        def inner_dec(g, pr, c, y, e):
            return g + W[pr] - D[pr] * (tp + e) * inv

        def last_dec(g, pr, c, e):
            return g + W[pr] - D[pr] * (tp + e) * inv
        return inner_dec, last_dec

    def rewire(self, state: RouteState, changes: dict[int, list[int]]) -> float:
        return _rewire_by_route(self.route_value, state, changes)

    def route_value(self, k: int, r: list[int]) -> float:
        """Value of route ``r`` flown by UAV ``k``."""
        inv = 1.0 / self.pb.uavs[k].speed
        arc, W, D = self.pb.arc, self.W, self.D
        t, total = 0.0, 0.0
        for a, b in pairwise(r):
            ln, pr = arc[a][b]
            t += ln
            total += W[pr] - (D[pr] * t * inv if self.decay else 0.0)
        return total


class RepeatedPairProfitEval:
    """:class:`RepeatedPairProfit`: ``Σ_pairs W·(0.5·count)^β`` (eqs. 16, 20); a traversal of a
    pair already flown ``c`` times gains ``W·(g[c+1] − g[c])`` with ``g[c] = (0.5 c)^β``."""

    prizes = None
    time_dependent = False
    reads_visits = False

    def __init__(self, term: RepeatedPairProfit, pb: Problem) -> None:
        self.W, self.pb = pb.W, pb
        self.gtab = [(0.5 * c) ** term.beta for c in range(2 * len(pb.uavs) + 3)]

    def value(self, state: RouteState) -> float:
        return sum(self.W[p] * self.gtab[c] for p, c in enumerate(state.pc) if c)

    def loss(self, state: RouteState, k: int, p: int, q: int) -> float:
        pc, W, gt, loss = state.pc, self.W, self.gtab, 0.0
        gone: dict[int, int] = {}               # a closed tour s-j-s flies one pair twice
        for pr in state.rp[k][p:q]:
            c = pc[pr] - gone.get(pr, 0)
            loss += W[pr] * (gt[c] - gt[c - 1])
            gone[pr] = gone.get(pr, 0) + 1
        return loss

    def shift(self, state: RouteState, k: int, q: int) -> float:
        return 0.0

    def steps(self, state: RouteState, k: int, p: int) -> tuple[Callable, Callable]:
        W, gt = self.W, self.gtab

        def inner(g, pr, c, y, e):
            return g + W[pr] * (gt[c + 1] - gt[c])

        def last(g, pr, c, e):
            return g + W[pr] * (gt[c + 1] - gt[c])
        return inner, last

    def rewire(self, state: RouteState, changes: dict[int, list[int]]) -> float:
        arc = self.pb.arc
        delta: dict[int, int] = {}                  # pair -> change in its count
        for k, r in changes.items():
            for pr in state.rp[k]:
                delta[pr] = delta.get(pr, 0) - 1
            for a, b in pairwise(r):
                pr = arc[a][b][1]
                delta[pr] = delta.get(pr, 0) + 1
        gain, W, gt, pc = 0.0, self.W, self.gtab, state.pc
        for pr, d in delta.items():
            if d:
                gain += W[pr] * (gt[pc[pr] + d] - gt[pc[pr]])
        return gain


class VertexPrizeEval:
    """:class:`VertexPrize`: each visited vertex's prize once; with decay a non-depot vertex is
    worth ``p_i − (p_i / c)·a_i`` at its arrival ``a_i`` (TOP-DP). With decay this needs the
    vertex-once rule (then the route visiting a vertex is the earliest one; see
    :func:`unsupported`)."""

    reads_visits = True

    def __init__(self, term: VertexPrize, pb: Problem) -> None:
        self.decay, self.pb, self.prize = term.decay, pb, pb.prize
        self.time_dependent = term.decay
        self.prizes = None if term.decay else pb.prize
        c = pb.instance.decay
        self.rate = [0.0 if (pb.depot[v] or not term.decay) else p / c for v, p in enumerate(pb.prize)]

    def value(self, state: RouteState) -> float:
        if not self.decay:
            return sum(self.prize[v] for v in range(self.pb.n) if state.vc[v])
        fixed = sum(self.prize[v] for v in range(self.pb.n) if self.pb.depot[v] and state.vc[v])
        return fixed + sum(self.timed_value(k, r) for k, r in enumerate(state.routes))

    def loss(self, state: RouteState, k: int, p: int, q: int) -> float:
        r, vc, prize, loss = state.routes[k], state.vc, self.prize, 0.0
        if not self.decay:
            for v in r[p + 1:q]:
                if vc[v] == 1:
                    loss += prize[v]
            return loss
        cum, rate, inv = state.cum[k], self.rate, 1.0 / self.pb.uavs[k].speed
        for i in range(p + 1, q):
            v = r[i]
            if vc[v] == 1:
                loss += prize[v] - rate[v] * cum[i] * inv
        return loss

    def shift(self, state: RouteState, k: int, q: int) -> float:
        return sum(self.rate[v] for v in state.routes[k][q:]) if self.decay else 0.0

    def steps(self, state: RouteState, k: int, p: int) -> tuple[Callable, Callable]:
        vc, prize = state.vc, self.prize

        def last(g, pr, c, e):
            return g
        if not self.decay:
            def inner(g, pr, c, y, e):
                return g + (prize[y] if not vc[y] else 0.0)
            return inner, last
        rate, tp, inv = self.rate, state.cum[k][p], 1.0 / self.pb.uavs[k].speed

        def inner_dec(g, pr, c, y, e):
            return g + (prize[y] - rate[y] * (tp + e) * inv if not vc[y] else 0.0)
        return inner_dec, last

    def rewire(self, state: RouteState, changes: dict[int, list[int]]) -> float:
        delta: dict[int, int] = {}                 # routes visiting each vertex, change
        for k, r in changes.items():
            for v in set(state.routes[k]):
                delta[v] = delta.get(v, 0) - 1
            for v in set(r):
                delta[v] = delta.get(v, 0) + 1
        gain, vc, prize = 0.0, state.vc, self.prize
        for v, d in delta.items():
            if d and (vc[v] == 0) != (vc[v] + d == 0):
                gain += prize[v] if vc[v] == 0 else -prize[v]
        if self.decay:        # vertex-once: the route visiting a vertex collects it
            gain += _rewire_by_route(self.timed_value, state, changes)
        return gain

    def timed_value(self, k: int, r: list[int]) -> float:
        """Decayed value of the non-depot vertices of route ``r`` flown by UAV ``k``."""
        inv = 1.0 / self.pb.uavs[k].speed
        arc, prize, rate, depot = self.pb.arc, self.prize, self.rate, self.pb.depot
        t, total = 0.0, 0.0
        for a, b in pairwise(r):
            t += arc[a][b][0]
            if not depot[b]:
                total += prize[b] - rate[b] * t * inv
        return total


class Sum:
    """The evaluators of several terms, added (the objective is the sum of the terms)."""

    prizes = None

    def __init__(self, parts: list) -> None:
        self.parts = parts
        self.time_dependent = any(e.time_dependent for e in parts)
        self.reads_visits = any(e.reads_visits for e in parts)

    def value(self, state: RouteState) -> float:
        return sum(e.value(state) for e in self.parts)

    def loss(self, state: RouteState, k: int, p: int, q: int) -> float:
        return sum(e.loss(state, k, p, q) for e in self.parts)

    def shift(self, state: RouteState, k: int, q: int) -> float:
        return sum(e.shift(state, k, q) for e in self.parts)

    def steps(self, state: RouteState, k: int, p: int) -> tuple[Callable, Callable]:
        inners, lasts = zip(*(e.steps(state, k, p) for e in self.parts), strict=True)

        def inner(g, pr, c, y, e):
            for f in inners:
                g = f(g, pr, c, y, e)
            return g

        def last(g, pr, c, e):
            for f in lasts:
                g = f(g, pr, c, e)
            return g
        return inner, last

    def rewire(self, state: RouteState, changes: dict[int, list[int]]) -> float:
        return sum(e.rewire(state, changes) for e in self.parts)


def _rewire_by_route(route_value: Callable, state: RouteState, changes: dict[int, list[int]]) -> float:
    """Gain of ``changes`` for a term that is a sum of per-route values."""
    new = sum(route_value(k, r) for k, r in changes.items())
    return new - sum(route_value(k, state.routes[k]) for k in changes)


#: term type -> evaluator class
EVALUATORS: dict[type[Term], type] = {
    PairProfit: PairProfitEval,
    RepeatedPairProfit: RepeatedPairProfitEval,
    VertexPrize: VertexPrizeEval,
}


def unsupported(declaration: Declaration) -> str | None:
    """Term combinations the evaluators cannot price (``None``: all fine).

    A decaying vertex prize is earned at the *earliest* arrival over the UAVs; the evaluator
    credits the route that visits the vertex, which is that arrival only under vertex-once sharing.
    """
    for term in declaration.objective:
        if isinstance(term, VertexPrize) and term.decay and not declaration.sharing.vertex_once:
            return f"objective term {term!r} without the vertex-once sharing rule"
    return None


def compile_objective(declaration: Declaration, pb: Problem):
    """The evaluator of ``declaration``'s objective: one per term, a :class:`Sum` of several."""
    parts = [EVALUATORS[type(t)](t, pb) for t in declaration.objective]
    return parts[0] if len(parts) == 1 else Sum(parts)
