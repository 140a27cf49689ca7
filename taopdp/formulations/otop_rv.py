"""Arc-based OTOP-RV (paper appendix, eqs. 16–24).

Objective (eq. 16): Σ_(i,j)∈E w_ij q_ij^β with q_ij = 0.5 Σ_k (x_ijk + x_jik) (eq. 20). Edges may
be traversed by several UAVs (repeatable visits); each route is still a simple path (eq. 21).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from taopdp.formulations.base import Formulation
from taopdp.formulations.model import REPEATABLE, Declaration
from taopdp.formulations.terms import RepeatedPairProfit

if TYPE_CHECKING:
    import pyomo.environ as pyo

    from taopdp.instance import Instance
    from taopdp.plan import Plan


class OtopRV(Formulation):
    """Open Team Orienteering with Repeatable Visits, arc-based (eqs. 16–24)."""

    name = "otop-rv"
    summary = "arc OTOP-RV: sum of w_ij q_ij^beta, q_ij = visits/2 of the pair, beta = 0.8 (eqs. 16-24)"

    def __init__(self, beta: float = 0.8) -> None:
        self.beta = RepeatedPairProfit(beta).beta          # validates 0 < beta <= 1

    def declare(self) -> Declaration:
        """Eq. 16 as one :class:`RepeatedPairProfit` term; visits are repeatable."""
        return Declaration(objective=(RepeatedPairProfit(beta=self.beta),), sharing=REPEATABLE)

    def pair_value(self, instance: Instance, edge: int) -> float:
        """w_ij + w_ji of the pair containing ``edge`` (eq. 16 counts both directions)."""
        return instance.pair_weights[edge]

    # -- reference MILP ----------------------------------------------------------------------
    def pair_capacity(self, instance: Instance, edge: int) -> int:
        """Most traversals of the pair of ``edge`` over all UAVs (2 q_ij can take 0 .. this).

        A route is a simple path (eq. 21), so a UAV flies a pair at most once, except a closed tour
        (s_k = e_k) that goes out and back on an edge at s_k.
        """
        net = instance.network
        e, r = net.edges[edge], net.reverse[edge]
        return sum(2 if (u.start == u.end and u.start in (e.tail, e.head) and r is not None) else 1
                   for u in instance.uavs)

    def build_pyomo(self, instance: Instance, variant: str = "as-written") -> pyo.ConcreteModel:
        """Arc-based OTOP-RV (eqs. 16–24) in Pyomo, q^β linearised exactly.

        Blocks: ``eq16_objective`` (max Σ_(i,j)∈E w_ij q_ij^β = Σ_pairs (w_ij + w_ji) q_ij^β, since
        q_ij = q_ji), ``eq17_leave_start``, ``eq18_enter_end``, ``eq19_flow``, ``eq20_q_def``
        (q_ij = 0.5 Σ_k (x_ijk + x_jik), one row per undirected pair), ``eq21_subtour`` (MTZ),
        ``eq22_budget`` (arrival time at e_k ≤ T_k); eq. 23 (a ≥ 0) and eq. 24 (x binary, over the
        network's edges) are variable domains.

        Linearisation of q^β: 2 q_ij is an integer in 0 .. N_ij (:meth:`pair_capacity`). As written,
        a one-hot selection ``y[p, n]`` (``q_onehot``: Σ_n y = 1, ``q_select``: q = Σ_n (n/2) y) and the
        objective Σ_p W_p Σ_n (n/2)^β y[p, n] — exact for every β. In the strengthened variant,
        continuous increments ``u[p, n] ∈ [0, 1]`` with q = 0.5 Σ_n u[p, n] and objective
        Σ_p W_p Σ_n ((n/2)^β − ((n−1)/2)^β) u[p, n]: the increments decrease (β ≤ 1, W ≥ 0), so the
        maximiser fills them in order and the value is exactly W q^β at integer 2q.

        The strengthened variant also adds ``s_budget``: Σ_(i,j) t_ijk x_ijk ≤ T_k (valid: it is the
        route's flight time). Travel times, big-M (M = T_k + max t as written), arc fixing, closed
        tours and the strengthened routing cuts as in :mod:`taopdp.formulations._pyomo`.
        """
        from taopdp.formulations._pyomo import RowNames, build_routing, pair_edges, pyomo_env

        pyo = pyomo_env()
        m = pyo.ConcreteModel(name=f"{self.name}:{instance.name}")
        names = RowNames(leave="eq17_leave_start", enter="eq18_enter_end", flow="eq19_flow",
                         subtour="eq21_subtour")
        build_routing(m, instance, variant, names, budget_rows=False)
        net = instance.network
        uavs = {u.id: u for u in instance.uavs}
        m.eq22_budget = pyo.Constraint(m.K, rule=lambda m, k: m.head_time(uavs[k].end, k) <= uavs[k].budget,
                                       doc="eq. 22: arrival time at e_k <= T_k")
        if variant == "strengthened":
            # the paper's OTOP-RV bounds the flight only through a_(n+1) <= Δ (eq. 22), which the
            # big-M rows hardly transmit to the LP; the travel-time knapsack row (as eq. 8) is valid
            arcs = list(m.E)
            m.s_budget = pyo.Constraint(
                m.K, rule=lambda m, k: sum(m.t[i, j, k] * m.x[i, j, k] for i, j in arcs) <= uavs[k].budget,
                doc="strengthened: sum_ij t_ijk x_ijk <= T_k")
        reps = pair_edges(instance)
        arc = {p: (net.edges[p].tail, net.edges[p].head) for p in reps}
        m.P = pyo.Set(dimen=2, initialize=[arc[p] for p in reps], ordered=True, doc="undirected edge pairs")
        m.q = pyo.Var(m.P, domain=pyo.NonNegativeReals, doc="q_ij: visits of the pair / 2 (eq. 20)")

        def q_def(m, i, j):
            terms = [m.x[i, j, k] for k in m.K]
            if net.edge_index(j, i) is not None:
                terms += [m.x[j, i, k] for k in m.K]
            return m.q[i, j] == 0.5 * sum(terms)

        m.eq20_q_def = pyo.Constraint(m.P, rule=q_def, doc="eq. 20: q_ij = 0.5 sum_k (x_ijk + x_jik)")
        cap = {arc[p]: self.pair_capacity(instance, p) for p in reps}
        value = {arc[p]: self.pair_value(instance, p) for p in reps}
        b = self.beta
        if variant == "strengthened":
            idx = [(i, j, n) for (i, j) in m.P for n in range(1, cap[i, j] + 1)]
            m.u = pyo.Var(idx, bounds=(0, 1), doc="increment n of 2 q_ij (concave, continuous)")
            m.q_increments = pyo.Constraint(
                m.P, doc="q_ij = 0.5 sum_n u_ijn",
                rule=lambda m, i, j: m.q[i, j] == 0.5 * sum(m.u[i, j, n] for n in range(1, cap[i, j] + 1)))
            obj = sum(value[i, j] * ((n / 2) ** b - ((n - 1) / 2) ** b) * m.u[i, j, n] for (i, j, n) in idx)
        else:
            idx = [(i, j, n) for (i, j) in m.P for n in range(cap[i, j] + 1)]
            m.y = pyo.Var(idx, domain=pyo.Binary, doc="y_ijn = 1 iff 2 q_ij = n")
            m.q_onehot = pyo.Constraint(
                m.P, rule=lambda m, i, j: sum(m.y[i, j, n] for n in range(cap[i, j] + 1)) == 1,
                doc="exactly one value of q_ij is selected")
            m.q_select = pyo.Constraint(
                m.P, doc="q_ij = sum_n (n/2) y_ijn",
                rule=lambda m, i, j: m.q[i, j] == sum(n / 2 * m.y[i, j, n] for n in range(cap[i, j] + 1)))
            obj = sum(value[i, j] * (n / 2) ** b * m.y[i, j, n] for (i, j, n) in idx if n > 0)
        m.eq16_objective = pyo.Objective(expr=obj, sense=pyo.maximize,
                                         doc="eq. 16: sum_(i,j) w_ij q_ij^beta (exact linearisation)")
        return m

    def plan_from_pyomo(self, instance: Instance, model: pyo.ConcreteModel) -> Plan:
        """Routes read by following the arcs with x = 1 from each s_k."""
        from taopdp.formulations._pyomo import plan_from_x

        return plan_from_x(instance, model)
