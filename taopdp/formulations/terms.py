"""Objective terms: the typed, frozen pieces a formulation's objective is the sum of.

Each term states *what* is worth something in a plan; backends read the term's type and
parameters and compile it (CP-SAT integers, Pyomo rows, a heuristic's delta evaluator, an
enumeration's path values), never the formulation's name. Each term also computes its own value
from walked routes (:meth:`Term.route_values`): that is the single source of truth behind
:meth:`taopdp.formulations.base.Formulation.evaluate`.

Times are those of the routes, walked edge by edge from the lengths and the UAV speed (DESIGN §4):
``walk.arrival[p]`` is the arrival time at the route's ``p``-th vertex, so the finish time of the
route's ``p``-th edge is ``z = walk.arrival[p + 1]`` (eq. 11).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from taopdp.formulations.walks import Walk
    from taopdp.instance import Instance


@dataclass(frozen=True)
class Term:
    """Base of every objective term (frozen data; subclasses add parameters)."""

    def route_values(self, instance: Instance, walks: dict[str, Walk]) -> dict[str, float]:
        """This term's contribution of each UAV's route (they sum to the term's value)."""
        raise NotImplementedError

    def describe(self) -> str:
        """One line for listings and error messages."""
        raise NotImplementedError


@dataclass(frozen=True)
class PairProfit(Term):
    """Profit of the undirected pair of every traversed edge, with optional linear decay (eq. 1).

    Each traversal of edge (i, j) by UAV k is worth ``(w_ij + w_ji) − (d_ij + d_ji)·z_ijk`` with
    ``d = w / c`` (``c`` = :attr:`taopdp.instance.Instance.decay`) and ``z_ijk`` the time the UAV
    finishes the edge; without ``decay`` it is worth ``w_ij + w_ji`` (TAOP). ``w_ji = 0`` when
    (j, i) is not an edge. Every traversal counts: a sharing rule (eq. 5) is what makes a pair
    count once per flight.
    """

    decay: bool = True

    def route_values(self, instance: Instance, walks: dict[str, Walk]) -> dict[str, float]:
        w, d = instance.pair_weights, instance.pair_decays
        out = {}
        for uid, wk in walks.items():
            total = 0.0
            for pos, k in enumerate(wk.edges):
                total += w[k]
                if self.decay:
                    total -= d[k] * wk.arrival[pos + 1]      # z_ijk = arrival at j (eq. 11)
            out[uid] = total
        return out

    def describe(self) -> str:
        return ("pair profit (w_ij + w_ji) - (d_ij + d_ji) z_ijk, d = w/c (eq. 1)" if self.decay
                else "pair profit (w_ij + w_ji) per traversal")


@dataclass(frozen=True)
class RepeatedPairProfit(Term):
    """Concave profit of repeated visits (OTOP-RV, eqs. 16 and 20).

    Σ over undirected pairs {i, j} of ``(w_ij + w_ji)·(0.5·count_ij)^β``, where ``count_ij`` is
    the number of traversals of (i, j) or (j, i) over all UAVs of the flight (eq. 20:
    q_ij = 0.5 Σ_k (x_ijk + x_jik)). Each traversal gets an equal share of its pair's value.
    """

    beta: float = 0.8

    def __post_init__(self) -> None:
        if not 0 < self.beta <= 1:
            raise ValueError(f"beta must be in (0, 1], got {self.beta!r}")

    def route_values(self, instance: Instance, walks: dict[str, Walk]) -> dict[str, float]:
        net, w = instance.network, instance.pair_weights
        count: Counter = Counter(net.pair_id[k] for wk in walks.values() for k in wk.edges)
        out = {}
        for uid, wk in walks.items():
            out[uid] = sum(w[k] * (0.5 * count[net.pair_id[k]]) ** self.beta / count[net.pair_id[k]]
                           for k in wk.edges)
        return out

    def describe(self) -> str:
        return f"repeated-visit pair profit (w_ij + w_ji)(0.5 count_ij)^beta, beta = {self.beta:g} (eq. 16)"


@dataclass(frozen=True)
class VertexPrize(Term):
    """Prize of every visited vertex, collected once per flight, with optional linear decay.

    The start and end vertices of the UAVs (*depots*) lie on every plan, so their prizes are a
    constant collected in full. Any other vertex ``i`` visited by the plan is worth ``p_i``, or
    with ``decay`` ``p_i − (p_i / c)·a_i`` where ``a_i`` is its earliest arrival time over the
    UAVs (TOP-DP; ``c`` = :attr:`taopdp.instance.Instance.decay`). The prize goes to the route
    that collects it (the earliest arrival; ties: the first route of the plan).
    """

    decay: bool = False

    def route_values(self, instance: Instance, walks: dict[str, Walk]) -> dict[str, float]:
        prizes = instance.prizes
        depots = instance.depots
        out = dict.fromkeys(walks, 0.0)
        best: dict[int, tuple[float, str]] = {}     # vertex -> (value, route credited)
        for uid, wk in walks.items():
            for v, a in zip(wk.vertices, wk.arrival, strict=True):
                p = prizes.get(v, 0.0)
                value = p - p / instance.decay * a if (self.decay and v not in depots) else p
                old = best.get(v)
                if old is None or value > old[0]:
                    best[v] = (value, uid)
        for value, uid in best.values():
            out[uid] += value
        return out

    def describe(self) -> str:
        return ("vertex prize p_i - (p_i/c) a_i at the earliest arrival, once per vertex" if self.decay
                else "vertex prize p_i, once per vertex")
