"""The compiled reference MILP (:mod:`~taopdp.backends.pyomo_milp.compiler`) solved through Pyomo.

* ``highs`` — :class:`HighsBackend`: HiGHS through Pyomo's ``pyomo.contrib.solver`` interface
  (``highs``, highspy in-process). The HiGHS log is captured into ``RawSolution.log``.
* ``pyomo:NAME`` — :class:`PyomoBackend`: any MIP solver of Pyomo's ``SolverFactory`` (``cbc``,
  ``glpk``, ``gurobi``, ``cplex``, ``scip``, ``appsi_highs`` ...); the log is read from the
  solver's log file.

Option mapping: ``time_limit`` (s; the model's build and, for ``highs``, its transfer to HiGHS
count against it: the solver gets what is left, at least :data:`MIN_SOLVER_TIME`), ``gap``
(relative MIP gap), ``threads``, ``seed`` (the solver's random seed), ``verbose`` (stream the log
to the console). When ``gap`` is ``None`` the relative gap is **0** (HiGHS would otherwise stop at
1e-4): these backends are the reference whose optima other backends are checked against. HiGHS
keeps its absolute gap of 1e-6.
``model_variant`` selects the as-written or strengthened model; ``export_model`` (``.lp`` or
``.mps``) writes the model before solving. The plan is read by following ``x`` from each start
vertex, and its objective is re-evaluated by the formulation (:class:`Backend.solve`).
"""

from __future__ import annotations

import io
import sys
import time
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from taopdp.backends.base import Backend, RawSolution
from taopdp.backends.pyomo_milp.compiler import compile_model
from taopdp.backends.pyomo_milp.routing import plan_from_x
from taopdp.backends.pyomo_milp.terms import COMPILERS
from taopdp.errors import UnsupportedError
from taopdp.plan import TerminationCondition

if TYPE_CHECKING:
    import pyomo.environ as pyo

    from taopdp.backends.problem import ProblemData
    from taopdp.plan import SolveOptions

#: Option names of common legacy Pyomo solvers: time_limit, gap, threads, seed (None = not mapped).
SOLVER_OPTIONS: dict[str, tuple[str | None, str | None, str | None, str | None]] = {
    "cbc": ("sec", "ratioGap", "threads", "randomCbcSeed"),
    "glpk": ("tmlim", "mipgap", None, None),
    "gurobi": ("TimeLimit", "MIPGap", "Threads", "Seed"),
    "gurobi_direct": ("TimeLimit", "MIPGap", "Threads", "Seed"),
    "gurobi_persistent": ("TimeLimit", "MIPGap", "Threads", "Seed"),
    "cplex": ("timelimit", "mipgap", "threads", "randomseed"),
    "cplex_direct": ("timelimit", "mip_tolerances_mipgap", "threads", "randomseed"),
    "scip": ("limits/time", "limits/gap", "parallel/maxnthreads", "randomization/randomseedshift"),
    "appsi_highs": ("time_limit", "mip_rel_gap", "threads", "random_seed"),
    "highs": ("time_limit", "mip_rel_gap", "threads", "random_seed"),
    "xpress": ("maxtime", "miprelstop", "threads", "randomseed"),
}


def export_model(model: pyo.ConcreteModel, path: str) -> None:
    """Write ``model`` as LP or MPS (chosen by the file extension), with readable names."""
    suffix = Path(path).suffix.lower()
    if suffix not in (".lp", ".mps"):
        raise UnsupportedError(f"cannot export the model to {path!r}: the file name must end in .lp or .mps")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    model.write(str(path), io_options={"symbolic_solver_labels": True})   # format from the suffix


#: Seconds the solver gets at least when building the model used up the time limit.
MIN_SOLVER_TIME = 0.01


def _left(options: SolveOptions, since: float) -> float | None:
    """What is left of ``options.time_limit`` after the model's build began at ``since``."""
    if options.time_limit is None:
        return None
    return max(options.time_limit - (time.perf_counter() - since), MIN_SOLVER_TIME)


def _build(data: ProblemData, options: SolveOptions) -> pyo.ConcreteModel:
    if options.export_model is not None:
        suffix = Path(options.export_model).suffix.lower()
        if suffix not in (".lp", ".mps"):
            raise UnsupportedError(
                f"cannot export the model to {options.export_model!r}: the file name must end in .lp or .mps")
    model = compile_model(data, options.model_variant)
    if options.export_model is not None:
        export_model(model, options.export_model)
    return model


def _read_plan(data: ProblemData, model: pyo.ConcreteModel, message: str):
    """The plan of a loaded solution, or ``None`` with the reason if x does not form routes."""
    try:
        return plan_from_x(data, model), message
    except RuntimeError as exc:
        return None, (message + "; " if message else "") + f"solution not readable as routes: {exc}"


def _finite(x: Any) -> float | None:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return None
    return x + 0.0 if abs(x) != float("inf") and x == x else None   # + 0.0: no -0.0


class HighsBackend(Backend):
    """HiGHS on the reference MILP, through ``pyomo.contrib.solver`` (highspy in-process)."""

    name = "highs"
    summary = "reference Pyomo MILP solved by HiGHS (highspy), as-written or strengthened"
    terms = frozenset(COMPILERS)
    exact = True

    def available(self) -> bool:
        return _highs_available()

    def version(self) -> str:
        return _highs_version() if self.available() else ""

    def _solve(self, data: ProblemData, options: SolveOptions) -> RawSolution:
        from pyomo.contrib.solver.common.results import SolutionStatus as PS
        from pyomo.contrib.solver.common.results import TerminationCondition as PT
        from pyomo.contrib.solver.solvers.highs import Highs

        since = time.perf_counter()
        model = _build(data, options)
        solver = Highs()
        try:
            solver.set_instance(model)   # the transfer to HiGHS (seconds for a city), inside the limit
            res = solver.solve(
                model, tee=bool(options.verbose), load_solutions=False,
                raise_exception_on_nonoptimal_result=False, time_limit=_left(options, since),
                rel_gap=0.0 if options.gap is None else options.gap, threads=options.threads,
                solver_options={"random_seed": int(options.seed)})
        except Exception as exc:   # noqa: BLE001 — a solver failure is a result, not a crash
            return RawSolution(termination=TerminationCondition.ERROR,
                               message=f"HiGHS failed: {exc.__class__.__name__}: {exc}")
        log = res.solver_log or ""
        tc = res.termination_condition
        if tc == PT.convergenceCriteriaSatisfied:
            term = TerminationCondition.OPTIMAL
        elif tc == PT.maxTimeLimit:
            term = TerminationCondition.TIME_LIMIT
        elif tc in (PT.provenInfeasible, PT.locallyInfeasible, PT.infeasibleOrUnbounded):
            # every reference model has a bounded objective, so "infeasible or unbounded" = infeasible
            term = TerminationCondition.INFEASIBLE
        else:
            term = TerminationCondition.ERROR
        plan, message = None, "" if term is not TerminationCondition.ERROR else f"HiGHS stopped: {tc.name}"
        if res.solution_status in (PS.optimal, PS.feasible) and term is not TerminationCondition.INFEASIBLE:
            res.solution_loader.load_vars()
            plan, message = _read_plan(data, model, message)
        bound = None if term is TerminationCondition.INFEASIBLE else _finite(res.objective_bound)
        return RawSolution(termination=term, plan=plan, bound=bound,
                           solver_objective=_finite(res.incumbent_objective), log=log, message=message)


@cache
def _highs_available() -> bool:
    try:
        from pyomo.contrib.solver.solvers.highs import Highs

        return bool(Highs().available())
    except Exception:   # noqa: BLE001 — any import/licence problem means "not available"
        return False


@cache
def _highs_version() -> str:
    import highspy

    h = highspy.Highs()
    return f"{h.versionMajor()}.{h.versionMinor()}.{h.versionPatch()}"


@cache
def _legacy_available(solver_name: str) -> bool:
    try:
        import pyomo.environ as pyo

        return bool(pyo.SolverFactory(solver_name).available(exception_flag=False))
    except Exception:   # noqa: BLE001
        return False


class PyomoBackend(Backend):
    """The reference MILP with any MIP solver of Pyomo's ``SolverFactory`` (``pyomo:NAME``)."""

    summary = "reference Pyomo MILP solved by any Pyomo MIP solver (pyomo:cbc, pyomo:gurobi, ...)"
    terms = frozenset(COMPILERS)
    exact = True

    def __init__(self, solver_name: str) -> None:
        if not solver_name:
            raise UnsupportedError("pyomo backend needs a solver name, e.g. pyomo:cbc")
        self.solver_name = solver_name
        self.name = f"pyomo:{solver_name}"

    def available(self) -> bool:
        return _legacy_available(self.solver_name)

    def version(self) -> str:
        if not self.available():
            return ""
        import pyomo.environ as pyo

        try:
            v = pyo.SolverFactory(self.solver_name).version()
        except Exception:   # noqa: BLE001 — a solver that cannot report its version
            return ""
        return ".".join(str(p) for p in v) if isinstance(v, tuple) else str(v or "")

    def solve(self, instance, formulation, options=None):
        if not self.available():
            raise UnsupportedError(
                f"backend {self.name!r} is not available: Pyomo cannot find solver {self.solver_name!r} "
                f"(install it and put it on PATH, or use the 'highs' backend)")
        return super().solve(instance, formulation, options)

    def solver_options(self, options: SolveOptions) -> dict[str, Any]:
        names = SOLVER_OPTIONS.get(self.solver_name, (None, None, None, None))
        gap = 0.0 if options.gap is None else options.gap
        values = (options.time_limit, gap, options.threads, options.seed)
        return {n: v for n, v in zip(names, values, strict=True) if n is not None and v is not None}

    def _solve(self, data: ProblemData, options: SolveOptions) -> RawSolution:
        import pyomo.environ as pyo
        from pyomo.common.tee import TeeStream, capture_output
        from pyomo.opt import SolutionStatus as LS
        from pyomo.opt import TerminationCondition as LT

        since = time.perf_counter()
        model = _build(data, options)
        solver = pyo.SolverFactory(self.solver_name)
        # the solver's output is captured at the file-descriptor level: this works for shell
        # solvers (cbc, glpk ...) and in-process ones (appsi_highs) alike, which ``logfile`` does not
        buf = io.StringIO()
        streams = (buf, sys.stdout) if options.verbose else (buf,)
        try:
            with capture_output(output=TeeStream(*streams), capture_fd=True):
                res = solver.solve(model, tee=True, load_solutions=False,
                                   options=self.solver_options(replace(options, time_limit=_left(options, since))))
        except Exception as exc:   # noqa: BLE001 — a solver failure is a result, not a crash
            return RawSolution(termination=TerminationCondition.ERROR, log=buf.getvalue(),
                               message=f"{self.solver_name} failed: {exc.__class__.__name__}: {exc}")
        log = buf.getvalue()
        tc = res.solver.termination_condition
        if tc in (LT.optimal, LT.globallyOptimal, LT.locallyOptimal):
            term = TerminationCondition.OPTIMAL
        elif tc == LT.maxTimeLimit:
            term = TerminationCondition.TIME_LIMIT
        elif tc in (LT.infeasible, LT.infeasibleOrUnbounded):
            term = TerminationCondition.INFEASIBLE
        else:
            term = TerminationCondition.ERROR
        plan = None
        has_solution = len(res.solution) > 0 and res.solution(0).status in (
            LS.optimal, LS.feasible, LS.globallyOptimal, LS.locallyOptimal, LS.bestSoFar, LS.other)
        message = "" if term is not TerminationCondition.ERROR else f"{self.solver_name} stopped: {tc}"
        if has_solution and term is not TerminationCondition.INFEASIBLE:
            model.solutions.load_from(res)
            plan, message = _read_plan(data, model, message)
        bound = None if term is TerminationCondition.INFEASIBLE else _finite(res.problem.upper_bound)
        objective = None
        if plan is not None:
            objective = _finite(pyo.value(next(model.component_data_objects(pyo.Objective, active=True))))
        return RawSolution(termination=term, plan=plan, bound=bound, solver_objective=objective,
                           log=log, message=message)
