"""Brute force over every plan of a tiny instance: the reference the exact backends must match."""

from __future__ import annotations

import itertools

from taopdp.formulations.base import BUDGET_TOL, Formulation
from taopdp.instance import UAV, Instance
from taopdp.plan import Plan, Route


def simple_paths(inst: Instance, uav: UAV) -> list[tuple[int, ...]]:
    """Every simple path start -> end within the budget (closed tours and ``(s,)`` when s = e)."""
    net, s, e = inst.network, uav.start, uav.end
    limit = uav.budget * (1 + BUDGET_TOL)
    out: list[tuple[int, ...]] = [(s,)] if s == e else []

    def dfs(path: list[int], t: float) -> None:
        for k in net.out_edges[path[-1]]:
            ed = net.edges[k]
            t2 = t + ed.length / uav.speed
            if t2 > limit:
                continue
            if ed.head == e:
                out.append((*path, e))
            if ed.head != e and ed.head not in path:
                dfs([*path, ed.head], t2)

    dfs([s], 0.0)
    return out


def brute_force_optimum(inst: Instance, form: Formulation) -> float | None:
    """Best objective over every combination of one path per UAV that breaks no rule (None: none)."""
    paths = [simple_paths(inst, u) for u in inst.uavs]
    best = None
    for combo in itertools.product(*paths):
        plan = Plan(tuple(Route(u.id, p) for u, p in zip(inst.uavs, combo, strict=True)))
        if form.violations(inst, plan):
            continue
        value = form.evaluate(inst, plan)
        if best is None or value > best:
            best = value
    return best
