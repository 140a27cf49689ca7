"""Construction, local search (variable neighbourhood descent) and the iterated local search.

1. Construction (:meth:`Search.improve` with ``ratio``): apply the move with the best gain per
   extra flight length until none gains.
2. Local search: apply the move with the best gain (ties: shorter flight) until none improves;
   for time-dependent objectives (decaying terms) a small segment neighbourhood first, then a
   large one at each of its local optima (variable neighbourhood descent). When no segment
   replacement improves: 2-opt (dense graphs), then route exchanges.
3. ILS (:func:`iterated_local_search`): perturb, rebuild by a randomised 1 and by 2, ask the
   acceptance criterion whether to keep the rebuilt plan, keep the best plan found.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

from taopdp.backends.heuristic.moves import DenseNodeMoves, Exchanges, Replace, SegmentReplacement, TwoOpt
from taopdp.backends.heuristic.state import RouteState

if TYPE_CHECKING:
    import random
    from collections.abc import Callable

    from taopdp.backends.heuristic.state import Problem
    from taopdp.plan import Plan

#: Randomised construction in the ILS: each gain/length ratio is scaled by U[1, 1 + NOISE).
NOISE = 0.5


class Search:
    """Routes, objective evaluator and neighbourhoods of one solve.

    Parameters
    ----------
    problem
        The static problem (:class:`~taopdp.backends.heuristic.state.Problem`).
    objective
        The declaration's delta evaluator (:func:`~.evaluators.compile_objective`).
    max_interior, max_span
        Fix one segment neighbourhood (most intermediate vertices of a replacement path, most
        edges of the replaced segment). Default from the graph's mean out-degree ``g``:
        ``(min(6, log 3000 / log g), ≤ 5)``, preceded for time-dependent objectives by
        ``(min(4, log 300 / log g), ≤ 3)``.
    dfs_cap
        Most search-tree nodes per replacement-path search.
    """

    def __init__(self, problem: Problem, objective, *, max_interior: int | None = None,
                 max_span: int | None = None, dfs_cap: int = 4000) -> None:
        self.problem, self.objective = problem, objective
        self.state = RouteState(problem)
        log_deg = math.log(problem.avg_degree)
        small = max(1, min(4, int(math.log(300) / log_deg)))
        large = max(small, min(6, int(math.log(3000) / log_deg)))
        levels = [(large, min(5, large + 2))]
        if objective.time_dependent:
            levels.insert(0, (small, min(3, small + 2)))
        if max_interior is not None or max_span is not None:
            m = max_interior if max_interior is not None else large
            levels = [(m, max_span if max_span is not None else min(5, m + 2))]
        self.levels = list(dict.fromkeys(levels))
        self.segments = SegmentReplacement(objective, dfs_cap)
        self.segments.M, self.segments.span = self.levels[0]
        # vectorised moves need a prize-only objective without decay and no pair rule to check
        dense_ok = problem.dense and objective.prizes is not None and not problem.sharing.pair_once
        self.dense = DenseNodeMoves(self.state, objective.prizes) if dense_ok else None
        self.two_opt = TwoOpt(objective, self.dense) if problem.dense else None
        # under vertex-once routes share only depots: nothing to exchange
        self.exchanges = None if problem.sharing.vertex_once else Exchanges(objective)

    def value(self) -> float:
        """Objective of the current routes (equals the formulation's ``evaluate`` of the plan)."""
        return self.objective.value(self.state)

    def plan(self) -> Plan:
        return self.state.plan()

    def sweep(self, ratio: bool, rng: random.Random | None = None, noise: float = 0.0):
        """The best move of the current neighbourhood, or ``None``.

        ``ratio``: best gain per extra length (construction), else best gain (local search), with
        2-opt (dense graphs) and route exchanges when no segment replacement improves. With
        ``rng`` and ``noise`` each ratio is scaled by a random factor in ``[1, 1 + noise)``.
        """
        state = self.state
        best = None
        bar = 0.0 if ratio else self.problem.eps
        if self.dense is not None:
            best = self.dense.sweep(state, ratio, bar, rng, noise)
        else:
            seg = self.segments
            for k in range(len(state.routes)):
                for p, q in seg.segments(state, k):
                    f = 1.0 + noise * rng.random() if rng is not None else 1.0
                    c = seg.best(state, k, p, q, ratio, bar if best is None else best.key, f)
                    if c is not None:
                        best = c
        if best is None and not ratio and self.two_opt is not None:
            for k in range(len(state.routes)):
                c = self.two_opt.best(state, k, bar if best is None else best.key)
                if c is not None:
                    best = c
        if best is not None:
            return best
        if not ratio and len(state.routes) > 1 and self.exchanges is not None:
            return self.exchanges.best(state)
        return None

    def improve(self, ratio: bool, deadline: float, rng: random.Random | None = None,
                noise: float = 0.0) -> bool:
        """Apply best moves until none gains; ``False`` if the deadline passed.

        Local search (``ratio`` false) uses the first segment neighbourhood and, at its local
        optima, the last one (variable neighbourhood descent).
        """
        if self.dense is not None:
            self.dense.reset()
        seg = self.segments
        while True:
            if time.perf_counter() > deadline:
                return False
            move = self.sweep(ratio, rng, noise)
            if move is None and not ratio and len(self.levels) > 1:
                seg.M, seg.span = self.levels[-1]
                move = self.sweep(False)
                seg.M, seg.span = self.levels[0]
            if move is None:
                return True
            if self.dense is not None:
                if isinstance(move, Replace):
                    self.dense.moved(self.state, move)
                else:
                    self.dense.reset()
            move.apply(self.state)


def iterated_local_search(search: Search, rng: random.Random, *, iterations: int, patience: int,
                          deadline: float, evaluate: Callable[[Plan], float],
                          accept: Callable[[float, float, float, int, int], bool],
                          perturb: Callable[[Search, random.Random], None]):
    """Construction + local search, then ILS rounds (``perturb``, randomised construction, local
    search, ``accept``). Stops after ``iterations`` rounds, ``patience`` rounds without a new best
    plan, or at ``deadline``.

    ``evaluate`` (the declaration's objective of a plan) decides which plan is the best one.
    Returns ``(best plan, its value, log lines, timed out)``.
    """
    log = []
    eps = search.problem.eps
    state = search.state
    ok = search.improve(True, deadline) and search.improve(False, deadline)
    cur_routes, cur_val = state.copy_routes(), search.value()
    best_plan = search.plan()
    best_val = evaluate(best_plan)
    log.append(f"local optimum {best_val:.6f}")
    stale = rounds = 0
    for it in range(iterations):
        if not ok or stale >= patience:
            break
        rounds += 1
        perturb(search, rng)
        ok = search.improve(True, deadline, rng, NOISE) and search.improve(False, deadline)
        val = search.value()
        if val > best_val + eps:
            plan = search.plan()
            true_val = evaluate(plan)
            if true_val > best_val + eps:
                best_plan, best_val, stale = plan, true_val, 0
                log.append(f"iteration {it}: {best_val:.6f}")
            else:
                stale += 1
        else:
            stale += 1
        if accept(val, cur_val, best_val, it, iterations):
            cur_routes, cur_val = state.copy_routes(), val
        else:
            state.set_routes(cur_routes)
    log.append(f"{rounds} ILS rounds")
    return best_plan, best_val, log, not ok
