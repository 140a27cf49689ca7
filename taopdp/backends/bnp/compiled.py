"""The exact forward labelling of :mod:`.pricing`, compiled with numba (``cache=True``).

Same labels, extensions, bounds and dominance as :class:`~.pricing._Forward` with ``width = 0``
(ng-route relaxation, Baldacci, Mingozzi & Roberti 2011; time dominance of Boussier, Feillet &
Gendreau 2007): a label at vertex v is (time ``t``, reduced profit, ng-memory), an arc finished at
``z`` adds ``α − β·z``, a label is dropped when ``t + to_end > T`` (eq. 8) or when the completion
bound cannot make it positive, and L dominates L' at the same vertex when it is no later, no
worse and its memory is a subset. The memory is a bit set over the live vertices in ``W`` 64-bit
words; it keeps ``(memory ∩ N(j)) ∪ {j, previous vertex}``. The pure-Python loop costs 50–200 µs
per label; this one a few µs.

Subset-row cuts (Jepsen, Spoorendonk, Pisinger & Sørensen 2008) enter as one more resource: a
cut over a subset ``S`` of three items (pairs, or vertices) charges its dual ``μ ≥ 0`` for every
second item of ``S`` a route collects, so a label keeps, per cut, whether it has collected an odd
number of them (bit set over the cuts, ``CW`` 64-bit words). L dominates L' only when
``profit(L) − Σ μ_c`` over the cuts odd in L and even in L' is still ``≥ profit(L')`` (the most
L can lose on them), the rule of Jepsen et al.
"""

from __future__ import annotations

import heapq
import math
import time

import numba
import numpy as np

#: label arrays start with room for this many labels and double when full
START_CAPACITY = 4096
#: labels popped between two looks at the clock (the first label looks too)
CLOCK_EVERY = 256


@numba.njit(cache=True)
def _clock() -> float:
    with numba.objmode(t="float64"):
        t = time.perf_counter()
    return t


@numba.njit(cache=True)
def forward(out_ptr, out_arc, head, dt, alpha, slope, banned, to_end, ng, ub, inv, limit, prune, thr, sigma,
            start, end, no_return, deadline, cut_ptr, cut_idx, cut_dual):  # pragma: no cover - compiled
    """Forward labels from ``start`` (vertex indices); see the module docstring.

    ``cut_idx[cut_ptr[a]:cut_ptr[a + 1]]`` are the subset-row cuts whose subset holds arc ``a``'s
    item, ``cut_dual`` their duals (``cut_ptr`` all zeros: no cut).

    Returns
    -------
    tuple
        ``(parent, arc, n_labels, end_label, end_arc, end_rc, timed_out)``: per label its parent
        label and last arc (``-1`` at the root); per path reaching ``end`` with reduced profit
        ``> thr`` its last label, last arc and reduced profit minus ``sigma``.
    """
    n_v = len(out_ptr) - 1
    n_words = ng.shape[1]
    n_grid = len(ub) - 1
    n_cw = max(1, (len(cut_dual) + 63) >> 6)
    one = np.uint64(1)
    cap = START_CAPACITY
    T = np.empty(cap)
    P = np.empty(cap)
    M = np.zeros((cap, n_words), dtype=np.uint64)
    ODD = np.zeros((cap, n_cw), dtype=np.uint64)     # cuts with an odd count of collected items
    V = np.empty(cap, dtype=np.int64)
    PAR = np.empty(cap, dtype=np.int64)
    ARC = np.empty(cap, dtype=np.int64)
    FIRST = np.zeros(cap, dtype=np.bool_)
    DEAD = np.zeros(cap, dtype=np.bool_)
    DONE = np.zeros(cap, dtype=np.bool_)
    NEXT = np.empty(cap, dtype=np.int64)          # the label before it in its vertex's pending list
    last = np.full(n_v, -1, dtype=np.int64)       # newest pending label at each vertex
    # per vertex, its extended labels by decreasing profit (the first ``count[v]`` entries)
    settled = [np.empty(16, dtype=np.int64) for _ in range(n_v)]
    count = np.zeros(n_v, dtype=np.int64)
    T[0] = 0.0
    P[0] = 0.0
    M[0, start >> 6] = one << np.uint64(start & 63)
    V[0] = start
    PAR[0] = -1
    ARC[0] = -1
    NEXT[0] = -1
    last[start] = 0
    n = 1
    heap = [(0.0, 0)]
    end_label = []
    end_arc = []
    end_rc = []
    mem2 = np.zeros(n_words, dtype=np.uint64)
    odd2 = np.zeros(n_cw, dtype=np.uint64)
    steps = 0
    timed_out = False
    while len(heap) > 0:
        t, i = heapq.heappop(heap)
        if DEAD[i]:
            continue
        DONE[i] = True
        _insert(settled, count, V[i], i, P)
        steps += 1
        # the first label looks too, so one call (warm_up's) runs the object-mode clock, which
        # numba compiles on its first run and does not cache
        if steps % CLOCK_EVERY == 1 and _clock() > deadline:
            timed_out = True
            break
        rp = P[i]
        v = V[i]
        first = no_return and v == start
        for k in range(out_ptr[v], out_ptr[v + 1]):
            a = out_arc[k]
            if banned[a]:
                continue
            j = head[a]
            t2 = t + dt[a]
            for w in range(n_cw):
                odd2[w] = ODD[i, w]
            charge = 0.0
            for q in range(cut_ptr[a], cut_ptr[a + 1]):
                c = cut_idx[q]
                bc = one << np.uint64(c & 63)
                if odd2[c >> 6] & bc:
                    charge += cut_dual[c]
                odd2[c >> 6] ^= bc
            if j == end:
                if FIRST[i]:
                    continue
                if t2 <= limit:
                    rc = rp + alpha[a] - slope[a] * t2 - charge
                    if rc > thr:
                        end_label.append(i)
                        end_arc.append(a)
                        end_rc.append(rc - sigma)
                continue
            if t2 + to_end[j] > prune:
                continue
            wj = j >> 6
            bj = one << np.uint64(j & 63)
            if M[i, wj] & bj:
                continue
            rp2 = rp + alpha[a] - slope[a] * t2 - charge
            g = int(t2 * inv)
            if rp2 + (ub[g] if g < n_grid else 0.0) <= thr:
                continue
            for w in range(n_words):
                mem2[w] = M[i, w] & ng[j, w]
            mem2[wj] |= bj
            mem2[v >> 6] |= one << np.uint64(v & 63)
            dominated = False
            row = settled[j]
            for q in range(count[j]):                 # no later than the new label
                o = row[q]
                if P[o] < rp2:
                    break
                if (FIRST[o] <= first and _subset(M, o, mem2)
                        and P[o] - _risk(ODD, o, odd2, cut_dual, True) >= rp2):
                    dominated = True
                    break
            if dominated:
                continue
            o = last[j]
            prev = -1
            while o >= 0:
                nxt = NEXT[o]
                if DEAD[o] or DONE[o]:                # unlink it
                    if prev < 0:
                        last[j] = nxt
                    else:
                        NEXT[prev] = nxt
                    o = nxt
                    continue
                if T[o] <= t2:
                    if (P[o] >= rp2 and FIRST[o] <= first and _subset(M, o, mem2)
                            and P[o] - _risk(ODD, o, odd2, cut_dual, True) >= rp2):
                        dominated = True
                        break
                elif (rp2 >= P[o] and first <= FIRST[o] and _superset(M, o, mem2)
                      and rp2 - _risk(ODD, o, odd2, cut_dual, False) >= P[o]):
                    DEAD[o] = True
                    if prev < 0:
                        last[j] = nxt
                    else:
                        NEXT[prev] = nxt
                    o = nxt
                    continue
                prev = o
                o = nxt
            if dominated:
                continue
            if n == cap:
                cap *= 2
                T = _grow(T, cap)
                P = _grow(P, cap)
                V = _grow(V, cap)
                PAR = _grow(PAR, cap)
                ARC = _grow(ARC, cap)
                FIRST = _grow(FIRST, cap)
                DEAD = _grow(DEAD, cap)
                DONE = _grow(DONE, cap)
                NEXT = _grow(NEXT, cap)
                M2 = np.zeros((cap, n_words), dtype=np.uint64)
                M2[:n] = M[:n]
                M = M2
                O2 = np.zeros((cap, n_cw), dtype=np.uint64)
                O2[:n] = ODD[:n]
                ODD = O2
            T[n] = t2
            P[n] = rp2
            M[n] = mem2
            ODD[n] = odd2
            V[n] = j
            PAR[n] = i
            ARC[n] = a
            FIRST[n] = first
            DEAD[n] = False
            DONE[n] = False
            NEXT[n] = last[j]
            last[j] = n
            heapq.heappush(heap, (t2, n))
            n += 1
    return (PAR[:n].copy(), ARC[:n].copy(), n, np.array(end_label, dtype=np.int64),
            np.array(end_arc, dtype=np.int64), np.array(end_rc, dtype=np.float64), timed_out)


def warm_up() -> None:
    """Compile :func:`forward`, or load it from numba's cache, before a solve's clock starts.

    The first call in a process costs about 25 s on a fresh checkout (compilation) and 1–2 s
    after (loading the cache); called before the time limit starts, like the build of the problem
    data, so that the limit is the search's. One call on a one-arc network with the argument types
    :func:`~.pricing._compiled` passes; a no-op once ``forward`` has a signature.
    """
    if forward.signatures:
        return
    forward(np.array([0, 1, 1], dtype=np.int64), np.array([0], dtype=np.int64), np.array([1], dtype=np.int64),
            np.array([1.0]), np.array([1.0]), np.array([0.0]), np.zeros(1, dtype=np.bool_), np.array([1.0, 0.0]),
            np.zeros((2, 1), dtype=np.uint64), np.array([1.0, 0.0]), 1.0, 2.0, 2.0, 0.0, 0.0, 0, 1, False,
            math.inf, np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0))


@numba.njit(cache=True)
def _grow(x, cap):  # pragma: no cover - compiled
    y = np.zeros(cap, dtype=x.dtype)
    y[:len(x)] = x
    return y


@numba.njit(cache=True)
def _subset(M, o, mem):  # pragma: no cover - compiled
    """Memory of label ``o`` within ``mem``."""
    for w in range(len(mem)):  # noqa: SIM110 - no generators in nopython mode
        if M[o, w] & ~mem[w]:
            return False
    return True


@numba.njit(cache=True)
def _superset(M, o, mem):  # pragma: no cover - compiled
    """``mem`` within the memory of label ``o``."""
    for w in range(len(mem)):  # noqa: SIM110 - no generators in nopython mode
        if mem[w] & ~M[o, w]:
            return False
    return True


@numba.njit(cache=True)
def _risk(ODD, o, odd, dual, of_o):  # pragma: no cover - compiled
    """Σ of the duals of the cuts odd in label ``o`` and even in ``odd`` (``of_o``), or odd in
    ``odd`` and even in ``o``: what the first can lose on them against the second."""
    total = 0.0
    for w in range(len(odd)):
        diff = (ODD[o, w] & ~odd[w]) if of_o else (odd[w] & ~ODD[o, w])
        while diff:
            low = diff & (~diff + np.uint64(1))
            total += dual[(w << 6) + _bit_index(low)]
            diff ^= low
    return total


@numba.njit(cache=True)
def _bit_index(x):  # pragma: no cover - compiled
    """Position of the single set bit of ``x``."""
    k = 0
    while x > np.uint64(1):
        x >>= np.uint64(1)
        k += 1
    return k


@numba.njit(cache=True)
def _insert(settled, count, v, i, P):  # pragma: no cover - compiled
    """Put label ``i`` into ``settled[v]`` at its place by decreasing profit."""
    row = settled[v]
    k = count[v]
    if k == len(row):
        row = _grow(row, 2 * k)
        settled[v] = row
    lo, hi = 0, k
    p = P[i]
    while lo < hi:
        mid = (lo + hi) >> 1
        if P[row[mid]] >= p:
            lo = mid + 1
        else:
            hi = mid
    row[lo + 1:k + 1] = row[lo:k].copy()
    row[lo] = i
    count[v] = k + 1
