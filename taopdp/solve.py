"""Library entry points behind ``taopdp solve`` and ``taopdp verify``."""

from __future__ import annotations

import json
from pathlib import Path

from taopdp.backends import get_backend
from taopdp.errors import TaopdpError
from taopdp.formulations import get_formulation
from taopdp.instance import load_instance
from taopdp.plan import Plan, Result, SolveOptions
from taopdp.verify import Verdict, verify_plan


def solve_instance(path: str | Path, *, formulation: str = "taop-dp", backend: str = "enum",
                   beta: float = 0.8, **options) -> tuple[Result, Verdict]:
    """Load ``path``, solve it and verify the plan independently."""
    inst = load_instance(path)
    params = {"beta": beta} if formulation == "otop-rv" else {}
    form = get_formulation(formulation, **params)
    try:
        opts = SolveOptions(**options)
    except ValueError as exc:
        raise TaopdpError(str(exc)) from None
    result = get_backend(backend).solve(inst, form, opts)
    verdict = (verify_plan(inst, form, result.plan, result.objective) if result.plan is not None
               else Verdict())
    return result, verdict


def verify_result_file(instance: str | Path, result: str | Path, *, formulation: str | None = None,
                       beta: float = 0.8) -> tuple[Verdict, str]:
    """Verify the plan stored in a result JSON file against ``instance``."""
    inst = load_instance(instance)
    src = str(result)
    try:
        data = json.loads(Path(result).read_text())
    except FileNotFoundError:
        raise TaopdpError(f"{src}: file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise TaopdpError(f"{src}: not valid JSON ({exc})") from None
    if not isinstance(data, dict) or not isinstance(data.get("plan"), dict):
        raise TaopdpError(f"{src}: plan: required object mapping UAV id to vertex list is missing")
    name = formulation or data.get("formulation") or "taop-dp"
    form = get_formulation(name, **({"beta": beta} if name == "otop-rv" else {}))
    try:
        plan = Plan.from_dict(data["plan"])
    except (TypeError, ValueError) as exc:
        raise TaopdpError(f"{src}: plan: vertex lists must hold integers ({exc})") from None
    claimed = data.get("objective")
    return verify_plan(inst, form, plan, claimed if isinstance(claimed, (int, float)) else None), name
