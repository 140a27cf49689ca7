"""Completion bounds: how much reduced profit a label at time t can still collect.

An elementary path enters each vertex at most once and, under eq. 5 (pair once), traverses each
undirected pair at most once. Group the arcs accordingly (by pair, else by head vertex); item
``i`` is worth at most ``A_i − B_i·t`` when collected after time ``t`` (``A_i`` = best
``α_a − β_a·dt_a`` over its arcs, ``B_i`` = least slope) and costs at least ``W_i`` flight time.
Two relaxations of the rest of the route, both valid for any start time ``t' ≤ t``:

- a fractional knapsack of the items within the remaining budget ``T − t`` (eq. 8);
- a sequencing bound for decaying profits: the k-th item collected finishes no earlier than the
  k smallest item times summed, so ``k`` items are worth at most the k best values minus
  ``B_min · Σ_{j<k} (W_(1) + … + W_(j))`` (the profit-rate argument of the decreasing-profit
  orienteering literature, e.g. Keshtkaran et al. 2016 for the knapsack-type bounds of TOP).

The bound at a grid time not after ``t`` bounds every completion from ``t``, so one table per
pricing call answers every label in O(1).
"""

from __future__ import annotations

import numpy as np

#: grid points per pricing call
GRID = 256


class CompletionBound:
    """Table ``ub[g]`` bounding the reduced profit collectable after time ``g·step``."""

    def __init__(self, groups: np.ndarray, alpha: np.ndarray, beta: np.ndarray, dt: np.ndarray,
                 limit: float) -> None:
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
        keep = A > 0
        A, B, W = A[keep], B[keep], W[keep]
        ub = np.zeros(GRID + 1)
        for g in range(GRID):
            t = g * self.step
            v = A - B * t
            pos = v > 0
            if not pos.any():
                break                      # values only fall with t: the rest stays 0
            ub[g] = min(_knapsack(v[pos], W[pos], limit - t), _sequencing(v[pos], B[pos], W[pos], limit - t))
        self.ub = ub.tolist()

    def at(self, t: float) -> float:
        g = int(t * self.inv)
        return self.ub[g] if g < GRID else 0.0


def _knapsack(v: np.ndarray, w: np.ndarray, cap: float) -> float:
    if cap < 0:
        return 0.0
    free = w <= 0
    total = float(v[free].sum())
    v, w = v[~free], w[~free]
    order = np.argsort(-v / w)
    v, w = v[order], w[order]
    cw = np.cumsum(w)
    n = int(np.searchsorted(cw, cap, side="right"))
    total += float(v[:n].sum())
    if n < len(v):
        prev = cw[n - 1] if n else 0.0
        total += float(v[n] * (cap - prev) / w[n])
    return total


def _sequencing(v: np.ndarray, b: np.ndarray, w: np.ndarray, cap: float) -> float:
    bmin = float(b.min())
    if bmin <= 0:
        return np.inf
    vals = np.concatenate(([0.0], np.cumsum(np.sort(v)[::-1])))
    s = np.cumsum(np.sort(w))                         # s[j-1] = j smallest times
    kmax = int(np.searchsorted(s, cap, side="right"))
    q = np.concatenate(([0.0, 0.0], np.cumsum(s)))[: kmax + 1]   # q[k] = Σ_{j<k} s_j
    return float(np.max(vals[: kmax + 1] - bmin * q))
