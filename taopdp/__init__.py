"""taopdp: UAV routing for traffic monitoring (TAOP-DP, OTOP-RV and variants).

The public API::

    import taopdp
    inst = taopdp.load_instance("instances/sioux.json")
    result = taopdp.solve(inst, "taop-dp", backend="enum")
    assert taopdp.verify_plan(inst, taopdp.get_formulation("taop-dp"), result.plan).ok
"""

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
from taopdp.solve import solve
from taopdp.verify import Verdict, verify_plan

__version__ = "0.1.0"

__all__ = [
    "PAIR_ONCE", "REPEATABLE", "UAV", "VERTEX_ONCE", "Declaration", "Formulation", "Instance", "PairProfit",
    "Plan", "RepeatedPairProfit", "Result", "Route", "RouteStructure", "Sharing", "SolutionStatus",
    "SolveOptions", "Term", "TerminationCondition", "Verdict", "VertexPrize", "__version__", "compose",
    "get_backend", "get_formulation", "load_instance", "save_instance", "solve", "verify_plan",
]
