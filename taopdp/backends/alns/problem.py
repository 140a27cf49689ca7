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
        n = self.n
        if not n:
            return []
        best: dict[tuple[int, int], float] = {}
        for a, out in enumerate(self.succ):
            for b, ln, _ in out:
                best[a, b] = min(ln, best.get((a, b), ln))
        rows, cols = zip(*best, strict=True) if best else ((), ())
        graph = csr_matrix((np.fromiter(best.values(), float, len(best)), (rows, cols)), shape=(n, n))
        return dijkstra(graph, directed=True).tolist()
