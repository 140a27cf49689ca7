"""ALNS engine for prize-only objectives on dense graphs (the Chao TOP benchmarks), on numpy.

Used when :class:`~taopdp.backends.heuristic.search.Search` would use its vectorised dense moves:
a dense graph, vertex prizes without decay and no pair rule (TOP, Chao et al. 1996). The plan is
one vertex list per UAV (a closed tour ``s = e`` is kept as ``[s, …, s]``; the stay route is
``[s, s]`` here and ``[s]`` outside). The value is the sum of the prizes of the visited non-depot
vertices (each visited at most once: VERTEX_ONCE); every route keeps its length within the budget
(eq. 8). Per route the engine caches the matrix of insertion costs of every candidate vertex at
every position, ``Δ[i, c] = D[r_i, c] + D[c, r_{i+1}] − D[r_i, r_{i+1}]``, recomputed only for a
route that changed, so an iteration costs about a millisecond.

One iteration (Ropke & Pisinger 2006 with the operators of the TOP literature, e.g. Vansteenwegen
et al. 2009's insert/shake ILS):

- destroy (:data:`DESTROY`, roulette wheel): random vertices, a block of consecutive vertices of
  one route, the vertices nearest a random vertex, the worst prize per saved length, or a whole
  route;
- 2-opt / or-opt on the touched routes (shorter routes leave room), then noisy best-ratio
  insertion (prize^power / extra length, the ratio scaled by a random factor; optionally the
  vertices just removed wait), then local search until none applies: 2-opt and or-opt,
  replacement of a visited vertex by an unvisited one of higher prize anywhere in the same route,
  relocation of a vertex to another route and 2-opt* between routes (both shorten the routes
  together), and insertion again;
- simulated-annealing acceptance (:class:`~.adaptive.Annealing`); every route built goes into the
  pool (:class:`~.pool.RoutePool`), whose set-packing MIP recombines them now and then.
"""

from __future__ import annotations

import math
from itertools import pairwise
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import random

    from taopdp.backends.heuristic.state import Problem

INF = math.inf


class DenseEngine:
    """Routes, lengths and cached insertion costs of a prize-only problem on a dense graph.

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
        self.cprize = np.array([prizes[v] for v in self.cand])
        self.prize = prizes
        self.DcT = D[self.cand].T.copy()           # DcT[b, c] = D[cand c, b]
        self.Dc = D[:, self.cand].copy()           # Dc[a, c] = D[a, cand c]
        self.budget = [u.length_budget for u in pb.uavs]
        self.ends = [(u.start, u.end) for u in pb.uavs]
        self.routes: list[list[int]] = []
        self.length: list[float] = []
        self.free = np.ones(len(self.cand), dtype=bool)
        #: candidates taken out since the last :meth:`improve` (kept out of its first insertions)
        self.removed = np.zeros(len(self.cand), dtype=bool)
        self.delta: list[np.ndarray | None] = []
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
        self.delta = [None] * len(self.routes)
        self.settled = [[False, False] for _ in self.routes]

    def snapshot(self) -> tuple:
        """What :meth:`restore` needs to return to the current routes (cached costs included)."""
        return ([list(r) for r in self.routes], list(self.length), self.free.copy(), list(self.delta),
                [list(f) for f in self.settled])

    def restore(self, snap: tuple) -> None:
        routes, length, free, delta, settled = snap
        self.routes, self.length, self.free = [list(r) for r in routes], list(length), free.copy()
        self.delta, self.settled = list(delta), [list(f) for f in settled]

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

    def _changed(self, k: int) -> None:
        self.length[k] = self.route_length(self.routes[k])
        self.delta[k] = None
        self.settled[k] = [False, False]

    def _delta(self, k: int) -> np.ndarray:
        d = self.delta[k]
        if d is None:
            r = np.asarray(self.routes[k])
            a, b = r[:-1], r[1:]
            d = self.Dc[a] + self.DcT[b] - self.D[a, b][:, None]
            self.delta[k] = d
        return d

    def remove(self, k: int, idx: list[int]) -> None:
        """Take the interior vertices at positions ``idx`` out of route ``k``."""
        r = self.routes[k]
        drop = set(idx)
        for i in drop:
            self.free[self.pos[r[i]]] = True
            self.removed[self.pos[r[i]]] = True
        for f in self.settled:            # a free vertex may now replace one of any route
            f[1] = False
        self.routes[k] = [v for i, v in enumerate(r) if i not in drop]
        self._changed(k)

    def insert(self, k: int, i: int, v: int) -> None:
        """Insert candidate ``v`` after position ``i`` of route ``k``."""
        r, d = self.routes[k], self.delta[k]
        a, b = r[i], r[i + 1]
        r.insert(i + 1, v)
        self.free[self.pos[v]] = False
        self._changed(k)
        if d is not None:                   # edge (a, b) becomes (a, v) and (v, b)
            D, Dc, DcT = self.D, self.Dc, self.DcT
            self.delta[k] = np.concatenate((d[:i], (Dc[a] + DcT[v] - D[a, v])[None],
                                            (Dc[v] + DcT[b] - D[v, b])[None], d[i + 1:]))

    # -- repair and local search -----------------------------------------------------------------
    def fill(self, gen: np.random.Generator | None, noise: float, power: float = 1.0,
             allowed: np.ndarray | None = None) -> bool:
        """Best-ratio insertions (prize^power / extra length, noisy with ``gen``) of the free
        candidates (and ``allowed``) while one fits; whether any was made.

        Each route's best insertion is kept between steps and recomputed only for the route that
        changed and for the routes whose best candidate was just taken."""
        made = False
        free = self.free.copy() if allowed is None else self.free & allowed
        cp = self.cprize ** power
        C = len(self.cand)

        def best_of(k: int) -> tuple[float, int]:
            d = self._delta(k)
            ok = (d <= self.budget[k] - self.length[k]) & free
            if not ok.any():
                return -1.0, -1
            ratio = np.where(ok, cp / np.maximum(d, self.tiny), -1.0)
            if gen is not None and noise:
                ratio = ratio * (1.0 + noise * gen.random(ratio.shape))
            j = int(np.argmax(ratio))
            return float(ratio.flat[j]), j

        tops = [best_of(k) for k in range(len(self.routes))]
        while True:
            k = max(range(len(tops)), key=lambda x: tops[x][0], default=-1)
            if k < 0 or tops[k][0] <= -1.0:
                return made
            i, c = divmod(tops[k][1], C)
            self.insert(k, i, int(self.cand[c]))
            free[c] = False
            made = True
            tops = [best_of(x) if x == k or tops[x][1] % C == c else tops[x] for x in range(len(tops))]

    def two_opt(self, k: int) -> bool:
        """Shorten route ``k`` by the best segment reversal (2-opt) or, when none shortens it,
        the best move of one vertex to another position (or-opt), until neither does; whether
        any did."""
        if self.settled[k][0]:
            return False
        changed = False
        while self._reverse(k) or self._or_opt(k):
            changed = True
        self.settled[k][0] = True
        return changed

    def _gain_bar(self, k: int) -> float:
        return 1e-9 * (1.0 + self.length[k])

    def _reverse(self, k: int) -> bool:
        r = self.routes[k]
        n = len(r)
        if n < 5:
            return False
        D = self.D
        ra = np.asarray(r)
        back = np.concatenate(([0.0], np.cumsum(D[ra[1:], ra[:-1]])))
        cum = np.concatenate(([0.0], np.cumsum(D[ra[:-1], ra[1:]])))
        p = np.arange(n - 3)[:, None]
        q = np.arange(3, n)[None, :]
        valid = q >= p + 3
        qc = np.maximum(q, p + 3).clip(max=n - 1)
        new = D[ra[p], ra[qc - 1]] + (back[qc - 1] - back[p + 1]) + D[ra[p + 1], ra[qc]]
        dl = np.where(valid, new - (cum[qc] - cum[p]), INF)
        j = int(np.argmin(dl))
        if not dl.flat[j] < -self._gain_bar(k):
            return False
        pi, qi = divmod(j, dl.shape[1])
        qi += 3
        self.routes[k] = r[:pi + 1] + r[qi - 1:pi:-1] + r[qi:]
        self._changed(k)
        return True

    def _or_opt(self, k: int) -> bool:
        r = self.routes[k]
        n = len(r)
        if n < 4:
            return False
        D = self.D
        ra = np.asarray(r)
        save = D[ra[:-2], ra[1:-1]] + D[ra[1:-1], ra[2:]] - D[ra[:-2], ra[2:]]     # per interior
        m = n - 2
        d = self._delta(k)[:, [self.pos[v] for v in r[1:-1]]].copy()               # (n - 1, m)
        ar = np.arange(m)
        d[ar, ar] = INF                                 # the positions next to the vertex itself
        d[ar + 1, ar] = INF
        gain = save - d.min(axis=0)
        i = int(np.argmax(gain))
        if not gain[i] > self._gain_bar(k):
            return False
        pos = int(np.argmin(d[:, i]))
        v = r[i + 1]
        new = r[:pos + 1] + [v] + r[pos + 1:]
        del new[i + 1 if pos > i else i + 2]
        self.routes[k] = new
        self._changed(k)
        return True

    def replace(self, k: int) -> bool:
        """Best exchange of a visited vertex of route ``k`` for an unvisited one of higher prize
        inserted anywhere in the route (not next to the removed one), if it fits; whether made."""
        r = self.routes[k]
        n = len(r)
        if self.settled[k][1] or n < 3 or not self.free.any():
            return False
        ra = np.asarray(r)
        D = self.D
        save = D[ra[:-2], ra[1:-1]] + D[ra[1:-1], ra[2:]] - D[ra[:-2], ra[2:]]     # per interior i
        room = self.budget[k] - self.length[k] + save
        fp = np.where(self.free, self.cprize, -INF)
        pv = np.array([self.prize[v] for v in r[1:-1]])
        cols = np.flatnonzero(fp > pv.min())
        if not len(cols):
            self.settled[k][1] = True
            return False
        m = n - 2
        # the three cheapest positions per candidate (stable: the first of equal costs); removing
        # interior i bars positions i and i + 1, so one of the three is the cheapest allowed
        d = self._delta(k)[:, cols]                                              # (n - 1, C')
        top = np.argsort(d, axis=0, kind="stable")[:3]                           # (t, C')
        ar = np.arange(m)[:, None, None]
        cost = np.where((top[None] == ar) | (top[None] == ar + 1), INF,
                        d[top, np.arange(len(cols))][None])                      # (m, t, C')
        g = np.where(cost.min(axis=1) <= room[:, None], fp[cols][None, :] - pv[:, None], -INF)
        j = int(np.argmax(g))
        if not g.flat[j] > 0:
            self.settled[k][1] = True
            return False
        ii, cc = divmod(j, len(cols))
        c = int(cols[cc])
        out, pos = r[ii + 1], int(top[int(np.argmin(cost[ii, :, cc])), cc])
        new = r[:pos + 1] + [int(self.cand[c])] + r[pos + 1:]
        if self.route_length([v for v in new if v != out]) > self.budget[k]:
            self.settled[k][1] = True
            return False
        self.free[c] = False
        self.routes[k] = new
        self.remove(k, [new.index(out)])               # frees ``out``, unsettles the other routes
        self.removed[self.pos[out]] = False
        return True

    def relocate(self) -> bool:
        """Best move of a visited vertex to another route that shortens the two routes together
        (room for insertions), if it fits that route's budget; whether made."""
        m = len(self.routes)
        if m < 2:
            return False
        D = self.D
        best, where = 1e-9 * (1.0 + max(self.length)), None
        for a in range(m):
            r = self.routes[a]
            if len(r) < 3:
                continue
            ra = np.asarray(r)
            save = D[ra[:-2], ra[1:-1]] + D[ra[1:-1], ra[2:]] - D[ra[:-2], ra[2:]]
            cols = np.array([self.pos[v] for v in r[1:-1]])
            for b in range(m):
                if b == a:
                    continue
                d = self._delta(b)[:, cols]                         # (len_b - 1, interior of a)
                at = d.argmin(axis=0)
                ins = d[at, np.arange(len(cols))]
                gain = np.where(ins <= self.budget[b] - self.length[b], save - ins, -INF)
                i = int(np.argmax(gain))
                if gain[i] > best:
                    best, where = float(gain[i]), (a, i + 1, b, int(at[i]))
        if where is None:
            return False
        a, i, b, pos = where
        v = self.routes[a][i]
        self.remove(a, [i])
        self.routes[b].insert(pos + 1, v)
        self.free[self.pos[v]] = False
        self._changed(b)
        return True

    def _tails(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Lengths of routes ``a`` and ``b`` after exchanging their tails after positions
        ``i`` of ``a`` and ``j`` of ``b`` (2-opt*, both routes end at the same vertex):
        ``(new a, new b)`` as ``(len_a − 1, len_b − 1)`` matrices, and the old total."""
        D = self.D
        ra, rb = np.asarray(self.routes[a]), np.asarray(self.routes[b])
        ca = np.concatenate(([0.0], np.cumsum(D[ra[:-1], ra[1:]])))
        cb = np.concatenate(([0.0], np.cumsum(D[rb[:-1], rb[1:]])))
        la, lb = ca[-1], cb[-1]
        # a[:i+1] + b[j+1:] and b[:j+1] + a[i+1:]
        na = ca[:-1, None] + D[ra[:-1][:, None], rb[1:][None, :]] + (lb - cb[1:])[None, :]
        nb = cb[:-1][None, :] + D[rb[:-1][None, :], ra[1:][:, None]] + (la - ca[1:])[:, None]
        return na, nb, np.array(la + lb)

    def cross(self, rng: random.Random | None = None) -> bool:
        """2-opt* between two routes with the same end: the best tail exchange that shortens
        them together and fits both budgets (with ``rng``: a random feasible one that changes
        both routes, a perturbation); whether made."""
        m = len(self.routes)
        pairs = [(a, b) for a in range(m) for b in range(a + 1, m)
                 if self.routes[a][-1] == self.routes[b][-1] and len(self.routes[a]) > 2 and len(self.routes[b]) > 2]
        if rng is not None:
            rng.shuffle(pairs)
        best, where = 1e-9 * (1.0 + max(self.length)), None
        for a, b in pairs:
            na, nb, old = self._tails(a, b)
            ok = (na <= self.budget[a]) & (nb <= self.budget[b])
            ok[0, 0] = ok[-1, -1] = False                     # whole routes exchanged / nothing
            if rng is not None:
                ok[0, :] = ok[:, 0] = False
                idx = np.flatnonzero(ok)
                if len(idx):
                    where = (a, b, *divmod(int(idx[rng.randrange(len(idx))]), ok.shape[1]))
                    break
                continue
            gain = np.where(ok, old - na - nb, -INF)
            j = int(np.argmax(gain))
            if gain.flat[j] > best:
                best, where = float(gain.flat[j]), (a, b, *divmod(j, gain.shape[1]))
        if where is None:
            return False
        a, b, i, j = where
        ra, rb = self.routes[a], self.routes[b]
        self.routes[a], self.routes[b] = ra[:i + 1] + rb[j + 1:], rb[:j + 1] + ra[i + 1:]
        self._changed(a)
        self._changed(b)
        return True

    def improve(self, ks: list[int], gen: np.random.Generator | None, noise: float, power: float = 1.0,
                keep_out: bool = False) -> None:
        """2-opt on ``ks``, insertion (with ``keep_out`` not of the vertices just removed), then
        2-opt / replacements / relocations / insertion until none applies."""
        for k in ks:
            self.two_opt(k)
        self.fill(gen, noise, power, ~self.removed if keep_out else None)
        self.removed[:] = False
        while True:
            moved = False
            for k in range(len(self.routes)):
                moved |= self.two_opt(k)
                moved |= self.replace(k)
            if not moved:
                moved = self.relocate() or self.cross()
            moved |= self.fill(None, 0.0, power)
            if not moved:
                return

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
        """A random feasible 2-opt* between two routes with the same end (no vertex removed;
        the repair fills the room it makes)."""
        before = [list(r) for r in self.routes]
        if not self.cross(rng):
            return []
        return [k for k, r in enumerate(self.routes) if r != before[k]]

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
