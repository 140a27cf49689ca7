"""Backend contract: ``solve(instance, formulation, options) -> Result``.

A backend states which objective terms it compiles (:attr:`Backend.terms`, refined by
:meth:`Backend.unsupported`) and implements :meth:`Backend._solve` on the shared
:class:`~taopdp.backends.problem.ProblemData` — the formulation's declaration, never its name or
class. The shared :meth:`Backend.solve` refuses what the backend cannot compile
(:class:`UnsupportedError` naming the term and the backends that can), builds the problem data,
times the solve, re-evaluates the plan with the formulation (the single source of truth for
objective values), fills the per-route report and sets the two status enums.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING

from taopdp.backends.problem import ProblemData
from taopdp.errors import UnsupportedError
from taopdp.plan import Plan, Result, SolutionStatus, SolveOptions, TerminationCondition

if TYPE_CHECKING:
    from taopdp.formulations.base import Formulation
    from taopdp.formulations.model import Declaration
    from taopdp.formulations.terms import Term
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
    """A solver for every declaration whose terms and rules it can compile."""

    name: str = ""
    summary: str = ""
    #: objective term types this backend compiles (see :mod:`taopdp.formulations.terms`)
    terms: frozenset[type[Term]] = frozenset()
    exact: bool = True
    #: the :class:`SolveOptions` fields this backend acts on; others are ignored (and the CLI says so)
    honours: frozenset[str] = frozenset(f.name for f in fields(SolveOptions))

    def available(self) -> bool:
        """Whether the underlying solver is installed (cheap; may be cached)."""
        return True

    def version(self) -> str:
        return ""

    def unsupported(self, declaration: Declaration) -> str | None:
        """Why this backend cannot compile ``declaration`` (``None``: it can).

        The default accepts the shipped route structure (simple paths within a budget) and every
        term whose type is in :attr:`terms`; backends refine it for term combinations or
        parameters they cannot handle.
        """
        routes = declaration.routes
        if not (routes.elementary and routes.budget):
            return f"route structure '{routes.describe()}'"
        for term in declaration.objective:
            if type(term) not in self.terms:
                return f"objective term {term!r}"
        return None

    def supports(self, formulation: Formulation) -> bool:
        return self.unsupported(formulation.declare()) is None

    @property
    def formulations(self) -> frozenset[str]:
        """Names of the registered formulations this backend can solve (for listings)."""
        from taopdp.formulations import FORMULATIONS

        return frozenset(n for n, cls in FORMULATIONS.items() if self.unsupported(cls().declare()) is None)

    @abstractmethod
    def _solve(self, data: ProblemData, options: SolveOptions) -> RawSolution:
        """Solve the declared problem; return a plan (or none) and why the search stopped."""

    def solve(self, instance: Instance, formulation: Formulation, options: SolveOptions | None = None) -> Result:
        options = options or SolveOptions()
        declaration = formulation.declare()
        if options.export_model is not None and "export_model" not in self.honours:
            raise UnsupportedError(f"backend {self.name!r} builds no MILP model, so --export-model has nothing "
                                   f"to write; use highs or pyomo:NAME")
        reason = self.unsupported(declaration)
        if reason is not None:
            raise UnsupportedError(
                f"backend {self.name!r} cannot compile {reason} of formulation {formulation.name!r}; "
                f"backends that can: {', '.join(_backends_for(declaration)) or 'none'}")
        if not self.available():
            raise UnsupportedError(f"backend {self.name!r} is not available: its solver is not installed")
        t0 = time.perf_counter()                  # preprocessing counts as solve time
        raw = self._solve(ProblemData.build(instance, declaration), options)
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
            instance=instance.name, info=dict(raw.info),
            provenance=self._provenance(instance, formulation, options))

    def _provenance(self, instance: Instance, formulation: Formulation, options: SolveOptions) -> dict:
        """Everything needed to reproduce a result (recorded in the result file)."""
        import platform
        from dataclasses import asdict

        import taopdp
        from taopdp.formulations import FORMULATIONS, parameters

        params = ({p: getattr(formulation, p) for p in parameters(formulation.name) if hasattr(formulation, p)}
                  if formulation.name in FORMULATIONS else {})
        return {
            "instance_hash": instance.content_hash,
            "formulation": {"name": formulation.name, "parameters": params,
                            "declaration": formulation.declare().describe()},
            "backend": {"name": self.name, "options": asdict(options), "settings": self.settings()},
            "versions": {"taopdp": taopdp.__version__, "python": platform.python_version(),
                         "solver": self.version()},
        }

    def settings(self) -> dict:
        """Backend-specific settings that change results (e.g. a heuristic's iteration counts)."""
        return {}


def ignored_options(backend: Backend, options: SolveOptions) -> list[str]:
    """The options set away from their defaults that ``backend`` does not act on, as CLI flags."""
    default = SolveOptions()
    return [f"--{f.name.replace('_', '-')}" for f in fields(SolveOptions)
            if f.name not in backend.honours and getattr(options, f.name) != getattr(default, f.name)]


def _backends_for(declaration: Declaration) -> list[str]:
    """Names of the registered backends that can compile ``declaration``."""
    from taopdp.backends import BACKENDS, get_backend

    return [n for n in BACKENDS if get_backend(n).unsupported(declaration) is None]
