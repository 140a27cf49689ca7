"""Formulation catalogue. Adding a variant: a module with a :class:`Formulation` subclass whose
:meth:`~Formulation.declare` states its terms, and one line in :data:`FORMULATIONS` — or no class
at all, :func:`compose` (see docs/extending.md)."""

from __future__ import annotations

from taopdp.errors import UnsupportedError
from taopdp.formulations.base import Formulation, compose
from taopdp.formulations.model import PAIR_ONCE, REPEATABLE, VERTEX_ONCE, Declaration, RouteStructure, Sharing
from taopdp.formulations.otop_rv import OtopRV
from taopdp.formulations.taop import Taop
from taopdp.formulations.taop_dp import TaopDP
from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, Term, VertexPrize
from taopdp.formulations.top import Top
from taopdp.formulations.top_dp import TopDP

#: name -> factory; keyword arguments (e.g. ``beta`` for otop-rv) are passed through.
FORMULATIONS: dict[str, type[Formulation]] = {
    TaopDP.name: TaopDP,
    Taop.name: Taop,
    OtopRV.name: OtopRV,
    Top.name: Top,
    TopDP.name: TopDP,
}


def _lookup(name: str) -> type[Formulation]:
    try:
        return FORMULATIONS[name]
    except KeyError:
        raise UnsupportedError(f"unknown formulation {name!r}; choose one of {', '.join(FORMULATIONS)}") from None


def parameters(name: str) -> tuple[str, ...]:
    """Keyword parameters of formulation ``name`` (e.g. ``("beta",)`` for otop-rv)."""
    import inspect

    cls = _lookup(name)
    if cls.__init__ is object.__init__:
        return ()
    return tuple(p for p in inspect.signature(cls.__init__).parameters if p != "self")


def get_formulation(name: str, **params) -> Formulation:
    """Formulation by name, e.g. ``get_formulation("otop-rv", beta=0.8)``."""
    cls = _lookup(name)
    unknown = sorted(set(params) - set(parameters(name)))
    if unknown:
        raise UnsupportedError(f"formulation {name!r} has no parameter {unknown[0]!r} "
                               f"(its parameters: {', '.join(parameters(name)) or 'none'})")
    try:
        return cls(**params)
    except ValueError as exc:
        raise UnsupportedError(f"formulation {name!r}: {exc}") from None


__all__ = ["FORMULATIONS", "PAIR_ONCE", "REPEATABLE", "VERTEX_ONCE", "Declaration", "Formulation", "PairProfit",
           "RepeatedPairProfit", "RouteStructure", "Sharing", "Term", "TopDP", "VertexPrize", "compose",
           "get_formulation", "parameters"]
