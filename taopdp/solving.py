"""Library entry points: :func:`solve` for Python users (``taopdp.solve``), and what
``taopdp solve`` / ``taopdp verify`` call."""

from __future__ import annotations

import json
import math
from pathlib import Path

from taopdp.backends import get_backend
from taopdp.errors import TaopdpError
from taopdp.formulations import Formulation, get_formulation, parameters
from taopdp.instance import Instance
from taopdp.plan import Plan, Result, SolveOptions
from taopdp.reading import is_benchmark, read_instance
from taopdp.verify import Verdict, verify_plan


def solve(instance: Instance, formulation: str | Formulation = "taop-dp", backend: str = "enum",
          **options) -> Result:
    """Solve one flight of ``instance``.

    ``formulation`` is a registered name (``"taop-dp"``, ``"top-dp"``, ...) or any
    :class:`~taopdp.formulations.Formulation` (a subclass, or one made by
    :func:`~taopdp.formulations.compose`); ``options`` are :class:`~taopdp.plan.SolveOptions`
    fields (``time_limit``, ``gap``, ``threads``, ``seed``, ``model_variant``, ...). The objective
    of the returned plan is re-evaluated by the formulation; check the plan with
    :func:`taopdp.verify.verify_plan`.
    """
    form = get_formulation(formulation) if isinstance(formulation, str) else formulation
    try:
        opts = SolveOptions(**options)
    except (TypeError, ValueError) as exc:
        raise TaopdpError(str(exc)) from None
    return get_backend(backend).solve(instance, form, opts)


def _formulation(name: str, beta: float) -> Formulation:
    """The named formulation, with ``beta`` where it has that parameter (OTOP-RV, eq. 16)."""
    return get_formulation(name, **({"beta": beta} if "beta" in parameters(name) else {}))


def default_formulation(path: str | Path) -> str:
    """``top`` for an orienteering benchmark file, else ``taop-dp`` (the paper's P1)."""
    return "top" if is_benchmark(path) else "taop-dp"


def solve_instance(path: str | Path, *, formulation: str | None = None, backend: str = "enum",
                   beta: float = 0.8, decay: float | None = None, **options) -> tuple[Result, Verdict]:
    """Read ``path`` (instance JSON or a TOP/OP benchmark file), solve it and verify the plan.

    ``formulation`` defaults to :func:`default_formulation`; ``decay`` sets c of a benchmark file.
    """
    inst = read_instance(path, decay=decay)
    form = _formulation(formulation or default_formulation(path), beta)
    result = solve(inst, form, backend, **options)
    verdict = (verify_plan(inst, form, result.plan, result.objective) if result.plan is not None
               else Verdict())
    return result, verdict


def verify_result_file(instance: str | Path, result: str | Path, *, formulation: str | None = None,
                       beta: float = 0.8) -> tuple[Verdict, str]:
    """Verify the plan stored in a result JSON file against ``instance`` (JSON or benchmark file)."""
    inst = read_instance(instance)
    src = str(result)
    try:
        data = json.loads(Path(result).read_text())
    except FileNotFoundError:
        raise TaopdpError(f"{src}: file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise TaopdpError(f"{src}: not valid JSON ({exc})") from None
    if not isinstance(data, dict) or not isinstance(data.get("plan"), dict):
        raise TaopdpError(f"{src}: plan: required object mapping UAV id to vertex list is missing")
    recorded = data.get("formulation")
    if recorded is not None and not isinstance(recorded, str):
        raise TaopdpError(f"{src}: formulation: must be a formulation name, got {recorded!r}")
    name = formulation or recorded or default_formulation(instance)
    form = _formulation(name, beta)
    try:
        plan = Plan.from_dict(data["plan"])
    except (TypeError, ValueError) as exc:
        raise TaopdpError(f"{src}: plan: {exc}") from None
    claimed = data.get("objective")
    if claimed is not None and (isinstance(claimed, bool) or not isinstance(claimed, int | float)
                                or not math.isfinite(claimed)):
        raise TaopdpError(f"{src}: objective: must be a finite number or null, got {claimed!r}")
    verdict = verify_plan(inst, form, plan, claimed)
    if recorded is not None and recorded != name:
        verdict.notes.append(f"the result file was solved as {recorded!r}; verified against {name!r}")
    if claimed is None:
        verdict.notes.append("the result file claims no objective; only feasibility was checked")
    return verdict, name
