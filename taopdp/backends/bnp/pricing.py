"""Pricing: elementary s_k → e_k paths within the budget of maximal reduced profit.

Label setting over (vertex, time, reduced profit, ng-memory), in order of time (Boussier,
Feillet & Gendreau 2007; ng-routes of Baldacci, Mingozzi & Roberti 2011):

- an arc ``a`` finished at ``z`` adds ``α_a − β_a·z`` (``α`` = the terms' value minus the master
  duals of the rows the arc touches, ``β ≥ 0`` the decay slope), so an earlier label is never
  worse and label L dominates L' at the same vertex when ``t ≤ t'``, ``profit ≥ profit'`` and
  ``memory ⊆ memory'``;
- a label is dropped when ``t + to_end[v] > T`` (eq. 8, :class:`~taopdp.backends.problem.UavBounds`)
  or when its reduced profit plus the :class:`~.completion.CompletionBound` cannot be positive;
- the ng-relaxation forbids revisiting a vertex held in the memory only (the memory keeps the
  ng-neighbours of the current vertex and the previous vertex, so no i → j → i); when the best paths
  still repeat a vertex, the repeated vertex joins the neighbourhoods of the vertices on the
  cycle (decremental state-space relaxation, DSSR) and the pricing runs again, so that every
  column that reaches the master is elementary (eq. 7);
- heuristic pricing first: the same labelling on elementary paths (the memory holds every
  vertex visited), with dominance on (time, profit) alone and few labels per vertex, widened
  (:data:`HEURISTIC_WIDTHS`) before the exact pricing runs;
- the exact runs use the compiled forward loop of :mod:`.compiled` (the same labels as
  :class:`_Forward` with ``width = 0``, which stays as its reference); the heuristic runs label
  from both ends with the midpoint ``T/2`` for open routes without decay (see :meth:`Pricer._label`);
- every exact round, relaxed or not, bounds the best elementary route (``Priced.best``: the
  Lagrangian bound of :mod:`.search` at every iteration);
- subset-row cuts of the master (:class:`CutDuals`, Jepsen et al. 2008) charge their dual for
  every second item of their subset on a route: every label keeps the parity of each cut (the
  exact dominance of :mod:`.compiled` accounts for it, the heuristic's ignores it), and a path
  joined from a forward and a backward label pays the cuts odd in both. Charges only lower a
  route's reduced profit, so the completion bounds stay valid.
"""

from __future__ import annotations

import bisect
import heapq
import math
import time
from dataclasses import dataclass

import numpy as np

from taopdp.backends.bnp.completion import CompletionBound
from taopdp.backends.bnp.network import PricingNetwork

#: reduced profit a column must exceed to enter the master
RC_EPS = 1e-6
#: initial ng-neighbourhood size (the vertex and its nearest neighbours by flight time). 1: the
#: memory starts as the current and previous vertex only and grows by DSSR where cycles appear,
#: which measured fastest on both road networks and Chao's complete graphs (vs 8)
NG_SIZE = 1
#: labels kept per vertex by the heuristic pricing runs, tried in turn until one finds a column;
#: widening to (3, 12, 40) measured 1.7x slower on Anaheim 2 and 4 UAVs and gave Berlin the same bound
HEURISTIC_WIDTHS = (3,)
#: the heuristic pricing is skipped while the last exact call took one round (no DSSR growth) and
#: created fewer than this many times the labels of the last heuristic call (the Python loop costs
#: about 30x the compiled one per label)
HEURISTIC_PAYS = 30
#: best paths of the relaxation kept per labelling run (columns and DSSR cycles come from these)
TOP_PATHS = 120


@dataclass(frozen=True)
class CutDuals:
    """The subset-row cuts of a node as one class's pricing sees them.

    ``idx[ptr[a]:ptr[a + 1]]`` are the cuts whose subset holds arc ``a``'s item (its pair, or
    its head vertex), ``dual`` the cuts' duals (``≥ 0``; every second item collected of a cut's
    subset costs its dual).
    """

    ptr: np.ndarray
    idx: np.ndarray
    dual: np.ndarray


class OutOfTime(Exception):
    """The deadline passed during a pricing run."""


@dataclass
class Priced:
    """Outcome of one pricing call: elementary columns (arc lists) with their reduced profits.

    ``best`` bounds the reduced profit of every elementary route: the least of the completion
    bound of the whole route and, after an exact run, the maxima of its ng-relaxed rounds
    (``-inf`` when no route exceeds :data:`RC_EPS`).
    """

    columns: list[tuple[tuple[int, ...], float]]
    best: float
    labels: int


class Pricer:
    """Labelling for one UAV class on its :class:`PricingNetwork` (ng-sets persist between calls)."""

    def __init__(self, net: PricingNetwork, pair_once: bool, group_by_pair: bool) -> None:
        self.net = net
        self.pair_once = pair_once
        live = net.bounds.live
        self.index = {v: i for i, v in enumerate(live)}
        self.bit = {v: 1 << i for i, v in enumerate(live)}
        self.ng = self._initial_ng()
        self.groups = np.array(net.pair if group_by_pair else [self.index[h] for h in net.head], dtype=np.int64)
        self.dt = np.array(net.dt)
        self.weight = self.dt if group_by_pair else self._visit_times()[self.groups]
        self.beta = np.array(net.slope)
        self.proven = math.inf
        self.decaying = any(b > 0.0 for b in net.slope)
        self.inc: dict[int, list[int]] = {v: [] for v in net.out}
        for a, h in enumerate(net.head):
            self.inc[h].append(a)
        # the arrays of the compiled exact labelling (vertices by their index in ``live``)
        order = sorted(range(net.n_arcs), key=lambda a: self.index[net.tail[a]])
        self.out_arc = np.array(order, dtype=np.int64)
        self.out_ptr = np.searchsorted(np.array([self.index[net.tail[a]] for a in order], dtype=np.int64),
                                       np.arange(len(live) + 1)).astype(np.int64)
        self.head_index = np.array([self.index[h] for h in net.head], dtype=np.int64)
        self.to_end = np.array([net.bounds.to_end[v] for v in live])
        self.n_words = (len(live) + 63) // 64
        #: labels of the last heuristic call, and whether the last exact call cost less (see
        #: :data:`HEURISTIC_PAYS`)
        self.heuristic_labels = 0
        self.exact_cheap = False
        #: the completion bound of the last call, with its ``alpha`` (by identity) and closed arcs
        self._bound: tuple[list[float], frozenset[int], CompletionBound] | None = None

    def _visit_times(self) -> np.ndarray:
        """Per vertex, half the least time of an arc in plus an arc out (from and to distinct
        vertices unless the route is a closed tour): what each visit adds to the flight time."""
        net = self.net
        ins: dict[int, list[tuple[float, int]]] = {v: [] for v in net.out}
        for a in range(net.n_arcs):
            ins[net.head[a]].append((net.dt[a], net.tail[a]))
        closed = net.start == net.end
        out = np.zeros(len(self.index))
        for v, i in self.index.items():
            best_in = sorted(ins[v])[:2]
            best_out = sorted((net.dt[a], net.head[a]) for a in net.out[v])[:2]
            if not best_out:                          # the end vertex: only its arc in counts
                out[i] = 0.5 * best_in[0][0] if best_in else 0.0
                continue
            pairs = [x + y for x, u in best_in for y, w in best_out if closed or u != w]
            out[i] = 0.5 * min(pairs) if pairs else 0.0
        return out

    def _initial_ng(self) -> dict[int, int]:
        """Each vertex with its NG_SIZE − 1 nearest vertices (flight time over usable arcs)."""
        net, bit = self.net, self.bit
        ng = {}
        for v in net.out:
            seen: set[int] = set()
            heap, mask = [(0.0, v)], 0
            while heap and len(seen) < NG_SIZE:
                d, u = heapq.heappop(heap)
                if u in seen:
                    continue
                seen.add(u)
                mask |= bit[u]
                for a in net.out[u]:
                    if net.head[a] not in seen:
                        heapq.heappush(heap, (d + net.dt[a], net.head[a]))
            ng[v] = mask
        return ng

    def price(self, alpha: list[float], sigma: float, banned: frozenset[int], deadline: float,
              width: int | None, max_columns: int = 30, cuts: CutDuals | None = None) -> Priced:
        """Best elementary columns of reduced profit > RC_EPS.

        Parameters
        ----------
        alpha
            Per arc, the terms' value minus the duals of the rows it touches (eqs. 1 and 5).
        sigma
            Dual of the class's convexity row (one route per UAV).
        banned
            Arcs closed at this branch-and-price node.
        deadline
            ``time.perf_counter()`` value after which :class:`OutOfTime` is raised.
        width
            Heuristic pricing: at most this many labels per vertex, elementary paths (the memory
            holds every vertex visited) and no memory in the dominance. ``None``: exact.
        max_columns
            At most this many columns are returned.
        cuts
            The subset-row cuts with their duals (None: none).

        Returns
        -------
        Priced
            The columns; ``best`` bounds every elementary route's reduced profit.
        """
        cached = self._bound
        if cached is not None and cached[0] is alpha and cached[1] == banned:
            bound = cached[2]                   # the heuristic run before at the same duals built it
        else:
            bound = self.completion(alpha, banned)
            self._bound = (alpha, banned, bound)
        #: bound on the reduced profit of every elementary route at these duals, so far
        self.proven = bound.at(0.0) - sigma
        labels = 0
        rounds = 0
        while True:
            ends, n = self._label(alpha, sigma, banned, bound, deadline, width or 0, cuts)
            labels += n
            rounds += 1
            ends.sort(key=lambda x: -x[1])
            best = ends[0][1] if ends else -math.inf
            columns: list[tuple[tuple[int, ...], float]] = []
            cycles: list[list[tuple[int, list[int]]]] = []
            for arcs, rc in ends:
                rep = self._repeated(arcs)
                if rep is None:
                    if len(columns) < max_columns:
                        columns.append((arcs, rc))
                elif len(cycles) < max_columns:
                    cycles.append(rep)
            for cycle in cycles:                          # DSSR: forbid the repeats
                for v, inner in cycle:
                    for u in inner:
                        self.ng[u] |= self.bit[v]
            if not width:                                 # each ng-relaxed round bounds them too
                self.proven = min(self.proven, best)
            if columns or not cycles:
                if width:
                    self.heuristic_labels = labels
                else:
                    self.exact_cheap = rounds == 1 and labels < HEURISTIC_PAYS * self.heuristic_labels
                return Priced(columns, self.proven, labels)

    def completion(self, alpha: list[float], banned: frozenset[int]) -> CompletionBound:
        """The completion bounds of the arcs open at a node, at the reduced values ``alpha``."""
        net = self.net
        mask = np.ones(net.n_arcs, dtype=bool)
        if banned:
            mask[list(banned)] = False
        a = np.asarray(alpha)
        return CompletionBound(self.groups[mask], a[mask], self.beta[mask], self.dt[mask], self.weight[mask],
                               net.bounds.limit)

    def _repeated(self, arcs: tuple[int, ...]) -> list[tuple[int, list[int]]] | None:
        """Repeated vertices of a path with the vertices strictly between two visits (None: elementary)."""
        net = self.net
        verts = [net.start] + [net.head[a] for a in arcs]
        if net.start == net.end:
            verts = verts[:-1]
        pos: dict[int, int] = {}
        out = []
        for i, v in enumerate(verts):
            if v in pos:
                out.append((v, verts[pos[v] + 1:i]))
            pos[v] = i
        return out or None

    def _label(self, alpha: list[float], sigma: float, banned: frozenset[int], bound: CompletionBound,
               deadline: float, width: int,
               cuts: CutDuals | None = None) -> tuple[list[tuple[tuple[int, ...], float]], int]:
        """The relaxation's best paths (arcs, reduced profit), best first, and the labels created.

        The exact relaxation (``width = 0``) runs the compiled forward loop of :mod:`.compiled`
        (measured faster than the Python labelling from both ends on Sioux Falls ``taop`` and the
        Chao TOP set). The heuristic labels an open route without decaying profits from both ends
        (Righini & Salani 2006): forward labels are extended while their time is at most ``T/2``, backward labels
        while their duration is, and the two meet at a vertex; every path within the budget is
        found, since its first vertex reached after ``T/2`` has a forward label and a backward one.
        A closed tour is labelled forward only (its return to s must not retrace the pair it left
        by, eq. 5), and so are decaying profits: a backward label's value then depends on its
        departure time, its dominance compares ranges and was measured several times slower than
        the forward labels on Berlin-Friedrichshain.
        """
        net = self.net
        thr = sigma + RC_EPS
        top: list[tuple[float, int, tuple]] = []
        seq = 0

        def offer(rc: float, path: tuple) -> None:
            nonlocal seq
            seq += 1
            if len(top) < TOP_PATHS:
                heapq.heappush(top, (rc, seq, path))
            elif rc > top[0][0]:
                heapq.heapreplace(top, (rc, seq, path))

        if not width:
            cf = _compiled(self, alpha, sigma, banned, bound, deadline, cuts)
            for i, a, rc in cf.ends:
                offer(rc, (cf, i, a))
            n = len(cf.PAR)
        elif net.start == net.end or self.decaying:
            fw = _Forward(self, alpha, sigma, banned, bound, deadline, width, math.inf, cuts)
            for i, a, rc in fw.ends:
                offer(rc, (fw, i, a))
            n = len(fw.T)
        else:
            mid = 0.5 * net.bounds.limit
            fw = _Forward(self, alpha, sigma, banned, bound, deadline, width, mid, cuts)
            bw = _Backward(self, alpha, sigma, banned, bound, deadline, width, mid, cuts)
            n = len(fw.T) + len(bw.D)
            for i, a, rc in fw.ends:
                offer(rc, (fw, i, a))
            for j, a, rc in bw.ends:
                offer(rc, (bw, j, a))
            limit = net.bounds.limit
            T, P, M, OF = fw.T, fw.P, fw.M, fw.ODD
            D, C, S, MB, OB = bw.D, bw.C, bw.S, bw.M, bw.ODD
            dual = [] if cuts is None else cuts.dual.tolist()
            bit = self.bit
            steps = 0
            for v, flist in fw.done.items():
                blist = bw.done.get(v)
                if not flist or not blist:
                    continue
                bs = sorted(blist, key=lambda b: -C[b])
                c_max = C[bs[0]]
                bv = bit[v]
                for f in flist:
                    pf, tf, mf = P[f], T[f], M[f]
                    cut = thr - pf
                    if c_max <= cut:
                        continue
                    steps += 1
                    if steps & 63 == 0 and time.perf_counter() > deadline:
                        raise OutOfTime
                    room = limit - tf
                    for b in bs:
                        cb = C[b]
                        if cb <= cut:
                            break
                        if D[b] > room or mf & MB[b] != bv:
                            continue
                        rc = pf + cb - S[b] * tf
                        both = OF[f] & OB[b]
                        if both:
                            rc -= _charge(both, dual)
                        if rc > thr and (len(top) < TOP_PATHS or rc - sigma > top[0][0]):
                            offer(rc - sigma, (fw, f, bw, b))
        paths = []
        seen = set()
        for rc, _, where in sorted(top, reverse=True):
            if len(where) == 3:
                lab, i, a = where
                key = (a, *lab.path(i)) if isinstance(lab, _Backward) else (*lab.path(i), a)
            else:
                key = (*where[0].path(where[1]), *where[2].path(where[3]))
            if key not in seen:
                seen.add(key)
                paths.append((key, rc))
        return paths, n


def _to_root(par, arc, i: int) -> list[int]:
    """The last arcs of label ``i``, its parent, ... up to the root label (last arc ``-1``): the
    arcs of a forward label's path backwards, of a backward label's path forwards."""
    arcs = []
    while arc[i] >= 0:
        arcs.append(arc[i])
        i = par[i]
    return arcs


class _Compiled:
    """The labels of :func:`~.compiled.forward`: parents and last arcs, paths reaching e."""

    def __init__(self, par: np.ndarray, arc: np.ndarray, ends: list[tuple[int, int, float]]) -> None:
        self.PAR, self.ARC, self.ends = par.tolist(), arc.tolist(), ends

    def path(self, i: int) -> tuple[int, ...]:
        """Arcs from s to label ``i``."""
        return tuple(reversed(_to_root(self.PAR, self.ARC, i)))


def _compiled(pricer: Pricer, alpha: list[float], sigma: float, banned: frozenset[int], bound: CompletionBound,
              deadline: float, cuts: CutDuals | None = None) -> _Compiled:
    """The exact forward labelling (:mod:`.compiled`) at these duals (and cut duals)."""
    from taopdp.backends.bnp.compiled import forward

    net = pricer.net
    ng = np.zeros((len(pricer.index), pricer.n_words), dtype=np.uint64)
    for v, mask in pricer.ng.items():
        row = ng[pricer.index[v]]
        for w in range(pricer.n_words):
            row[w] = (mask >> (64 * w)) & 0xFFFFFFFFFFFFFFFF
    closed = np.zeros(net.n_arcs, dtype=np.bool_)
    if banned:
        closed[list(banned)] = True
    if cuts is None:
        cuts = CutDuals(np.zeros(net.n_arcs + 1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0))
    try:
        par, arc, _, e_lab, e_arc, e_rc, timed_out = forward(
            pricer.out_ptr, pricer.out_arc, pricer.head_index, pricer.dt, np.asarray(alpha, dtype=np.float64),
            pricer.beta, closed, pricer.to_end, ng, np.asarray(bound.ub), bound.inv, net.bounds.limit,
            net.bounds.prune, sigma + RC_EPS, sigma, pricer.index[net.start], pricer.index[net.end],
            net.start == net.end and pricer.pair_once, deadline, cuts.ptr, cuts.idx, cuts.dual)
    except SystemError as exc:
        # a Ctrl-C lands in the loop's object-mode clock, and numba turns it into a SystemError
        if isinstance(exc.__cause__, KeyboardInterrupt):
            raise KeyboardInterrupt from None
        raise
    if timed_out:
        raise OutOfTime
    return _Compiled(par, arc, list(zip(e_lab.tolist(), e_arc.tolist(), e_rc.tolist(), strict=True)))


def _arc_cuts(pricer: Pricer, cuts: CutDuals | None) -> tuple[list[list[int]], list[float]]:
    """Per arc the cuts its item belongs to, and the cuts' duals (none without cuts)."""
    if cuts is None:
        return [[] for _ in range(pricer.net.n_arcs)], []
    ptr, idx = cuts.ptr.tolist(), cuts.idx.tolist()
    return [idx[ptr[a]:ptr[a + 1]] for a in range(pricer.net.n_arcs)], cuts.dual.tolist()


def _step(odd: int, cuts_of_arc: list[int], dual: list[float]) -> tuple[int, float]:
    """Cut parities after one more arc, and the duals the arc's item pays (every second item)."""
    charge = 0.0
    for c in cuts_of_arc:
        b = 1 << c
        if odd & b:
            charge += dual[c]
        odd ^= b
    return odd, charge


def _charge(odd: int, dual: list[float]) -> float:
    """Σ of the duals of the cuts set in ``odd``."""
    total = 0.0
    while odd:
        low = odd & -odd
        total += dual[low.bit_length() - 1]
        odd ^= low
    return total


class _Forward:
    """Forward labels from s (time, reduced profit, ng-memory, cut parities), extended while ``t ≤ mid``.

    ``done[v]``: the labels kept at v, by decreasing profit; ``ends``: (label, last arc, reduced
    profit) of the paths reaching e.
    """

    def __init__(self, pricer: Pricer, alpha, sigma, banned, bound, deadline, width, mid, cuts=None) -> None:
        heuristic = width > 0
        arc_cuts, dual = _arc_cuts(pricer, cuts)
        net = pricer.net
        head, dt, slope, out = net.head, net.dt, net.slope, net.out
        to_end, limit, prune = net.bounds.to_end, net.bounds.limit, net.bounds.prune
        end, start = net.end, net.start
        bit, ng = pricer.bit, pricer.ng
        # s -> j -> s is an elementary closed tour, but it traverses its pair twice (eq. 5)
        no_return = start == end and pricer.pair_once
        ub = bound.ub
        inv = bound.inv
        n_grid = len(ub) - 1
        thr = sigma + RC_EPS
        # labels: parallel lists
        T, P, M, V, PAR, ARC = [0.0], [0.0], [bit[start]], [start], [-1], [-1]
        ODD = [0]
        FIRST = [False]                   # label one arc after s, which cannot close the tour
        dead = [False]
        # labels per vertex: waiting in the heap, and extended already (by decreasing profit)
        pending: dict[int, list[int]] = {v: [] for v in out}
        done: dict[int, list[int]] = {v: [] for v in out}
        pending[start].append(0)
        profit_of = P.__getitem__
        heap = [(0.0, 0)]
        ends = []
        steps = 0
        while heap:
            t, i = heapq.heappop(heap)
            if dead[i]:
                continue
            pending[V[i]].remove(i)
            bisect.insort(done[V[i]], i, key=lambda o: -profit_of(o))
            steps += 1
            if steps & 63 == 0 and time.perf_counter() > deadline:
                raise OutOfTime
            if t > mid:
                continue
            rp, mem, v = P[i], M[i], V[i]
            first = no_return and v == start
            keep_v = bit[v]
            for a in out[v]:
                if a in banned:
                    continue
                j = head[a]
                t2 = t + dt[a]
                odd2, charge = _step(ODD[i], arc_cuts[a], dual)
                if j == end:
                    if FIRST[i]:
                        continue
                    if t2 <= limit:
                        rc = rp + alpha[a] - slope[a] * t2 - charge
                        if rc > thr:
                            ends.append((i, a, rc - sigma))
                    continue
                if t2 + to_end[j] > prune:
                    continue
                bj = bit[j]
                if mem & bj:
                    continue
                rp2 = rp + alpha[a] - slope[a] * t2 - charge
                g = int(t2 * inv)
                if rp2 + (ub[g] if g < n_grid else 0.0) <= thr:
                    continue
                # the previous vertex too: no i -> j -> i; the heuristic keeps every vertex (elementary)
                mem2 = (mem | bj) if heuristic else (mem & ng[j]) | bj | keep_v
                dominated = False
                settled = done[j]
                for o in settled:                          # T[o] <= t <= t2
                    if P[o] < rp2:
                        break
                    if (heuristic or (M[o] & ~mem2 == 0 and P[o] - _charge(ODD[o] & ~odd2, dual) >= rp2)) \
                            and FIRST[o] <= first:
                        dominated = True
                        break
                if dominated:
                    continue
                keep = pending[j]
                kills = None
                for o in keep:
                    if T[o] <= t2:
                        if P[o] >= rp2 and FIRST[o] <= first and (heuristic or (
                                M[o] & ~mem2 == 0 and P[o] - _charge(ODD[o] & ~odd2, dual) >= rp2)):
                            dominated = True
                            break
                    elif rp2 >= P[o] and first <= FIRST[o] and (heuristic or (
                            mem2 & ~M[o] == 0 and rp2 - _charge(odd2 & ~ODD[o], dual) >= P[o])):
                        dead[o] = True
                        kills = True
                if dominated:
                    continue
                if kills:
                    keep = [o for o in keep if not dead[o]]
                if heuristic and len(keep) + len(settled) >= width:
                    worst = min(keep + settled[-1:], key=profit_of)
                    if P[worst] >= rp2:
                        continue
                    if settled and worst == settled[-1]:
                        settled.pop()
                    else:
                        dead[worst] = True
                        keep.remove(worst)
                n = len(T)
                T.append(t2)
                P.append(rp2)
                M.append(mem2)
                ODD.append(odd2)
                V.append(j)
                PAR.append(i)
                ARC.append(a)
                FIRST.append(first)
                dead.append(False)
                keep.append(n)
                pending[j] = keep
                heapq.heappush(heap, (t2, n))
        self.T, self.P, self.M, self.PAR, self.ARC, self.ODD = T, P, M, PAR, ARC, ODD
        self.done, self.ends = done, ends

    def path(self, i: int) -> tuple[int, ...]:
        """Arcs from s to label ``i``."""
        return tuple(reversed(_to_root(self.PAR, self.ARC, i)))


class _Backward:
    """Backward labels of the heuristic pricing from e, extended (against the arcs) while their
    duration is ``≤ mid``, at most ``width`` per vertex, on elementary paths.

    A label at v stands for a path v → e of duration ``D`` whose reduced profit, when it leaves v at
    time ``t``, is ``C − S·t`` (every arc is worth ``α − β·z``, eq. 1). Departures lie in
    ``[from_start[v], T − D]``, so L dominates L' at v when ``D ≤ D'`` and its value is at least as
    high at both ends of the range of L' (both are linear in ``t``; the memory, every vertex of the
    path, does not enter the heuristic's dominance). A label is dropped when
    ``from_start[v] + D > T`` or when the prefix table of the :class:`~.completion.CompletionBound`
    plus its best value cannot make it positive.
    """

    def __init__(self, pricer: Pricer, alpha, sigma, banned, bound, deadline, width, mid, cuts=None) -> None:
        arc_cuts, dual = _arc_cuts(pricer, cuts)
        net = pricer.net
        tail, dt, slope, inc = net.tail, net.dt, net.slope, pricer.inc
        fs, limit, prune = net.bounds.from_start, net.bounds.limit, net.bounds.prune
        end, start = net.end, net.start
        bit = pricer.bit
        joined = bound.joined
        thr = sigma + RC_EPS
        D, C, S, M, V, PAR, ARC = [0.0], [0.0], [0.0], [bit[end]], [end], [-1], [-1]
        LO = [0.0]                                        # value at the earliest departure
        ODD = [0]
        dead = [False]
        pending: dict[int, list[int]] = {v: [] for v in inc}
        done: dict[int, list[int]] = {v: [] for v in inc}
        pending[end].append(0)
        lo_of = LO.__getitem__
        heap = [(0.0, 0)]
        ends = []
        steps = 0
        while heap:
            d, i = heapq.heappop(heap)
            if dead[i]:
                continue
            pending[V[i]].remove(i)
            bisect.insort(done[V[i]], i, key=lambda o: -lo_of(o))
            steps += 1
            if steps & 63 == 0 and time.perf_counter() > deadline:
                raise OutOfTime
            if d > mid:
                continue
            c, s, mem, v = C[i], S[i], M[i], V[i]
            for a in inc[v]:
                if a in banned:
                    continue
                u = tail[a]
                da = dt[a]
                d2 = d + da
                s2 = s + slope[a]
                odd2, charge = _step(ODD[i], arc_cuts[a], dual)
                c2 = c + alpha[a] - s2 * da - charge
                if u == start:
                    if d2 <= limit and c2 > thr:
                        ends.append((i, a, c2 - sigma))
                    continue
                lo = fs[u]
                if lo + d2 > prune:
                    continue
                bu = bit[u]
                if mem & bu:
                    continue
                hi = limit - d2
                if c2 + joined(s2, lo, hi) <= thr:
                    continue
                v_lo = c2 - s2 * lo
                v_hi = c2 - s2 * hi
                mem2 = mem | bu
                dominated = False
                settled = done[u]
                for o in settled:                          # D[o] <= d <= d2
                    if LO[o] < v_lo:
                        break
                    if C[o] - S[o] * hi >= v_hi:
                        dominated = True
                        break
                if dominated:
                    continue
                keep = pending[u]
                kills = None
                for o in keep:
                    if D[o] <= d2:
                        if LO[o] >= v_lo and C[o] - S[o] * hi >= v_hi:
                            dominated = True
                            break
                    elif v_lo >= LO[o]:
                        h_o = limit - D[o]
                        if c2 - s2 * h_o >= C[o] - S[o] * h_o:
                            dead[o] = True
                            kills = True
                if dominated:
                    continue
                if kills:
                    keep = [o for o in keep if not dead[o]]
                if len(keep) + len(settled) >= width:
                    worst = min(keep + settled[-1:], key=lo_of)
                    if LO[worst] >= v_lo:
                        continue
                    if settled and worst == settled[-1]:
                        settled.pop()
                    else:
                        dead[worst] = True
                        keep.remove(worst)
                n = len(D)
                D.append(d2)
                C.append(c2)
                S.append(s2)
                M.append(mem2)
                V.append(u)
                PAR.append(i)
                ARC.append(a)
                LO.append(v_lo)
                ODD.append(odd2)
                dead.append(False)
                keep.append(n)
                pending[u] = keep
                heapq.heappush(heap, (d2, n))
        self.D, self.C, self.S, self.M, self.PAR, self.ARC, self.ODD = D, C, S, M, PAR, ARC, ODD
        self.done, self.ends = done, ends

    def path(self, i: int) -> tuple[int, ...]:
        """Arcs from label ``i`` to e."""
        return tuple(_to_root(self.PAR, self.ARC, i))
