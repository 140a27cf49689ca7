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
pricing call answers every label in O(1).
"""

from __future__ import annotations

import numpy as np

#: grid points per pricing call
GRID = 256


class CompletionBound:
    """Table ``ub[g]`` bounding the reduced profit collectable after time ``g·step``.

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

    def at(self, t: float) -> float:
        g = int(t * self.inv)
        return self.ub[g] if g < GRID else 0.0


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
