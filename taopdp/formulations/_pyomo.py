"""Routing core shared by the reference MILPs (P1 eqs. 2–9, OTOP-RV eqs. 17–24, node-based TOP).

Every model indexes its arc variables ``x[i, j, k]`` by the network's directed edges ``(i, j)``
and the UAV ids ``k`` (eq. 9), and arrival times ``a[i, k] >= 0`` by vertex and UAV (eq. 6).

Conventions shared by all reference models (documented once here, referenced in each docstring):

* **Travel times** ``t[i, j, k] = length_ij / speed_k`` (seconds).
* **Arc fixing.** For a UAV with ``s_k != e_k`` the arcs entering ``s_k`` and leaving ``e_k`` are
  fixed to 0: with MTZ (eq. 7) no feasible plan uses them, so this is safe (DESIGN §4).
* **Closed tours** (``s_k == e_k``). The paper's MTZ rows (eq. 7) forbid returning to ``s_k``,
  because ``a`` would have to increase around the tour. The end is therefore modelled as a
  separate *sink copy* of ``s_k``: arcs ``(i, s_k)`` of that UAV lead into the copy, whose arrival
  time is ``a_end[k]`` instead of ``a[s_k, k]``. Such a UAV may also stay at ``s_k`` (the route
  ``(s_k,)`` that ``Formulation.violations`` accepts only when ``s_k == e_k``): a binary
  ``stay[k]`` enters eqs. 2–3 as ``Σ_i x[s_k, i, k] + stay[k] = 1``.
* **Big-M, as written.** ``M_k = T_k + max_(i,j) t[i, j, k]`` for every row of UAV ``k``
  (eqs. 7, 11, 12). It is valid because a plan's arrival times lie in ``[0, T_k]`` and vertices off
  the route can take ``a = 0``. The LP relaxation is weak (DESIGN §4).
* **Strengthened variant** (``variant="strengthened"``), same optimum, stronger LP:
  shortest-path times ``lb_i = sp(s_k, i)`` and ``sp(i, e_k)`` give bounds
  ``lb_i <= a[i, k] <= ub_i = T_k - sp(i, e_k)`` with ``a[s_k, k] = 0``; arcs that cannot lie on any
  route within the budget (``lb_i + t_ij + sp(j, e_k) > T_k``) are fixed to 0; per-arc big-M
  ``M_ijk = ub_i + t_ij - lb_j``; and each vertex is entered at most once per UAV
  (``s_indegree``). Formulation-specific cuts are listed in each model's docstring.

MTZ cannot forbid a cycle of zero-length edges. Two-edge cycles on a zero-length pair are cut
explicitly (``zero_length_2cycle``); a detached cycle of three or more zero-length edges would still
be possible (it is ignored when the plan is read, and the re-evaluated objective would then differ
from the solver's). Road networks and the Chao/Tsiligirides benchmarks have no such cycles.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from taopdp.plan import Plan, Route

if TYPE_CHECKING:
    import pyomo.environ as pyo

    from taopdp.instance import Instance

VARIANTS = ("as-written", "strengthened")


def pyomo_env():
    """Import Pyomo lazily (it is slow to import and only MILP backends need it)."""
    import pyomo.environ as pyo

    return pyo


def check_variant(variant: str) -> None:
    if variant not in VARIANTS:
        raise ValueError(f"model variant must be one of {', '.join(VARIANTS)}, got {variant!r}")


@dataclass(frozen=True)
class RowNames:
    """Names of the routing constraint blocks, so each model can use its own paper numbering."""

    leave: str = "eq2_leave_start"
    enter: str = "eq3_enter_end"
    flow: str = "eq4_flow"
    subtour: str = "eq7_subtour"


def _dijkstra(n_ids, adj: dict[int, list[tuple[int, float]]], src: int) -> dict[int, float]:
    dist = {v: math.inf for v in n_ids}
    dist[src] = 0.0
    heap = [(0.0, src)]
    while heap:
        d, v = heapq.heappop(heap)
        if d > dist[v]:
            continue
        for w, t in adj[v]:
            nd = d + t
            if nd < dist[w]:
                dist[w] = nd
                heapq.heappush(heap, (nd, w))
    return dist


def sum_or_rule(terms: list, rhs: float, sense: str):
    """``Σ terms (sense) rhs``, or ``Constraint.Skip``/``Constraint.Infeasible`` for an empty sum."""
    pyo = pyomo_env()
    if not terms:
        ok = {"==": rhs == 0, "<=": rhs >= 0, ">=": rhs <= 0}[sense]
        return pyo.Constraint.Skip if ok else pyo.Constraint.Infeasible
    lhs = sum(terms)
    return {"==": lhs == rhs, "<=": lhs <= rhs, ">=": lhs >= rhs}[sense]


def build_routing(m: pyo.ConcreteModel, instance: Instance, variant: str, names: RowNames = RowNames(),
                  *, budget_rows: bool = True) -> None:
    """Add sets, ``x``, ``a``, ``a_end``, ``stay``, eqs. 2–4, 7 (and eq. 8 if ``budget_rows``).

    Also stores on ``m``: ``t`` (travel times, Param), ``M`` (big-M per arc and UAV, Param), and
    ``lb_a``/``ub_a`` (Python dicts of arrival-time bounds used by the strengthened cuts).
    """
    pyo = pyomo_env()
    check_variant(variant)
    strong = variant == "strengthened"
    net = instance.network
    uavs = {u.id: u for u in instance.uavs}
    arcs = [(e.tail, e.head) for e in net.edges]

    m.K = pyo.Set(initialize=[u.id for u in instance.uavs], ordered=True, doc="UAVs")
    m.V = pyo.Set(initialize=list(net.node_ids), ordered=True, doc="vertices")
    m.E = pyo.Set(dimen=2, initialize=arcs, ordered=True, doc="directed edges (i, j)")
    closed = [u.id for u in instance.uavs if u.start == u.end]
    m.Kc = pyo.Set(initialize=closed, ordered=True, doc="UAVs with s_k == e_k (closed tour)")

    t = {(i, j, k): net.edges[p].length / uavs[k].speed for p, (i, j) in enumerate(arcs) for k in uavs}
    m.t = pyo.Param(m.E, m.K, initialize=t, within=pyo.NonNegativeReals, doc="t_ijk = length / speed (s)")

    # eq. 9: x binary; eq. 6: a >= 0
    m.x = pyo.Var(m.E, m.K, domain=pyo.Binary, doc="eq. 9: x_ijk = 1 iff UAV k flies edge (i, j)")
    m.a = pyo.Var(m.V, m.K, domain=pyo.NonNegativeReals, doc="eq. 6: arrival time of UAV k at vertex i")
    m.a_end = pyo.Var(m.Kc, domain=pyo.NonNegativeReals, doc="arrival time at the sink copy of s_k = e_k")
    m.stay = pyo.Var(m.Kc, domain=pyo.Binary, doc="UAV k (s_k = e_k) stays at s_k: route (s_k,)")

    out = {v: [arcs[p] for p in net.out_edges[v]] for v in net.node_ids}
    inc = {v: [arcs[p] for p in net.in_edges[v]] for v in net.node_ids}

    # arrival-time bounds and arc elimination (strengthened only)
    lb_a: dict[tuple[int, str], float] = {}
    ub_a: dict[tuple[int, str], float] = {}
    usable: dict[tuple[int, int, str], bool] = {}
    for k, u in uavs.items():
        fwd: dict[int, list[tuple[int, float]]] = {v: [] for v in net.node_ids}
        bwd: dict[int, list[tuple[int, float]]] = {v: [] for v in net.node_ids}
        for i, j in arcs:
            fwd[i].append((j, t[i, j, k]))
            bwd[j].append((i, t[i, j, k]))
        sp_s = _dijkstra(net.node_ids, fwd, u.start)
        sp_e = _dijkstra(net.node_ids, bwd, u.end)
        for v in net.node_ids:
            lo, hi = sp_s[v], u.budget - sp_e[v]
            if strong and lo <= hi:
                lb_a[v, k], ub_a[v, k] = lo, hi
            else:
                lb_a[v, k], ub_a[v, k] = 0.0, u.budget
        if strong:
            lb_a[u.start, k] = ub_a[u.start, k] = 0.0
        for i, j in arcs:
            fixed = u.start != u.end and (j == u.start or i == u.end)
            if strong and not fixed:
                head_rest = 0.0 if j == u.end else sp_e[j]
                fixed = sp_s[i] + t[i, j, k] + head_rest > u.budget * (1 + 1e-9)
            usable[i, j, k] = not fixed

    # big-M per arc: as written M_k = T_k + max t; strengthened M_ijk = ub_i + t_ij - lb_j
    big_m = {}
    for k, u in uavs.items():
        m_k = u.budget + max((t[i, j, k] for i, j in arcs), default=0.0)
        for i, j in arcs:
            if strong:
                lb_head = 0.0 if (u.start == u.end and j == u.start) else lb_a[j, k]
                big_m[i, j, k] = max(0.0, ub_a[i, k] + t[i, j, k] - lb_head)
            else:
                big_m[i, j, k] = m_k
    m.M = pyo.Param(m.E, m.K, initialize=big_m, doc="big-M of eq. 7 (and eqs. 11-12)")

    for (i, j, k), ok in usable.items():
        if not ok:
            m.x[i, j, k].fix(0)
    if strong:
        for (v, k), lo in lb_a.items():
            m.a[v, k].setlb(lo)
            m.a[v, k].setub(ub_a[v, k])
        for k in closed:
            m.a_end[k].setub(uavs[k].budget)
    m.lb_a, m.ub_a, m.usable = lb_a, ub_a, usable

    def stay_term(k):
        return [m.stay[k]] if k in closed else []

    def leave(m, k):
        s = uavs[k].start
        return sum_or_rule([m.x[s, j, k] for (_, j) in out[s]] + stay_term(k), 1, "==")

    def enter(m, k):
        e = uavs[k].end
        return sum_or_rule([m.x[i, e, k] for (i, _) in inc[e]] + stay_term(k), 1, "==")

    setattr(m, names.leave, pyo.Constraint(m.K, rule=leave, doc="eq. 2: UAV k leaves s_k once"))
    setattr(m, names.enter, pyo.Constraint(m.K, rule=enter, doc="eq. 3: UAV k enters e_k once"))

    flow_idx = [(v, k) for k, u in uavs.items() for v in net.node_ids if v not in (u.start, u.end)]

    def flow(m, v, k):
        lhs = [m.x[i, v, k] for (i, _) in inc[v]]
        rhs = [m.x[v, j, k] for (_, j) in out[v]]
        if not lhs and not rhs:
            return pyo.Constraint.Skip
        return sum(lhs) - sum(rhs) == 0

    setattr(m, names.flow, pyo.Constraint(flow_idx, rule=flow,
                                          doc="eq. 4: flow conservation at l not in {s_k, e_k}"))

    def head_time(j, k):
        u = uavs[k]
        return m.a_end[k] if (u.start == u.end and j == u.start) else m.a[j, k]

    m.head_time = head_time

    def ub_head(i, j, k):
        """Upper bound on the arrival time at the head of arc (i, j): T_k as written."""
        u = uavs[k]
        if not strong or (u.start == u.end and j == u.start):
            return u.budget
        return ub_a[j, k]

    m.ub_head = ub_head

    def subtour(m, i, j, k):
        if strong and not usable[i, j, k]:
            return pyo.Constraint.Skip
        return m.a[i, k] + m.t[i, j, k] - head_time(j, k) <= m.M[i, j, k] * (1 - m.x[i, j, k])

    setattr(m, names.subtour, pyo.Constraint(m.E, m.K, rule=subtour,
                                             doc="eq. 7: a_ik + t_ijk - a_jk <= M (1 - x_ijk) (MTZ)"))
    if budget_rows:
        m.eq8_budget = pyo.Constraint(
            m.K, rule=lambda m, k: sum(m.x[i, j, k] * m.t[i, j, k] for i, j in arcs) <= uavs[k].budget,
            doc="eq. 8: sum_ij t_ijk x_ijk <= T_k")
    # MTZ cannot forbid a cycle of zero-length arcs; kill the 2-cycles (a UAV never flies i -> j -> i
    # except out and back from the start of a closed tour). Longer zero-length cycles: see module doc.
    zero = [(i, j, k) for (i, j, k), tt in t.items() if tt == 0 and i < j and net.edge_index(j, i) is not None
            and t[j, i, k] == 0 and not (uavs[k].start == uavs[k].end and uavs[k].start in (i, j))]
    if zero:
        m.zero_length_2cycle = pyo.Constraint(
            zero, rule=lambda m, i, j, k: m.x[i, j, k] + m.x[j, i, k] <= 1,
            doc="a zero-length edge pair is not flown both ways by one UAV (MTZ cannot see it)")
    if strong:
        indeg_idx = [(v, k) for k, u in uavs.items() for v in net.node_ids
                     if inc[v] and not (u.start != u.end and v == u.start)]
        m.s_indegree = pyo.Constraint(
            indeg_idx, rule=lambda m, v, k: sum(m.x[i, v, k] for (i, _) in inc[v]) <= 1,
            doc="strengthened: each vertex entered at most once per UAV")


def add_time_flow(m: pyo.ConcreteModel, instance: Instance, z: pyo.Var, *, upper: bool = False) -> None:
    """Strengthened-variant cuts on arc finishing times ``z[i, j, k]`` (arrival at j via (i, j)).

    ``s_z_min``: z_ijk >= (lb_i + t_ijk) x_ijk; ``s_time_flow``: at every vertex l other than e_k,
    Σ_j z_ljk − Σ_i z_ilk >= Σ_j t_ljk x_ljk (times grow by the travel time along the route; the
    plan's own times satisfy it with equality, so no plan is cut off; it also forbids subtours);
    with ``upper``: ``s_z_max``: z_ijk <= ub_j x_ijk (arrival at j leaves time to reach e_k).
    """
    pyo = pyomo_env()
    net = instance.network
    uavs = {u.id: u for u in instance.uavs}
    arcs = list(m.E)
    out = {v: [arcs[p] for p in net.out_edges[v]] for v in net.node_ids}
    inc = {v: [arcs[p] for p in net.in_edges[v]] for v in net.node_ids}
    m.s_z_min = pyo.Constraint(
        m.E, m.K, doc="strengthened: z_ijk >= (lb_i + t_ijk) x_ijk",
        rule=lambda m, i, j, k: z[i, j, k] >= (m.lb_a[i, k] + m.t[i, j, k]) * m.x[i, j, k])
    if upper:
        m.s_z_max = pyo.Constraint(
            m.E, m.K, doc="strengthened: z_ijk <= ub_j x_ijk",
            rule=lambda m, i, j, k: z[i, j, k] <= m.ub_head(i, j, k) * m.x[i, j, k])
    idx = [(v, k) for k, u in uavs.items() for v in net.node_ids if v != u.end or u.start == u.end]

    def time_flow(m, v, k):
        if not out[v]:
            return pyo.Constraint.Skip
        z_in = [z[i, v, k] for (i, _) in inc[v]] if v != uavs[k].start else []
        return (sum(z[v, j, k] for (_, j) in out[v]) - sum(z_in)
                >= sum(m.t[v, j, k] * m.x[v, j, k] for (_, j) in out[v]))

    m.s_time_flow = pyo.Constraint(idx, rule=time_flow,
                                   doc="strengthened: finishing times grow along the route")


def pair_edges(instance: Instance) -> list[int]:
    """One representative edge position per undirected pair (``pair_id[p] == p``)."""
    return [p for p, q in enumerate(instance.network.pair_id) if p == q]


def plan_from_x(instance: Instance, m: pyo.ConcreteModel) -> Plan:
    """Follow the arcs with ``x > 0.5`` from each ``s_k`` to ``e_k`` (never the ``a``/``z`` values)."""
    net = instance.network
    routes = []
    for u in instance.uavs:
        k = u.id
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
