"""The ALNS of ``alns`` on road graphs and for every objective but prize-only TOP.

Start with ``greedy``'s start plan and a short iterated local search
(:mod:`taopdp.backends.heuristic`). When the objective is a sum of route values (the pool of
:mod:`~.pool` exists) and ``bnp``'s pricing network compiles its terms (:mod:`~.reopt`): block
coordinate ascent (each route replaced by its best route against the others, then local search),
column generation over the pool and the set-packing MIP (:data:`CG_ROUNDS` rounds or fewer for
many UAVs, at most :data:`CG_SHARE` of the time limit), then up to :data:`RESTARTS` restarts by
randomised rounding of the pool's LP relaxation (:class:`~.reopt.Rounding`, at most
:data:`RESTART_SHARE` of the time limit); every route they build is pooled. Then, until the time
limit or ``patience`` iterations without a new best plan: draw a destroy and a repair operator by
roulette wheel (:class:`~.adaptive.RouletteWheel`; the destroy operators of :mod:`~.operators` and the
destroy-and-rebuild ones of :mod:`~.reopt`), destroy, repair the touched routes, accept or reject
by simulated annealing (:class:`~.adaptive.Annealing`), and credit both operators with the segment
score of the outcome. A new best plan gets a full local search over all routes (route exchanges)
and the coordinate ascent, and is re-evaluated with the declaration's ``evaluate`` (the source of
truth). After ``restart`` iterations without a new best plan the search returns to the best plan
and reheats. Every ``pool_every`` iterations (after one more round of column generation), and once
at the end, the set-packing MIP recombines the pooled routes.
"""

from __future__ import annotations

import random
import time
from typing import TYPE_CHECKING

from taopdp.backends.alns import operators
from taopdp.backends.alns.adaptive import Annealing, RouletteWheel, iteration_outcome, loop_result
from taopdp.backends.alns.pool import MIP_RESERVE, RoutePool, route_valuer
from taopdp.backends.alns.problem import FastProblem
from taopdp.backends.alns.reopt import Reoptimise, Restart, Rounding, descend, generate, route_optimiser
from taopdp.backends.base import RawSolution
from taopdp.backends.heuristic.acceptance import ThresholdAcceptance
from taopdp.backends.heuristic.perturbation import Ruin
from taopdp.backends.heuristic.search import Search, iterated_local_search

if TYPE_CHECKING:
    from taopdp.backends.alns.backend import AlnsBackend
    from taopdp.formulations.base import Formulation
    from taopdp.plan import Plan

#: share of the time limit one exact single-route labelling may take (:mod:`~.reopt`)
EXACT_SHARE = 0.1
#: :class:`~.reopt.Reoptimise` operators: (routes reset first, best routes drawn from)
REOPTIMISE = ((0, 3), (1, 1))
#: column generation at the start: most rounds, pricing runs (one per UAV and round; at least two
#: rounds), and the share of the time limit they may take (with 10 UAVs the MIP over many rounds'
#: routes took the time the restarts use better: anaheim-fleet10 129.15 after 8 rounds, 135.85 after 2)
CG_ROUNDS, CG_CALLS, CG_SHARE = 8, 24, 0.5
#: restarts by randomised rounding of the pool's LP after the column generation
#: (:class:`~.reopt.Rounding`): most restarts, share of the time limit
RESTARTS, RESTART_SHARE = 64, 0.75
#: best routes each route of a :class:`~.reopt.Restart` is drawn from
RESTART_CHOICE = 3
#: shortest time limit HiGHS is given for a pool MIP (:meth:`~taopdp.backends.bnp.master.Master.solve_mip`)
MIP_FLOOR = 0.05
#: repair operators: plain, mildly and strongly randomised insertion, all routes at once or one by one
REPAIRS = tuple(operators.Repair(noise, seq) for seq in (False, True) for noise in (0.0, 0.3, 1.0))


def solve_road(backend: AlnsBackend, search: Search, declared: Formulation, routes: list[list[int]],
               rng: random.Random, t0: float, limit: float) -> RawSolution:
    """ILS start, coordinate ascent, column generation and restarts, then the ALNS on the
    heuristic route state with the pool MIP."""
    deadline = t0 + limit
    problem = search.problem
    instance = problem.instance
    evaluate = lambda plan: declared.evaluate(instance, plan)  # noqa: E731
    best_plan, best, _, _ = iterated_local_search(
        search, rng, iterations=backend.ils_rounds, patience=backend.ils_rounds,
        deadline=min(deadline, t0 + backend.ils_share * limit), evaluate=evaluate,
        accept=ThresholdAcceptance(), perturb=Ruin())
    idx = {v: i for i, v in enumerate(problem.ids)}
    search.state.set_routes([[idx[v] for v in r.vertices] for r in best_plan.routes])
    best_routes, ok = search.state.copy_routes(), time.perf_counter() <= deadline
    found_at = time.perf_counter() - t0
    log = [f"start (ILS) {best:.6f} after {found_at:.3f} s"]
    destroy: tuple[operators.Destroy, ...] = operators.ROAD_DESTROY
    repair = REPAIRS
    anneal = Annealing(backend.start, backend.cooling)
    anneal.reheat(best)
    eps, state = problem.eps, search.state

    def take(plan: Plan, true: float, what: str) -> bool:
        """``plan`` (of true value ``true``, the route state's) becomes the best plan if it beats
        it; logged as ``what``. ``True`` if it did."""
        nonlocal best, best_plan, best_routes, found_at
        if true <= best + eps:
            return False
        best, best_plan, best_routes = true, plan, state.copy_routes()
        found_at = time.perf_counter() - t0
        log.append(f"{what} {best:.6f} after {found_at:.3f} s")
        return True

    valuer = route_valuer(search.objective, problem) if backend.pool_every else None
    pool = RoutePool(problem, valuer) if valuer is not None else None
    reserve = min(backend.mip_share * limit, MIP_RESERVE) if pool is not None else 0.0
    mips = 0
    opt = (route_optimiser(problem.data, problem, EXACT_SHARE * limit)
           if pool is not None and isinstance(problem, FastProblem) else None)
    if opt is not None and pool is not None:
        pool.add(state.routes)
        if descend(search, opt, pool, deadline - reserve):
            plan = search.plan()
            if not take(plan, evaluate(plan), "route re-optimisation"):
                state.set_routes(best_routes)
        destroy += (*(Reoptimise(opt, pool, drop, choice, deadline - reserve) for drop, choice in REOPTIMISE),
                    Restart(opt, pool, routes, RESTART_CHOICE, deadline - reserve))
    dwheel, rwheel = RouletteWheel(len(destroy)), RouletteWheel(len(repair))
    cur = search.value()

    def recombine(until: float, rounds: int, cg_until: float) -> bool:
        """``rounds`` rounds of column generation (until ``cg_until``), then the set-packing MIP
        over the pool (until ``until``); when its plan beats the best plan, the search goes on
        from it (else it stays where it is). ``True`` if it gave a new best plan."""
        nonlocal cur, mips
        if pool is None or valuer is None:
            return False
        pool.add(state.routes)
        if opt is not None:
            generate(pool, opt, state.routes, rounds, cg_until)
        if until - time.perf_counter() < MIP_FLOOR:       # the MIP would outlast ``until``
            return False
        got = pool.solve(state.routes, until - time.perf_counter())
        if got is None:
            return False
        mips += 1
        if got[0] <= sum(valuer(k, r) for k, r in enumerate(best_routes)) + eps:
            return False
        state.set_routes(got[1])
        search.improve(False, until)
        plan = search.plan()
        cur = search.value()
        return take(plan, evaluate(plan), f"pool MIP {mips} ({len(pool)} routes):")

    if opt is not None and pool is not None:
        cg_until = min(deadline - reserve, time.perf_counter() + CG_SHARE * limit)
        rounds = min(CG_ROUNDS, max(2, CG_CALLS // len(state.routes)))
        recombine(min(deadline, cg_until + reserve), rounds, cg_until)
        log.append(f"column generation: {len(pool)} routes after {time.perf_counter() - t0:.3f} s")
    if opt is not None and pool is not None and RESTART_SHARE > 0:
        until = min(deadline - reserve, time.perf_counter() + RESTART_SHARE * limit)
        rounding, restarts = Rounding(opt, pool, routes, RESTART_CHOICE, until), 0
        while restarts < RESTARTS and time.perf_counter() < until:
            rounding(search, rng)
            restarts += 1
            if search.value() > best + eps:
                plan = search.plan()
                take(plan, evaluate(plan), f"restart {restarts}:")
        state.set_routes(best_routes)
        cur = search.value()
    it = stale = 0
    while ok and stale < backend.patience:
        if time.perf_counter() > deadline - reserve:
            ok = False
            break
        it += 1
        stale += 1
        if pool is not None and it % backend.pool_every == 0 and recombine(
                min(deadline, time.perf_counter() + reserve), 1, deadline - reserve):
            stale = 0
            anneal.reheat(best)
        d, r = dwheel.pick(rng), rwheel.pick(rng)
        saved = state.copy_routes()
        touched = destroy[d](search, rng)
        if touched is None:
            dwheel.reward(d, "rejected")
            continue
        ok = repair[r](search, touched, rng, deadline - reserve)
        if pool is not None:
            pool.add(state.routes)
        val = search.value()
        new_best = False
        if val > best + eps:
            ok = ok and search.improve(False, deadline - reserve)
            val = search.value()
            plan = search.plan()
            true = evaluate(plan)
            if true > best + eps and opt is not None and pool is not None \
                    and descend(search, opt, pool, deadline - reserve):
                val = search.value()
                plan = search.plan()
                true = evaluate(plan)
            if take(plan, true, f"iteration {it}:"):
                stale, new_best = 0, True
        accepted = anneal(val, cur, rng)
        outcome = iteration_outcome(new_best, accepted, val > cur + eps)
        if accepted:
            cur = val
        else:
            state.set_routes(saved)
        dwheel.reward(d, outcome)
        rwheel.reward(r, outcome)
        if stale and stale % backend.restart == 0:
            state.set_routes(best_routes)
            cur = search.value()
            anneal.reheat(best)
    if pool is not None and time.perf_counter() < deadline:
        recombine(deadline, 0, deadline)
    log.append(f"{it} iterations; best {best:.6f} found after {found_at:.3f} s; "
               f"destroy weights {[round(w, 2) for w in dwheel.weights]}, "
               f"repair weights {[round(w, 2) for w in rwheel.weights]}")
    return loop_result(ok, best_plan, best, log, it, found_at, mips, pool)
