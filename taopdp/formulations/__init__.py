"""Formulation catalogue. Adding a variant: a module with a :class:`Formulation` subclass and one
line in :data:`FORMULATIONS` (see docs/extending.md)."""

from __future__ import annotations

from taopdp.errors import UnsupportedError
from taopdp.formulations.base import Formulation
from taopdp.formulations.otop_rv import OtopRV
from taopdp.formulations.taop import Taop
from taopdp.formulations.taop_dp import TaopDP
from taopdp.formulations.top import Top

#: name -> factory; keyword arguments (e.g. ``beta`` for otop-rv) are passed through.
FORMULATIONS: dict[str, type[Formulation]] = {
    TaopDP.name: TaopDP,
    Taop.name: Taop,
    OtopRV.name: OtopRV,
    Top.name: Top,
}


def get_formulation(name: str, **params) -> Formulation:
    """Formulation by name, e.g. ``get_formulation("otop-rv", beta=0.8)``."""
    try:
        cls = FORMULATIONS[name]
    except KeyError:
        raise UnsupportedError(f"unknown formulation {name!r}; choose one of {', '.join(FORMULATIONS)}") from None
    return cls(**params)


__all__ = ["FORMULATIONS", "Formulation", "get_formulation"]
