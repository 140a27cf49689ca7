"""Exact solver by path enumeration + set packing (backend ``enum``), compiled from the declaration.

1. **Size check** (:mod:`.paths`). Each UAV setting (start, end, speed, budget) first gets a
   bounded number of DFS steps; a setting that does not finish within them is sized by Knuth's
   random-probe estimate of the search tree, and when some estimate is far above
   :attr:`EnumBackend.MAX_PATHS` the instance is refused at once (``ERROR``, pointing to
   ``cpsat``) instead of after minutes of enumeration. Full enumeration still stops with the same
   refusal when it counts more than ``MAX_PATHS`` paths.
2. **Paths** (:mod:`.paths`). For each UAV setting, a depth-first search lists every
   budget-feasible simple path from the start to the end vertex (every closed tour, plus the stay
   route ``(s,)``, when start == end) on the usable edges of
   :class:`~taopdp.backends.problem.UavBounds`; a branch is cut as soon as the time flown plus the
   shortest time to the end exceeds the budget, and the test at the end is the verifier's (eq. 8).
3. **Values** (:mod:`.values`), by term type, summed: a traversal of edge (i, j) finishing at
   time z is worth ``(w_ij + w_ji) − (d_ij + d_ji)·z`` under ``PairProfit(decay=True)`` (eq. 1),
   ``w_ij + w_ji`` without decay; ``VertexPrize`` adds the prize of a non-depot head, decayed
   ``p_j − (p_j / c)·a_j`` at its arrival a_j with decay, and the depot prizes as a constant;
   ``RepeatedPairProfit`` (eq. 16) adds the standalone value ``(w_ij + w_ji)·f(m)``,
   ``f(q) = (q/2)^β``, m = 1 (2 for the out-and-back tour s → j → s), which bounds the path's
   contribution to any plan from above since f is concave with f(0) = 0.
4. **Masks.** Each path carries the bits of the pairs it traverses and of its non-depot vertices;
   the sharing rule decides which of them conflict: pair-once (eq. 5) the pair bits, vertex-once
   the vertex bits, both or neither. Paths with the same *key* are dominated by the best of them:
   the key is the conflict bits, plus the pair bits and double traversals when the pair counts
   matter (RepeatedPairProfit with repeatable pairs). With repeatable visits and separable terms
   the key is empty: every UAV simply flies its best path. ``VertexPrize`` without vertex-once
   sharing is refused (:meth:`EnumBackend.unsupported`): shared vertices count once, a union that
   is no sum of path values.
5. **Search** (:mod:`.search`). A depth-first branch-and-bound picks one path per UAV, UAVs in
   the instance's order, each UAV's paths by decreasing value. Separable values: the paths still
   open to each UAV are a bit set over its sorted list (conflict bit sets per path cached), so the
   best open path of every later UAV is a lowest-bit lookup; a branch is cut when ``value so far
   + this path + Σ best open path of each later UAV`` cannot beat the incumbent. Pair counts:
   exact marginal gains of all paths of a UAV from the pair counts (one matrix-vector product);
   Σ W f(q) plus separable values is submodular, so every later UAV's best gain *now* bounds what
   it can add. Identical UAVs take paths in non-decreasing list order (symmetry).

Everything is deterministic (DFS in edge order, stable sorts, seeded probes). The search respects
``time_limit``: it returns the incumbent with ``TIME_LIMIT`` and a valid upper bound.
"""

from taopdp.backends.enumeration.backend import EnumBackend

__all__ = ["EnumBackend"]
