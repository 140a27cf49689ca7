"""OR-Tools CP-SAT backend (``cpsat``): one ``AddCircuit`` per UAV.

Model, per UAV k
----------------
- Circuit nodes: the vertices that can lie on a budget-feasible route (shortest time from the
  start + shortest time to the end within the budget), plus — when start == end — a copy of the
  start that plays the end. Arc literals: the network edges (none into the start, none out of
  the end; edges that cannot lie on a feasible route are dropped), a self-loop (= "skip") on every
  vertex except start and end, the artificial arc end → start fixed to true, and — when
  start == end — the "stay" arc start → copy (the route ``(s,)``). A circuit through the start is
  then exactly a simple path start → end (a closed tour when start == end).
- Budget (eq. 8): Σ ⌈t_ij / BUDGET_RESOLUTION⌉ x_ij ≤ ⌊T (1 + BUDGET_TOL) / BUDGET_RESOLUTION⌋.
  Rounding up keeps every plan the model accepts within the verifier's budget; it only excludes
  routes whose flight time lies within (number of arcs) × BUDGET_RESOLUTION ≈ 0.25 ms below the
  verifier's limit T (1 + 10⁻⁶), i.e. routes that already use the tolerance band above T.
- Visit rules: eq. 5 (``taop``, ``taop-dp``): Σ_k (x_ijk + x_jik) ≤ 1 per undirected pair;
  ``top``: Σ_k visit_vk ≤ 1 per non-depot vertex.

Objectives (all scaled to integers; the scaled value is converted back)
------------------------------------------------------------------------
- ``taop-dp`` (eq. 1): arrival times a_vk in units of TIME_RESOLUTION with
  ``a_j = a_i + τ_ij`` enforced by x_ij (τ_ij = t_ij / TIME_RESOLUTION rounded to nearest),
  a_start = 0, and z_ijk = a_jk if x_ijk else 0. Multiplying eq. 1 by c / (TIME_RESOLUTION ·
  WEIGHT_RESOLUTION) gives integer coefficients: Σ n_ij (C x_ijk − z_ijk) with
  n_ij = round((w_ij + w_ji) / WEIGHT_RESOLUTION) and C = round(c / TIME_RESOLUTION).
- ``taop``: Σ round((w_ij + w_ji) / OBJECTIVE_RESOLUTION) x_ijk.
- ``otop-rv`` (eq. 16): the pair count q_p = Σ_k (x_ijk + x_jik) takes the values 0..Q_p, so
  W_p (q_p / 2)^β is linearised exactly by unary booleans y_p1 ≥ y_p2 ≥ … with Σ_m y_pm = q_p and
  objective coefficients round(W_p (f(m) − f(m−1)) / OBJECTIVE_RESOLUTION) (concave: decreasing
  increments).
- ``top``: prize of each visited vertex, counted once (depots may be visited by several UAVs).

Error bound and the reported bound
----------------------------------
For every plan P the model value M(P) and the exact value V(P) (``formulation.evaluate``) differ
by at most E, computed per solve by :meth:`CpSatBackend.error_bound`:

- ``taop-dp``: per undirected pair p (each used at most once by eq. 5),
  |ΔW_p| (1 + T/c) + W_p (L · TIME_RESOLUTION / 2 + T |1/c − 1/c'|) / c, where ΔW_p is the weight
  rounding (≤ WEIGHT_RESOLUTION / 2; 0 for weights that are multiples of it), L the longest
  route in arcs (≤ number of vertices) — an arrival time is a sum of ≤ L rounded travel times —
  and c' = C · TIME_RESOLUTION. On Sioux Falls (38 pairs, L = 23, T = 1800 s, c = 900 s) this is
  ≈ 0.001 with TIME_RESOLUTION = 0.001 s, about 5·10⁻⁵ of the optimum (19.82).
- others: OBJECTIVE_RESOLUTION / 2 per objective coefficient.

The reported ``bound`` is CP-SAT's best objective bound converted back **plus E**, so it remains a
valid upper bound on the exact objective of every plan. A plan CP-SAT proves optimal is optimal
for the exact objective within 2 E; the returned objective is always re-evaluated exactly.
"""

from __future__ import annotations

import math
from functools import cache
from typing import TYPE_CHECKING

from taopdp.backends.base import Backend, RawSolution
from taopdp.backends.enumeration import shortest_times
from taopdp.formulations.base import BUDGET_TOL
from taopdp.plan import Plan, Route, TerminationCondition

if TYPE_CHECKING:
    from taopdp.formulations.base import Formulation
    from taopdp.instance import UAV, Instance
    from taopdp.plan import SolveOptions

_PRUNE_SLACK = 1e-9


@cache
def _ortools_version() -> str | None:
    try:
        import ortools
        from ortools.sat.python import cp_model  # noqa: F401
    except ImportError:
        return None
    return ortools.__version__


class _UavModel:
    """Circuit of one UAV: literals per network edge, visit literal per vertex, time variables."""

    def __init__(self, uav: UAV) -> None:
        self.uav = uav
        self.arc: dict[int, object] = {}          # edge position -> literal
        self.visit: dict[int, object] = {}        # vertex -> literal (or True for start/end)
        self.stay = None                          # literal of the stay route (start == end)
        self.n_nodes = 0


class CpSatBackend(Backend):
    """OR-Tools CP-SAT with one circuit constraint per UAV (exact up to the documented scaling)."""

    name = "cpsat"
    summary = "OR-Tools CP-SAT: AddCircuit per UAV, integer-scaled times and objective (exact within 2E)"
    formulations = frozenset({"taop-dp", "taop", "otop-rv", "top"})
    exact = True

    #: seconds per time unit of the arrival-time variables (taop-dp decay term)
    TIME_RESOLUTION = 0.001
    #: seconds per unit in the budget constraint (coefficients rounded up: plans stay feasible)
    BUDGET_RESOLUTION = 1e-5
    #: taop-dp: weights w_ij + w_ji are rounded to multiples of this
    WEIGHT_RESOLUTION = 1e-4
    #: taop / otop-rv / top: objective coefficients are rounded to multiples of this
    OBJECTIVE_RESOLUTION = 1e-6
    #: extra CP-SAT parameters (``SatParameters`` field -> value), applied before the options
    PARAMETERS: dict[str, object] = {}
    #: CP-SAT parameters per formulation. taop-dp: the LP relaxation of the enforced time equalities
    #: is weak (big-M) and only slows the search; without it Sioux Falls solves in ≈ 2 s instead of
    #: ≈ 15–35 s (1 worker, measured). otop-rv is the other way round (≈ 1 s with the LP, ≈ 10 s
    #: without).
    FORMULATION_PARAMETERS: dict[str, dict[str, object]] = {"taop-dp": {"linearization_level": 0}}
    #: CP-SAT workers when ``options.threads`` is not given: one worker is deterministic and, on
    #: Sioux Falls, faster than the portfolio of two (the portfolio brings back the LP workers).
    DEFAULT_THREADS = 1

    def available(self) -> bool:
        return _ortools_version() is not None

    def version(self) -> str:
        return _ortools_version() or ""

    # ------------------------------------------------------------------------------------------
    def _solve(self, instance: Instance, formulation: Formulation, options: SolveOptions) -> RawSolution:
        from ortools.sat.python import cp_model

        kind = formulation.name
        net = instance.network
        model = cp_model.CpModel()
        uav_models: list[_UavModel] = []
        z_terms: list[tuple[int, object, object]] = []      # (edge, x literal, z variable) for taop-dp
        routes_max_arcs = 0
        for u in instance.uavs:
            um, max_arcs = self._circuit(model, instance, u, need_time=kind == "taop-dp", z_terms=z_terms)
            if um is None:
                return RawSolution(TerminationCondition.INFEASIBLE,
                                   message=f"cpsat: no budget-feasible route for UAV {u.id!r} "
                                           f"(shortest {u.start}->{u.end} exceeds its budget {u.budget} s)")
            uav_models.append(um)
            routes_max_arcs = max(routes_max_arcs, max_arcs)

        # visit rules -----------------------------------------------------------------------
        if formulation.pair_once:
            by_pair: dict[int, list] = {}
            for um in uav_models:
                for k, lit in um.arc.items():
                    by_pair.setdefault(net.pair_id[k], []).append(lit)
            for lits in by_pair.values():
                if len(lits) > 1:
                    model.add_at_most_one(lits)
        depots = {u.start for u in instance.uavs} | {u.end for u in instance.uavs}
        if formulation.vertex_once:
            for v in net.node_ids:
                if v in depots:
                    continue
                lits = [um.visit[v] for um in uav_models if v in um.visit]
                if len(lits) > 1:
                    model.add_at_most_one(lits)

        # objective -------------------------------------------------------------------------
        obj_terms, scale, err = self._objective(model, instance, formulation, uav_models, z_terms,
                                                routes_max_arcs, depots)
        model.maximize(cp_model.LinearExpr.weighted_sum([v for _, v in obj_terms], [c for c, _ in obj_terms]))

        # solve -----------------------------------------------------------------------------
        solver = cp_model.CpSolver()
        p = solver.parameters
        for key, value in {**self.FORMULATION_PARAMETERS.get(kind, {}), **self.PARAMETERS}.items():
            setattr(p, key, value)
        if options.time_limit is not None:
            p.max_time_in_seconds = float(options.time_limit)
        if options.gap is not None:
            p.relative_gap_limit = float(options.gap)
        p.num_workers = int(options.threads if options.threads is not None else self.DEFAULT_THREADS)
        p.random_seed = int(options.seed)
        lines: list[str] = []
        if options.verbose:
            p.log_search_progress = True
            p.log_to_stdout = False
            solver.log_callback = lines.append
        status = solver.solve(model)
        log = "\n".join(lines + [solver.response_stats()])

        if status == cp_model.INFEASIBLE:
            return RawSolution(TerminationCondition.INFEASIBLE, log=log,
                               message="cpsat: proved that no plan satisfies the routing rules")
        if status == cp_model.MODEL_INVALID:
            return RawSolution(TerminationCondition.ERROR, log=log,
                               message=f"cpsat: model invalid: {model.validate()}")
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            # UNKNOWN: CP-SAT's bound is not meaningful before it finds a plan (it reports 0)
            return RawSolution(TerminationCondition.TIME_LIMIT, log=log,
                               message=f"cpsat: stopped ({solver.status_name(status)}) without a plan")
        bound = solver.best_objective_bound * scale + err
        plan = Plan(tuple(self._route(solver, instance, um) for um in uav_models))
        term = TerminationCondition.OPTIMAL if status == cp_model.OPTIMAL else TerminationCondition.TIME_LIMIT
        return RawSolution(term, plan, bound=bound, solver_objective=solver.objective_value * scale, log=log,
                           message=f"cpsat: model error bound E = {err:.3g} (see taopdp.backends.cpsat)",
                           info={"error_bound": err})

    # ------------------------------------------------------------------------------------------
    def _circuit(self, model, instance: Instance, u: UAV, need_time: bool, z_terms: list):
        """Add the circuit of UAV ``u``; return (its model, max arcs on a route) or (None, 0)."""
        net = instance.network
        s, e = u.start, u.end
        closed = s == e
        limit = u.budget * (1 + BUDGET_TOL)
        prune = limit * (1 + _PRUNE_SLACK)
        to_end = shortest_times(instance, u, e, reverse=True)
        from_start = shortest_times(instance, u, s, reverse=False)
        inf = math.inf
        if not closed and to_end.get(s, inf) > limit:
            return None, 0
        alive = [v for v in net.node_ids if from_start.get(v, inf) + to_end.get(v, inf) <= prune]
        if s not in alive:
            alive.append(s)
        idx = {v: i for i, v in enumerate(alive)}
        end_node = len(alive) if closed else idx[e]
        n_nodes = len(alive) + (1 if closed else 0)
        um = _UavModel(u)
        um.n_nodes = n_nodes
        circuit: list[tuple[int, int, object]] = []
        tmin = inf
        for k, ed in enumerate(net.edges):
            a, b = ed.tail, ed.head
            if a not in idx or b not in idx or a == e and not closed or b == s and not closed:
                continue
            dt = ed.length / u.speed
            if from_start[a] + dt + to_end[b] > prune:
                continue
            lit = model.new_bool_var(f"x[{u.id},{a},{b}]")
            head = end_node if b == e else idx[b]
            circuit.append((idx[a], head, lit))
            um.arc[k] = lit
            tmin = min(tmin, dt)
        back = model.new_bool_var(f"back[{u.id}]")
        model.add(back == 1)
        circuit.append((end_node, idx[s], back))
        if closed:
            um.stay = model.new_bool_var(f"stay[{u.id}]")
            circuit.append((idx[s], end_node, um.stay))
        for v in alive:
            if v in (s, e):
                um.visit[v] = True
                continue
            lit = model.new_bool_var(f"visit[{u.id},{v}]")
            circuit.append((idx[v], idx[v], ~lit))
            um.visit[v] = lit
        model.add_circuit(circuit)

        # budget (eq. 8), conservative rounding
        br = self.BUDGET_RESOLUTION
        if um.arc:
            from ortools.sat.python.cp_model import LinearExpr

            model.add(LinearExpr.weighted_sum(list(um.arc.values()),
                                              [math.ceil(net.edges[k].length / u.speed / br) for k in um.arc])
                      <= math.floor(limit / br))
        max_arcs = min(n_nodes - 1, int(limit / tmin) if tmin > 0 else n_nodes)

        if need_time:
            tr = self.TIME_RESOLUTION
            horizon = math.ceil(limit / tr) + n_nodes
            tau = {k: round(net.edges[k].length / u.speed / tr) for k in um.arc}
            # earliest arrival in model units (Dijkstra on the rounded times) for the LP
            early = _dijkstra_int(alive, s, [(net.edges[k].tail, net.edges[k].head, tau[k]) for k in um.arc],
                                  exclude_into=s)
            a = {v: model.new_int_var(0, horizon, f"a[{u.id},{v}]") for v in alive}
            a_end = model.new_int_var(0, horizon, f"a[{u.id},end]") if closed else a[e]
            model.add(a[s] == 0)
            for k, lit in um.arc.items():
                ed = net.edges[k]
                head = a_end if ed.head == e else a[ed.head]
                model.add(head == a[ed.tail] + tau[k]).only_enforce_if(lit)
                z = model.new_int_var(0, horizon, f"z[{u.id},{ed.tail},{ed.head}]")
                model.add(z == head).only_enforce_if(lit)
                model.add(z == 0).only_enforce_if(~lit)
                lb = early.get(ed.tail, 0) + tau[k]
                model.add(z >= lb * lit)
                model.add(z <= horizon * lit)
                z_terms.append((k, lit, z))
        return um, max_arcs

    def _objective(self, model, instance: Instance, formulation: Formulation, uav_models: list[_UavModel],
                   z_terms: list, max_arcs: int, depots: set[int]):
        """Integer objective terms, the factor back to objective units, and the error bound E."""
        net = instance.network
        kind = formulation.name
        w = instance.weights
        terms: list[tuple[int, object]] = []

        def pair_weight(k: int) -> float:
            r = net.reverse[k]
            return w[k] + (w[r] if r is not None else 0.0)

        if kind == "taop-dp":
            wr, tr = self.WEIGHT_RESOLUTION, self.TIME_RESOLUTION
            big_c = max(1, round(instance.decay / tr))
            c_eff = big_c * tr
            budget = max((u.budget * (1 + BUDGET_TOL) for u in instance.uavs), default=0.0)
            for k, lit, z in z_terms:
                n = round(pair_weight(k) / wr)
                if n:
                    terms.append((n * big_c, lit))
                    terms.append((-n, z))
            scale = wr / big_c
            err = 0.0
            seen = set()
            for k in range(net.n_edges):
                p = net.pair_id[k]
                if p in seen:
                    continue
                seen.add(p)
                wp = pair_weight(k)
                dw = abs(round(wp / wr) * wr - wp)
                wmax = max(wp, round(wp / wr) * wr)
                err += dw * (1 + budget / instance.decay) + wmax * (
                    max_arcs * tr / 2 / c_eff + budget * abs(1 / instance.decay - 1 / c_eff))
            return terms, scale, err
        orr = self.OBJECTIVE_RESOLUTION
        if kind == "taop":
            for um in uav_models:
                for k, lit in um.arc.items():
                    n = round(pair_weight(k) / orr)
                    if n:
                        terms.append((n, lit))
            return terms, orr, orr / 2 * len(terms)
        if kind == "otop-rv":
            beta = formulation.beta
            by_pair: dict[int, list] = {}
            wpair: dict[int, float] = {}
            for um in uav_models:
                for k, lit in um.arc.items():
                    p = net.pair_id[k]
                    by_pair.setdefault(p, []).append(lit)
                    wpair[p] = pair_weight(k)
            for p, lits in by_pair.items():
                if wpair[p] == 0:
                    continue
                ys = [model.new_bool_var(f"y[{p},{m}]") for m in range(1, len(lits) + 1)]
                model.add(sum(ys) == sum(lits))
                for y1, y2 in zip(ys, ys[1:], strict=False):
                    model.add_implication(y2, y1)
                for m, y in enumerate(ys, start=1):
                    inc = wpair[p] * ((0.5 * m) ** beta - (0.5 * (m - 1)) ** beta)
                    n = round(inc / orr)
                    if n:
                        terms.append((n, y))
            return terms, orr, orr / 2 * len(terms)
        if kind == "top":
            prizes = instance.prizes
            const = 0
            for v in net.node_ids:
                n = round(prizes.get(v, 0.0) / orr)
                if not n:
                    continue
                lits = [um.visit[v] for um in uav_models if v in um.visit]
                if any(lit is True for lit in lits):
                    const += n
                    continue
                if not lits:
                    continue
                if v in depots and len(lits) > 1:
                    y = model.new_bool_var(f"seen[{v}]")
                    model.add_bool_or(lits).only_enforce_if(y)
                    terms.append((n, y))
                else:
                    terms.extend((n, lit) for lit in lits)
            if const:
                one = model.new_constant(1)
                terms.append((const, one))
            return terms, orr, orr / 2 * (len(terms) + 1)
        raise AssertionError(kind)

    @staticmethod
    def _route(solver, instance: Instance, um: _UavModel) -> Route:
        u = um.uav
        if um.stay is not None and solver.boolean_value(um.stay):
            return Route(u.id, (u.start,))
        net = instance.network
        succ = {net.edges[k].tail: net.edges[k].head
                for k, lit in um.arc.items() if solver.boolean_value(lit)}
        vs = [u.start]
        while True:
            nxt = succ.get(vs[-1])
            if nxt is None:
                break
            vs.append(nxt)
            if nxt == u.end or len(vs) > len(net.node_ids) + 1:
                break
        return Route(u.id, tuple(vs))


def _dijkstra_int(nodes, source: int, arcs: list[tuple[int, int, int]], exclude_into: int) -> dict[int, int]:
    """Shortest integer distances from ``source`` over ``arcs`` (no arc back into the source)."""
    import heapq

    adj: dict[int, list[tuple[int, int]]] = {v: [] for v in nodes}
    for a, b, t in arcs:
        if b != exclude_into:
            adj[a].append((b, t))
    dist = {source: 0}
    heap = [(0, source)]
    while heap:
        d, v = heapq.heappop(heap)
        if d > dist[v]:
            continue
        for b, t in adj[v]:
            if d + t < dist.get(b, math.inf):
                dist[b] = d + t
                heapq.heappush(heap, (d + t, b))
    return dist
