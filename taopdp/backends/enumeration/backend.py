"""The ``enum`` backend: size check, path enumeration per UAV setting, then the plan search."""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

from taopdp.backends.base import Backend, RawSolution
from taopdp.backends.enumeration.paths import (
    Masks,
    OutOfTime,
    PathSet,
    StepCap,
    TooManyPaths,
    adjacency,
    enumerate_paths,
    estimate_paths,
)
from taopdp.backends.enumeration.search import ConcaveSearch, PackingSearch
from taopdp.backends.enumeration.values import TERMS, PathValues, unsupported_combination
from taopdp.plan import Plan, Route, TerminationCondition

if TYPE_CHECKING:
    from taopdp.backends.enumeration.search import Search
    from taopdp.backends.problem import ProblemData, UavBounds
    from taopdp.formulations.model import Declaration
    from taopdp.plan import SolveOptions


class EnumBackend(Backend):
    """Exact: enumerate every budget-feasible path per UAV, then branch-and-bound set packing."""

    name = "enum"
    summary = "exact path enumeration (DFS with shortest-path pruning) + branch-and-bound set packing"
    terms = TERMS
    exact = True
    honours = frozenset({"time_limit", "gap"})      # deterministic, one thread

    #: Refuse (``ERROR``) when one UAV has more budget-feasible paths than this.
    MAX_PATHS = 2_000_000
    #: Check the clock every this many DFS steps / search nodes.
    _CLOCK_EVERY = 4096
    #: DFS steps after which an unfinished enumeration pauses for the size estimate.
    PROBE_AFTER = 65_536
    #: Random probes of the size estimate (:func:`~.paths.estimate_paths`).
    PROBES = 4096
    #: Refuse before enumerating when the estimate exceeds ``ESTIMATE_MARGIN · MAX_PATHS``.
    ESTIMATE_MARGIN = 2.0

    def unsupported(self, declaration: Declaration) -> str | None:
        return super().unsupported(declaration) or unsupported_combination(declaration)

    # -- public helper -------------------------------------------------------------------------
    def paths(self, data: ProblemData, bounds: UavBounds, deadline: float = math.inf,
              max_steps: float = math.inf) -> PathSet:
        """All candidate paths of one UAV with values and masks (see :mod:`.paths`)."""
        values = PathValues.compile(data)
        return enumerate_paths(bounds, adjacency(data, bounds, values), Masks.build(data, values),
                               data.declaration.sharing.pair_once, self.MAX_PATHS, deadline,
                               self._CLOCK_EVERY, max_steps)

    def _path_sets(self, data: ProblemData, deadline: float) -> tuple[list[PathSet], int]:
        """One path set per UAV (shared by UAVs of the same setting), the number of settings.

        Every setting first gets :attr:`PROBE_AFTER` DFS steps; the unfinished ones are estimated
        before any is enumerated in full, so a network with far too many paths is refused at once.
        """
        values = PathValues.compile(data)
        masks = Masks.build(data, values)
        pair_once = data.declaration.sharing.pair_once
        settings: dict[tuple, tuple[UavBounds, dict]] = {}
        for b in data.uavs:
            key = (b.uav.start, b.uav.end, b.uav.speed, b.uav.budget)
            if key not in settings:
                settings[key] = (b, adjacency(data, b, values))
        done: dict[tuple, PathSet] = {}
        for key, (b, adj) in settings.items():
            try:
                done[key] = enumerate_paths(b, adj, masks, pair_once, self.MAX_PATHS, deadline,
                                            self._CLOCK_EVERY, self.PROBE_AFTER)
            except StepCap:
                est = estimate_paths(b, adj, self.PROBES)
                if est > self.ESTIMATE_MARGIN * self.MAX_PATHS:
                    raise TooManyPaths(est) from None
        for key, (b, adj) in settings.items():
            if key not in done:
                done[key] = enumerate_paths(b, adj, masks, pair_once, self.MAX_PATHS, deadline,
                                            self._CLOCK_EVERY)
        return [done[(b.uav.start, b.uav.end, b.uav.speed, b.uav.budget)] for b in data.uavs], len(done)

    # -- search --------------------------------------------------------------------------------
    def _solve(self, data: ProblemData, options: SolveOptions) -> RawSolution:
        t0 = time.perf_counter()
        deadline = t0 + options.time_limit if options.time_limit is not None else math.inf
        values = PathValues.compile(data)
        uavs = [b.uav for b in data.uavs]
        if not uavs:
            return RawSolution(TerminationCondition.OPTIMAL, Plan(()), bound=values.constant,
                               solver_objective=values.constant)
        try:
            sets, n_settings = self._path_sets(data, deadline)
        except TooManyPaths as exc:
            how = (f"an estimated {exc.estimate:.3g} (random probes of the search tree)"
                   if exc.estimate is not None else "more than")
            return RawSolution(
                TerminationCondition.ERROR,
                message=f"enum: {how} budget-feasible paths for one UAV, above MAX_PATHS = "
                        f"{self.MAX_PATHS:,}; path enumeration does not scale to this network/budget "
                        f"— use backend {_instead(data)}")
        except OutOfTime:
            return RawSolution(TerminationCondition.TIME_LIMIT,
                               message="enum: time limit reached while enumerating paths (no plan)")
        t_enum = time.perf_counter() - t0
        counts = ", ".join(f"{u.id}: {p.enumerated}/{len(p)}" for u, p in zip(uavs, sets, strict=True))
        log = [f"enum: {n_settings} distinct UAV setting(s); paths per UAV (enumerated / kept after "
               f"dominance): {counts}",
               f"enum: enumeration {t_enum:.3f} s"]
        empty = [u.id for u, p in zip(uavs, sets, strict=True) if not len(p)]
        if empty:
            return RawSolution(TerminationCondition.INFEASIBLE, log="\n".join(log),
                               message=f"enum: no budget-feasible route for UAV(s) {', '.join(empty)}")

        # identical UAVs (same path set object) take paths in non-decreasing index order
        same_as_prev = [k > 0 and sets[k] is sets[k - 1] for k in range(len(sets))]
        constant = values.constant
        search: Search
        if values.counts:
            cover = None
            if values.cover is not None:
                free = [v for v in data.instance.network.node_ids if v not in data.depots]
                cover = [values.cover[v] for v in free]
                if min(cover, default=0.0) < 0:
                    return RawSolution(TerminationCondition.ERROR, message=(
                        "enum: negative vertex prizes shared by several UAVs break the submodular "
                        "bound of the search; use backend 'cpsat'"))
            weights = [data.pair_weights[k] for k in data.pair_rep]
            search = ConcaveSearch(sets, same_as_prev, deadline, options.gap, self._CLOCK_EVERY,
                                   values.f if values.betas else None, weights, cover)
        else:
            search = PackingSearch(sets, same_as_prev, deadline, options.gap, self._CLOCK_EVERY)
        search.run()
        log.append(f"enum: search {search.nodes} nodes, {time.perf_counter() - t0 - t_enum:.3f} s")
        if search.choice is None:
            if search.timed_out:
                return RawSolution(TerminationCondition.TIME_LIMIT, log="\n".join(log),
                                   bound=search.bound + constant,
                                   message="enum: time limit reached before a plan was found")
            return RawSolution(TerminationCondition.INFEASIBLE, log="\n".join(log),
                               message="enum: the UAVs' paths cannot be combined into a plan "
                                       "(every combination breaks the sharing rule)")
        plan = Plan(tuple(Route(u.id, sets[k].vertices[i])
                          for k, (u, i) in enumerate(zip(uavs, search.choice, strict=True))))
        term = TerminationCondition.TIME_LIMIT if search.timed_out else TerminationCondition.OPTIMAL
        return RawSolution(term, plan, bound=search.bound + constant,
                           solver_objective=search.best + constant, log="\n".join(log))


def _instead(data: ProblemData) -> str:
    """The backends to name when enumeration does not scale: an exact one that compiles the
    declaration (``bnp``, else ``cpsat``) and the heuristic ``alns``."""
    from taopdp.backends import get_backend

    exact = "bnp" if get_backend("bnp").unsupported(data.declaration) is None else "cpsat"
    heuristic = " or 'alns' (heuristic)" if get_backend("alns").unsupported(data.declaration) is None else ""
    return f"'{exact}' (exact){heuristic}"
