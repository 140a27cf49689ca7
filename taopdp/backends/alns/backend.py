"""Heuristic backend ``alns``: adaptive large neighbourhood search with route recombination.

Road graphs and every objective but prize-only TOP (:func:`~.road_search.solve_road`): start with
``greedy``'s start plan, best-ratio construction and local search (and ``ils_rounds`` rounds of
iterated local search, :mod:`taopdp.backends.heuristic`). When the objective is a sum of route
values, each route is then replaced in turn by its best route against the others (the labelling of
``bnp`` at zero duals, :mod:`~.reopt`), and column generation over the route pool feeds a
set-packing MIP (:mod:`~.pool`). Then, until the time limit or ``patience`` iterations without
a new best plan: draw a destroy and a repair operator by roulette wheel
(:class:`~.adaptive.RouletteWheel`), destroy (:mod:`~.operators`), repair the touched routes,
accept or reject by simulated annealing (:class:`~.adaptive.Annealing`), and credit both
operators with the segment score of the outcome. A new best plan gets a full local search over all
routes (route exchanges) and is re-evaluated with the declaration's ``evaluate`` (the source of
truth). After ``restart`` iterations without a new best plan the search returns to the best plan
and reheats. On road graphs the segment moves do not count the inner vertices of road chains
(:class:`~.problem.FastProblem`), so one move can reroute a whole chain.

Prize-only objectives on dense graphs (TOP benchmarks; :func:`~.dense_search.solve_dense`): the
same adaptive loop on the numpy engine of :mod:`~.dense`.

Route recombination (:mod:`~.pool`), when the objective is a sum of per-route values: every route
built is pooled, and every ``pool_every`` iterations and once at the end (a ``mip_share`` of the
time limit, at most :data:`~.pool.MIP_RESERVE` seconds, is kept for it) a set-packing MIP over the pool
picks the best plan of pooled routes; the search goes on from it when it beats the best plan.

Anytime: without ``options.time_limit`` the search runs :func:`default_time_limit` seconds (2 s up
to 2 UAVs, 5 s with 10); the best plan so far is returned at the limit (``TIME_LIMIT``), or at
``patience`` (``COMPLETED``). ``info["time_to_best"]`` is when the returned plan was found (for a
plan of the start phase: the end of that phase). Every plan respects the budget (eq. 8) and the
sharing rule of the declaration (eq. 5 for pairs; vertex-once for prizes).

The objective is the sum of the declaration's terms, priced by the heuristic package's delta
evaluators (one per term type); no formulation is named. The random generator is
``random.Random(options.seed)``, every schedule counts iterations, and the MIP is deterministic, so
the same seed gives the same plan unless the time limit cuts the search or a MIP. No bound, never
``OPTIMAL``.
"""

from __future__ import annotations

import math
import random
import time
from typing import TYPE_CHECKING

from taopdp.backends.alns.dense_search import solve_dense
from taopdp.backends.alns.problem import FastProblem
from taopdp.backends.alns.road_search import solve_road
from taopdp.backends.base import Backend, RawSolution
from taopdp.backends.bnp.network import COMPILERS
from taopdp.backends.heuristic import evaluators
from taopdp.backends.heuristic.search import Search
from taopdp.backends.heuristic.start import start_routes
from taopdp.formulations.base import compose
from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, VertexPrize
from taopdp.plan import SolveOptions, TerminationCondition

if TYPE_CHECKING:
    from taopdp.backends.problem import ProblemData
    from taopdp.formulations.model import Declaration

def default_time_limit(n_uavs: int) -> float:
    """Seconds when no time limit is given: 2 s up to 2 UAVs, +0.375 s per further UAV (5 s at 10)."""
    return 2.0 + 0.375 * max(0, n_uavs - 2)


class AlnsBackend(Backend):
    """Adaptive large neighbourhood search; anytime, seeded, no bound.

    Parameters
    ----------
    patience
        Stop after this many iterations without a new best plan (before the time limit).
    restart
        Return to the best plan after this many iterations without a new best plan.
    start, cooling
        Annealing: start temperature (fraction of the best value) and cooling per iteration.
    max_interior, max_span
        Fix the segment neighbourhood of the road-graph moves (see ``Search``).
    ils_rounds, ils_share
        Rounds and share of the time limit of the start ILS (road graphs).
    pool_every, mip_share
        Iterations between two pool MIPs (0: no pool), and the share of the time limit (at most
        :data:`~.pool.MIP_RESERVE` seconds) kept for the last one.
    dense_start, dense_pool_every
        ``start`` and ``pool_every`` of the dense (TOP) loop (:func:`~.dense_search.solve_dense`;
        0.05 gave 41-43 instead of 38 of 106 Chao instances at the best known in 1 s; with the
        compiled moves no pool MIP, 0, gave 51-52 of a 60-instance set where every 1000-3000
        iterations gave 47-52: a MIP over the pool costs 0.1-0.2 s of the second).
    """

    name = "alns"
    summary = "adaptive large neighbourhood search (road-graph destroy/repair, annealing); no bound"
    terms = frozenset({PairProfit, RepeatedPairProfit, VertexPrize})
    exact = False
    honours = frozenset({"time_limit", "seed"})

    def __init__(self, patience: int = 1500, restart: int = 150, start: float = 0.02,
                 cooling: float = 0.99, max_interior: int | None = None, max_span: int | None = None,
                 ils_rounds: int = 10, ils_share: float = 0.2, pool_every: int = 50,
                 mip_share: float = 0.1, dense_start: float = 0.05, dense_pool_every: int = 0) -> None:
        self.patience, self.restart = patience, restart
        self.pool_every, self.mip_share = pool_every, mip_share
        self.ils_rounds, self.ils_share = ils_rounds, ils_share
        self.start, self.cooling = start, cooling
        self.max_interior, self.max_span = max_interior, max_span
        self.dense_start, self.dense_pool_every = dense_start, dense_pool_every

    def version(self) -> str:
        return "4"   # bump when plans change: cached experiment rows of another version are flagged

    def settings(self) -> dict:
        return {"patience": self.patience, "restart": self.restart, "start": self.start,
                "cooling": self.cooling, "max_interior": self.max_interior, "max_span": self.max_span,
                "ils_rounds": self.ils_rounds, "ils_share": self.ils_share,
                "pool_every": self.pool_every, "mip_share": self.mip_share,
                "dense_start": self.dense_start, "dense_pool_every": self.dense_pool_every}

    def unsupported(self, declaration: Declaration) -> str | None:
        return super().unsupported(declaration) or evaluators.unsupported(declaration)

    def _solve(self, data: ProblemData, options: SolveOptions) -> RawSolution:
        t0 = time.perf_counter()
        limit = options.time_limit if options.time_limit is not None else default_time_limit(len(data.uavs))
        problem = FastProblem(data)
        search = Search(problem, evaluators.compile_objective(data.declaration, problem),
                        max_interior=self.max_interior, max_span=self.max_span)
        if search.dense is None:
            search.segments.step = problem.chain_step
            if self.pool_every and all(type(t) in COMPILERS for t in data.declaration.objective):
                # the single-route labelling of :mod:`.reopt` is compiled (bnp); numba's import
                # and its compile or cache load are not the search's time
                t = time.perf_counter()
                from taopdp.backends.bnp.compiled import warm_up

                warm_up()
                t0 += time.perf_counter() - t
        unreachable = problem.unreachable_uavs()
        if unreachable:
            msg = "; ".join(f"UAV {u!r}: shortest path {d:.1f} m > budget {b:.1f} m" if math.isfinite(d)
                            else f"UAV {u!r}: end vertex unreachable" for u, d, b in unreachable)
            return RawSolution(TerminationCondition.INFEASIBLE, message=f"infeasible: {msg}")
        routes = start_routes(problem)
        if routes is None:
            return RawSolution(TerminationCondition.COMPLETED,
                               message="no feasible start plan found (infeasibility not proven)")
        decl = data.declaration
        declared = compose("declared", *decl.objective, sharing=decl.sharing, routes=decl.routes)
        search.state.set_routes(routes)
        rng = random.Random(options.seed)
        solve = solve_dense if search.dense is not None else solve_road
        return solve(self, search, declared, routes, rng, t0, limit)
