"""A first plan, or a proof that there is none: the arc-flow feasibility MILP (HiGHS).

When the quickest routes of :meth:`~.search.BranchAndPrice._initial_routes` do not combine into
a plan (a sparse road graph whose UAVs compete for the same bridges), the column generation may
run for long with artificial columns in the master and no incumbent. This MILP asks only whether
a plan exists: per UAV with an open route one unit of flow ``s_k → e_k`` over its usable arcs
(eq. 2–4), its flight time within the budget (eq. 8), each undirected pair at most once over all
UAVs (eq. 5) and / or each non-depot vertex entered at most once (VERTEX_ONCE). UAVs with a closed
tour stay at their depot, which uses nothing. The subtour rows (eq. 7) are left out:

- a flow that satisfies the rows contains an ``s_k → e_k`` path on a subset of its arcs (walk
  from ``s_k`` along the flow and cut every loop), which keeps the budget and the sharing rows,
  so the routes read off the flow form a plan;
- without plan, the relaxation is infeasible, so HiGHS' "infeasible" proves that no plan exists.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import highspy
import numpy as np

if TYPE_CHECKING:
    from taopdp.backends.bnp.network import PricingNetwork


def flow_plan(nets: list[PricingNetwork], pair_once: bool, vertex_once: bool, depots: frozenset[int] | set[int],
              time_limit: float) -> list[tuple[int, ...]] | None | bool:
    """Routes (arc lists, one per network in ``nets``) of some plan, ``False`` when no plan exists,
    ``None`` when HiGHS decided nothing within ``time_limit`` seconds."""
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    h.setOptionValue("time_limit", max(time_limit, 0.05))
    h.setOptionValue("mip_rel_gap", 1.0)                   # any plan will do
    offset: list[int] = []
    n = 0
    open_ = [net.start != net.end for net in nets]
    for net, op in zip(nets, open_, strict=True):
        offset.append(n)
        n += net.n_arcs if op else 0
    if n == 0:
        return [() for _ in nets]
    h.addVars(n, np.zeros(n), np.ones(n))
    h.changeColsIntegrality(n, np.arange(n, dtype=np.int32), np.array([highspy.HighsVarType.kInteger] * n))
    shared: dict[tuple[str, int], list[int]] = {}

    def row(lo: float, hi: float, idx: list[int], val: list[float]) -> None:
        h.addRow(lo, hi, len(idx), np.array(idx, dtype=np.int32), np.array(val))

    for net, op, off in zip(nets, open_, offset, strict=True):
        if not op:
            continue
        flow: dict[int, tuple[list[int], list[float]]] = {v: ([], []) for v in net.out}
        for a in range(net.n_arcs):
            for v, sign in ((net.tail[a], 1.0), (net.head[a], -1.0)):
                flow[v][0].append(off + a)
                flow[v][1].append(sign)
            if pair_once:
                shared.setdefault(("pair", net.pair[a]), []).append(off + a)
            if vertex_once and net.head[a] not in depots:
                shared.setdefault(("vertex", net.head[a]), []).append(off + a)
        for v, (idx, val) in flow.items():                 # eqs. 2–4: one unit s -> e
            rhs = (v == net.start) - (v == net.end)
            if idx:
                row(rhs, rhs, idx, val)
        row(0.0, net.bounds.limit, [off + a for a in range(net.n_arcs)], list(net.dt))    # eq. 8
    for idx in shared.values():                            # eq. 5 / VERTEX_ONCE
        row(0.0, 1.0, idx, [1.0] * len(idx))
    h.run()
    status = h.getModelStatus()
    if status == highspy.HighsModelStatus.kInfeasible:
        return False
    if h.getInfo().primal_solution_status != 2:            # kSolutionStatusFeasible
        return None
    x = h.getSolution().col_value
    return [_path(net, [a for a in range(net.n_arcs) if x[off + a] > 0.5]) if op else ()
            for net, op, off in zip(nets, open_, offset, strict=True)]


def _path(net: PricingNetwork, arcs: list[int]) -> tuple[int, ...]:
    """The ``s → e`` path inside a unit flow: follow it from s, cutting each loop when it closes."""
    out: dict[int, list[int]] = {}
    for a in arcs:
        out.setdefault(net.tail[a], []).append(a)
    path: list[int] = []
    at = {net.start: 0}
    v = net.start
    while v != net.end:
        a = out[v].pop()
        v = net.head[a]
        if v in at:                                        # a loop closes at v: drop it
            k = at[v]
            del path[k:]
            at = {u: i for u, i in at.items() if i <= k}
        else:
            path.append(a)
            at[v] = len(path)
    return tuple(path)
