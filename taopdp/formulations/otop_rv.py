"""Arc-based OTOP-RV (paper appendix, eqs. 16–24).

Objective (eq. 16): Σ_(i,j)∈E w_ij q_ij^β with q_ij = 0.5 Σ_k (x_ijk + x_jik) (eq. 20). Edges may
be traversed by several UAVs (repeatable visits); each route is still a simple path (eq. 21).
"""

from __future__ import annotations

from collections import Counter
from typing import TYPE_CHECKING

from taopdp.formulations.base import Formulation

if TYPE_CHECKING:
    from taopdp.instance import Instance
    from taopdp.plan import Plan


class OtopRV(Formulation):
    """Open Team Orienteering with Repeatable Visits, arc-based (eqs. 16–24)."""

    name = "otop-rv"
    summary = "arc OTOP-RV: sum of w_ij q_ij^beta, q_ij = visits/2 of the pair, beta = 0.8 (eqs. 16-24)"
    pair_once = False

    def __init__(self, beta: float = 0.8) -> None:
        if not 0 < beta <= 1:
            raise ValueError(f"beta must be in (0, 1], got {beta!r}")
        self.beta = beta

    def pair_value(self, instance: Instance, edge: int) -> float:
        """w_ij + w_ji of the pair containing ``edge`` (eq. 16 counts both directions)."""
        r = instance.network.reverse[edge]
        return instance.weights[edge] + (instance.weights[r] if r is not None else 0.0)

    def route_profits(self, instance: Instance, plan: Plan) -> dict[str, float]:
        net = instance.network
        walks = self.walks(instance, plan)
        count: Counter = Counter(net.pair_id[k] for wk in walks.values() for k in wk.edges)
        out = {}
        for uid, wk in walks.items():
            # each traversal gets an equal share of its pair's value w q^β
            out[uid] = sum(self.pair_value(instance, k) * (0.5 * count[net.pair_id[k]]) ** self.beta
                           / count[net.pair_id[k]] for k in wk.edges)
        return out
