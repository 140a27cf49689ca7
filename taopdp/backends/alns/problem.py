"""The heuristic's static problem with all-pairs shortest lengths from SciPy's Dijkstra, and the
road chains.

Same data as :class:`~taopdp.backends.heuristic.state.Problem`, but ``dist`` is computed by
:func:`scipy.sparse.csgraph.dijkstra` over the shortest parallel edge of each vertex pair (a
546-vertex city starts in a tenth of a second instead of a second), and :attr:`FastProblem.chain_step`
marks the inner vertices of road chains (exactly two neighbours, not a depot): a simple path that
enters one must go on along the chain, so the segment moves do not count them
(:attr:`~taopdp.backends.heuristic.moves.SegmentReplacement.step`).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from taopdp.backends.heuristic.state import Problem


class FastProblem(Problem):
    """:class:`~taopdp.backends.heuristic.state.Problem` with vectorised all-pairs lengths and
    ``chain_step[v]`` = 0 for chain vertices, 1 otherwise; ``data`` is the solve's
    :class:`~taopdp.backends.problem.ProblemData`."""

    def __init__(self, data) -> None:
        super().__init__(data)
        self.data = data
        nbrs: list[set[int]] = [set() for _ in range(self.n)]
        for a, out in enumerate(self.succ):
            for b, _, _ in out:
                nbrs[a].add(b)
                nbrs[b].add(a)
        self.chain_step = [0 if len(nb) == 2 and not self.depot[v] else 1 for v, nb in enumerate(nbrs)]

    def all_pairs(self) -> list[list[float]]:
        return dijkstra(self._graph(), directed=True).tolist() if self.n else []

    def lengths_from(self, x: int) -> list[float]:
        return dijkstra(self._graph(), directed=True, indices=x).tolist()

    def lengths_to(self, v: int) -> list[float]:
        if not hasattr(self, "_reverse"):
            self._reverse = self._graph().T.tocsr()
        return dijkstra(self._reverse, directed=True, indices=v).tolist()

    def _graph(self) -> csr_matrix:
        """The compact graph with the shortest parallel edge of each vertex pair (cached)."""
        if not hasattr(self, "_csr"):
            n = self.n
            best: dict[tuple[int, int], float] = {}
            for a, out in enumerate(self.succ):
                for b, ln, _ in out:
                    best[a, b] = min(ln, best.get((a, b), ln))
            rows, cols = zip(*best, strict=True) if best else ((), ())
            self._csr = csr_matrix((np.fromiter(best.values(), float, len(best)), (rows, cols)), shape=(n, n))
        return self._csr
