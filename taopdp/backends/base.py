"""Backend contract: ``solve(instance, formulation, options) -> Result``.

A backend implements :meth:`Backend._solve` and returns a :class:`RawSolution`; the shared
:meth:`Backend.solve` times it, re-evaluates the plan with the formulation (the single source of
truth for objective values), fills the per-route report and sets the two status enums.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from taopdp.errors import UnsupportedError
from taopdp.plan import Plan, Result, SolutionStatus, SolveOptions, TerminationCondition

if TYPE_CHECKING:
    from taopdp.formulations.base import Formulation
    from taopdp.instance import Instance


@dataclass
class RawSolution:
    """What a backend found, before re-evaluation."""

    termination: TerminationCondition
    plan: Plan | None = None
    bound: float | None = None             # proven upper bound on the objective (maximisation)
    solver_objective: float | None = None  # the solver's own objective value, for cross-checks
    log: str = ""
    message: str = ""
    info: dict = field(default_factory=dict)   # backend-specific facts (e.g. cpsat's error bound)


class Backend(ABC):
    """A solver for one or more formulations."""

    name: str = ""
    summary: str = ""
    formulations: frozenset[str] = frozenset()
    exact: bool = True

    def available(self) -> bool:
        """Whether the underlying solver is installed (cheap; may be cached)."""
        return True

    def version(self) -> str:
        return ""

    def supports(self, formulation: Formulation) -> bool:
        return formulation.name in self.formulations

    @abstractmethod
    def _solve(self, instance: Instance, formulation: Formulation, options: SolveOptions) -> RawSolution:
        """Solve; return a plan (or none) and why the search stopped."""

    def solve(self, instance: Instance, formulation: Formulation, options: SolveOptions | None = None) -> Result:
        options = options or SolveOptions()
        if not self.supports(formulation):
            raise UnsupportedError(
                f"backend {self.name!r} does not support formulation {formulation.name!r} "
                f"(it supports: {', '.join(sorted(self.formulations))})")
        if not self.available():
            raise UnsupportedError(f"backend {self.name!r} is not available: its solver is not installed")
        t0 = time.perf_counter()
        raw = self._solve(instance, formulation, options)
        wall = time.perf_counter() - t0
        objective, routes = None, []
        if raw.plan is not None:
            objective = formulation.evaluate(instance, raw.plan)
            routes = formulation.report(instance, raw.plan)
        if raw.plan is None:
            status = SolutionStatus.NO_SOLUTION
        elif raw.termination is TerminationCondition.OPTIMAL:
            status = SolutionStatus.OPTIMAL
        else:
            status = SolutionStatus.FEASIBLE
        bound = raw.bound
        if status is SolutionStatus.OPTIMAL and bound is None:
            bound = objective
        return Result(
            formulation=formulation.name, backend=self.name, termination=raw.termination,
            status=status, plan=raw.plan, objective=objective, bound=bound, wall_time=wall,
            solver_name=self.name, solver_version=self.version(), seed=options.seed, routes=routes,
            solver_objective=raw.solver_objective, log=raw.log, message=raw.message,
            instance=instance.name, info=dict(raw.info))
