"""Classic node-based Team Orienteering (Chao, Golden & Wasil 1996), for published benchmarks.

Maximise the sum of prizes of the vertices visited (each collected once); every route goes from
its start to its end vertex within the budget; a vertex other than a start/end is visited by at
most one UAV.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from taopdp.formulations.base import Formulation
from taopdp.formulations.model import VERTEX_ONCE, Declaration
from taopdp.formulations.terms import VertexPrize

if TYPE_CHECKING:
    import pyomo.environ as pyo

    from taopdp.instance import Instance
    from taopdp.plan import Plan


class Top(Formulation):
    """Team Orienteering Problem with prizes on vertices."""

    name = "top"
    summary = "classic node-based team orienteering: sum of vertex prizes, each vertex once"

    def declare(self) -> Declaration:
        """Vertex prizes collected once; each non-depot vertex visited by at most one UAV."""
        return Declaration(objective=(VertexPrize(decay=False),), sharing=VERTEX_ONCE)

    # -- reference MILP ----------------------------------------------------------------------
    def build_pyomo(self, instance: Instance, variant: str = "as-written") -> pyo.ConcreteModel:
        """Node-based TOP on the instance's directed graph (complete for Chao instances).

        Blocks: ``objective`` (max Σ_v p_v Σ_k y_vk over vertices that are no UAV's start or end,
        plus the constant prizes of those depots, which every plan collects), ``leave_start``,
        ``enter_end``, ``flow`` (as eqs. 2–4 of P1), ``subtour`` (MTZ, as eq. 7), ``eq8_budget``
        (Σ t_ijk x_ijk ≤ T_k), ``visit_def`` (y_vk = Σ_i x_ivk) and ``visit_once`` (Σ_k y_vk ≤ 1).
        Big-M, arc fixing, closed tours and the strengthened routing cuts as in
        :mod:`taopdp.formulations._pyomo`; the strengthened variant also adds arrival times
        ``s_z`` on arcs with the time-flow cuts of :func:`~taopdp.formulations._pyomo.add_time_flow`,
        ``s_no_2cycle`` (x_ijk + x_jik <= y_ik) and ``s_symmetry`` (identical UAVs ordered by the
        prize they collect).
        """
        from taopdp.formulations._pyomo import RowNames, add_time_flow, build_routing, pyomo_env

        pyo = pyomo_env()
        m = pyo.ConcreteModel(name=f"{self.name}:{instance.name}")
        build_routing(m, instance, variant, RowNames("leave_start", "enter_end", "flow", "subtour"))
        net = instance.network
        depots = {u.start for u in instance.uavs} | {u.end for u in instance.uavs}
        free = [v for v in net.node_ids if v not in depots]
        arcs = list(m.E)
        inc = {v: [arcs[p] for p in net.in_edges[v]] for v in net.node_ids}
        m.VF = pyo.Set(initialize=free, ordered=True, doc="vertices that are no UAV's start or end")
        m.y = pyo.Var(m.VF, m.K, bounds=(0, 1), doc="y_vk = 1 iff UAV k visits v (integral through x)")
        m.visit_def = pyo.Constraint(
            m.VF, m.K, rule=lambda m, v, k: m.y[v, k] == sum(m.x[i, v, k] for (i, _) in inc[v]),
            doc="y_vk = number of arcs of UAV k entering v")
        m.visit_once = pyo.Constraint(m.VF, rule=lambda m, v: sum(m.y[v, k] for k in m.K) <= 1,
                                      doc="each vertex other than a start/end visited at most once")
        if variant == "strengthened":
            m.s_z = pyo.Var(m.E, m.K, domain=pyo.NonNegativeReals, doc="arrival time at j via arc (i, j)")
            add_time_flow(m, instance, m.s_z, upper=True)
            uavs = {u.id: u for u in instance.uavs}
            two = [(i, j, k, i if i in m.VF else j) for (i, j) in arcs for k in m.K
                   if i < j and (j, i) in m.E and (i in m.VF or j in m.VF)
                   and not (uavs[k].start == uavs[k].end and uavs[k].start in (i, j))]
            m.s_no_2cycle = pyo.Constraint(
                two, rule=lambda m, i, j, k, v: m.x[i, j, k] + m.x[j, i, k] <= m.y[v, k],
                doc="strengthened: no 2-cycle i -> j -> i (except out and back from a closed tour's start)")
            # identical UAVs (same start, end, speed, budget) are interchangeable: order them by prize
            ident = [(a.id, b.id) for a, b in zip(instance.uavs, instance.uavs[1:], strict=False)
                     if (a.start, a.end, a.speed, a.budget) == (b.start, b.end, b.speed, b.budget)]
            m.s_symmetry = pyo.Constraint(
                ident, rule=lambda m, a, b: sum(instance.prizes.get(v, 0.0) * (m.y[v, a] - m.y[v, b])
                                                for v in free) >= 0,
                doc="strengthened: identical UAVs ordered by collected prize")
        const = sum(instance.prizes.get(v, 0.0) for v in depots)
        m.objective = pyo.Objective(
            expr=const + sum(instance.prizes.get(v, 0.0) * m.y[v, k] for v in free for k in m.K),
            sense=pyo.maximize, doc="sum of the prizes of the visited vertices")
        return m

    def plan_from_pyomo(self, instance: Instance, model: pyo.ConcreteModel) -> Plan:
        """Routes read by following the arcs with x = 1 from each s_k."""
        from taopdp.formulations._pyomo import plan_from_x

        return plan_from_x(instance, model)
