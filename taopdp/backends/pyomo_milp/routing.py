"""Routing rows of every reference MILP: one simple path s_k -> e_k per UAV within its budget.

P1 eqs. 2–4 and 6–9 (OTOP-RV eqs. 17–19 and 21–24). Arc variables ``x[i, j, k]`` are indexed by
the network's directed edges (i, j) and the UAV ids k (eq. 9), arrival times ``a[i, k] >= 0`` by
vertex and UAV (eq. 6). Conventions shared by every compiled model:

* **Travel times** ``t[i, j, k] = length_ij / speed_k`` (seconds).
* **Arc fixing.** For a UAV with s_k != e_k the arcs entering s_k and leaving e_k are fixed to 0:
  with MTZ (eq. 7) no feasible plan uses them, so this is safe (DESIGN §4).
* **Closed tours** (s_k = e_k). The MTZ rows (eq. 7) forbid returning to s_k, because ``a``
  would have to increase around the tour. The end is therefore a *sink copy* of s_k: arcs
  (i, s_k) of that UAV lead into the copy, whose arrival time is ``a_end[k]`` instead of
  ``a[s_k, k]``. Such a UAV may also stay at s_k (the route ``(s_k,)``): a binary ``stay[k]``
  enters eqs. 2–3 as ``Σ_i x[s_k, i, k] + stay[k] = 1``.
* **Big-M, as written.** ``M_k = T_k + max_(i,j) t_ijk`` for every row of UAV k (eqs. 7, 11,
  12). It is valid because a plan's arrival times lie in [0, T_k] and vertices off the route can
  take a = 0. The LP relaxation is weak (DESIGN §4).
* **Strengthened variant**, same optimum, stronger LP: the shortest flight times of
  :class:`~taopdp.backends.problem.UavBounds` give ``lb_i = sp(s_k, i) <= a[i, k] <= ub_i =
  T_k − sp(i, e_k)`` with a[s_k, k] = 0; arcs that lie on no route within the budget (not in
  ``UavBounds.usable``) are fixed to 0; per-arc big-M ``M_ijk = ub_i + t_ij − lb_j``; each vertex
  is entered at most once per UAV (``s_indegree``); the time-flow cuts of :func:`add_time_flow`.

MTZ cannot forbid a cycle of zero-length edges. Two-edge cycles on a zero-length pair are cut
explicitly (``zero_length_2cycle``); a detached cycle of three or more zero-length edges would
still be possible (it is ignored when the plan is read, and the re-evaluated objective would then
differ from the solver's). Road networks and the Chao/Tsiligirides benchmarks have no such cycles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

from taopdp.plan import Plan, Route

if TYPE_CHECKING:
    import pyomo.environ as pyo

    from taopdp.backends.problem import ProblemData
    from taopdp.instance import UAV

VARIANTS = ("as-written", "strengthened")


def pyomo_env():
    """Import Pyomo lazily (it is slow to import and only the MILP backends need it)."""
    import pyomo.environ as pyo

    return pyo


def sum_or_rule(terms: list, rhs: float, sense: str):
    """``Σ terms (sense) rhs``, or ``Constraint.Skip``/``Constraint.Infeasible`` for an empty sum."""
    pyo = pyomo_env()
    if not terms:
        ok = {"==": rhs == 0, "<=": rhs >= 0, ">=": rhs <= 0}[sense]
        return pyo.Constraint.Skip if ok else pyo.Constraint.Infeasible
    lhs = sum(terms)
    return {"==": lhs == rhs, "<=": lhs <= rhs, ">=": lhs >= rhs}[sense]


@dataclass
class Model:
    """A model under construction: the Pyomo model, the problem data and the routing facts.

    Attributes
    ----------
    m
        The Pyomo model.
    data
        The problem data of the solve (instance, declaration, per-UAV bounds).
    strong
        Whether the strengthened variant is built.
    labels
        Row role -> block name (the declaration's ``labels``, generic names otherwise).
    lb_a, ub_a
        Arrival-time bounds per (vertex, UAV): shortest-path bounds when strengthened, else [0, T_k].
    usable
        Per (i, j, k): whether the arc is left free (not fixed to 0).
    pairs, visits, arc_times
        Components several rows and terms share, made once by their first user
        (:mod:`taopdp.backends.pyomo_milp.terms`): the set of undirected pairs, the visit
        variables y_vk and the arc finishing times z_ijk.
    """

    m: Any
    data: ProblemData
    strong: bool
    labels: dict[str, str]
    lb_a: dict[tuple[int, str], float] = field(default_factory=dict)
    ub_a: dict[tuple[int, str], float] = field(default_factory=dict)
    usable: dict[tuple[int, int, str], bool] = field(default_factory=dict)
    pairs: Any = None
    visits: Any = None
    arc_times: Any = None
    time_cuts: set[str] = field(default_factory=set)

    @cached_property
    def uavs(self) -> dict[str, UAV]:
        return {b.uav.id: b.uav for b in self.data.uavs}

    @cached_property
    def arcs(self) -> list[tuple[int, int]]:
        return [(e.tail, e.head) for e in self.data.instance.network.edges]

    def out_arcs(self, v: int) -> list[tuple[int, int]]:
        net = self.data.instance.network
        return [(v, net.edges[p].head) for p in net.out_edges[v]]

    def in_arcs(self, v: int) -> list[tuple[int, int]]:
        net = self.data.instance.network
        return [(net.edges[p].tail, v) for p in net.in_edges[v]]

    def closed(self, k: str) -> bool:
        u = self.uavs[k]
        return u.start == u.end

    def head_time(self, j: int, k: str):
        """Arrival time at the head j of an arc: the sink copy's ``a_end[k]`` when j = s_k = e_k."""
        return self.m.a_end[k] if (self.closed(k) and j == self.uavs[k].start) else self.m.a[j, k]

    def ub_head(self, i: int, j: int, k: str) -> float:
        """Upper bound on the arrival time at the head of arc (i, j): T_k as written."""
        if not self.strong or (self.closed(k) and j == self.uavs[k].start):
            return self.uavs[k].budget
        return self.ub_a[j, k]

    def add(self, name: str, component) -> Any:
        """Add ``component`` as ``name`` (suffixed ``_2``, ``_3`` ... if two terms ask for one name)."""
        unique, n = name, 1
        while hasattr(self.m, unique):
            n += 1
            unique = f"{name}_{n}"
        setattr(self.m, unique, component)
        return component


def build_routing(mod: Model) -> None:
    """Sets, ``x``, ``a``, ``a_end``, ``stay``, eqs. 2–4 and 7, the budget row, routing cuts.

    The budget row is eq. 8 (Σ_(i,j) t_ijk x_ijk ≤ T_k) unless the declaration labels an
    ``arrival_budget`` row (OTOP-RV's eq. 22, a_(e_k) ≤ T_k), which is added after the routing
    rows, with the eq. 8 row as the strengthened cut ``s_budget``.
    """
    pyo = pyomo_env()
    m, data, strong, names = mod.m, mod.data, mod.strong, mod.labels
    net = data.instance.network
    uavs = mod.uavs
    arcs = mod.arcs

    m.K = pyo.Set(initialize=list(uavs), ordered=True, doc="UAVs")
    m.V = pyo.Set(initialize=list(net.node_ids), ordered=True, doc="vertices")
    m.E = pyo.Set(dimen=2, initialize=arcs, ordered=True, doc="directed edges (i, j)")
    closed = [k for k in uavs if mod.closed(k)]
    m.Kc = pyo.Set(initialize=closed, ordered=True, doc="UAVs with s_k == e_k (closed tour)")

    t = {(i, j, k): net.edges[p].length / uavs[k].speed for p, (i, j) in enumerate(arcs) for k in uavs}
    m.t = pyo.Param(m.E, m.K, initialize=t, within=pyo.NonNegativeReals, doc="t_ijk = length / speed (s)")

    # eq. 9: x binary; eq. 6: a >= 0
    m.x = pyo.Var(m.E, m.K, domain=pyo.Binary, doc="eq. 9: x_ijk = 1 iff UAV k flies edge (i, j)")
    m.a = pyo.Var(m.V, m.K, domain=pyo.NonNegativeReals, doc="eq. 6: arrival time of UAV k at vertex i")
    m.a_end = pyo.Var(m.Kc, domain=pyo.NonNegativeReals, doc="arrival time at the sink copy of s_k = e_k")
    m.stay = pyo.Var(m.Kc, domain=pyo.Binary, doc="UAV k (s_k = e_k) stays at s_k: route (s_k,)")

    _bounds(mod, t)
    big_m = {}
    for k, u in uavs.items():
        m_k = u.budget + max((t[i, j, k] for i, j in arcs), default=0.0)
        for i, j in arcs:
            if strong:
                lb_head = 0.0 if (u.start == u.end and j == u.start) else mod.lb_a[j, k]
                big_m[i, j, k] = max(0.0, mod.ub_a[i, k] + t[i, j, k] - lb_head)
            else:
                big_m[i, j, k] = m_k
    m.M = pyo.Param(m.E, m.K, initialize=big_m, doc="big-M of eq. 7 (and eqs. 11-12)")

    for (i, j, k), ok in mod.usable.items():
        if not ok:
            m.x[i, j, k].fix(0)
    if strong:
        for (v, k), lo in mod.lb_a.items():
            m.a[v, k].setlb(lo)
            m.a[v, k].setub(mod.ub_a[v, k])
        for k in closed:
            m.a_end[k].setub(uavs[k].budget)

    def stay_term(k):
        return [m.stay[k]] if k in closed else []

    def leave(m, k):
        s = uavs[k].start
        return sum_or_rule([m.x[s, j, k] for (_, j) in mod.out_arcs(s)] + stay_term(k), 1, "==")

    def enter(m, k):
        e = uavs[k].end
        return sum_or_rule([m.x[i, e, k] for (i, _) in mod.in_arcs(e)] + stay_term(k), 1, "==")

    setattr(m, names["leave"], pyo.Constraint(m.K, rule=leave, doc="eq. 2: UAV k leaves s_k once"))
    setattr(m, names["enter"], pyo.Constraint(m.K, rule=enter, doc="eq. 3: UAV k enters e_k once"))

    flow_idx = [(v, k) for k, u in uavs.items() for v in net.node_ids if v not in (u.start, u.end)]

    def flow(m, v, k):
        lhs = [m.x[i, v, k] for (i, _) in mod.in_arcs(v)]
        rhs = [m.x[v, j, k] for (_, j) in mod.out_arcs(v)]
        if not lhs and not rhs:
            return pyo.Constraint.Skip
        return sum(lhs) - sum(rhs) == 0

    setattr(m, names["flow"], pyo.Constraint(flow_idx, rule=flow,
                                             doc="eq. 4: flow conservation at l not in {s_k, e_k}"))

    def subtour(m, i, j, k):
        if strong and not mod.usable[i, j, k]:
            return pyo.Constraint.Skip
        return m.a[i, k] + m.t[i, j, k] - mod.head_time(j, k) <= m.M[i, j, k] * (1 - m.x[i, j, k])

    setattr(m, names["subtour"], pyo.Constraint(m.E, m.K, rule=subtour,
                                                doc="eq. 7: a_ik + t_ijk - a_jk <= M (1 - x_ijk) (MTZ)"))
    arrival_budget = "arrival_budget" in names
    if not arrival_budget:
        setattr(m, names["budget"], _travel_budget(mod, "eq. 8: sum_ij t_ijk x_ijk <= T_k"))
    # MTZ cannot forbid a cycle of zero-length arcs; kill the 2-cycles (a UAV never flies i -> j -> i
    # except out and back from the start of a closed tour). Longer zero-length cycles: module doc.
    zero = [(i, j, k) for (i, j, k), tt in t.items() if tt == 0 and i < j and net.edge_index(j, i) is not None
            and t[j, i, k] == 0 and not (mod.closed(k) and uavs[k].start in (i, j))]
    if zero:
        m.zero_length_2cycle = pyo.Constraint(
            zero, rule=lambda m, i, j, k: m.x[i, j, k] + m.x[j, i, k] <= 1,
            doc="a zero-length edge pair is not flown both ways by one UAV (MTZ cannot see it)")
    if strong:
        indeg_idx = [(v, k) for k, u in uavs.items() for v in net.node_ids
                     if mod.in_arcs(v) and not (u.start != u.end and v == u.start)]
        m.s_indegree = pyo.Constraint(
            indeg_idx, rule=lambda m, v, k: sum(m.x[i, v, k] for (i, _) in mod.in_arcs(v)) <= 1,
            doc="strengthened: each vertex entered at most once per UAV")
    if arrival_budget:
        setattr(m, names["arrival_budget"], pyo.Constraint(
            m.K, rule=lambda m, k: mod.head_time(uavs[k].end, k) <= uavs[k].budget,
            doc="eq. 22: arrival time at e_k <= T_k"))
        if strong:
            # a_(e_k) <= T_k is hardly transmitted to the LP by the big-M rows; the travel-time
            # knapsack row (as eq. 8) is valid: it is the route's flight time
            m.s_budget = _travel_budget(mod, "strengthened: sum_ij t_ijk x_ijk <= T_k")


def _travel_budget(mod: Model, doc: str):
    pyo = pyomo_env()
    uavs, arcs = mod.uavs, mod.arcs
    return pyo.Constraint(mod.m.K, doc=doc, rule=lambda m, k: sum(
        m.x[i, j, k] * m.t[i, j, k] for i, j in arcs) <= uavs[k].budget)


def _bounds(mod: Model, t: dict) -> None:
    """Arrival-time bounds and free arcs per UAV, from the problem data's shortest times."""
    inf = math.inf
    for b in mod.data.uavs:
        u, k = b.uav, b.uav.id
        for v in mod.data.instance.network.node_ids:
            lo, hi = b.from_start.get(v, inf), u.budget - b.to_end.get(v, inf)
            if mod.strong and lo <= hi:
                mod.lb_a[v, k], mod.ub_a[v, k] = lo, hi
            else:
                mod.lb_a[v, k], mod.ub_a[v, k] = 0.0, u.budget
        if mod.strong:
            mod.lb_a[u.start, k] = mod.ub_a[u.start, k] = 0.0
        usable = set(b.usable)
        for p, (i, j) in enumerate(mod.arcs):
            fixed = u.start != u.end and (j == u.start or i == u.end)
            if mod.strong:
                fixed = fixed or p not in usable
            mod.usable[i, j, k] = not fixed


def add_time_flow(mod: Model, z: pyo.Var, *, upper: bool = False) -> None:
    """Strengthened-variant cuts on arc finishing times ``z[i, j, k]`` (arrival at j via (i, j)).

    ``s_z_min``: z_ijk ≥ (lb_i + t_ijk) x_ijk; ``s_time_flow``: at every vertex l other than e_k,
    Σ_j z_ljk − Σ_i z_ilk ≥ Σ_j t_ljk x_ljk (times grow by the travel time along the route; the
    plan's own times satisfy it with equality, so no plan is cut off; it also forbids subtours);
    with ``upper``: ``s_z_max``: z_ijk ≤ ub_j x_ijk (arrival at j leaves time to reach e_k).
    """
    pyo = pyomo_env()
    m = mod.m
    uavs = mod.uavs
    m.s_z_min = pyo.Constraint(
        m.E, m.K, doc="strengthened: z_ijk >= (lb_i + t_ijk) x_ijk",
        rule=lambda m, i, j, k: z[i, j, k] >= (mod.lb_a[i, k] + m.t[i, j, k]) * m.x[i, j, k])
    if upper:
        m.s_z_max = pyo.Constraint(
            m.E, m.K, doc="strengthened: z_ijk <= ub_j x_ijk",
            rule=lambda m, i, j, k: z[i, j, k] <= mod.ub_head(i, j, k) * m.x[i, j, k])
    idx = [(v, k) for k, u in uavs.items() for v in m.V if v != u.end or u.start == u.end]

    def time_flow(m, v, k):
        out = mod.out_arcs(v)
        if not out:
            return pyo.Constraint.Skip
        z_in = [z[i, v, k] for (i, _) in mod.in_arcs(v)] if v != uavs[k].start else []
        return (sum(z[v, j, k] for (_, j) in out) - sum(z_in)
                >= sum(m.t[v, j, k] * m.x[v, j, k] for (_, j) in out))

    m.s_time_flow = pyo.Constraint(idx, rule=time_flow, doc="strengthened: finishing times grow along the route")


def plan_from_x(data: ProblemData, m: pyo.ConcreteModel) -> Plan:
    """Follow the arcs with ``x > 0.5`` from each s_k to e_k (never the ``a``/``z`` values)."""
    net = data.instance.network
    routes = []
    for b in data.uavs:
        u, k = b.uav, b.uav.id
        if u.start == u.end and (m.stay[k].value or 0) > 0.5:
            routes.append(Route(k, (u.start,)))
            continue
        vs = [u.start]
        cur = u.start
        for _ in range(len(net.node_ids) + 1):
            best, best_val = None, 0.5
            for p in net.out_edges[cur]:
                j = net.edges[p].head
                val = m.x[cur, j, k].value or 0.0
                if val > best_val:
                    best, best_val = j, val
            if best is None:
                raise RuntimeError(f"UAV {k!r}: solution has no arc leaving vertex {cur} (route {vs})")
            vs.append(best)
            cur = best
            if cur == u.end:
                break
        else:
            raise RuntimeError(f"UAV {k!r}: route from the solution does not reach {u.end} ({vs})")
        routes.append(Route(k, tuple(vs)))
    return Plan(tuple(routes))
