"""OR-Tools CP-SAT backend (``cpsat``): one ``AddCircuit`` per UAV, the objective compiled term by term.

The backend reads the declaration (:class:`~taopdp.formulations.model.Declaration`), never the
formulation: the routing part is the same for every declaration, the sharing rule comes from
``declaration.sharing`` and each objective term has its compiler (:data:`COMPILERS`).

Model, per UAV k
----------------
- Circuit nodes: the vertices ``live`` in the UAV's :class:`~taopdp.backends.problem.UavBounds`
  (on some budget-feasible route) plus — when start == end — a copy of the start that plays the
  end. Arc literals x_ijk: the ``usable`` edges, a self-loop (= "skip", the negated visit literal
  visit_ik) on every vertex except start and end, the artificial arc end → start fixed to true,
  and — when start == end — the "stay" arc start → copy (the route ``(s,)``). A circuit through the
  start is then exactly a simple path start → end (a closed tour when start == end), eqs. 2–4, 7.
- Budget (eq. 8): Σ ⌈t_ij / BUDGET_RESOLUTION⌉ x_ijk ≤ ⌊T (1 + BUDGET_TOL) / BUDGET_RESOLUTION⌋.
  Rounding up keeps every plan the model accepts within the verifier's budget; it only excludes
  routes whose flight time lies within (number of arcs) × BUDGET_RESOLUTION ≈ 0.25 ms below the
  verifier's limit T (1 + 10⁻⁶), i.e. routes that already use the tolerance band above T.
- Arrival times, created once per UAV when a term decays (eqs. 9–11): a_ik in units of
  TIME_RESOLUTION with ``a_j = a_i + τ_ij`` enforced by x_ijk (τ_ij = t_ij / TIME_RESOLUTION
  rounded to nearest) and a_start = 0; with a decaying :class:`PairProfit` also the edge finish
  times z_ijk = a_jk if x_ijk else 0 (eq. 11).

Sharing
-------
``pair_once`` (eq. 5): Σ_k (x_ijk + x_jik) ≤ 1 per undirected pair. ``vertex_once``:
Σ_k visit_ik ≤ 1 per non-depot vertex. Neither: visits are repeatable.

Objective: one integer sum over the terms, one common scale
-----------------------------------------------------------
Every compiled coefficient is an integer in units of S (objective units per model unit):
S = WEIGHT_RESOLUTION / C when some term decays (C = round(c / TIME_RESOLUTION), c' = C ·
TIME_RESOLUTION), otherwise S = OBJECTIVE_RESOLUTION. A decaying value W − (W / c)·t is compiled
as n (C·lit − t_model), n = round(W / WEIGHT_RESOLUTION) (eq. 1 multiplied by
c' / (TIME_RESOLUTION · WEIGHT_RESOLUTION)); a constant value v as round(v / S).

- :class:`PairProfit` with decay (eq. 1): Σ n_ij (C x_ijk − z_ijk), W = w_ij + w_ji.
- :class:`PairProfit` without decay: Σ round((w_ij + w_ji) / S) x_ijk.
- :class:`RepeatedPairProfit` (eq. 16): the pair count q_p = Σ_k (x_ijk + x_jik) takes the values
  0..Q_p, so W_p (q_p / 2)^β is linearised exactly by unary booleans y_p1 ≥ y_p2 ≥ … with
  Σ_m y_pm = q_p and coefficients round(W_p (f(m) − f(m−1)) / S) (concave: decreasing increments).
- :class:`VertexPrize`: depot prizes are a constant. A non-depot vertex i that at most one UAV can
  hold (``vertex_once``, or only one UAV reaches it) contributes per UAV round(p_i / S) visit_ik,
  with decay n_i (C visit_ik − g_ik), g_ik = a_ik if visit_ik else 0. Otherwise the prize is
  collected once, y_i = max_k visit_ik, and with decay at the EARLIEST arrival m_i = min_k b_ik
  (b_ik = a_ik if visit_ik else the horizon H ≥ every arrival):
  n_i (C y_i − m_i + H (1 − y_i)) = n_i (C − m_i) when visited, 0 when not.

Error bound and the reported bound
----------------------------------
For every plan P the model value M(P) and the exact value V(P) (``formulation.evaluate``) differ
by at most E = the sum of the terms' bounds (``result.info["error_bound"]``):

- each decaying value W (a pair of a decaying PairProfit, eq. 1; a non-depot vertex of a decaying
  VertexPrize): |ΔW| (1 + T/c) + W_max (L · TIME_RESOLUTION / 2 + T |1/c − 1/c'|) / c', where ΔW is
  the weight rounding (≤ WEIGHT_RESOLUTION / 2), W_max = max(|W|, |W + ΔW|), T the largest
  flight-time limit and L the longest route in arcs — an arrival time is a sum of ≤ L rounded
  travel times, and the earliest of several arrivals is off by no more than each of them. It
  counts once per pair under ``pair_once`` (once per vertex: a vertex is collected once), once
  per arc literal of the pair otherwise. On Sioux Falls taop-dp (38 pairs, L = 23, T = 1800 s,
  c = 900 s) E ≈ 0.001, about 5·10⁻⁵ of the optimum (19.82).
- each constant coefficient: its rounding error |round(v / S) S − v| ≤ S / 2 (PairProfit without
  decay, eq. 16 increments, prizes, the depot constant).

The reported ``bound`` is CP-SAT's best objective bound converted back **plus E**, so it remains a
valid upper bound on the exact objective of every plan. A plan CP-SAT proves optimal is optimal
for the exact objective within 2 E; the returned objective is always re-evaluated exactly.

Termination
-----------
CP-SAT OPTIMAL → OPTIMAL: proved optimal, or — with ``options.gap`` — proved within the requested
relative gap (CP-SAT reports OPTIMAL when ``relative_gap_limit`` stops it; the reported bound shows
the remaining gap). FEASIBLE / UNKNOWN → TIME_LIMIT only when ``options.time_limit`` was set and
either nothing else could stop the search (no other stop criterion among
:attr:`CpSatBackend.PARAMETERS`; CP-SAT may stop up to a third of a very short limit early, so the
clock alone cannot tell) or the time spent in ``CpSolver.solve`` reached the limit; any other stop
(e.g. ``stop_after_first_solution`` or ``max_deterministic_time`` in PARAMETERS, without the time
limit reached) → COMPLETED: the search ended without a proof and without hitting the time
limit. CP-SAT's own SIGINT handler is switched off (``catch_sigint_signal = False``):
Ctrl-C stops the search and raises :class:`KeyboardInterrupt` — an interrupted solve returns
nothing.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from functools import cache
from typing import TYPE_CHECKING, Any

from taopdp.backends.base import Backend, RawSolution
from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, VertexPrize
from taopdp.plan import Plan, Route, TerminationCondition

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    from ortools.sat.python.cp_model import CpModel, CpSolver, CpSolverStatus, IntVar, LiteralT

    from taopdp.backends.problem import ProblemData, UavBounds
    from taopdp.formulations.model import Declaration
    from taopdp.formulations.terms import Term
    from taopdp.plan import SolveOptions


#: SatParameters fields that can end a search before the time limit without a proof
_OTHER_STOPS = frozenset({"max_deterministic_time", "max_number_of_conflicts", "max_memory_in_mb",
                          "stop_after_first_solution", "stop_after_presolve", "stop_after_root_propagation"})


@cache
def _ortools_version() -> str | None:
    from importlib.metadata import version

    try:
        from ortools.sat.python import cp_model  # noqa: F401
        # the distribution's version is ortools.__version__ (ortools/__init__.py has no type information)
        return version("ortools")
    except ImportError:                                 # also PackageNotFoundError
        return None


class _UavModel:
    """Circuit of one UAV: literals per usable edge, visit literal per live vertex, time variables."""

    def __init__(self, bounds: UavBounds) -> None:
        self.bounds = bounds
        self.uav = bounds.uav
        self.arc: dict[int, IntVar] = {}          # edge position -> literal
        self.visit: dict[int, IntVar] = {}        # live vertex other than start/end -> visit literal
        self.stay: IntVar | None = None           # literal of the stay route (start == end)
        self.n_nodes = 0
        self.max_arcs = 0                         # longest route in arcs (L)
        self.arrival: dict[int, IntVar] = {}      # vertex -> a_ik (model time units), if timed
        self.early: dict[int, int] = {}           # vertex -> lower bound on a_ik (model units)
        self.horizon = 0                          # upper bound of every a_ik
        self.finish: dict[int, IntVar] = {}       # edge position -> z_ijk, if edge finish times


class _Objective:
    """The integer objective under construction: coefficients, common scale S and error bound E."""

    def __init__(self, backend: CpSatBackend, model: CpModel, data: ProblemData, uavs: list[_UavModel]) -> None:
        self.model = model
        self.data = data
        self.uavs = uavs
        self.coeffs: list[tuple[int, IntVar]] = []
        self.error = 0.0
        self.wr, self.tr = backend.WEIGHT_RESOLUTION, backend.TIME_RESOLUTION
        decay = data.instance.decay
        self.big_c = max(1, round(decay / self.tr))
        self.c_eff = self.big_c * self.tr
        self.scale = self.wr / self.big_c if _decays(data.declaration) else backend.OBJECTIVE_RESOLUTION
        self.limit = max((b.limit for b in data.uavs), default=0.0)
        self.max_arcs = max((um.max_arcs for um in uavs), default=0)
        self._one: IntVar | None = None

    def constant(self, value: float, var: IntVar) -> None:
        """Add ``value · var`` rounded to the scale; E grows by the rounding error."""
        n = self.rounded(value)
        if n:
            self.coeffs.append((n, var))

    def rounded(self, value: float) -> int:
        """round(value / S); E grows by the rounding error |round(value / S) S − value|."""
        n = round(value / self.scale)
        self.error += abs(n * self.scale - value)
        return n

    def one(self) -> IntVar:
        """The constant 1 of the model (for constant objective parts)."""
        if self._one is None:
            self._one = self.model.new_constant(1)
        return self._one

    def decaying(self, value: float, count: int = 1) -> int:
        """n = round(W / WEIGHT_RESOLUTION) of a decaying value W; E grows by ``count`` times
        its bound (module docstring, first bullet)."""
        n = round(value / self.wr)
        dw = abs(n * self.wr - value)
        wmax = max(abs(value), abs(n * self.wr))
        decay = self.data.instance.decay
        self.error += count * (dw * (1 + self.limit / decay) + wmax * (
            self.max_arcs * self.tr / 2 / self.c_eff + self.limit * abs(1 / decay - 1 / self.c_eff)))
        return n


def _decays(declaration: Declaration) -> bool:
    """Whether some term decays in time (the model then needs arrival times)."""
    for term in declaration.objective:
        match term:
            case PairProfit(decay=True) | VertexPrize(decay=True):
                return True
    return False


def _edge_finish(declaration: Declaration) -> bool:
    """Whether a decaying PairProfit needs the edge finish times z_ijk (eq. 11)."""
    for term in declaration.objective:
        match term:
            case PairProfit(decay=True):
                return True
    return False


def _pair_profit(obj: _Objective, term: PairProfit) -> None:
    """PairProfit: W x_ijk, or with decay n (C x_ijk − z_ijk) (eq. 1)."""
    w = obj.data.pair_weights
    if not term.decay:
        for um in obj.uavs:
            for k, lit in um.arc.items():
                obj.constant(w[k], lit)
        return
    pair = obj.data.pair_index
    count: dict[int, int] = {}
    weight: dict[int, float] = {}
    for um in obj.uavs:
        for k, z in um.finish.items():
            n = round(w[k] / obj.wr)
            if n:
                obj.coeffs.append((n * obj.big_c, um.arc[k]))
                obj.coeffs.append((-n, z))
            count[pair[k]] = count.get(pair[k], 0) + 1
            weight[pair[k]] = w[k]
    once = obj.data.declaration.sharing.pair_once
    for p, wp in weight.items():
        obj.decaying(wp, 1 if once else count[p])


def _repeated_pair_profit(obj: _Objective, term: RepeatedPairProfit) -> None:
    """RepeatedPairProfit (eq. 16): unary y_p1 ≥ y_p2 ≥ … with Σ_m y_pm = q_p."""
    w, pair = obj.data.pair_weights, obj.data.pair_index
    model = obj.model
    by_pair: dict[int, list[IntVar]] = {}
    wpair: dict[int, float] = {}
    for um in obj.uavs:
        for k, lit in um.arc.items():
            by_pair.setdefault(pair[k], []).append(lit)
            wpair[pair[k]] = w[k]
    for p, lits in by_pair.items():
        if wpair[p] == 0:
            continue
        ys = [model.new_bool_var(f"y[{p},{m}]") for m in range(1, len(lits) + 1)]
        model.add(sum(ys) == sum(lits))
        for y1, y2 in zip(ys, ys[1:], strict=False):
            model.add_implication(y2, y1)
        for m, y in enumerate(ys, start=1):
            obj.constant(wpair[p] * ((0.5 * m) ** term.beta - (0.5 * (m - 1)) ** term.beta), y)


def _vertex_prize(obj: _Objective, term: VertexPrize) -> None:
    """VertexPrize: depot constant; per visitor, or once (at the earliest arrival with decay)."""
    model, data = obj.model, obj.data
    depots = data.depots
    once = data.declaration.sharing.vertex_once
    depot_n = 0
    for v in data.instance.network.node_ids:
        p = data.instance.prizes.get(v, 0.0)
        if not p:
            continue
        if v in depots:
            depot_n += obj.rounded(p)
            continue
        holders = [um for um in obj.uavs if v in um.visit]
        if not holders:
            continue
        if not term.decay:
            lits = [um.visit[v] for um in holders]
            if once or len(lits) == 1:
                for lit in lits:
                    obj.constant(p, lit)
            else:
                y = model.new_bool_var(f"seen[{v}]")
                model.add_max_equality(y, lits)
                obj.constant(p, y)
            continue
        n = obj.decaying(p)
        if not n:
            continue
        if once or len(holders) == 1:
            for um in holders:
                lit, a = um.visit[v], um.arrival[v]
                g = model.new_int_var(0, um.horizon, f"g[{um.uav.id},{v}]")
                model.add(g == a).only_enforce_if(lit)
                model.add(g == 0).only_enforce_if(~lit)
                model.add(g >= um.early.get(v, 0) * lit)
                obj.coeffs += [(n * obj.big_c, lit), (-n, g)]
            continue
        horizon = max(um.horizon for um in holders)
        bs = []
        for um in holders:
            lit, a = um.visit[v], um.arrival[v]
            b = model.new_int_var(um.early.get(v, 0), horizon, f"b[{um.uav.id},{v}]")
            model.add(b == a).only_enforce_if(lit)
            model.add(b == horizon).only_enforce_if(~lit)
            bs.append(b)
        y = model.new_bool_var(f"seen[{v}]")
        model.add_max_equality(y, [um.visit[v] for um in holders])
        m = model.new_int_var(0, horizon, f"m[{v}]")
        model.add_min_equality(m, bs)
        obj.coeffs += [(n * (obj.big_c - horizon), y), (-n, m), (n * horizon, obj.one())]
    if depot_n:
        obj.coeffs.append((depot_n, obj.one()))


#: objective term type -> compiler adding its integer coefficients and its share of E (each compiler
#: takes its own term type, which a dict's value type cannot express: the term is typed Any)
COMPILERS: dict[type[Term], Callable[[_Objective, Any], None]] = {
    PairProfit: _pair_profit,
    RepeatedPairProfit: _repeated_pair_profit,
    VertexPrize: _vertex_prize,
}


class CpSatBackend(Backend):
    """OR-Tools CP-SAT with one circuit constraint per UAV (exact up to the documented scaling)."""

    name = "cpsat"
    summary = "OR-Tools CP-SAT: AddCircuit per UAV, integer-scaled times and objective (exact within 2E)"
    terms = frozenset(COMPILERS)
    exact = True
    honours = frozenset({"time_limit", "gap", "threads", "seed", "verbose"})

    #: seconds per time unit of the arrival-time variables (decaying terms)
    TIME_RESOLUTION = 0.001
    #: seconds per unit in the budget constraint (coefficients rounded up: plans stay feasible)
    BUDGET_RESOLUTION = 1e-5
    #: decaying terms: weights (w_ij + w_ji, p_i) are rounded to multiples of this
    WEIGHT_RESOLUTION = 1e-4
    #: no decaying term: objective coefficients are rounded to multiples of this
    OBJECTIVE_RESOLUTION = 1e-6
    #: extra CP-SAT parameters (``SatParameters`` field -> value), applied after the content-based ones
    PARAMETERS: dict[str, object] = {}
    #: CP-SAT workers when ``options.threads`` is not given: one worker is deterministic and, on
    #: Sioux Falls, faster than the portfolio of two (the portfolio brings back the LP workers).
    DEFAULT_THREADS = 1

    def available(self) -> bool:
        return _ortools_version() is not None

    def version(self) -> str:
        return _ortools_version() or ""

    @staticmethod
    def model_parameters(declaration: Declaration) -> dict[str, object]:
        """CP-SAT parameters chosen by the model's content.

        A decaying term brings the arrival times with their enforced equalities (and z or g
        variables) whose LP relaxation is weak (big-M) and only slows the search: without the LP
        (``linearization_level`` 0) Sioux Falls taop-dp solves in ≈ 2 s instead of ≈ 15–35 s,
        Chao p2.2.c top-dp (c = T) in 4 s instead of 27 s (1 worker, measured). Without decay
        the LP helps (Sioux otop-rv ≈ 1 s with it, ≈ 10 s without): the default is kept.
        """
        return {"linearization_level": 0} if _decays(declaration) else {}

    # ------------------------------------------------------------------------------------------
    def _solve(self, data: ProblemData, options: SolveOptions) -> RawSolution:
        from ortools.sat.python import cp_model

        declaration = data.declaration
        sharing = declaration.sharing
        net = data.instance.network
        model = cp_model.CpModel()
        timed, finish = _decays(declaration), _edge_finish(declaration)
        uav_models: list[_UavModel] = []
        for b in data.uavs:
            if not b.feasible:
                u = b.uav
                return RawSolution(TerminationCondition.INFEASIBLE,
                                   message=f"cpsat: no budget-feasible route for UAV {u.id!r} "
                                           f"(shortest {u.start}->{u.end} exceeds its budget {u.budget} s)")
            uav_models.append(self._circuit(model, data, b, timed=timed, finish=finish))

        # sharing ---------------------------------------------------------------------------
        if sharing.pair_once:
            by_pair: dict[int, list[IntVar]] = {}
            for um in uav_models:
                for k, lit in um.arc.items():
                    by_pair.setdefault(net.pair_id[k], []).append(lit)
            for lits in by_pair.values():
                if len(lits) > 1:
                    model.add_at_most_one(lits)
        if sharing.vertex_once:
            for v in net.node_ids:
                if v in data.depots:
                    continue
                lits = [um.visit[v] for um in uav_models if v in um.visit]
                if len(lits) > 1:
                    model.add_at_most_one(lits)

        # objective -------------------------------------------------------------------------
        obj = _Objective(self, model, data, uav_models)
        for term in declaration.objective:
            COMPILERS[type(term)](obj, term)
        model.maximize(cp_model.LinearExpr.weighted_sum([v for _, v in obj.coeffs], [c for c, _ in obj.coeffs]))

        # solve -----------------------------------------------------------------------------
        solver = cp_model.CpSolver()
        p = solver.parameters
        for key, value in {**self.model_parameters(declaration), **self.PARAMETERS}.items():
            setattr(p, key, value)
        p.catch_sigint_signal = False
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
        t0 = time.perf_counter()
        status = _interruptible_solve(solver, model)
        elapsed = time.perf_counter() - t0
        log = "\n".join(lines + [solver.response_stats()])

        if status == cp_model.INFEASIBLE:
            return RawSolution(TerminationCondition.INFEASIBLE, log=log,
                               message="cpsat: proved that no plan satisfies the routing rules")
        if status == cp_model.MODEL_INVALID:
            return RawSolution(TerminationCondition.ERROR, log=log,
                               message=f"cpsat: model invalid: {model.validate()}")
        if status == cp_model.OPTIMAL:
            cond = TerminationCondition.OPTIMAL
        elif options.time_limit is not None and (elapsed >= options.time_limit
                                                 or not _OTHER_STOPS.intersection(self.PARAMETERS)):
            cond = TerminationCondition.TIME_LIMIT
        else:
            cond = TerminationCondition.COMPLETED
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            # UNKNOWN: CP-SAT's bound is not meaningful before it finds a plan (it reports 0)
            return RawSolution(cond, log=log,
                               message=f"cpsat: stopped ({solver.status_name(status)}) without a plan")
        scale, err = obj.scale, obj.error
        bound = solver.best_objective_bound * scale + err
        plan = Plan(tuple(self._route(solver, data, um) for um in uav_models))
        return RawSolution(cond, plan, bound=bound, solver_objective=solver.objective_value * scale, log=log,
                           message=f"cpsat: model error bound E = {err:.3g} (see taopdp.backends.cpsat)",
                           info={"error_bound": err})

    # ------------------------------------------------------------------------------------------
    def _circuit(self, model: CpModel, data: ProblemData, bounds: UavBounds, timed: bool, finish: bool) -> _UavModel:
        """Add the circuit, the budget row and (``timed``) the arrival times of one UAV.

        ``finish`` adds the edge finish times z_ijk (eq. 11) for a decaying PairProfit.
        """
        from ortools.sat.python.cp_model import LinearExpr

        net = data.instance.network
        u = bounds.uav
        s, e = u.start, u.end
        closed = bounds.closed
        alive = list(bounds.live)
        idx = {v: i for i, v in enumerate(alive)}
        end_node = len(alive) if closed else idx[e]
        n_nodes = len(alive) + (1 if closed else 0)
        um = _UavModel(bounds)
        um.n_nodes = n_nodes
        circuit: list[tuple[int, int, LiteralT]] = []
        tmin = math.inf
        for k in bounds.usable:
            ed = net.edges[k]
            a, b = ed.tail, ed.head
            lit = model.new_bool_var(f"x[{u.id},{a},{b}]")
            head = end_node if b == e else idx[b]
            circuit.append((idx[a], head, lit))
            um.arc[k] = lit
            tmin = min(tmin, ed.length / u.speed)
        back = model.new_bool_var(f"back[{u.id}]")
        model.add(back == 1)
        circuit.append((end_node, idx[s], back))
        if closed:
            um.stay = model.new_bool_var(f"stay[{u.id}]")
            circuit.append((idx[s], end_node, um.stay))
        for v in alive:
            if v in (s, e):                     # always visited (depots: no prize literal is read)
                continue
            lit = model.new_bool_var(f"visit[{u.id},{v}]")
            circuit.append((idx[v], idx[v], ~lit))
            um.visit[v] = lit
        model.add_circuit(circuit)

        # budget (eq. 8), conservative rounding
        br = self.BUDGET_RESOLUTION
        limit = bounds.limit
        if um.arc:
            model.add(LinearExpr.weighted_sum(list(um.arc.values()),
                                              [math.ceil(net.edges[k].length / u.speed / br) for k in um.arc])
                      <= math.floor(limit / br))
        um.max_arcs = min(n_nodes - 1, int(limit / tmin) if tmin > 0 else n_nodes)

        if timed:
            tr = self.TIME_RESOLUTION
            um.horizon = horizon = math.ceil(limit / tr) + n_nodes
            tau = {k: round(net.edges[k].length / u.speed / tr) for k in um.arc}
            um.early = _dijkstra_int(alive, s, [(net.edges[k].tail, net.edges[k].head, tau[k]) for k in um.arc],
                                     exclude_into=s)
            arr = {v: model.new_int_var(0, horizon, f"a[{u.id},{v}]") for v in alive}
            a_end = model.new_int_var(0, horizon, f"a[{u.id},end]") if closed else arr[e]
            um.arrival = arr
            model.add(arr[s] == 0)
            for k, lit in um.arc.items():
                ed = net.edges[k]
                a_head = a_end if ed.head == e else arr[ed.head]
                model.add(a_head == arr[ed.tail] + tau[k]).only_enforce_if(lit)
                if not finish:
                    continue
                z = model.new_int_var(0, horizon, f"z[{u.id},{ed.tail},{ed.head}]")
                model.add(z == a_head).only_enforce_if(lit)
                model.add(z == 0).only_enforce_if(~lit)
                lb = um.early.get(ed.tail, 0) + tau[k]
                model.add(z >= lb * lit)
                model.add(z <= horizon * lit)
                um.finish[k] = z
        return um

    @staticmethod
    def _route(solver: CpSolver, data: ProblemData, um: _UavModel) -> Route:
        u = um.uav
        if um.stay is not None and solver.boolean_value(um.stay):
            return Route(u.id, (u.start,))
        net = data.instance.network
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


def _interruptible_solve(solver: CpSolver, model: CpModel) -> CpSolverStatus:
    """``solver.solve(model)`` in a worker thread, so that Ctrl-C reaches Python at once.

    CP-SAT's own SIGINT handler is off (``catch_sigint_signal``), and a solve in the calling
    thread would only see Ctrl-C once CP-SAT returns. So the caller waits on an event (not on
    ``Thread.join``, whose interruption leaves the thread half-joined and aborts the interpreter
    at exit on Python 3.11): a :class:`KeyboardInterrupt` there stops the search
    (``stop_search``), waits for the worker and is raised again. An exception of the solve is
    raised in the caller.
    """
    status: list[CpSolverStatus] = []
    error: list[BaseException] = []
    done = threading.Event()

    def run() -> None:
        if hasattr(signal, "pthread_sigmask"):                      # POSIX: Ctrl-C goes to the caller
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            status.append(solver.solve(model))
        except BaseException as exc:  # noqa: BLE001 - handed to the calling thread
            error.append(exc)
        finally:
            done.set()

    worker = threading.Thread(target=run, name="cpsat-solve")
    worker.start()
    try:
        done.wait()
    except KeyboardInterrupt:
        solver.stop_search()
        done.wait()
        raise
    finally:
        worker.join()
    if error:
        raise error[0]
    return status[0]


def _dijkstra_int(nodes: Iterable[int], source: int, arcs: list[tuple[int, int, int]],
                  exclude_into: int) -> dict[int, int]:
    """Shortest distances in *model time units* from ``source`` (no arc back into the source).

    Not :func:`taopdp.backends.problem.shortest_times`: the arcs carry the rounded integer travel
    times τ_ij of the arrival-time model, and a lower bound on a model arrival must be a sum of
    those (the exact shortest time, rounded, can exceed it by up to L/2 units).
    """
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
