"""Heuristic backend ``alns``: adaptive large neighbourhood search with route recombination.

Road graphs and every objective but prize-only TOP (:meth:`AlnsBackend._solve_road`): start with
``greedy``'s start plan, best-ratio construction, local search and a short iterated local search
(:mod:`taopdp.backends.heuristic`). Then, until the time limit or ``patience`` iterations without
a new best plan: draw a destroy and a repair operator by roulette wheel
(:class:`~.adaptive.RouletteWheel`), destroy (:mod:`~.operators`), repair the touched routes,
accept or reject by simulated annealing (:class:`~.adaptive.Annealing`), and credit both
operators with the segment score of the outcome. A new best plan gets a full local search over all
routes (route exchanges) and is re-evaluated with the declaration's ``evaluate`` (the source of
truth). After ``restart`` iterations without a new best plan the search returns to the best plan
and reheats. On road graphs the segment moves do not count the inner vertices of road chains
(:class:`~.problem.FastProblem`), so one move can reroute a whole chain.

Prize-only objectives on dense graphs (TOP benchmarks; :meth:`AlnsBackend._solve_dense`): the
same adaptive loop on the numpy engine of :mod:`~.dense`.

Route recombination (:mod:`~.pool`), when the objective is a sum of per-route values: every route
built is pooled, and every ``pool_every`` iterations and once at the end (a ``mip_share`` of the
time limit, at most :data:`MIP_RESERVE` seconds, is kept for it) a set-packing MIP over the pool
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

import numpy as np

from taopdp.backends.alns import operators
from taopdp.backends.alns.adaptive import Annealing, RouletteWheel, iteration_outcome
from taopdp.backends.alns.dense import DESTROY as DENSE_DESTROY
from taopdp.backends.alns.dense import DenseEngine
from taopdp.backends.alns.pool import RoutePool, route_valuer
from taopdp.backends.alns.problem import FastProblem
from taopdp.backends.base import Backend, RawSolution
from taopdp.backends.heuristic import evaluators
from taopdp.backends.heuristic.acceptance import ThresholdAcceptance
from taopdp.backends.heuristic.perturbation import Ruin
from taopdp.backends.heuristic.search import Search, iterated_local_search
from taopdp.backends.heuristic.start import start_routes
from taopdp.formulations.base import compose
from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, VertexPrize
from taopdp.plan import SolveOptions, TerminationCondition

if TYPE_CHECKING:
    from taopdp.backends.problem import ProblemData
    from taopdp.formulations.base import Formulation
    from taopdp.formulations.model import Declaration

#: repairs of the dense engine: noise and power of the insertion ratio prize^power / extra length,
#: whether the vertices just removed wait until the first insertions are done
DENSE_REPAIRS = tuple((noise, power, out) for out in (False, True) for noise, power in
                      ((0.0, 1.0), (0.2, 1.0), (0.5, 1.0), (0.2, 2.0)))
#: repair operators: plain, mildly and strongly randomised insertion, all routes at once or one by one
REPAIRS = tuple(operators.Repair(noise, seq) for seq in (False, True) for noise in (0.0, 0.3, 1.0))


#: most seconds kept for the pool MIP at the end (and given to each MIP), whatever the limit
MIP_RESERVE = 0.1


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
        :data:`MIP_RESERVE` seconds) kept for the last one.
    """

    name = "alns"
    summary = "adaptive large neighbourhood search (road-graph destroy/repair, annealing); no bound"
    terms = frozenset({PairProfit, RepeatedPairProfit, VertexPrize})
    exact = False
    honours = frozenset({"time_limit", "seed"})

    def __init__(self, patience: int = 1500, restart: int = 150, start: float = 0.02,
                 cooling: float = 0.99, max_interior: int | None = None, max_span: int | None = None,
                 ils_rounds: int = 30, ils_share: float = 0.4, pool_every: int = 50,
                 mip_share: float = 0.1) -> None:
        self.patience, self.restart = patience, restart
        self.pool_every, self.mip_share = pool_every, mip_share
        self.ils_rounds, self.ils_share = ils_rounds, ils_share
        self.start, self.cooling = start, cooling
        self.max_interior, self.max_span = max_interior, max_span

    def version(self) -> str:
        return "1"

    def settings(self) -> dict:
        return {"patience": self.patience, "restart": self.restart, "start": self.start,
                "cooling": self.cooling, "max_interior": self.max_interior, "max_span": self.max_span,
                "ils_rounds": self.ils_rounds, "ils_share": self.ils_share,
                "pool_every": self.pool_every, "mip_share": self.mip_share}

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
        solve = self._solve_dense if search.dense is not None else self._solve_road
        return solve(search, declared, routes, rng, t0, limit)

    def _solve_road(self, search: Search, declared: Formulation, routes: list[list[int]],
                    rng: random.Random, t0: float, limit: float) -> RawSolution:
        """ILS start, then the ALNS on the heuristic route state with the pool MIP."""
        deadline = t0 + limit
        problem = search.problem
        instance = problem.instance
        evaluate = lambda plan: declared.evaluate(instance, plan)  # noqa: E731
        best_plan, best, _, _ = iterated_local_search(
            search, rng, iterations=self.ils_rounds, patience=self.ils_rounds,
            deadline=min(deadline, t0 + self.ils_share * limit), evaluate=evaluate,
            accept=ThresholdAcceptance(), perturb=Ruin())
        idx = {v: i for i, v in enumerate(problem.ids)}
        search.state.set_routes([[idx[v] for v in r.vertices] for r in best_plan.routes])
        best_routes, ok = search.state.copy_routes(), time.perf_counter() <= deadline
        found_at = time.perf_counter() - t0
        log = [f"start (ILS) {best:.6f} after {found_at:.3f} s"]
        destroy, repair = operators.ROAD_DESTROY, REPAIRS
        dwheel, rwheel = RouletteWheel(len(destroy)), RouletteWheel(len(repair))
        anneal = Annealing(self.start, self.cooling)
        anneal.reheat(best)
        eps, state = problem.eps, search.state
        valuer = route_valuer(search.objective, problem) if self.pool_every else None
        pool = RoutePool(problem, valuer) if valuer is not None else None
        reserve = min(self.mip_share * limit, MIP_RESERVE) if pool is not None else 0.0
        mips = 0
        cur = search.value()

        def recombine(until: float) -> bool:
            """Set-packing MIP over the pool; when its plan beats the best plan, the search goes
            on from it (else it stays where it is). ``True`` if it gave a new best plan."""
            nonlocal best, best_plan, best_routes, found_at, cur, mips
            if pool is None or valuer is None:
                return False
            pool.add(state.routes)
            got = pool.solve(state.routes, until - time.perf_counter())
            if got is None:
                return False
            mips += 1
            if got[0] <= sum(valuer(k, r) for k, r in enumerate(best_routes)) + eps:
                return False
            state.set_routes(got[1])
            search.improve(False, until)
            plan = search.plan()
            true = evaluate(plan)
            cur = search.value()
            if true <= best + eps:
                return False
            best, best_plan, best_routes = true, plan, state.copy_routes()
            found_at = time.perf_counter() - t0
            log.append(f"pool MIP {mips} ({len(pool)} routes): {best:.6f} after {found_at:.3f} s")
            return True

        it = stale = 0
        while ok and stale < self.patience:
            if time.perf_counter() > deadline - reserve:
                ok = False
                break
            it += 1
            stale += 1
            if pool is not None and it % self.pool_every == 0 and recombine(
                    min(deadline, time.perf_counter() + reserve)):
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
                if true > best + eps:
                    best, best_plan, best_routes, stale = true, plan, state.copy_routes(), 0
                    found_at = time.perf_counter() - t0
                    log.append(f"iteration {it}: {best:.6f} after {found_at:.3f} s")
                    new_best = True
            accepted = anneal(val, cur, rng)
            outcome = iteration_outcome(new_best, accepted, val > cur + eps)
            if accepted:
                cur = val
            else:
                state.set_routes(saved)
            dwheel.reward(d, outcome)
            rwheel.reward(r, outcome)
            if stale and stale % self.restart == 0:
                state.set_routes(best_routes)
                cur = search.value()
                anneal.reheat(best)
        if pool is not None and time.perf_counter() < deadline:
            recombine(deadline)
        log.append(f"{it} iterations; best {best:.6f} found after {found_at:.3f} s; "
                   f"destroy weights {[round(w, 2) for w in dwheel.weights]}, "
                   f"repair weights {[round(w, 2) for w in rwheel.weights]}")
        term = TerminationCondition.TIME_LIMIT if not ok else TerminationCondition.COMPLETED
        return RawSolution(term, plan=best_plan, solver_objective=best, log="\n".join(log),
                           info={"iterations": it, "time_to_best": found_at, "pool_mips": mips,
                                 "pool_routes": len(pool) if pool is not None else 0})

    def _solve_dense(self, search: Search, declared: Formulation, routes: list[list[int]],
                     rng: random.Random, t0: float, limit: float) -> RawSolution:
        """The ALNS of :mod:`.dense` (prize-only objective on a dense graph) with the pool MIP."""
        deadline = t0 + limit
        problem = search.problem
        assert search.objective.prizes is not None       # prize-only (Search.dense)
        engine = DenseEngine(problem, search.objective.prizes)
        engine.set_routes(routes)
        gen = np.random.default_rng(rng.getrandbits(32))
        m = len(routes)
        engine.improve(list(range(m)), None, 0.0)
        pool = RoutePool(problem, lambda k, r: engine.route_value(r)) if self.pool_every else None
        reserve = min(self.mip_share * limit, MIP_RESERVE) if pool is not None else 0.0
        best, best_snap = engine.value(), engine.snapshot()
        found_at = time.perf_counter() - t0
        log = [f"start {best:g} after {found_at:.3f} s"]
        repairs = DENSE_REPAIRS
        wheel, rwheel = RouletteWheel(len(DENSE_DESTROY)), RouletteWheel(len(repairs))
        anneal = Annealing(self.start, self.cooling)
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

        while stale < self.patience:
            if time.perf_counter() > deadline - reserve:
                ok = False
                break
            it += 1
            stale += 1
            if pool is not None and it % self.pool_every == 0 and recombine(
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
            if stale and stale % self.restart == 0:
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
        term = TerminationCondition.TIME_LIMIT if not ok else TerminationCondition.COMPLETED
        return RawSolution(term, plan=plan, solver_objective=value, log="\n".join(log),
                           info={"iterations": it, "time_to_best": found_at, "pool_mips": mips,
                                 "pool_routes": len(pool) if pool is not None else 0})
