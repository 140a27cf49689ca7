"""The ALNS of ``alns`` for prize-only objectives on dense graphs (the TOP benchmarks).

The adaptive loop of :mod:`~.road_search` (roulette wheels, annealing, restarts, optionally the
pool MIP of :mod:`~.pool`) on the engine of :mod:`~.dense`, whose repair and local search are
compiled (:mod:`~.dense_jit`; compiled or loaded from numba's cache before the clock starts).
"""

from __future__ import annotations

import random
import time
from typing import TYPE_CHECKING

import numpy as np

from taopdp.backends.alns.adaptive import Annealing, RouletteWheel, iteration_outcome, loop_result
from taopdp.backends.alns.dense import DESTROY as DENSE_DESTROY
from taopdp.backends.alns.dense import DenseEngine
from taopdp.backends.alns.pool import MIP_RESERVE, RoutePool
from taopdp.backends.base import RawSolution

if TYPE_CHECKING:
    from taopdp.backends.alns.backend import AlnsBackend
    from taopdp.backends.heuristic.search import Search
    from taopdp.formulations.base import Formulation

#: repairs of the dense engine: noise and power of the insertion ratio prize^power / extra length,
#: whether the vertices just removed wait until the first insertions are done
DENSE_REPAIRS = tuple((noise, power, out) for out in (False, True) for noise, power in
                      ((0.0, 1.0), (0.2, 1.0), (0.5, 1.0), (0.2, 2.0)))
#: the dense loop's patience is ``patience`` times this: its iterations are compiled and cost
#: about a tenth of a road-graph iteration (0.1-0.3 ms on the Chao set)
PATIENCE_SCALE = 5


def solve_dense(backend: AlnsBackend, search: Search, declared: Formulation, routes: list[list[int]],
                rng: random.Random, t0: float, limit: float) -> RawSolution:
    """The ALNS of :mod:`.dense` (prize-only objective on a dense graph), with the pool MIP when
    ``backend.dense_pool_every`` is set."""
    t = time.perf_counter()            # numba's import and compile or cache load are not the search's
    from taopdp.backends.alns.dense_jit import warm_up

    warm_up()
    t0 += time.perf_counter() - t
    deadline = t0 + limit
    problem = search.problem
    assert search.objective.prizes is not None       # prize-only (Search.dense)
    engine = DenseEngine(problem, search.objective.prizes)
    engine.set_routes(routes)
    gen = np.random.default_rng(rng.getrandbits(32))
    m = len(routes)
    engine.improve(list(range(m)), None, 0.0)
    pool = RoutePool(problem, lambda k, r: engine.route_value(r)) if backend.dense_pool_every else None
    reserve = min(backend.mip_share * limit, MIP_RESERVE) if pool is not None else 0.0
    best, best_snap = engine.value(), engine.snapshot()
    found_at = time.perf_counter() - t0
    log = [f"start {best:g} after {found_at:.3f} s"]
    repairs = DENSE_REPAIRS
    wheel, rwheel = RouletteWheel(len(DENSE_DESTROY)), RouletteWheel(len(repairs))
    anneal = Annealing(backend.dense_start, backend.cooling)
    anneal.reheat(best)
    cur, eps = best, problem.eps
    it = stale = mips = 0
    ok = True

    def recombine(until: float) -> bool:
        """Set-packing MIP over the pool; when its plan beats the best plan, the engine
        goes on from it and ``True`` (else the engine stays where it is)."""
        nonlocal mips, cur, best, best_snap, found_at
        if pool is None:
            return False
        pool.add(engine.export())
        got = pool.solve(engine.export(), until - time.perf_counter())
        if got is None:
            return False
        mips += 1
        if got[0] <= best + eps:
            return False
        engine.set_routes(got[1])
        engine.improve([], None, 0.0)
        best = cur = engine.value()
        best_snap = engine.snapshot()
        found_at = time.perf_counter() - t0
        log.append(f"pool MIP {mips} ({len(pool)} routes): {best:g} after {found_at:.3f} s")
        return True

    while stale < backend.patience * PATIENCE_SCALE:
        if time.perf_counter() > deadline - reserve:
            ok = False
            break
        it += 1
        stale += 1
        if pool is not None and it % backend.dense_pool_every == 0 and recombine(
                min(deadline, time.perf_counter() + reserve)):
            stale = 0
            anneal.reheat(best)
        d, rp = wheel.pick(rng), rwheel.pick(rng)
        saved = engine.snapshot()
        touched = DENSE_DESTROY[d](engine, rng)
        if not touched:
            wheel.reward(d, "rejected")
            continue
        engine.improve(touched, gen, *repairs[rp])
        val = engine.value()
        if pool is not None:
            pool.add(engine.export())
        new_best = False
        if val > best + eps:
            best, best_snap, stale = val, engine.snapshot(), 0
            found_at = time.perf_counter() - t0
            log.append(f"iteration {it}: {best:g} after {found_at:.3f} s")
            new_best = True
        accepted = anneal(val, cur, rng)
        outcome = iteration_outcome(new_best, accepted, val > cur + eps)
        if accepted:
            cur = val
        else:
            engine.restore(saved)
        wheel.reward(d, outcome)
        rwheel.reward(rp, outcome)
        if stale and stale % backend.restart == 0:
            engine.restore(best_snap)
            cur = best
            anneal.reheat(best)
    if pool is not None and time.perf_counter() < deadline:
        recombine(deadline)
    engine.restore(best_snap)
    search.state.set_routes(engine.export())
    plan = search.plan()
    value = declared.evaluate(problem.instance, plan)
    log.append(f"{it} iterations; best {value:g} found after {found_at:.3f} s; "
               f"destroy weights {[round(w, 2) for w in wheel.weights]}")
    return loop_result(ok, plan, value, log, it, found_at, mips, pool)
