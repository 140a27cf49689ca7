"""Backend registry. Optional solvers are imported lazily, only when a backend is used.

Names: ``highs`` (reference Pyomo MILP + HiGHS), ``pyomo:NAME`` (the same MILP with any Pyomo MIP
solver), ``cpsat`` (OR-Tools CP-SAT), ``enum`` (exact path enumeration + set packing),
``greedy`` (constructive heuristic + local search).
"""

from __future__ import annotations

import importlib
from functools import cache

from taopdp.backends.base import Backend, RawSolution
from taopdp.errors import UnsupportedError

#: name -> "module:Class". Adding a backend: one module under taopdp/backends and one line here.
BACKENDS: dict[str, str] = {
    "highs": "taopdp.backends.pyomo_milp:HighsBackend",
    "cpsat": "taopdp.backends.cpsat:CpSatBackend",
    "enum": "taopdp.backends.enumeration:EnumBackend",
    "greedy": "taopdp.backends.heuristic:GreedyBackend",
    "bnp": "taopdp.backends.bnp:BnpBackend",
    "alns": "taopdp.backends.alns:AlnsBackend",
}


@cache
def get_backend(name: str) -> Backend:
    """Backend by name; ``pyomo:NAME`` wraps any Pyomo MIP solver (e.g. ``pyomo:cbc``)."""
    if name.startswith("pyomo:"):
        from taopdp.backends.pyomo_milp import PyomoBackend

        return PyomoBackend(name.split(":", 1)[1])
    try:
        target = BACKENDS[name]
    except KeyError:
        raise UnsupportedError(
            f"unknown backend {name!r}; choose one of {', '.join(BACKENDS)} or pyomo:SOLVER") from None
    module, cls = target.split(":")
    return getattr(importlib.import_module(module), cls)()


__all__ = ["BACKENDS", "Backend", "RawSolution", "get_backend"]
