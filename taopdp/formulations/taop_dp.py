"""TAOP-DP: the paper's single-flight model P1 (eqs. 1–12).

Objective (eq. 1): Σ_(i,j)∈E Σ_k ((w_ij + w_ji) x_ijk − (d_ij + d_ji) z_ijk), d = w / c, where
z_ijk is the time UAV k finishes edge (i, j), measured from the start of the flight (eqs. 11–12).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from taopdp.formulations.base import Formulation

if TYPE_CHECKING:
    from taopdp.instance import Instance
    from taopdp.plan import Plan


class TaopDP(Formulation):
    """Team Arc Orienteering with Decreasing Profits (P1, eqs. 1–12)."""

    name = "taop-dp"
    summary = "P1: team arc orienteering, profit w_ij + w_ji minus decay (d_ij + d_ji)·z_ijk (eqs. 1-12)"
    decreasing = True

    def route_profits(self, instance: Instance, plan: Plan) -> dict[str, float]:
        net, w, d = instance.network, instance.weights, instance.decay_ratios
        out = {}
        for uid, wk in self.walks(instance, plan).items():
            total = 0.0
            for pos, k in enumerate(wk.edges):
                r = net.reverse[k]
                wij = w[k] + (w[r] if r is not None else 0.0)
                total += wij
                if self.decreasing:
                    dij = d[k] + (d[r] if r is not None else 0.0)
                    total -= dij * wk.arrival[pos + 1]      # z_ijk = arrival at j (eq. 11)
            out[uid] = total
        return out
