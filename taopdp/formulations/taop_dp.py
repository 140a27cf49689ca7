"""TAOP-DP: the paper's single-flight model P1 (eqs. 1–12).

Objective (eq. 1): Σ_(i,j)∈E Σ_k ((w_ij + w_ji) x_ijk − (d_ij + d_ji) z_ijk), d = w / c, where
z_ijk is the time UAV k finishes edge (i, j), measured from the start of the flight (eqs. 11–12).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from taopdp.formulations.base import Formulation
from taopdp.formulations.model import PAIR_ONCE, Declaration
from taopdp.formulations.terms import PairProfit

if TYPE_CHECKING:
    import pyomo.environ as pyo

    from taopdp.instance import Instance
    from taopdp.plan import Plan


class TaopDP(Formulation):
    """Team Arc Orienteering with Decreasing Profits (P1, eqs. 1–12)."""

    name = "taop-dp"
    summary = "P1: team arc orienteering, profit w_ij + w_ji minus decay (d_ij + d_ji)·z_ijk (eqs. 1-12)"
    #: whether the pair profit decays with the finish time z (eq. 1); ``False`` gives TAOP
    decreasing = True

    def declare(self) -> Declaration:
        """Eq. 1 as one :class:`PairProfit` term; eq. 5 as the pair-once sharing rule."""
        return Declaration(objective=(PairProfit(decay=self.decreasing),), sharing=PAIR_ONCE)

    # -- reference MILP ----------------------------------------------------------------------
    def build_pyomo(self, instance: Instance, variant: str = "as-written") -> pyo.ConcreteModel:
        """P1 (eqs. 1–12) in Pyomo; ``Taop`` (``decreasing = False``) drops z and eqs. 11–12.

        Blocks (one per paper equation):

        * ``eq1_objective``: max Σ_(i,j)∈E Σ_k ((w_ij + w_ji) x_ijk − (d_ij + d_ji) z_ijk), with
          w_ji = d_ji = 0 when (j, i) is not an edge; d = w / c.
        * ``eq2_leave_start``, ``eq3_enter_end``: Σ_i x_(s_k,i,k) = 1, Σ_i x_(i,e_k,k) = 1.
        * ``eq4_flow``: flow conservation at l ∉ {s_k, e_k}.
        * ``eq5_pair_once``: Σ_k (x_ijk + x_jik) ≤ 1, one row per undirected pair {i, j} (the rows
          for (i, j) and (j, i) of the paper are identical).
        * eq. 6 (a ≥ 0), eq. 9 (x binary), eq. 10 (z ≥ 0): variable domains of ``a``, ``x``, ``z``.
        * ``eq7_subtour``: MTZ a_ik + t_ijk − a_jk ≤ M (1 − x_ijk).
        * ``eq8_budget``: Σ_(i,j) t_ijk x_ijk ≤ T_k.
        * ``eq11_z_lower``: z_ijk ≥ a_ik + t_ijk − M (1 − x_ijk).
        * ``eq12_z_upper``: z_ijk ≤ M x_ijk.

        t_ijk = length_ij / speed_k. As written, M = T_k + max_(i,j) t_ijk for every row of UAV k.
        Arcs entering s_k and leaving e_k are fixed to 0 (safe, DESIGN §4). A UAV with s_k = e_k
        ends at a sink copy of s_k (arrival ``a_end[k]``) so that MTZ does not forbid the return,
        and may stay at s_k (``stay[k]`` in eqs. 2–3; route ``(s_k,)``). See
        :mod:`taopdp.formulations._pyomo` for these conventions.

        ``variant="strengthened"`` adds shortest-path bounds on ``a``, arc elimination, per-arc
        big-M, at most one entry per vertex and UAV, and for the decay term (same optimum) the
        time-flow cuts of :func:`~taopdp.formulations._pyomo.add_time_flow`: ``s_z_min``
        (z_ijk ≥ (lb_i + t_ijk) x_ijk) and ``s_time_flow`` (at every vertex l ≠ e_k,
        Σ_j z_ljk − Σ_i z_ilk ≥ Σ_j t_ljk x_ljk; the plan's own times satisfy it with equality).
        Eq. 11 uses M = ub_i + t_ijk, eq. 12 uses min(ub_i + t_ijk, ub_j).
        """
        from taopdp.formulations._pyomo import add_time_flow, build_routing, pair_edges, pyomo_env

        pyo = pyomo_env()
        m = pyo.ConcreteModel(name=f"{self.name}:{instance.name}")
        build_routing(m, instance, variant)
        strong = variant == "strengthened"
        net, w, d = instance.network, instance.weights, instance.decay_ratios
        arcs = list(m.E)

        def both(vals, p):
            r = net.reverse[p]
            return vals[p] + (vals[r] if r is not None else 0.0)

        pos = {arc: p for p, arc in enumerate(arcs)}
        pairs = [arcs[p] for p in pair_edges(instance)]

        def pair_once(m, i, j):
            terms = [m.x[i, j, k] for k in m.K]
            if net.edge_index(j, i) is not None:
                terms += [m.x[j, i, k] for k in m.K]
            return sum(terms) <= 1

        m.P = pyo.Set(dimen=2, initialize=pairs, ordered=True, doc="undirected edge pairs")
        m.eq5_pair_once = pyo.Constraint(m.P, rule=pair_once, doc="eq. 5: each pair {i, j} at most once")

        profit = sum(both(w, pos[i, j]) * m.x[i, j, k] for i, j in arcs for k in m.K)
        if self.decreasing:
            m.z = pyo.Var(m.E, m.K, domain=pyo.NonNegativeReals,
                          doc="eq. 10: z_ijk >= 0, time UAV k finishes edge (i, j)")
            mz = {(i, j, k): (m.ub_a[i, k] + m.t[i, j, k] if strong else m.M[i, j, k])
                  for i, j in arcs for k in m.K}     # eq. 11 needs M >= a_i + t for every a_i <= ub_i

            def z_lower(m, i, j, k):
                if strong and not m.usable[i, j, k]:
                    return pyo.Constraint.Skip
                return m.z[i, j, k] >= m.a[i, k] + m.t[i, j, k] - mz[i, j, k] * (1 - m.x[i, j, k])

            def z_upper(m, i, j, k):
                return m.z[i, j, k] <= min(mz[i, j, k], m.ub_head(i, j, k)) * m.x[i, j, k]

            m.eq11_z_lower = pyo.Constraint(m.E, m.K, rule=z_lower,
                                            doc="eq. 11: z_ijk >= a_ik + t_ijk - M (1 - x_ijk)")
            m.eq12_z_upper = pyo.Constraint(m.E, m.K, rule=z_upper, doc="eq. 12: z_ijk <= M x_ijk")
            if strong:
                add_time_flow(m, instance, m.z)
            decay = sum(both(d, pos[i, j]) * m.z[i, j, k] for i, j in arcs for k in m.K)
            m.eq1_objective = pyo.Objective(expr=profit - decay, sense=pyo.maximize,
                                            doc="eq. 1: sum (w_ij + w_ji) x_ijk - (d_ij + d_ji) z_ijk")
        else:
            m.eq1_objective = pyo.Objective(expr=profit, sense=pyo.maximize,
                                            doc="eq. 1 with d = 0: sum (w_ij + w_ji) x_ijk")
        return m

    def plan_from_pyomo(self, instance: Instance, model: pyo.ConcreteModel) -> Plan:
        """Routes read by following the arcs with x = 1 from each s_k (not the a/z values)."""
        from taopdp.formulations._pyomo import plan_from_x

        return plan_from_x(instance, model)
