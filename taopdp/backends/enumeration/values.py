"""Path values compiled from the declaration's objective terms, by term type.

A simple path's value is a sum over its edges: the traversal of edge k finishing at time z (the
arrival at its head) is worth ``first[k] + slope[k]·z``, or ``again[k] + slope[k]·z`` when it is
the second traversal of the same pair (only the out-and-back tour s → j → s traverses a pair
twice). Each term adds its share to these per-edge numbers:

- :class:`PairProfit`: ``w_ij + w_ji`` per traversal, with decay ``− (d_ij + d_ji)·z`` (eq. 1);
- :class:`VertexPrize`: the prize ``p_j`` of a non-depot head j, with decay ``− (p_j / c)·a_j``
  (a_j = z); the depot prizes are the constant :attr:`PathValues.constant`;
- :class:`RepeatedPairProfit`: with pair-once sharing the count of a traversed pair is 1, so it is
  the separable ``(w_ij + w_ji)·0.5^β``; otherwise its standalone value ``(w_ij + w_ji)·f(m)``,
  ``f(q) = (q/2)^β`` (m = 1, or 2 for the out-and-back tour), and :attr:`PathValues.betas` asks
  the search for exact marginal gains from the pair counts (eq. 16).

A :class:`VertexPrize` without decay whose vertices several UAVs may visit is collected once:
each path carries the prizes of its vertices and :attr:`PathValues.cover` asks the search to
subtract the prizes of vertices already covered (the coverage count ``min(q, 1)`` is concave).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, Term, VertexPrize

if TYPE_CHECKING:
    from taopdp.backends.problem import ProblemData
    from taopdp.formulations.model import Declaration


@dataclass
class PathValues:
    """Per-edge value coefficients of a declaration (see the module docstring)."""

    first: list[float]
    slope: list[float]
    again: list[float]
    constant: float = 0.0
    #: exponents of the RepeatedPairProfit terms left to the concave search (pairs repeatable)
    betas: tuple[float, ...] = ()
    #: prize per non-depot vertex collected once although several UAVs may visit it (the
    #: coverage part of a VertexPrize without decay and without vertex-once sharing)
    cover: dict[int, float] | None = None

    @property
    def counts(self) -> bool:
        """Whether a path's worth depends on the other paths (pair or vertex counts)."""
        return bool(self.betas) or self.cover is not None

    @classmethod
    def compile(cls, data: ProblemData) -> PathValues:
        n = len(data.instance.network.edges)
        out = cls([0.0] * n, [0.0] * n, [0.0] * n)
        for term in data.declaration.objective:
            _COMPILERS[type(term)](term, data, out)
        return out

    def f(self, q: int) -> float:
        """The concave pair value per unit weight at count q: Σ_β (q/2)^β."""
        return sum((0.5 * q) ** b for b in self.betas)


def unsupported_combination(declaration: Declaration) -> str | None:
    """Why the enumeration cannot value ``declaration`` exactly (``None``: it can).

    A path's value must depend on the path alone, or on the pair / vertex counts the concave
    search keeps: a :class:`VertexPrize` with decay and without vertex-once sharing is worth the
    *earliest* arrival at each shared vertex, which depends on the other routes' times.
    """
    if declaration.sharing.vertex_once:
        return None
    for term in declaration.objective:
        if isinstance(term, VertexPrize) and term.decay:
            return (f"objective term {term!r} without vertex-once sharing (a vertex visited by several "
                    f"UAVs is worth its prize at the earliest arrival over the routes: no path value)")
    return None


def _pair_profit(term: PairProfit, data: ProblemData, out: PathValues) -> None:
    w, d = data.pair_weights, data.pair_decays
    for k in range(len(w)):
        out.first[k] += w[k]
        out.again[k] += w[k]
        if term.decay:
            out.slope[k] -= d[k]


def _vertex_prize(term: VertexPrize, data: ProblemData, out: PathValues) -> None:
    inst = data.instance
    prizes, depots = inst.prizes, data.depots
    out.constant += sum(prizes.get(v, 0.0) for v in depots)
    if not data.declaration.sharing.vertex_once:         # no decay (unsupported_combination)
        cover = out.cover if out.cover is not None else {}
        for v in inst.network.node_ids:
            if v not in depots:
                cover[v] = cover.get(v, 0.0) + prizes.get(v, 0.0)
        out.cover = cover
    for k, ed in enumerate(inst.network.edges):
        if ed.head in depots:
            continue
        p = prizes.get(ed.head, 0.0)
        out.first[k] += p
        if term.decay:
            out.slope[k] -= p / inst.decay


def _repeated_pair_profit(term: RepeatedPairProfit, data: ProblemData, out: PathValues) -> None:
    f1 = 0.5 ** term.beta
    f2 = 1.0 ** term.beta
    w = data.pair_weights
    for k in range(len(w)):
        out.first[k] += w[k] * f1
        out.again[k] += w[k] * (f2 - f1)
    if not data.declaration.sharing.pair_once:
        out.betas += (term.beta,)


_COMPILERS: dict[type[Term], Callable[[Any, ProblemData, PathValues], None]] = {
    PairProfit: _pair_profit,
    VertexPrize: _vertex_prize,
    RepeatedPairProfit: _repeated_pair_profit,
}

#: the term types this module compiles
TERMS = frozenset(_COMPILERS)
