"""Independent check of a plan: routes, budgets, visit rules and the objective, backend-free."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from taopdp.formulations.base import Formulation
    from taopdp.instance import Instance
    from taopdp.plan import Plan

#: Absolute + relative tolerance when a claimed objective is compared with the recomputed one.
OBJ_TOL = 1e-6


@dataclass
class Verdict:
    """Outcome of :func:`verify_plan`: ``ok`` iff no violation was found."""

    violations: list[str] = field(default_factory=list)
    objective: float | None = None
    notes: list[str] = field(default_factory=list)   # facts worth telling that are no violation

    @property
    def ok(self) -> bool:
        return not self.violations


def verify_plan(instance: Instance, formulation: Formulation, plan: Plan,
                claimed_objective: float | None = None) -> Verdict:
    """List every violation of ``formulation``'s rules by ``plan`` and recompute its objective.

    Checks: one route per UAV, starting at its start and ending at its end vertex (eqs. 2–3),
    consecutive vertices joined by existing edges, simple paths (eq. 7), flight time within the
    budget (eq. 8), the formulation's visit rule (eq. 5 for TAOP/TAOP-DP, one visit per vertex
    for TOP), and — when given — that the claimed objective equals the recomputed one.
    """
    v = Verdict(violations=formulation.violations(instance, plan))
    try:
        v.objective = formulation.evaluate(instance, plan)
    except (ValueError, KeyError) as exc:
        v.violations.append(f"objective cannot be computed: {exc}")
        return v
    if claimed_objective is not None and not math.isclose(
            claimed_objective, v.objective, rel_tol=OBJ_TOL, abs_tol=OBJ_TOL):
        v.violations.append(f"claimed objective {claimed_objective!r} differs from recomputed {v.objective!r}")
    return v
