"""Exact route-based backend ``bnp``: branch-and-price over routes (column generation).

The plan is a set packing of routes (Boussier, Feillet & Gendreau 2007; Keshtkaran et al. 2016
for TOP): one budget-feasible elementary route per UAV (eqs. 2–4, 7, 8), each undirected pair at
most once (eq. 5, PAIR_ONCE) and / or each non-depot vertex at most once (VERTEX_ONCE). The
objective (eq. 1) must be separable over routes:

- :class:`~taopdp.formulations.terms.PairProfit` (with or without decay) under any sharing rule
  (every traversal counts);
- :class:`~taopdp.formulations.terms.VertexPrize` (with or without decay) under VERTEX_ONCE,
  where the earliest arrival at a vertex is that of its only visitor.

:class:`~taopdp.formulations.terms.RepeatedPairProfit` is refused: its concave value of the
visit count couples the routes, which is no set packing. Modules: :mod:`.network` (terms → arc
values), :mod:`.completion` (completion bounds), :mod:`.pricing` (labelling, ng-route / DSSR),
:mod:`.master` (HiGHS master LP / MIP), :mod:`.search` (branch-and-price).

The result reports the best plan, the bound (valid at every moment, also on ``TIME_LIMIT``) and
``info = {"root_bound", "root_solved", "columns", "nodes", "mip_runs", "labels", "cuts"}``
(``root_bound``: the root LP bound with its subset-row cuts, or its Lagrangian bound so far when
the time limit came first; ``cuts``: subset-row cuts separated).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

from taopdp.backends.base import Backend, RawSolution
from taopdp.backends.bnp.network import plan_constant
from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, VertexPrize
from taopdp.plan import Plan, Route, TerminationCondition

if TYPE_CHECKING:
    from taopdp.backends.problem import ProblemData
    from taopdp.formulations.model import Declaration
    from taopdp.plan import SolveOptions


class BnpBackend(Backend):
    """Branch-and-price: HiGHS master over route columns, labelling pricing, best-bound tree."""

    name = "bnp"
    summary = "branch-and-price over routes (HiGHS master, ng-route/DSSR labelling, completion bounds)"
    terms = frozenset({PairProfit, VertexPrize})
    exact = True
    honours = frozenset({"time_limit", "gap"})

    def available(self) -> bool:
        try:
            import highspy  # noqa: F401
        except ImportError:
            return False
        return True

    def version(self) -> str:
        import highspy

        h = highspy.Highs()
        return f"highs {h.version()}"

    def unsupported(self, declaration: Declaration) -> str | None:
        for term in declaration.objective:
            if isinstance(term, RepeatedPairProfit):
                return (f"objective term {term!r} (its concave value of the visit count couples the "
                        f"routes: not a set packing of routes)")
        reason = super().unsupported(declaration)
        if reason is not None:
            return reason
        if not declaration.sharing.vertex_once:
            for term in declaration.objective:
                if isinstance(term, VertexPrize):
                    return (f"objective term {term!r} together with sharing '{declaration.sharing.describe()}' "
                            f"(a vertex visited by several UAVs is collected once: not separable over routes; "
                            f"needs VERTEX_ONCE)")
        return None

    def _solve(self, data: ProblemData, options: SolveOptions) -> RawSolution:
        from taopdp.backends.bnp.compiled import warm_up
        from taopdp.backends.bnp.search import BranchAndPrice

        warm_up()                                 # numba's compile or cache load: not the search's time
        t0 = time.perf_counter()
        deadline = t0 + options.time_limit if options.time_limit is not None else math.inf
        if not data.uavs:
            return RawSolution(TerminationCondition.OPTIMAL, Plan(()), bound=0.0, solver_objective=0.0)
        stuck = [b.uav.id for b in data.uavs if not b.feasible]
        if stuck:
            return RawSolution(TerminationCondition.INFEASIBLE,
                               message=f"bnp: no budget-feasible route for UAV(s) {', '.join(stuck)}")
        const = plan_constant(data)
        bp = BranchAndPrice(data, deadline, options.gap or 0.0)
        finished, bound = bp.run()
        info = {"root_bound": None if bp.root_bound is None else bp.root_bound + const,
                "root_solved": bp.root_solved,
                "columns": len(bp.pool), "nodes": bp.nodes, "mip_runs": bp.mip_runs, "labels": bp.labels,
                "cuts": len(bp.cuts)}
        log = (f"bnp: {len(bp.classes)} UAV class(es), {len(bp.pool)} columns, {bp.nodes} nodes, "
               f"{bp.mip_runs} restricted MIPs, {time.perf_counter() - t0:.3f} s")
        routes = bp.plan_routes()
        if routes is None:
            if finished:
                return RawSolution(TerminationCondition.INFEASIBLE, log=log, info=info,
                                   message="bnp: the UAVs' routes cannot be combined into a plan")
            return RawSolution(TerminationCondition.TIME_LIMIT, bound=bound + const, log=log, info=info,
                               message="bnp: time limit reached before a plan was found")
        plan = Plan(tuple(Route(data.uavs[k].uav.id, vs) for k, vs in sorted(routes)))
        term = TerminationCondition.OPTIMAL if finished else TerminationCondition.TIME_LIMIT
        return RawSolution(term, plan, bound=max(bound, bp.best) + const, solver_objective=bp.best + const,
                           log=log, info=info)
