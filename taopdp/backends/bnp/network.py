"""The pricing network of one UAV class: usable arcs with the declaration's terms compiled.

Every supported term is *linear in the finish time* ``z`` of an arc (i, j) (the arrival at j):

- :class:`~taopdp.formulations.terms.PairProfit` contributes ``(w_ij + w_ji) − (d_ij + d_ji)·z``
  (eq. 1; without decay only ``w_ij + w_ji``);
- :class:`~taopdp.formulations.terms.VertexPrize` contributes ``p_j − (p_j / c)·z`` when j is not
  a depot (without decay ``p_j``); depot prizes are a constant of every plan.

So each arc carries ``value − slope·z`` with ``slope ≥ 0``: an earlier arrival is never worse,
which is what makes the labels' time dominance valid (Boussier, Feillet & Gendreau 2007).
Term types are dispatched through :data:`COMPILERS`; the formulation's name is never read.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from taopdp.formulations.terms import PairProfit, VertexPrize

if TYPE_CHECKING:
    from taopdp.backends.problem import ProblemData, UavBounds
    from taopdp.formulations.terms import Term


def _pair_profit(term: PairProfit, data: ProblemData, edge: int, head: int) -> tuple[float, float]:
    return data.pair_weights[edge], (data.pair_decays[edge] if term.decay else 0.0)


def _vertex_prize(term: VertexPrize, data: ProblemData, edge: int, head: int) -> tuple[float, float]:
    if head in data.depots:
        return 0.0, 0.0
    p = data.instance.prizes.get(head, 0.0)
    return p, (p / data.instance.decay if term.decay else 0.0)


#: term type -> (term, data, edge, head) -> (value, slope) of one traversal finishing at z
COMPILERS: dict[type, Callable[[Any, ProblemData, int, int], tuple[float, float]]] = {
    PairProfit: _pair_profit, VertexPrize: _vertex_prize}


def plan_constant(data: ProblemData) -> float:
    """Objective part common to every plan: the depot prizes of each vertex-prize term."""
    prizes = data.instance.prizes
    n = sum(1 for t in data.declaration.objective if isinstance(t, VertexPrize))
    return n * sum(prizes.get(v, 0.0) for v in data.depots)


@dataclass
class PricingNetwork:
    """Arcs open to one UAV class (positions in the lists are arc ids).

    ``value[a] − slope[a]·z`` is the profit of arc ``a`` finished at time ``z``; ``pair[a]`` its
    compact undirected pair, ``edge[a]`` the network edge, ``out[v]`` the arcs leaving ``v``.
    """

    bounds: UavBounds
    start: int
    end: int
    tail: list[int]
    head: list[int]
    edge: list[int]
    pair: list[int]
    dt: list[float]
    value: list[float]
    slope: list[float]
    out: dict[int, list[int]]

    @classmethod
    def build(cls, data: ProblemData, bounds: UavBounds) -> PricingNetwork:
        net, uav = data.instance.network, bounds.uav
        terms: tuple[Term, ...] = data.declaration.objective
        tail: list[int] = []
        head: list[int] = []
        edge: list[int] = []
        pair: list[int] = []
        dt: list[float] = []
        value: list[float] = []
        slope: list[float] = []
        out: dict[int, list[int]] = {v: [] for v in bounds.live}
        for k in bounds.usable:
            ed = net.edges[k]
            a, b = 0.0, 0.0
            for term in terms:
                va, vb = COMPILERS[type(term)](term, data, k, ed.head)
                a += va
                b += vb
            out[ed.tail].append(len(tail))
            tail.append(ed.tail)
            head.append(ed.head)
            edge.append(k)
            pair.append(data.pair_index[k])
            dt.append(ed.length / uav.speed)
            value.append(a)
            slope.append(b)
        return cls(bounds, uav.start, uav.end, tail, head, edge, pair, dt, value, slope, out)

    @property
    def n_arcs(self) -> int:
        return len(self.tail)

    def route_cost(self, arcs: list[int] | tuple[int, ...]) -> tuple[float, float]:
        """Profit and flight time of a route given by its arcs, walked in order (eqs. 1, 8, 11)."""
        t, total = 0.0, 0.0
        for a in arcs:
            t += self.dt[a]
            total += self.value[a] - self.slope[a] * t
        return total, t
