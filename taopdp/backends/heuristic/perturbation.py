"""Perturbations of the iterated local search: ``perturb(search, rng)`` changes the routes.

:class:`Ruin` is the default; any callable of that signature can be passed to
:class:`~taopdp.backends.heuristic.backend.GreedyBackend`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import random

    from taopdp.backends.heuristic.search import Search


class Ruin:
    """1–3 random perturbations (on dense graphs :meth:`shake` instead), each one of

    - reroute a random segment by a shortest path avoiding one of its edge pairs;
    - the same ignoring what the other UAVs use, then reroute each UAV it conflicts with by a
      shortest path avoiding everything the others use (undone if that fails; needed when two
      UAVs must trade edges, e.g. both leave a vertex of degree 2);
    - (route exchanges enabled, several UAVs) a random :class:`~.moves.Exchanges` swap.
    """

    def __call__(self, search: Search, rng: random.Random) -> None:
        state, pb = search.state, search.problem
        if pb.dense:
            self.shake(search, rng)
            return
        shared = len(state.routes) > 1 and (pb.sharing.pair_once or pb.sharing.vertex_once)
        for _ in range(rng.randint(1, 3)):
            x = rng.random()
            if len(state.routes) > 1 and search.exchanges is not None and x < 0.25:
                swap = search.exchanges.random(state, rng)
                if swap is not None:
                    swap.apply(state)
                    continue
            ks = [k for k, r in enumerate(state.routes) if len(r) >= 2]
            if not ks:
                return
            k = rng.choice(ks)
            r, rp = state.routes[k], state.rp[k]
            n = len(r)
            p = rng.randrange(n - 1)
            q = rng.randint(p + 1, min(n - 1, p + search.segments.span + 2))
            if r[p] == r[q]:                     # the whole closed tour: stay instead
                state.replace(k, p, q, [r[p]])
                continue
            eject = shared and x > 0.75
            seg = self.reroute(search, k, p, q, rng.choice(rp[p:q]), respect_others=not eject)
            if seg is None:
                continue
            if not eject:
                state.replace(k, p, q, seg)
                continue
            saved = state.copy_routes()
            state.replace(k, p, q, seg)
            for j in range(len(state.routes)):
                if j != k and state.conflicts(j) and not state.reset_to_shortest(j):
                    state.set_routes(saved)
                    break

    @staticmethod
    def shake(search: Search, rng: random.Random) -> None:
        """Dense graphs: cut a random block of consecutive vertices (up to half the route) out of
        each route, or of one, joining its ends directly (as the ILS of Vansteenwegen et al. 2009)."""
        state, arc = search.state, search.problem.arc
        ks = [k for k, r in enumerate(state.routes) if len(r) >= 3]
        if not ks:
            return
        chosen = ks if rng.random() < 0.5 else [rng.choice(ks)]
        for k in chosen:
            r = state.routes[k]
            size = rng.randint(1, max(1, (len(r) - 2) // 2))
            p = rng.randrange(len(r) - 1 - size)
            q = p + size + 1
            if r[q] in arc[r[p]] or r[p] == r[q]:
                state.replace(k, p, q, [r[p]] if r[p] == r[q] else [r[p], r[q]])

    @staticmethod
    def reroute(search: Search, k: int, p: int, q: int, cut: int, respect_others: bool) -> list[int] | None:
        """Shortest path r[p] -> r[q] avoiding the rest of route ``k`` and edge pair ``cut``
        (and, if ``respect_others``, what the other routes use); ``None`` if none fits."""
        state, pb = search.state, search.problem
        r = state.routes[k]
        su, sv = r[p], r[q]
        banned_v = (set(r[:p]) | set(r[q + 1:])) - {su, sv}
        banned_p = set(state.rp[k][:p] + state.rp[k][q:]) if pb.sharing.pair_once else set()
        if respect_others:
            state.index_route(k, -1)
            pairs, verts = state.taken()
            state.index_route(k, +1)
            banned_p |= pairs
            banned_v |= verts - {su, sv}
        banned_p.add(cut)
        seg = pb.shortest(su, sv, banned_p, banned_v)
        if seg is None:
            return None
        new_len = state.cum[k][-1] - (state.cum[k][q] - state.cum[k][p]) + pb.length(seg)
        return seg if new_len <= pb.uavs[k].length_budget else None
