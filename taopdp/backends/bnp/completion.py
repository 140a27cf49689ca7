"""Completion bounds: how much reduced profit a label at time t can still collect.

An elementary path enters each vertex at most once and, under eq. 5 (pair once), traverses each
undirected pair at most once. Group the arcs accordingly (by pair, else by head vertex); item
``i`` is worth at most ``A_i − B_i·t`` when collected after time ``t`` (``A_i`` = best
``α_a − β_a·dt_a`` over its arcs, ``B_i`` = least slope) and costs at least ``W_i`` flight time.
Two relaxations of the rest of the route, both valid for any start time ``t' ≤ t``:

- a fractional knapsack of the items within the remaining budget ``T − t`` (eq. 8), a vertex
  weighing half its cheapest arc in plus arc out (each arc of the rest is shared by its two
  ends; the Euclidean-TOP bound of Boussier et al. 2007 uses the arc in alone);
- a sequencing bound for decaying profits: the k-th item collected finishes no earlier than the
  k smallest item times summed, so ``k`` items are worth at most the k best values minus
  ``B_min · Σ_{j<k} (W_(1) + … + W_(j))`` (the profit-rate argument of the decreasing-profit
  orienteering literature, e.g. Keshtkaran et al. 2016 for the knapsack-type bounds of TOP).

The bound at a grid time not after ``t`` bounds every completion from ``t``, so one table per
pricing call answers every label in O(1). A second table bounds the *prefix* of a route (what a
backward label of the bidirectional labelling can still collect before it): the same two
relaxations with the values at time 0 and the capacity on the grid.
"""

from __future__ import annotations

import bisect
import math
from functools import cached_property

import numpy as np

#: grid points per pricing call
GRID = 256


class CompletionBound:
    """Tables bounding the reduced profit collectable after time ``g·step`` (``ub[g]``) and
    within the first ``g·step`` of flight (``prefix[g]``).

    Parameters
    ----------
    groups
        Per arc, its item (undirected pair, or head vertex).
    alpha, beta
        Per arc, reduced value ``α`` and decay slope ``β`` (the arc is worth ``α − β z``).
    dt
        Per arc, its flight time.
    weight
        Per arc, the flight time its item costs in the knapsack (``dt``, or the head vertex's
        half arc in + arc out).
    limit
        The flight-time limit ``T`` (eq. 8).
    """

    def __init__(self, groups: np.ndarray, alpha: np.ndarray, beta: np.ndarray, dt: np.ndarray,
                 weight: np.ndarray, limit: float) -> None:
        self.step = max(limit, 1e-9) / (GRID - 1)
        self.inv = 1.0 / self.step
        n_groups = int(groups.max()) + 1 if len(groups) else 0
        a0 = alpha - beta * dt
        A = np.full(n_groups, -np.inf)
        np.maximum.at(A, groups, a0)
        B = np.full(n_groups, np.inf)
        np.minimum.at(B, groups, beta)
        W = np.full(n_groups, np.inf)
        np.minimum.at(W, groups, dt)
        K = np.full(n_groups, np.inf)
        np.minimum.at(K, groups, weight)
        keep = A > 0
        A, B, W, K = A[keep], B[keep], W[keep], K[keep]
        t = np.arange(GRID) * self.step
        cap = limit - t
        V = np.maximum(A[None, :] - B[None, :] * t[:, None], 0.0)
        ub = np.minimum(_knapsack(V, K, cap), _sequencing(V, B, W, cap)) if len(A) else np.zeros(GRID)
        self.ub = [*np.maximum(ub, 0.0).tolist(), 0.0]
        self._items = (A, B, W, K, t)

    @cached_property
    def prefix(self) -> list[float]:
        """``prefix[g]``: the most a route collects in its first ``g·step`` of flight (built when a
        backward labelling first asks: the forward one never does)."""
        A, B, W, K, t = self._items
        V0 = np.broadcast_to(np.maximum(A, 0.0)[None, :], (GRID, len(A)))
        pre = np.minimum(_knapsack(V0, K, t), _sequencing(V0, B, W, t)) if len(A) else np.zeros(GRID)
        out: list[float] = np.maximum(pre, 0.0).tolist()
        return out

    def at(self, t: float) -> float:
        g = int(t * self.inv)
        return self.ub[g] if g < GRID else 0.0

    def within(self, c: float) -> float:
        """Bound on the reduced profit of the arcs flown in the first ``c`` of a route."""
        return self.prefix[min(math.ceil(c * self.inv), GRID - 1)]

    @cached_property
    def _hull(self) -> tuple[list[float], list[float], list[float]]:
        """Upper concave envelope of the prefix table, each value moved one grid step earlier (so
        the envelope bounds ``within`` at every capacity), for :meth:`joined`."""
        prefix = self.prefix
        xs: list[float] = []
        ys: list[float] = []
        for g, y in enumerate(prefix):
            x = max(g - 1, 0) * self.step
            if xs and x == xs[-1]:
                ys[-1] = max(ys[-1], y)
                continue
            while len(xs) >= 2 and (ys[-1] - ys[-2]) * (x - xs[-2]) <= (y - ys[-2]) * (xs[-1] - xs[-2]):
                xs.pop()
                ys.pop()
            xs.append(x)
            ys.append(y)
        # with the negated slopes of the envelope's pieces (increasing), for bisection
        return xs, ys, [-(ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k]) for k in range(len(xs) - 1)]

    def joined(self, slope: float, lo: float, hi: float) -> float:
        """Bound on ``within(t) − slope·t`` over departure times ``t ∈ [lo, hi]``: what a
        backward label worth ``C − slope·t`` (left at t) adds to ``C`` with its prefix."""
        xs, ys, hs = self._hull
        k = bisect.bisect_left(hs, -slope)           # the envelope's vertex of slope ``slope``
        t = min(max(xs[k], lo), hi) if hi >= lo else lo
        if t >= xs[-1]:
            return ys[-1] - slope * t
        j = bisect.bisect_right(xs, t) - 1
        y = ys[j] + (ys[j + 1] - ys[j]) * (t - xs[j]) / (xs[j + 1] - xs[j])
        return y - slope * t


def _knapsack(V: np.ndarray, w: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """Fractional knapsack per row of values ``V`` (items' times ``w``, capacity ``cap`` per row)."""
    ratio = np.where(w > 0, V / np.where(w > 0, w, 1.0), np.inf)
    order = np.argsort(-ratio, axis=1, kind="stable")
    vs = np.take_along_axis(V, order, axis=1)
    ws = w[order]
    cw = np.cumsum(ws, axis=1)
    full = cw <= cap[:, None]
    total = np.where(full, vs, 0.0).sum(axis=1)
    n = full.sum(axis=1)
    rows = np.flatnonzero(n < V.shape[1])
    if len(rows):
        k = n[rows]
        prev = np.where(k > 0, cw[rows, np.maximum(k - 1, 0)], 0.0)
        wk = ws[rows, k]
        total[rows] += np.where(wk > 0, vs[rows, k] * np.maximum(cap[rows] - prev, 0.0) / np.where(wk > 0, wk, 1.0),
                                0.0)
    return total


def _sequencing(V: np.ndarray, b: np.ndarray, w: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """Per row: max_k (k best values − b_min · Σ_{j<k} (j smallest times)) within the capacity."""
    pos = V > 0
    bmin = np.where(pos, b[None, :], np.inf).min(axis=1)
    n_rows = V.shape[0]
    vals = np.concatenate((np.zeros((n_rows, 1)), np.cumsum(-np.sort(-V, axis=1), axis=1)), axis=1)
    S = np.concatenate((np.zeros((n_rows, 1)), np.cumsum(np.sort(np.where(pos, w[None, :], np.inf), axis=1),
                                                         axis=1)), axis=1)
    Q = np.concatenate((np.zeros((n_rows, 1)), np.cumsum(S, axis=1)[:, :-1]), axis=1)
    ok = cap[:, None] >= S
    with np.errstate(invalid="ignore"):
        val = np.where(ok, vals - np.where(np.isfinite(bmin), bmin, 0.0)[:, None] * np.where(ok, Q, 0.0), -np.inf)
    out = val.max(axis=1)
    out[~(bmin > 0)] = np.inf          # no decay among the items: no sequencing argument
    out[~pos.any(axis=1)] = 0.0
    return out
