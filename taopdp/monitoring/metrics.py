"""Network MAE of the estimates (vehicles / 10 min): per interval, per edge, per flight, overall."""

from __future__ import annotations

import numpy as np


def mae_tables(estimate: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """MAE per interval ``(N,)`` (mean over edges), per edge ``(E,)`` (mean over intervals), and
    over the horizon (mean over both)."""
    err = np.abs(np.asarray(estimate, dtype=float) - np.asarray(truth, dtype=float))
    return err.mean(axis=0), err.mean(axis=1), float(err.mean())


def window_mae(
    mae_interval: np.ndarray, interval_start: np.ndarray, interval: float, t0: float, t1: float
) -> float:
    """Mean of the per-interval MAE over the intervals overlapping the time window ``(t0, t1]``."""
    sel = (interval_start < t1) & (interval_start + interval > t0)
    return float(mae_interval[sel].mean()) if sel.any() else float("nan")
