"""taopdp: UAV routing for traffic monitoring (TAOP-DP, OTOP-RV and variants).

The public API (loaded on first use, so that ``import taopdp`` — and the ``taopdp`` command's
start-up — stays cheap)::

    import taopdp
    inst = taopdp.load_instance("instances/sioux.json")
    result = taopdp.solve(inst, "taop-dp", backend="enum")
    assert taopdp.verify_plan(inst, taopdp.get_formulation("taop-dp"), result.plan).ok
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: public name -> the module that defines it
_API = {
    "get_backend": "taopdp.backends",
    **dict.fromkeys(("PAIR_ONCE", "REPEATABLE", "VERTEX_ONCE", "Declaration", "Formulation", "PairProfit",
                     "RepeatedPairProfit", "RouteStructure", "Sharing", "Term", "VertexPrize", "compose",
                     "get_formulation"), "taopdp.formulations"),
    **dict.fromkeys(("UAV", "Instance", "load_instance", "save_instance"), "taopdp.instance"),
    **dict.fromkeys(("Plan", "Result", "Route", "SolutionStatus", "SolveOptions", "TerminationCondition"),
                    "taopdp.plan"),
    "solve": "taopdp.solving",
    **dict.fromkeys(("Verdict", "verify_plan"), "taopdp.verify"),
    "library": "taopdp.library",
}

__all__ = [
    "PAIR_ONCE", "REPEATABLE", "UAV", "VERTEX_ONCE", "Declaration", "Formulation", "Instance", "PairProfit", "Plan",
    "RepeatedPairProfit", "Result", "Route", "RouteStructure", "Sharing", "SolutionStatus", "SolveOptions", "Term",
    "TerminationCondition", "Verdict", "VertexPrize", "__version__", "compose", "get_backend", "get_formulation",
    "library", "load_instance", "save_instance", "solve", "verify_plan",
]

if TYPE_CHECKING:
    from taopdp import library
    from taopdp.backends import get_backend
    from taopdp.formulations import (
        PAIR_ONCE,
        REPEATABLE,
        VERTEX_ONCE,
        Declaration,
        Formulation,
        PairProfit,
        RepeatedPairProfit,
        RouteStructure,
        Sharing,
        Term,
        VertexPrize,
        compose,
        get_formulation,
    )
    from taopdp.instance import UAV, Instance, load_instance, save_instance
    from taopdp.plan import Plan, Result, Route, SolutionStatus, SolveOptions, TerminationCondition
    from taopdp.solving import solve
    from taopdp.verify import Verdict, verify_plan


def __getattr__(name: str) -> Any:
    """The public API, imported on first use (PEP 562)."""
    try:
        module = _API[name]
    except KeyError:
        raise AttributeError(f"module 'taopdp' has no attribute {name!r}") from None
    value = importlib.import_module(module) if name == "library" else getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
