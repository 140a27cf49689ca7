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
- heuristic pricing first: the same labelling with dominance on (time, profit) alone and few
  labels per vertex, exact pricing only when it finds nothing.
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
#: labels kept per vertex by the heuristic pricing
HEURISTIC_WIDTH = 3
#: DSSR rounds of the heuristic pricing before the exact one takes over
HEURISTIC_ROUNDS = 3


class OutOfTime(Exception):
    """The deadline passed during a pricing run."""


@dataclass
class Priced:
    """Outcome of one pricing call: elementary columns (arc lists) with their reduced profits.

    ``best`` bounds the reduced profit of every elementary route: the labelling's maximum after
    an exact run, the completion bound of the whole route after a heuristic one.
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
              heuristic: bool, max_columns: int = 30) -> Priced:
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
        heuristic
            Restricted label sets (few labels per vertex, no memory in the dominance).
        max_columns
            At most this many columns are returned.

        Returns
        -------
        Priced
            The columns; ``best`` bounds every elementary route's reduced profit.
        """
        net = self.net
        mask = np.ones(net.n_arcs, dtype=bool)
        if banned:
            mask[list(banned)] = False
        a = np.asarray(alpha)
        bound = CompletionBound(self.groups[mask], a[mask], self.beta[mask], self.dt[mask], self.weight[mask],
                                net.bounds.limit)
        labels = rounds = 0
        while True:
            ends, n = self._label(alpha, sigma, banned, bound, deadline, heuristic)
            labels += n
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
            rounds += 1
            if columns or not cycles or (heuristic and rounds >= HEURISTIC_ROUNDS):
                if heuristic:                             # the completion bound from s at time 0
                    best = bound.at(0.0) - sigma
                return Priced(columns, best, labels)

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

    def _label(self, alpha, sigma, banned, bound, deadline, heuristic):
        net = self.net
        head, dt, slope, out = net.head, net.dt, net.slope, net.out
        to_end, limit, prune = net.bounds.to_end, net.bounds.limit, net.bounds.prune
        end, start = net.end, net.start
        bit, ng = self.bit, self.ng
        # s -> j -> s is an elementary closed tour, but it traverses its pair twice (eq. 5)
        no_return = start == end and self.pair_once
        ub = bound.ub
        inv = bound.inv
        n_grid = len(ub) - 1
        thr = sigma + RC_EPS
        # labels: parallel lists
        T, P, M, V, PAR, ARC = [0.0], [0.0], [bit[start]], [start], [-1], [-1]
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
            rp, mem, v = P[i], M[i], V[i]
            first = no_return and v == start
            keep_v = bit[v]
            for a in out[v]:
                if a in banned:
                    continue
                j = head[a]
                t2 = t + dt[a]
                if j == end:
                    if FIRST[i]:
                        continue
                    if t2 <= limit:
                        rc = rp + alpha[a] - slope[a] * t2
                        if rc > thr:
                            ends.append((i, a, rc - sigma))
                    continue
                if t2 + to_end[j] > prune:
                    continue
                bj = bit[j]
                if mem & bj:
                    continue
                rp2 = rp + alpha[a] - slope[a] * t2
                g = int(t2 * inv)
                if rp2 + (ub[g] if g < n_grid else 0.0) <= thr:
                    continue
                mem2 = (mem & ng[j]) | bj | keep_v        # the previous vertex too: no i -> j -> i
                dominated = False
                settled = done[j]
                for o in settled:                          # T[o] <= t <= t2
                    if P[o] < rp2:
                        break
                    if (heuristic or M[o] & ~mem2 == 0) and FIRST[o] <= first:
                        dominated = True
                        break
                if dominated:
                    continue
                keep = pending[j]
                kills = None
                for o in keep:
                    if T[o] <= t2:
                        if P[o] >= rp2 and (heuristic or M[o] & ~mem2 == 0) and FIRST[o] <= first:
                            dominated = True
                            break
                    elif rp2 >= P[o] and (heuristic or mem2 & ~M[o] == 0) and first <= FIRST[o]:
                        dead[o] = True
                        kills = True
                if dominated:
                    continue
                if kills:
                    keep = [o for o in keep if not dead[o]]
                if heuristic and len(keep) + len(settled) >= HEURISTIC_WIDTH:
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
                V.append(j)
                PAR.append(i)
                ARC.append(a)
                FIRST.append(first)
                dead.append(False)
                keep.append(n)
                pending[j] = keep
                heapq.heappush(heap, (t2, n))
        paths = []
        seen = set()
        for i, a, rc in ends:
            arcs = [a]
            while ARC[i] >= 0:
                arcs.append(ARC[i])
                i = PAR[i]
            key = tuple(reversed(arcs))
            if key not in seen:
                seen.add(key)
                paths.append((key, rc))
        return paths, len(T)
