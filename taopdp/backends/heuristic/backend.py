"""Heuristic backend ``greedy``: best-ratio construction + iterated local search (ILS).

The search (:mod:`~taopdp.backends.heuristic.search`) works on a route state
(:mod:`~.state`) with moves as small objects (:mod:`~.moves`) priced by one delta evaluator per
objective term (:mod:`~.evaluators`); acceptance (:mod:`~.acceptance`) and perturbation
(:mod:`~.perturbation`) are callables given to the backend. The random generator is
``random.Random(options.seed)``: same seed, same plan (unless the time limit cuts the search).

Infeasible instances — some UAV cannot reach its end vertex within its budget even alone — are
reported as :attr:`TerminationCondition.INFEASIBLE`; that is a proof (shortest path > budget).
If every UAV can reach its end but no joint start plan respecting the sharing rules is found, the
result is ``COMPLETED`` with no plan (not a proof).
"""

from __future__ import annotations

import math
import random
import time
from typing import TYPE_CHECKING

from taopdp.backends.base import Backend, RawSolution
from taopdp.backends.heuristic import evaluators
from taopdp.backends.heuristic.acceptance import ThresholdAcceptance
from taopdp.backends.heuristic.perturbation import Ruin
from taopdp.backends.heuristic.search import Search, iterated_local_search
from taopdp.backends.heuristic.start import start_routes
from taopdp.backends.heuristic.state import Problem
from taopdp.formulations.base import compose
from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, VertexPrize
from taopdp.plan import SolveOptions, TerminationCondition

if TYPE_CHECKING:
    from collections.abc import Callable

    from taopdp.backends.problem import ProblemData
    from taopdp.formulations.model import Declaration


class GreedyBackend(Backend):
    """Constructive heuristic + iterated local search; no optimality proof, no bound.

    Parameters
    ----------
    iterations
        ILS rounds (perturb and rebuild) after the first local optimum.
    patience
        Stop after this many rounds without a new best plan.
    max_interior, max_span, dfs_cap
        Segment neighbourhood (see :class:`~taopdp.backends.heuristic.search.Search`).
    accept
        Acceptance criterion ``accept(candidate, current, best, round, rounds) -> bool``
        (default :class:`~.acceptance.ThresholdAcceptance`).
    perturb
        Perturbation ``perturb(search, rng)`` (default :class:`~.perturbation.Ruin`).
    """

    name = "greedy"
    summary = "best-ratio construction + iterated local search (segment replacement); no bound"
    terms = frozenset({PairProfit, RepeatedPairProfit, VertexPrize})
    exact = False
    honours = frozenset({"time_limit", "seed"})

    def __init__(self, iterations: int = 200, patience: int = 60, max_interior: int | None = None,
                 max_span: int | None = None, dfs_cap: int = 4000,
                 accept: Callable[[float, float, float, int, int], bool] | None = None,
                 perturb: Callable[[Search, random.Random], None] | None = None) -> None:
        self.iterations = iterations
        self.patience = patience
        self.max_interior = max_interior
        self.max_span = max_span
        self.dfs_cap = dfs_cap
        self.accept = accept if accept is not None else ThresholdAcceptance()
        self.perturb = perturb if perturb is not None else Ruin()

    def version(self) -> str:
        return "2"

    def unsupported(self, declaration: Declaration) -> str | None:
        return super().unsupported(declaration) or evaluators.unsupported(declaration)

    def search(self, data: ProblemData) -> Search:
        """A fresh search on ``data`` with this backend's neighbourhood settings."""
        problem = Problem(data)
        return Search(problem, evaluators.compile_objective(data.declaration, problem),
                      max_interior=self.max_interior, max_span=self.max_span, dfs_cap=self.dfs_cap)

    def _solve(self, data: ProblemData, options: SolveOptions) -> RawSolution:
        t0 = time.perf_counter()
        deadline = t0 + options.time_limit if options.time_limit is not None else math.inf
        search = self.search(data)
        unreachable = search.problem.unreachable_uavs()
        if unreachable:
            msg = "; ".join(f"UAV {u!r}: shortest path {d:.1f} m > budget {b:.1f} m" if math.isfinite(d)
                            else f"UAV {u!r}: end vertex unreachable" for u, d, b in unreachable)
            return RawSolution(TerminationCondition.INFEASIBLE, message=f"infeasible: {msg}")
        routes = start_routes(search.problem)
        if routes is None:
            return RawSolution(TerminationCondition.COMPLETED,
                               message="no feasible start plan found (infeasibility not proven)")
        search.state.set_routes(routes)
        decl = data.declaration
        declared = compose("declared", *decl.objective, sharing=decl.sharing, routes=decl.routes)
        best_plan, best_value, log, timed_out = iterated_local_search(
            search, random.Random(options.seed), iterations=self.iterations, patience=self.patience,
            deadline=deadline, evaluate=lambda plan: declared.evaluate(data.instance, plan),
            accept=self.accept, perturb=self.perturb)
        term = TerminationCondition.TIME_LIMIT if timed_out else TerminationCondition.COMPLETED
        log.append(f"best {best_value:.6f} after {time.perf_counter() - t0:.3f} s")
        return RawSolution(term, plan=best_plan, solver_objective=best_value, log="\n".join(log))
