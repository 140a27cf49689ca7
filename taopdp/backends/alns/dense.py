"""ALNS engine for prize-only objectives on dense graphs (the Chao TOP benchmarks).

Used when :class:`~taopdp.backends.heuristic.search.Search` would use its vectorised dense moves:
a dense graph, vertex prizes without decay and no pair rule (TOP, Chao et al. 1996). The plan is
one vertex list per UAV (a closed tour ``s = e`` is kept as ``[s, …, s]``; the stay route is
``[s, s]`` here and ``[s]`` outside). The value is the sum of the prizes of the visited non-depot
vertices (each visited at most once: VERTEX_ONCE); every route keeps its length within the budget
(eq. 8). The destroy operators work on the route lists here; the repair and local search of an
iteration is one compiled call (:func:`.dense_jit.improve`, on the arrays of :meth:`DenseEngine.pack`),
so an iteration costs tens to a few hundred microseconds.

One iteration (Ropke & Pisinger 2006 with the operators of the TOP literature, e.g. Vansteenwegen
et al. 2009's insert/shake ILS):

- destroy (:data:`DESTROY`, roulette wheel): random vertices, a block of consecutive vertices of
  one route, the vertices nearest a random vertex, the worst prize per saved length, a whole
  route, or a random tail exchange (2-opt*) between two routes;
- 2-opt / or-opt on the touched routes (shorter routes leave room), then noisy best-ratio
  insertion (prize^power / extra length, the ratio scaled by a random factor; optionally the
  vertices just removed wait), then local search until none applies: 2-opt and or-opt,
  replacement of a visited vertex by an unvisited one (in its place or anywhere else in the
  route) for more prize, or for as much prize and a shorter route,
  relocation of a vertex to another route and 2-opt* between routes (both shorten the routes
  together), and insertion again;
- simulated-annealing acceptance (:class:`~.adaptive.Annealing`); with ``dense_pool_every`` every
  route built goes into the pool (:class:`~.pool.RoutePool`), whose set-packing MIP recombines
  them now and then (off by default: at 1 s it costs more than it gains).
"""

from __future__ import annotations

import math
from itertools import pairwise
from typing import TYPE_CHECKING

import numpy as np

from taopdp.backends.alns import dense_jit

if TYPE_CHECKING:
    import random

    from taopdp.backends.heuristic.state import Problem

INF = math.inf


class DenseEngine:
    """Routes, lengths and free candidates of a prize-only problem on a dense graph.

    Parameters
    ----------
    pb
        The static problem.
    prizes
        Vertex prizes (depots excluded from the candidates).
    """

    def __init__(self, pb: Problem, prizes: list[float]) -> None:
        n = pb.n
        D = np.full((n, n), INF)
        for a in range(n):
            for b, (ln, _) in pb.arc[a].items():
                D[a, b] = min(D[a, b], ln)
        np.fill_diagonal(D, 0.0)
        self.D, self.Dl = D, D.tolist()
        self.cand = np.array([v for v in range(n) if prizes[v] > 0 and not pb.depot[v]], dtype=np.int64)
        self.pos = {int(v): i for i, v in enumerate(self.cand)}
        self.cpos = np.full(n, -1, dtype=np.int64)
        self.cpos[self.cand] = np.arange(len(self.cand))
        self.cprize = np.array([prizes[v] for v in self.cand], dtype=float)
        self.prize = prizes
        self.budget = [u.length_budget for u in pb.uavs]
        self.ends = [(u.start, u.end) for u in pb.uavs]
        self.routes: list[list[int]] = []
        self.length: list[float] = []
        self.free = np.ones(len(self.cand), dtype=bool)
        #: candidates taken out since the last :meth:`improve` (kept out of its first insertions)
        self.removed = np.zeros(len(self.cand), dtype=bool)
        self.tiny = 1e-9 * max(self.budget + [1e-12])

    # -- state -----------------------------------------------------------------------------------
    def set_routes(self, routes: list[list[int]]) -> None:
        """Routes in compact ids (``[s]`` for the stay route)."""
        self.routes = [list(r) if len(r) > 1 else [r[0], r[0]] for r in routes]
        self.free[:] = True
        for r in self.routes:
            for v in r[1:-1]:
                self.free[self.pos[v]] = False
        self.length = [self.route_length(r) for r in self.routes]

    def snapshot(self) -> tuple:
        """What :meth:`restore` needs to return to the current routes."""
        return [list(r) for r in self.routes], list(self.length), self.free.copy()

    def restore(self, snap: tuple) -> None:
        routes, length, free = snap
        self.routes, self.length, self.free = [list(r) for r in routes], list(length), free.copy()

    def export(self) -> list[list[int]]:
        """Routes in the route state's form (the stay route as ``[s]``)."""
        return [[r[0]] if len(r) == 2 and r[0] == r[1] else list(r) for r in self.routes]

    def route_length(self, r: list[int]) -> float:
        Dl = self.Dl
        return sum(Dl[a][b] for a, b in pairwise(r))

    def value(self) -> float:
        """Prizes of the visited non-depot vertices."""
        return float(self.cprize[~self.free].sum())

    def route_value(self, r: list[int] | tuple[int, ...]) -> float:
        prize = self.prize
        return sum(prize[v] for v in r[1:-1])

    def remove(self, k: int, idx: list[int]) -> None:
        """Take the interior vertices at positions ``idx`` out of route ``k``."""
        r = self.routes[k]
        drop = set(idx)
        for i in drop:
            self.free[self.pos[r[i]]] = True
            self.removed[self.pos[r[i]]] = True
        self.routes[k] = [v for i, v in enumerate(r) if i not in drop]
        self.length[k] = self.route_length(self.routes[k])

    # -- repair and local search (compiled, :mod:`.dense_jit`) -----------------------------------
    def pack(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The routes as the arrays of :mod:`.dense_jit`: ``(R, cnt, length, budget)``."""
        m = len(self.routes)
        R = np.zeros((m, len(self.cand) + 2), dtype=np.int64)
        for k, r in enumerate(self.routes):
            R[k, :len(r)] = r
        return (R, np.array([len(r) for r in self.routes], dtype=np.int64), np.array(self.length, dtype=float),
                np.array(self.budget, dtype=float))

    def unpack(self, R: np.ndarray, cnt: np.ndarray, length: np.ndarray) -> None:
        """Take the routes back from the arrays of :meth:`pack` (:attr:`free` is shared)."""
        self.routes = [R[k, :c].tolist() for k, c in enumerate(cnt.tolist())]
        self.length = length.tolist()

    def improve(self, ks: list[int], gen: np.random.Generator | None, noise: float, power: float = 1.0,
                keep_out: bool = False) -> None:
        """2-opt on ``ks``, insertion (with ``keep_out`` not of the vertices just removed), then
        2-opt / replacements / relocations / 2-opt* / insertion until none applies
        (:func:`.dense_jit.improve`; its noise is seeded from ``gen``)."""
        R, cnt, length, budget = self.pack()
        allowed = ~self.removed if keep_out else np.ones(len(self.cand), dtype=bool)
        seed = int(gen.integers(2 ** 31)) if gen is not None and noise else 0
        dense_jit.improve(self.D, self.cand, self.cpos, self.cprize, R, cnt, length, budget, self.free, allowed,
                          np.array(ks, dtype=np.int64), float(noise) if gen is not None else 0.0, float(power),
                          self.tiny, seed)
        self.removed[:] = False
        self.unpack(R, cnt, length)

    def _tails(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """Lengths of routes ``a`` and ``b`` after exchanging their tails after positions
        ``i`` of ``a`` and ``j`` of ``b`` (2-opt*, both routes end at the same vertex):
        ``(new a, new b)`` as ``(len_a − 1, len_b − 1)`` matrices."""
        D = self.D
        ra, rb = np.asarray(self.routes[a]), np.asarray(self.routes[b])
        ca = np.concatenate(([0.0], np.cumsum(D[ra[:-1], ra[1:]])))
        cb = np.concatenate(([0.0], np.cumsum(D[rb[:-1], rb[1:]])))
        la, lb = ca[-1], cb[-1]
        # a[:i+1] + b[j+1:] and b[:j+1] + a[i+1:]
        na = ca[:-1, None] + D[ra[:-1][:, None], rb[1:][None, :]] + (lb - cb[1:])[None, :]
        nb = cb[:-1][None, :] + D[rb[:-1][None, :], ra[1:][:, None]] + (la - ca[1:])[:, None]
        return na, nb

    # -- destroy ---------------------------------------------------------------------------------
    def _visited(self) -> list[tuple[int, int]]:
        return [(k, i) for k, r in enumerate(self.routes) for i in range(1, len(r) - 1)]

    def _drop(self, picks: list[tuple[int, int]]) -> list[int]:
        by: dict[int, list[int]] = {}
        for k, i in picks:
            by.setdefault(k, []).append(i)
        for k, idx in by.items():
            self.remove(k, idx)
        return sorted(by)

    def random_removal(self, rng: random.Random) -> list[int]:
        vis = self._visited()
        if not vis:
            return []
        q = rng.randint(1, max(1, min(len(vis), 2 + len(vis) // 6)))
        return self._drop(rng.sample(vis, q))

    def block_removal(self, rng: random.Random) -> list[int]:
        ks = [k for k, r in enumerate(self.routes) if len(r) > 2]
        if not ks:
            return []
        k = rng.choice(ks)
        m = len(self.routes[k]) - 2
        size = rng.randint(1, max(1, m // 2))
        start = rng.randint(1, m - size + 1)
        self.remove(k, list(range(start, start + size)))
        return [k]

    def related_removal(self, rng: random.Random) -> list[int]:
        vis = self._visited()
        if not vis:
            return []
        k0, i0 = rng.choice(vis)
        seed = self.routes[k0][i0]
        q = rng.randint(2, max(2, min(len(vis), 2 + len(vis) // 5)))
        Dl = self.Dl
        near = sorted(vis, key=lambda ki: Dl[seed][self.routes[ki[0]][ki[1]]])[:q]
        return self._drop(near)

    def worst_removal(self, rng: random.Random) -> list[int]:
        vis = self._visited()
        if not vis:
            return []
        Dl, prize = self.Dl, self.prize

        def score(ki: tuple[int, int]) -> float:
            r, i = self.routes[ki[0]], ki[1]
            save = Dl[r[i - 1]][r[i]] + Dl[r[i]][r[i + 1]] - Dl[r[i - 1]][r[i + 1]]
            return prize[r[i]] / max(save, self.tiny) * (1.0 + 0.5 * rng.random())

        q = rng.randint(1, max(1, min(len(vis), 2 + len(vis) // 8)))
        return self._drop(sorted(vis, key=score)[:q])

    def tail_exchange(self, rng: random.Random) -> list[int]:
        """A random feasible 2-opt* between two routes with the same end that changes both
        (no vertex removed; the repair fills the room it makes); the two routes, or none."""
        m = len(self.routes)
        pairs = [(a, b) for a in range(m) for b in range(a + 1, m)
                 if self.routes[a][-1] == self.routes[b][-1] and len(self.routes[a]) > 2 and len(self.routes[b]) > 2]
        rng.shuffle(pairs)
        for a, b in pairs:
            na, nb = self._tails(a, b)
            ok = (na <= self.budget[a]) & (nb <= self.budget[b])
            ok[0, :] = ok[:, 0] = ok[-1, -1] = False          # a whole route exchanged / nothing
            idx = np.flatnonzero(ok)
            if len(idx):
                i, j = divmod(int(idx[rng.randrange(len(idx))]), ok.shape[1])
                ra, rb = self.routes[a], self.routes[b]
                self.routes[a], self.routes[b] = ra[:i + 1] + rb[j + 1:], rb[:j + 1] + ra[i + 1:]
                self.length[a], self.length[b] = self.route_length(self.routes[a]), self.route_length(self.routes[b])
                return [a, b]
        return []

    def route_removal(self, rng: random.Random) -> list[int]:
        ks = [k for k, r in enumerate(self.routes) if len(r) > 2]
        if not ks:
            return []
        k = rng.choice(ks)
        self.remove(k, list(range(1, len(self.routes[k]) - 1)))
        return [k]


#: destroy operators of the dense engine
DESTROY = (DenseEngine.random_removal, DenseEngine.block_removal, DenseEngine.related_removal,
           DenseEngine.worst_removal, DenseEngine.route_removal, DenseEngine.tail_exchange)
