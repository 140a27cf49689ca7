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


def get_formulation(name: str, **params) -> Formulation:
    """Formulation by name, e.g. ``get_formulation("otop-rv", beta=0.8)``."""
    try:
        cls = FORMULATIONS[name]
    except KeyError:
        raise UnsupportedError(f"unknown formulation {name!r}; choose one of {', '.join(FORMULATIONS)}") from None
    return cls(**params)


__all__ = ["FORMULATIONS", "PAIR_ONCE", "REPEATABLE", "VERTEX_ONCE", "Declaration", "Formulation", "PairProfit",
           "RepeatedPairProfit", "RouteStructure", "Sharing", "Term", "TopDP", "VertexPrize", "compose",
           "get_formulation"]
