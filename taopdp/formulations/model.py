"""What a formulation declares: route structure, sharing rule and objective terms (frozen data).

A :class:`Declaration` is everything a backend needs to know about a formulation; backends read
it, never the formulation's name or class. Variants are new declarations
(``dataclasses.replace``) or new term combinations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar

from taopdp.formulations.terms import Term

T = TypeVar("T", bound=Term)


@dataclass(frozen=True)
class RouteStructure:
    """How one UAV's route looks.

    Every shipped formulation uses the default: each UAV k flies one *simple path* from its start
    s_k to its end e_k (no vertex twice, eqs. 2–4 and 7 of P1, 17–19 and 21 of OTOP-RV), a
    *closed tour* when s_k = e_k (the route may also be the stay route ``(s_k,)``), within its
    own flight-time budget T_k (eq. 8 / eq. 22).
    """

    elementary: bool = True
    budget: bool = True

    def describe(self) -> str:
        kind = "simple path s_k -> e_k (closed tour when s_k = e_k)" if self.elementary else "walk s_k -> e_k"
        return kind + (", time budget T_k per UAV" if self.budget else ", no budget")


@dataclass(frozen=True)
class Sharing:
    """What the UAVs of one flight may share.

    ``pair_once``: each undirected edge {i, j} is traversed at most once per flight over all UAVs
    and both directions (eq. 5). ``vertex_once``: each vertex other than a UAV's start or end is
    visited by at most one UAV (node-based TOP). Neither: visits are repeatable (OTOP-RV).
    """

    pair_once: bool = False
    vertex_once: bool = False

    def describe(self) -> str:
        rules = [r for r, on in (("each undirected edge at most once per flight (eq. 5)", self.pair_once),
                                 ("each non-depot vertex at most once per flight", self.vertex_once)) if on]
        return "; ".join(rules) or "repeatable visits"


PAIR_ONCE = Sharing(pair_once=True)
VERTEX_ONCE = Sharing(vertex_once=True)
REPEATABLE = Sharing()


@dataclass(frozen=True)
class Declaration:
    """A formulation as data: maximise the sum of ``objective`` subject to ``routes`` and ``sharing``.

    ``labels`` names the rows of the reference MILP by role, ``(("budget", "eq8_budget"), ...)``:
    the paper's equation labels of a shipped formulation, read by the Pyomo compiler
    (roles and generic names: :mod:`taopdp.backends.pyomo_milp.compiler`). Labelling the role
    ``arrival_budget`` makes the budget row the arrival time at e_k (OTOP-RV eq. 22) instead of
    the travel-time row (P1 eq. 8). Other backends ignore it.
    """

    objective: tuple[Term, ...]
    sharing: Sharing
    routes: RouteStructure = RouteStructure()
    labels: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if not self.objective:
            raise ValueError("a formulation needs at least one objective term")
        for t in self.objective:
            if not isinstance(t, Term):
                raise TypeError(f"objective terms must be Term instances, got {t!r}")

    def terms_of(self, kind: type[T]) -> tuple[T, ...]:
        """The objective terms of type ``kind``."""
        return tuple(t for t in self.objective if isinstance(t, kind))

    def describe(self) -> str:
        terms = " + ".join(t.describe() for t in self.objective)
        return f"max {terms}; routes: {self.routes.describe()}; sharing: {self.sharing.describe()}"
