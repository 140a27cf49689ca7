"""The local search of the dense (TOP) engine of ``alns`` (:mod:`.dense`), compiled with numba.

The plan is packed into arrays: ``R[k, :cnt[k]]`` is route ``k`` (vertex ids, both ends
included), ``length[k]`` its length, ``free[c]`` whether candidate ``c`` (vertex ``cand[c]``,
prize ``cprize[c]``; ``pos[v]`` is the candidate index of vertex ``v``) is unvisited. Every move
keeps each route within its budget (eq. 8) and each vertex on at most one route (VERTEX_ONCE);
a route that changes gets its length recounted. The moves (Vansteenwegen et al. 2009's
insert / 2-opt / replace ILS moves and the inter-route moves of the TOP literature):

- :func:`fill`: best-ratio insertion, prize^power / extra length, noisy with a factor
  ``1 + noise·U(0, 1)``, while a candidate fits;
- :func:`two_opt`: the best segment reversal (2-opt), else the best move of one vertex to
  another position (or-opt), until neither shortens the route;
- :func:`replace`: the best exchange of a visited vertex for an unvisited one of higher prize
  inserted anywhere in the route;
- :func:`relocate`: the best move of a vertex to another route that shortens both together;
- :func:`cross`: the best tail exchange (2-opt*) between two routes with the same end;
- :func:`improve`: one repair and local search of the ALNS, all of the above until none applies.

The insertion costs are recounted on the fly (``D[a, v] + D[v, b] − D[a, b]``); compiled, an
iteration of the ALNS costs tens of microseconds instead of about two milliseconds in numpy.
"""

from __future__ import annotations

import numba
import numpy as np

INF = np.inf


@numba.njit(cache=True)
def route_length(D, R, cnt, k):  # pragma: no cover - compiled
    s = 0.0
    for i in range(cnt[k] - 1):
        s += D[R[k, i], R[k, i + 1]]
    return s


@numba.njit(cache=True)
def _insert(R, cnt, k, i, v):  # pragma: no cover - compiled
    """Put vertex ``v`` after position ``i`` of route ``k``."""
    for j in range(cnt[k], i + 1, -1):
        R[k, j] = R[k, j - 1]
    R[k, i + 1] = v
    cnt[k] += 1


@numba.njit(cache=True)
def _delete(R, cnt, k, i):  # pragma: no cover - compiled
    """Take the vertex at position ``i`` out of route ``k``."""
    for j in range(i, cnt[k] - 1):
        R[k, j] = R[k, j + 1]
    cnt[k] -= 1


@numba.njit(cache=True)
def _best_insertion(D, cand, cpp, R, cnt, length, budget, ok, k, noise, tiny):  # pragma: no cover
    """Best ratio ``cpp[c] / extra length`` (noisy) over the fitting insertions of the
    candidates with ``ok`` into route ``k``: ``(ratio, position, candidate)``, ratio −1 if none."""
    room = budget[k] - length[k]
    best, bi, bc = -1.0, -1, -1
    for i in range(cnt[k] - 1):
        a, b = R[k, i], R[k, i + 1]
        dab = D[a, b]
        for c in range(len(cand)):
            if not ok[c]:
                continue
            v = cand[c]
            d = D[a, v] + D[v, b] - dab
            if d > room:
                continue
            ratio = cpp[c] / max(d, tiny)
            if noise > 0.0:
                ratio *= 1.0 + noise * np.random.random()
            if ratio > best:
                best, bi, bc = ratio, i, c
    return best, bi, bc


@numba.njit(cache=True)
def fill(D, cand, cprize, R, cnt, length, budget, free, allowed, noise, power, tiny, fresh):  # pragma: no cover
    """Best-ratio insertions of the free candidates with ``allowed`` while one fits; whether
    any was made. ``fresh[k]`` is cleared for every route that changes."""
    m = len(cnt)
    ok = free & allowed
    cpp = cprize ** power
    tr = np.empty(m)
    ti = np.empty(m, dtype=np.int64)
    tc = np.empty(m, dtype=np.int64)
    for k in range(m):
        tr[k], ti[k], tc[k] = _best_insertion(D, cand, cpp, R, cnt, length, budget, ok, k, noise, tiny)
    made = False
    while True:
        k = int(np.argmax(tr))
        if tr[k] <= -1.0:
            return made
        c = tc[k]
        _insert(R, cnt, k, ti[k], cand[c])
        length[k] = route_length(D, R, cnt, k)
        free[c] = False
        ok[c] = False
        fresh[k] = False
        made = True
        for x in range(m):
            if x == k or tc[x] == c:
                tr[x], ti[x], tc[x] = _best_insertion(D, cand, cpp, R, cnt, length, budget, ok, x, noise, tiny)


@numba.njit(cache=True)
def _reverse(D, R, cnt, length, k):  # pragma: no cover - compiled
    """The best reversal of ``R[k, p+1 .. q-1]`` (at least two vertices) if it shortens the route."""
    n = cnt[k]
    if n < 5:
        return False
    cum = np.zeros(n)
    back = np.zeros(n)
    for i in range(1, n):
        cum[i] = cum[i - 1] + D[R[k, i - 1], R[k, i]]
        back[i] = back[i - 1] + D[R[k, i], R[k, i - 1]]
    best, bp, bq = -1e-9 * (1.0 + length[k]), -1, -1
    for p in range(n - 3):
        rp, rp1 = R[k, p], R[k, p + 1]
        for q in range(p + 3, n):
            dl = D[rp, R[k, q - 1]] + (back[q - 1] - back[p + 1]) + D[rp1, R[k, q]] - (cum[q] - cum[p])
            if dl < best:
                best, bp, bq = dl, p, q
    if bp < 0:
        return False
    lo, hi = bp + 1, bq - 1
    while lo < hi:
        R[k, lo], R[k, hi] = R[k, hi], R[k, lo]
        lo += 1
        hi -= 1
    return True


@numba.njit(cache=True)
def _or_opt(D, R, cnt, length, k):  # pragma: no cover - compiled
    """The best move of one vertex of route ``k`` to another position if it shortens the route."""
    n = cnt[k]
    if n < 4:
        return False
    best, bi, bp = 1e-9 * (1.0 + length[k]), -1, -1
    for i in range(1, n - 1):
        u, v, w = R[k, i - 1], R[k, i], R[k, i + 1]
        save = D[u, v] + D[v, w] - D[u, w]
        if save <= best:
            continue
        for p in range(n - 1):
            if p == i - 1 or p == i:
                continue
            a, b = R[k, p], R[k, p + 1]
            g = save - (D[a, v] + D[v, b] - D[a, b])
            if g > best:
                best, bi, bp = g, i, p
    if bi < 0:
        return False
    v = R[k, bi]
    _delete(R, cnt, k, bi)
    _insert(R, cnt, k, bp if bp < bi else bp - 1, v)
    return True


@numba.njit(cache=True)
def two_opt(D, R, cnt, length, k):  # pragma: no cover - compiled
    """2-opt, else or-opt, on route ``k`` until neither shortens it; whether any did."""
    changed = False
    while _reverse(D, R, cnt, length, k) or _or_opt(D, R, cnt, length, k):
        length[k] = route_length(D, R, cnt, k)
        changed = True
    return changed


@numba.njit(cache=True)
def replace(D, cand, pos, cprize, R, cnt, length, budget, free, k):  # pragma: no cover - compiled
    """The best exchange of a visited vertex of route ``k`` for a free candidate inserted in its
    place or at any position not next to it, if the route stays within its budget: the most prize gained, and
    among those the most length saved (an exchange of equal prize must shorten the route, which
    leaves room for insertions); whether made. The three cheapest positions per candidate
    suffice (removing a vertex bars two)."""
    n = cnt[k]
    if n < 3:
        return False
    m_in = n - 2
    save = np.empty(n)
    pv = np.empty(n)
    low = INF
    for i in range(1, n - 1):
        u, v, w = R[k, i - 1], R[k, i], R[k, i + 1]
        save[i] = D[u, v] + D[v, w] - D[u, w]
        pv[i] = cprize[pos[v]]
        low = min(low, pv[i])
    spare = budget[k] - length[k]
    bar = 1e-9 * (1.0 + length[k])
    best, short, bi, bp, bc = 0.0, bar, -1, -1, -1
    for c in range(len(cand)):
        if not free[c] or cprize[c] < low:
            continue
        x = cand[c]
        c1 = c2 = c3 = INF
        p1 = p2 = p3 = -1
        for p in range(n - 1):
            a, b = R[k, p], R[k, p + 1]
            d = D[a, x] + D[x, b] - D[a, b]
            if d < c1:
                c3, p3, c2, p2, c1, p1 = c2, p2, c1, p1, d, p
            elif d < c2:
                c3, p3, c2, p2 = c2, p2, d, p
            elif d < c3:
                c3, p3 = d, p
        for i in range(1, m_in + 1):
            g = cprize[c] - pv[i]
            if g < best:
                continue
            if p1 != i - 1 and p1 != i:
                d, p = c1, p1
            elif p2 != i - 1 and p2 != i:
                d, p = c2, p2
            else:
                d, p = c3, p3
            u, w = R[k, i - 1], R[k, i + 1]
            here = D[u, x] + D[x, w] - D[u, w]          # in the place of the removed vertex
            if here <= d:
                d, p = here, -1
            if d > spare + save[i]:
                continue
            if g > best or save[i] - d > short:      # more prize, or as much and shorter
                best, short, bi, bp, bc = g, save[i] - d, i, p, c
    if bi < 0:
        return False
    out = R[k, bi]
    old = R[k, :n].copy()
    if bp < 0:
        R[k, bi] = cand[bc]
    else:
        _insert(R, cnt, k, bp, cand[bc])
        _delete(R, cnt, k, bi + 1 if bp < bi else bi)
    new = route_length(D, R, cnt, k)
    if new > budget[k]:                       # rounding: keep the route as it was
        R[k, :n] = old
        cnt[k] = n
        return False
    length[k] = new
    free[bc] = False
    free[pos[out]] = True
    return True


@numba.njit(cache=True)
def relocate(D, R, cnt, length, budget):  # pragma: no cover - compiled
    """The best move of a visited vertex to another route that shortens the two together and
    fits that route's budget; the two routes changed, or ``(-1, -1)``."""
    m = len(cnt)
    best = 1e-9 * (1.0 + length.max())
    ba, bi, bb, bp = -1, -1, -1, -1
    for a in range(m):
        for i in range(1, cnt[a] - 1):
            u, v, w = R[a, i - 1], R[a, i], R[a, i + 1]
            save = D[u, v] + D[v, w] - D[u, w]
            if save <= best:
                continue
            for b in range(m):
                if b == a:
                    continue
                room = budget[b] - length[b]
                for p in range(cnt[b] - 1):
                    x, y = R[b, p], R[b, p + 1]
                    d = D[x, v] + D[v, y] - D[x, y]
                    if d <= room and save - d > best:
                        best, ba, bi, bb, bp = save - d, a, i, b, p
    if ba < 0:
        return -1, -1
    v = R[ba, bi]
    _delete(R, cnt, ba, bi)
    _insert(R, cnt, bb, bp, v)
    length[ba] = route_length(D, R, cnt, ba)
    length[bb] = route_length(D, R, cnt, bb)
    return ba, bb


@numba.njit(cache=True)
def cross(D, R, cnt, length, budget):  # pragma: no cover - compiled
    """The best tail exchange after positions ``i`` of route ``a`` and ``j`` of route ``b``
    (same end, both with a visit) that shortens them together and fits both budgets; the two
    routes changed, or ``(-1, -1)``."""
    m = len(cnt)
    best = 1e-9 * (1.0 + length.max())
    ba, bb, bi, bj = -1, -1, -1, -1
    for a in range(m):
        na_ = cnt[a]
        if na_ <= 2:
            continue
        ca = np.zeros(na_)
        for t in range(1, na_):
            ca[t] = ca[t - 1] + D[R[a, t - 1], R[a, t]]
        for b in range(a + 1, m):
            nb_ = cnt[b]
            if nb_ <= 2 or R[a, na_ - 1] != R[b, nb_ - 1]:
                continue
            cb = np.zeros(nb_)
            for t in range(1, nb_):
                cb[t] = cb[t - 1] + D[R[b, t - 1], R[b, t]]
            la, lb = ca[na_ - 1], cb[nb_ - 1]
            for i in range(na_ - 1):
                for j in range(nb_ - 1):
                    if (i == 0 and j == 0) or (i == na_ - 2 and j == nb_ - 2):
                        continue
                    new_a = ca[i] + D[R[a, i], R[b, j + 1]] + (lb - cb[j + 1])
                    if new_a > budget[a]:
                        continue
                    new_b = cb[j] + D[R[b, j], R[a, i + 1]] + (la - ca[i + 1])
                    if new_b > budget[b]:
                        continue
                    g = la + lb - new_a - new_b
                    if g > best:
                        best, ba, bb, bi, bj = g, a, b, i, j
    if ba < 0:
        return -1, -1
    ra, rb = R[ba, :cnt[ba]].copy(), R[bb, :cnt[bb]].copy()
    la_, lb_ = len(ra), len(rb)
    R[ba, :bi + 1] = ra[:bi + 1]
    R[ba, bi + 1:bi + 1 + lb_ - bj - 1] = rb[bj + 1:]
    R[bb, :bj + 1] = rb[:bj + 1]
    R[bb, bj + 1:bj + 1 + la_ - bi - 1] = ra[bi + 1:]
    cnt[ba], cnt[bb] = bi + 1 + lb_ - bj - 1, bj + 1 + la_ - bi - 1
    length[ba] = route_length(D, R, cnt, ba)
    length[bb] = route_length(D, R, cnt, bb)
    return ba, bb


@numba.njit(cache=True)
def improve(D, cand, pos, cprize, R, cnt, length, budget, free, allowed, ks, noise, power, tiny,
            seed):  # pragma: no cover - compiled
    """2-opt on the routes ``ks``, noisy insertion of the free candidates with ``allowed``
    (numba's generator seeded with ``seed``), then 2-opt / replacement on every route,
    relocation or 2-opt* when neither applies, and insertion, until none applies."""
    np.random.seed(seed)
    m = len(cnt)
    opt = np.zeros(m, dtype=np.bool_)          # route k is 2-opt / or-opt optimal
    rep = np.zeros(m, dtype=np.bool_)          # route k has no replacement
    for k in ks:
        two_opt(D, R, cnt, length, k)
    fill(D, cand, cprize, R, cnt, length, budget, free, allowed, noise, power, tiny, opt)
    everyone = np.ones(len(cand), dtype=np.bool_)
    while True:
        moved = False
        for k in range(m):
            if not opt[k]:
                if two_opt(D, R, cnt, length, k):
                    moved = True
                    rep[k] = False
                opt[k] = True
            if not rep[k]:
                if replace(D, cand, pos, cprize, R, cnt, length, budget, free, k):
                    moved = True
                    opt[k] = False
                    rep[:] = False              # a freed vertex may replace one of any route
                else:
                    rep[k] = True
        if not moved:
            a, b = relocate(D, R, cnt, length, budget)
            if a < 0:
                a, b = cross(D, R, cnt, length, budget)
            if a >= 0:
                moved = True
                opt[a] = opt[b] = rep[a] = rep[b] = False
        before = cnt.copy()
        if fill(D, cand, cprize, R, cnt, length, budget, free, everyone, 0.0, power, tiny, opt):
            moved = True
            for k in range(m):
                if cnt[k] != before[k]:
                    rep[k] = False
        if not moved:
            return


def warm_up() -> None:
    """Compile :func:`improve` (and what it calls), or load it from numba's cache, before a
    solve's clock starts: one call on a two-vertex problem with the argument types
    :meth:`~.dense.DenseEngine.improve` passes; a no-op once ``improve`` has a signature."""
    if improve.signatures:
        return
    D = np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    R = np.zeros((1, 4), dtype=np.int64)
    improve(D, np.array([1, 2], dtype=np.int64), np.array([-1, 0, 1], dtype=np.int64), np.array([1.0, 1.0]),
            R, np.array([2], dtype=np.int64), np.array([0.0]), np.array([3.0]), np.ones(2, dtype=np.bool_),
            np.ones(2, dtype=np.bool_), np.array([0], dtype=np.int64), 0.5, 1.0, 1e-9, 0)
