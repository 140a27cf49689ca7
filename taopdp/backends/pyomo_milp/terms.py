"""Sharing rows and one compiler per objective term (:mod:`taopdp.formulations.terms`).

Each term compiler adds its variables and rows to a :class:`~taopdp.backends.pyomo_milp.routing.Model`
and returns its objective expression; the objective is the sum of the terms' expressions. Rows
of the paper carry the declaration's labels (the role in brackets); the others have fixed names.

Sharing (``declaration.sharing``):

* pair once — [pair_once] Σ_k (x_ijk + x_jik) ≤ 1, one row per undirected pair (P1 eq. 5).
* vertex once — [visit_once] Σ_k y_vk ≤ 1 for every vertex v that is no UAV's start or end, with
  the visit variables y_vk = Σ_i x_ivk ([visit_def]; y ∈ [0, 1], integral through x).

Terms:

* :class:`PairProfit` — Σ_(i,j)∈E Σ_k (w_ij + w_ji) x_ijk, minus with decay Σ (d_ij + d_ji) z_ijk
  with the finishing times z ≥ 0 (eq. 10): [z_lower] z_ijk ≥ a_ik + t_ijk − M (1 − x_ijk)
  (eq. 11), [z_upper] z_ijk ≤ M x_ijk (eq. 12). As written M is the routing big-M; strengthened,
  eq. 11 uses M = ub_i + t_ijk, eq. 12 min(ub_i + t_ijk, ub_j), plus the time-flow cuts
  (:func:`~taopdp.backends.pyomo_milp.routing.add_time_flow`).
* :class:`RepeatedPairProfit` — Σ_pairs (w_ij + w_ji) q_ij^β with [q_def] q_ij = 0.5 Σ_k (x_ijk +
  x_jik) (OTOP-RV eqs. 16, 20), linearised exactly: 2 q_ij is an integer in 0 .. N_ij
  (:func:`pair_capacity`). As written a one-hot ``y[p, n]`` (``q_onehot``: Σ_n y = 1,
  ``q_select``: q = Σ_n (n/2) y) and the value Σ_n (n/2)^β y[p, n]; strengthened, continuous
  increments ``u[p, n] ∈ [0, 1]`` (``q_increments``: q = 0.5 Σ_n u) worth (n/2)^β − ((n−1)/2)^β
  each: they decrease (β ≤ 1, w ≥ 0), so the maximiser fills them in order and the value is
  exactly W q^β at integer 2q.
* :class:`VertexPrize` — the depots' prizes as a constant plus, for every other vertex v, p_v per
  collecting UAV: the visit y_vk under vertex once; otherwise binaries ``credit[v, k]`` ≤ y_vk
  with Σ_k credit_vk ≥ y_vk' for every k' and Σ_k credit_vk ≤ 1 (exactly one visitor collects a
  visited vertex). With decay the value is p_v credit_vk − (p_v / c) g_vk with the arrival
  g_vk ≥ 0: ``g_upper`` g_vk ≤ M credit_vk, ``g_lower`` g_vk ≥ a_vk − M (1 − credit_vk); the
  maximiser credits the visitor of highest value p_v − (p_v / c) a_vk, the earliest (p ≥ 0), and
  pushes g down to the route's own arrival time. M is the routing big-M as written, ub_v
  strengthened. The strengthened variant adds arc arrival times ``s_z`` with the time-flow cuts
  (``s_z_min``, ``s_z_max``, ``s_time_flow``), ``s_no_2cycle`` (x_ijk + x_jik ≤ y_vk for a
  non-depot end v), ``s_symmetry`` (identical UAVs ordered by collected prize) and with decay
  ``g_arcs`` (g_vk ≥ Σ_i z_ivk − M (1 − credit_vk), the arrival through the arc times).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from taopdp.backends.pyomo_milp.routing import Model, add_time_flow, pyomo_env
from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, VertexPrize

if TYPE_CHECKING:
    from collections.abc import Callable

    from taopdp.backends.problem import ProblemData
    from taopdp.formulations.terms import Term


# -- shared components ---------------------------------------------------------------------------

def pairs(mod: Model):
    """The set ``P`` of undirected pairs, one representative arc (i, j) each (made once)."""
    if mod.pairs is None:
        pyo = pyomo_env()
        net = mod.data.instance.network
        reps = [(net.edges[p].tail, net.edges[p].head) for p in mod.data.pair_rep]
        mod.pairs = mod.m.P = pyo.Set(dimen=2, initialize=reps, ordered=True, doc="undirected edge pairs")
    return mod.pairs


def pair_traversals(mod: Model, i: int, j: int) -> list:
    """x_ijk + x_jik over the UAVs (x_jik only when (j, i) is an edge)."""
    m = mod.m
    terms = [m.x[i, j, k] for k in m.K]
    if mod.data.instance.network.edge_index(j, i) is not None:
        terms += [m.x[j, i, k] for k in m.K]
    return terms


def visits(mod: Model):
    """Visit variables y_vk of the non-depot vertices and their definition (made once)."""
    if mod.visits is None:
        pyo = pyomo_env()
        m = mod.m
        depots = mod.data.depots
        m.VF = pyo.Set(initialize=[v for v in m.V if v not in depots], ordered=True,
                       doc="vertices that are no UAV's start or end")
        mod.visits = m.y = pyo.Var(m.VF, m.K, bounds=(0, 1),
                                   doc="y_vk = 1 iff UAV k visits v (integral through x)")
        setattr(m, mod.labels["visit_def"], pyo.Constraint(
            m.VF, m.K, rule=lambda m, v, k: m.y[v, k] == sum(m.x[i, v, k] for (i, _) in mod.in_arcs(v)),
            doc="y_vk = number of arcs of UAV k entering v"))
    return mod.visits


def arc_times(mod: Model, name: str, doc: str):
    """Arc finishing times z_ijk ≥ 0 (arrival at j via (i, j)), made once under the first name asked."""
    if mod.arc_times is None:
        pyo = pyomo_env()
        mod.arc_times = mod.add(name, pyo.Var(mod.m.E, mod.m.K, domain=pyo.NonNegativeReals, doc=doc))
    return mod.arc_times


def time_cuts(mod: Model, *, upper: bool) -> None:
    """The time-flow cuts on the arc times, once per model (``s_z_max`` too if ``upper``)."""
    pyo = pyomo_env()
    z = mod.arc_times
    if not mod.time_cuts:
        add_time_flow(mod, z, upper=upper)
        mod.time_cuts = {"lower", "upper"} if upper else {"lower"}
    elif upper and "upper" not in mod.time_cuts:
        mod.m.s_z_max = pyo.Constraint(
            mod.m.E, mod.m.K, doc="strengthened: z_ijk <= ub_j x_ijk",
            rule=lambda m, i, j, k: z[i, j, k] <= mod.ub_head(i, j, k) * m.x[i, j, k])
        mod.time_cuts.add("upper")


# -- sharing ---------------------------------------------------------------------------------------

def add_sharing(mod: Model) -> None:
    """The rows of ``declaration.sharing``: pair once (eq. 5) and vertex once."""
    pyo = pyomo_env()
    m, sharing = mod.m, mod.data.declaration.sharing
    if sharing.pair_once:
        setattr(m, mod.labels["pair_once"], pyo.Constraint(
            pairs(mod), rule=lambda m, i, j: sum(pair_traversals(mod, i, j)) <= 1,
            doc="eq. 5: each pair {i, j} at most once"))
    if sharing.vertex_once:
        y = visits(mod)
        setattr(m, mod.labels["visit_once"], pyo.Constraint(
            m.VF, rule=lambda m, v: sum(y[v, k] for k in m.K) <= 1,
            doc="each vertex other than a start/end visited at most once"))


# -- terms -----------------------------------------------------------------------------------------

def pair_profit(mod: Model, term: PairProfit):
    """Σ (w_ij + w_ji) x_ijk [− Σ (d_ij + d_ji) z_ijk with eqs. 10–12] (P1 eq. 1)."""
    pyo = pyomo_env()
    m, inst = mod.m, mod.data.instance
    arcs = mod.arcs
    pos = {arc: p for p, arc in enumerate(arcs)}
    w, d = inst.pair_weights, inst.pair_decays
    profit = sum(w[pos[i, j]] * m.x[i, j, k] for i, j in arcs for k in m.K)
    if not term.decay:
        return profit
    z = arc_times(mod, "z", "eq. 10: z_ijk >= 0, time UAV k finishes edge (i, j)")
    strong = mod.strong
    mz = {(i, j, k): (mod.ub_a[i, k] + m.t[i, j, k] if strong else m.M[i, j, k])
          for i, j in arcs for k in m.K}     # eq. 11 needs M >= a_i + t for every a_i <= ub_i

    def z_lower(m, i, j, k):
        if strong and not mod.usable[i, j, k]:
            return pyo.Constraint.Skip
        return z[i, j, k] >= m.a[i, k] + m.t[i, j, k] - mz[i, j, k] * (1 - m.x[i, j, k])

    mod.add(mod.labels["z_lower"], pyo.Constraint(m.E, m.K, rule=z_lower,
                                                  doc="eq. 11: z_ijk >= a_ik + t_ijk - M (1 - x_ijk)"))
    mod.add(mod.labels["z_upper"], pyo.Constraint(
        m.E, m.K, doc="eq. 12: z_ijk <= M x_ijk",
        rule=lambda m, i, j, k: z[i, j, k] <= min(mz[i, j, k], mod.ub_head(i, j, k)) * m.x[i, j, k]))
    if strong:
        time_cuts(mod, upper=False)
    decay = sum(d[pos[i, j]] * z[i, j, k] for i, j in arcs for k in m.K)
    return profit - decay


def pair_capacity(data: ProblemData, edge: int) -> int:
    """Most traversals of the pair of ``edge`` over all UAVs (2 q_ij takes 0 .. this).

    A route is a simple path, so a UAV flies a pair at most once, except a closed tour
    (s_k = e_k) that goes out and back on an edge at s_k.
    """
    net = data.instance.network
    e, r = net.edges[edge], net.reverse[edge]
    return sum(2 if (b.closed and b.uav.start in (e.tail, e.head) and r is not None) else 1 for b in data.uavs)


def repeated_pair_profit(mod: Model, term: RepeatedPairProfit):
    """Σ_pairs (w_ij + w_ji) q_ij^β with eq. 20, linearised exactly (module docstring)."""
    pyo = pyomo_env()
    data = mod.data
    net = data.instance.network
    P = pairs(mod)
    q = mod.add("q", pyo.Var(P, domain=pyo.NonNegativeReals, doc="q_ij: visits of the pair / 2 (eq. 20)"))
    mod.add(mod.labels["q_def"], pyo.Constraint(
        P, rule=lambda m, i, j: q[i, j] == 0.5 * sum(pair_traversals(mod, i, j)),
        doc="eq. 20: q_ij = 0.5 sum_k (x_ijk + x_jik)"))
    reps = {(net.edges[p].tail, net.edges[p].head): p for p in data.pair_rep}
    cap = {arc: pair_capacity(data, p) for arc, p in reps.items()}
    value = {arc: data.pair_weights[p] for arc, p in reps.items()}
    b = term.beta
    if mod.strong:
        idx = [(i, j, n) for (i, j) in P for n in range(1, cap[i, j] + 1)]
        u = mod.add("u", pyo.Var(idx, bounds=(0, 1), doc="increment n of 2 q_ij (concave, continuous)"))
        mod.add("q_increments", pyo.Constraint(
            P, doc="q_ij = 0.5 sum_n u_ijn",
            rule=lambda m, i, j: q[i, j] == 0.5 * sum(u[i, j, n] for n in range(1, cap[i, j] + 1))))
        return sum(value[i, j] * ((n / 2) ** b - ((n - 1) / 2) ** b) * u[i, j, n] for (i, j, n) in idx)
    idx = [(i, j, n) for (i, j) in P for n in range(cap[i, j] + 1)]
    y = mod.add("y", pyo.Var(idx, domain=pyo.Binary, doc="y_ijn = 1 iff 2 q_ij = n"))
    mod.add("q_onehot", pyo.Constraint(
        P, rule=lambda m, i, j: sum(y[i, j, n] for n in range(cap[i, j] + 1)) == 1,
        doc="exactly one value of q_ij is selected"))
    mod.add("q_select", pyo.Constraint(
        P, doc="q_ij = sum_n (n/2) y_ijn",
        rule=lambda m, i, j: q[i, j] == sum(n / 2 * y[i, j, n] for n in range(cap[i, j] + 1))))
    return sum(value[i, j] * (n / 2) ** b * y[i, j, n] for (i, j, n) in idx if n > 0)


def vertex_prize(mod: Model, term: VertexPrize):
    """Depot prizes (constant) + Σ_v Σ_k p_v credit_vk [− (p_v / c) g_vk] (module docstring)."""
    pyo = pyomo_env()
    m, data = mod.m, mod.data
    inst = data.instance
    prizes = inst.prizes
    y = visits(mod)
    credit = y if data.declaration.sharing.vertex_once else _credit(mod, y)
    if mod.strong:
        z = arc_times(mod, "s_z", "arrival time at j via arc (i, j)")
        time_cuts(mod, upper=True)
        uavs = mod.uavs
        two = [(i, j, k, i if i in m.VF else j) for (i, j) in mod.arcs for k in m.K
               if i < j and (j, i) in m.E and (i in m.VF or j in m.VF)
               and not (mod.closed(k) and uavs[k].start in (i, j))]
        mod.add("s_no_2cycle", pyo.Constraint(
            two, rule=lambda m, i, j, k, v: m.x[i, j, k] + m.x[j, i, k] <= y[v, k],
            doc="strengthened: no 2-cycle i -> j -> i (except out and back from a closed tour's start)"))
        # identical UAVs (same start, end, speed, budget) are interchangeable: order them by prize
        ident = [(a.id, b.id) for a, b in zip(inst.uavs, inst.uavs[1:], strict=False)
                 if (a.start, a.end, a.speed, a.budget) == (b.start, b.end, b.speed, b.budget)]
        mod.add("s_symmetry", pyo.Constraint(
            ident, rule=lambda m, a, b: sum(prizes.get(v, 0.0) * (y[v, a] - y[v, b]) for v in m.VF) >= 0,
            doc="strengthened: identical UAVs ordered by collected prize"))
    const = sum(prizes.get(v, 0.0) for v in data.depots)
    value = const + sum(prizes.get(v, 0.0) * credit[v, k] for v in m.VF for k in m.K)
    if not term.decay:
        return value
    edges = inst.network.edges
    big = {(v, k): (mod.ub_a[v, k] if mod.strong else u.budget + max((e.length / u.speed for e in edges), default=0.0))
           for k, u in mod.uavs.items() for v in m.VF}
    g = mod.add("g", pyo.Var(m.VF, m.K, domain=pyo.NonNegativeReals,
                             doc="arrival time of UAV k at v if it collects v's prize, else 0"))
    mod.add("g_upper", pyo.Constraint(m.VF, m.K, doc="g_vk <= M credit_vk",
                                      rule=lambda m, v, k: g[v, k] <= big[v, k] * credit[v, k]))
    mod.add("g_lower", pyo.Constraint(
        m.VF, m.K, doc="g_vk >= a_vk - M (1 - credit_vk)",
        rule=lambda m, v, k: g[v, k] >= m.a[v, k] - big[v, k] * (1 - credit[v, k])))
    if mod.strong:
        mod.add("g_arcs", pyo.Constraint(
            m.VF, m.K, doc="strengthened: g_vk >= sum_i z_ivk - M (1 - credit_vk)",
            rule=lambda m, v, k: g[v, k] >= sum(z[i, v, k] for (i, _) in mod.in_arcs(v))
            - big[v, k] * (1 - credit[v, k])))
    return value - sum(prizes.get(v, 0.0) / inst.decay * g[v, k] for v in m.VF for k in m.K)


def _credit(mod: Model, y):
    """Binaries credit_vk: exactly one visitor of a visited vertex collects its prize."""
    pyo = pyomo_env()
    m = mod.m
    credit = mod.add("credit", pyo.Var(m.VF, m.K, domain=pyo.Binary, doc="UAV k collects the prize of v"))
    mod.add("credit_visit", pyo.Constraint(m.VF, m.K, rule=lambda m, v, k: credit[v, k] <= y[v, k],
                                           doc="only a visitor collects"))
    mod.add("credit_once", pyo.Constraint(m.VF, rule=lambda m, v: sum(credit[v, k] for k in m.K) <= 1,
                                          doc="a prize is collected once"))
    mod.add("credit_any", pyo.Constraint(
        m.VF, m.K, rule=lambda m, v, k: sum(credit[v, j] for j in m.K) >= y[v, k],
        doc="a visited vertex's prize is collected"))
    return credit


#: term type -> compiler returning the term's (Pyomo, untyped) objective expression; the backend
#: compiles exactly these types. Each compiler takes its own term type, which a dict's value type
#: cannot express: the term is typed Any.
COMPILERS: dict[type[Term], Callable[[Model, Any], Any]] = {
    PairProfit: pair_profit, RepeatedPairProfit: repeated_pair_profit, VertexPrize: vertex_prize}
