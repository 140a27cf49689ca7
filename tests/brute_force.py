"""Brute force over every plan of a tiny instance: the reference the exact backends must match.

One implementation for every test folder (``from brute_force import ...`` works anywhere under
``tests/``: pytest puts ``tests/`` on ``sys.path`` when it loads ``tests/conftest.py``).

A plan is one route per UAV (eq. 2-3: start to end; eq. 7: simple, or a closed tour / the stay
``(s,)`` when ``s = e``; eq. 8: within the budget). The optimum is the best ``evaluate`` over the
combinations that :meth:`Formulation.violations` accepts.
"""

from __future__ import annotations

import itertools
import math

from taopdp.formulations.base import BUDGET_TOL, Formulation
from taopdp.instance import UAV, Instance
from taopdp.plan import Plan, Route

__all__ = ["TooMany", "brute_force_optimum", "simple_paths"]


class TooMany(Exception):
    """More route combinations than the caller's ``max_combos``: draw another instance."""


def simple_paths(inst: Instance, uav: UAV) -> list[tuple[int, ...]]:
    """Every simple path start -> end within the budget (closed tours and ``(s,)`` when s = e).

    The budget test is the verifier's (``T (1 + BUDGET_TOL)``, eq. 8); a vertex sequence appears
    once even when parallel edges join the same vertices.
    """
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
    return list(dict.fromkeys(out))


def brute_force_optimum(inst: Instance, form: Formulation, max_combos: int | None = None) -> float | None:
    """Best objective over every combination of one route per UAV that breaks no rule.

    Parameters
    ----------
    inst, form
        The instance and the formulation (its ``violations`` decides feasibility).
    max_combos
        Raise :class:`TooMany` when the product of the per-UAV route counts exceeds it (after
        dropping routes that break a rule on their own); ``None``: no limit.

    Returns
    -------
    float or None
        The optimum; ``None`` when no combination is feasible.
    """
    per_uav = []
    for uav in inst.uavs:
        alone = inst.with_uavs([uav])
        per_uav.append([Route(uav.id, p) for p in simple_paths(inst, uav)
                        if not form.violations(alone, Plan((Route(uav.id, p),)))])
    if max_combos is not None and math.prod(len(r) for r in per_uav) > max_combos:
        raise TooMany(f"{math.prod(len(r) for r in per_uav)} combinations > {max_combos}")
    best = None
    for combo in itertools.product(*per_uav):
        plan = Plan(combo)
        if form.violations(inst, plan):
            continue
        value = form.evaluate(inst, plan)
        if best is None or value > best:
            best = value
    return best
