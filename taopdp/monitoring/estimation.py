"""Observation and estimation: latest observation, else historical average, else 0 (DESIGN §4).

All arrays are laid out like the ground truth, ``(E, N)``: one row per instance edge, one column
per 10-minute interval. The helpers are pure numpy so that Algorithm 1 (thousands of calls) and
the driver share them. A dataset is always a :class:`~taopdp.simulation.dataset.GroundTruth`
(read from a file, or synthetic); the helpers below take its arrays in an instance's edge order.
"""

from __future__ import annotations

import hashlib
from typing import TYPE_CHECKING, Any

import numpy as np

from taopdp.errors import TaopdpError
from taopdp.monitoring.errors import DatasetError
from taopdp.simulation.dataset import GroundTruth, load_ground_truth

if TYPE_CHECKING:
    from taopdp.instance import Instance

#: Demand level thresholds of eq. 13 (average flow per 10-minute interval) and their levels.
LEVEL_BOUNDS = (15.0, 30.0, 45.0)
LEVELS = (3, 4, 5, 6)
LOWEST_LEVEL = LEVELS[0]


def demand_levels(flow: Any) -> np.ndarray:
    """eq. 13: ``≤ 15 → 3``, ``≤ 30 → 4``, ``≤ 45 → 5``, ``> 45 → 6`` (vehicles / 10 min).

    ``nan`` (no information) gets the lowest level.
    """
    f = np.asarray(flow, dtype=float)
    lv = np.asarray(LEVELS, dtype=float)[
        np.searchsorted(LEVEL_BOUNDS, np.nan_to_num(f, nan=0.0), side="left")
    ]
    return lv


def forward_fill(values: np.ndarray, observed: np.ndarray, fill: np.ndarray | float = 0.0) -> np.ndarray:
    """Estimate of every ``(edge, interval)``: ``values`` at the latest observed interval ≤ it.

    Parameters
    ----------
    values
        ``(E, N)`` ground truth.
    observed
        ``(E, N)`` bool: the edge was observed during that interval.
    fill
        Estimate before the first observation: scalar or ``(E,)`` (historical average or 0).
    """
    n = values.shape[1]
    idx = np.where(observed, np.arange(n), -1)
    np.maximum.accumulate(idx, axis=1, out=idx)
    est = np.take_along_axis(values, np.maximum(idx, 0), axis=1)
    fill = np.broadcast_to(
        np.asarray(fill, dtype=float).reshape(-1, 1) if np.ndim(fill) else fill, values.shape
    )
    return np.where(idx >= 0, est, fill)


# ---------------------------------------------------------------------------------------------
# ground truth access
# ---------------------------------------------------------------------------------------------


def load_dataset(path, instance: Instance | None = None) -> GroundTruth:
    """:func:`taopdp.simulation.dataset.load_ground_truth`, with errors as :class:`DatasetError`."""
    try:
        return load_ground_truth(path, instance)
    except TaopdpError:
        raise
    except FileNotFoundError:
        raise DatasetError(f"{path}: dataset file not found") from None
    except (OSError, ValueError, KeyError) as exc:
        raise DatasetError(f"{path}: cannot read dataset ({exc.__class__.__name__}: {exc})") from None


def dataset_from_spec(spec: str, instance: Instance | None = None) -> GroundTruth:
    """A ground-truth file, or ``synthetic[:SEED[:INTERVALS]]`` (seeded synthetic flows, no SUMO)."""
    if spec != "synthetic" and not spec.startswith("synthetic:"):      # a file such as synthetic-1.npz
        return load_dataset(spec, instance)
    from taopdp.monitoring.synthetic import synthetic_ground_truth

    parts = spec.split(":")
    try:
        seed = int(parts[1]) if len(parts) > 1 and parts[1] else 0
        n = int(parts[2]) if len(parts) > 2 else 600
    except ValueError:
        raise DatasetError(f"dataset: expected synthetic[:SEED[:INTERVALS]], got {spec!r}") from None
    if seed < 0 or n < 1 or len(parts) > 3:
        raise DatasetError(f"dataset: expected synthetic[:SEED[:INTERVALS]] with SEED >= 0 and INTERVALS >= 1 "
                           f"(10-min intervals), got {spec!r}")
    if instance is None:
        raise DatasetError("a synthetic dataset needs an instance (its edges)")
    return synthetic_ground_truth(instance, n_intervals=n, seed=seed)


def edge_rows(gt: GroundTruth, instance: Instance) -> np.ndarray:
    """Row of ``gt`` holding each instance edge (instance order); error if one is missing."""
    rows = []
    for e in instance.network.edges:
        try:
            rows.append(gt.edge_row(e.id))
        except (KeyError, ValueError, IndexError):
            raise DatasetError(
                f"dataset has no data for edge {e.id!r} of instance {instance.name!r}; "
                "was it recorded on another network?"
            ) from None
    return np.asarray(rows, dtype=int)


def instance_flow(gt: GroundTruth, instance: Instance | None, quantity: str = "flow") -> np.ndarray:
    """``(E, T)`` array of ``quantity`` in the instance's edge order (the dataset's without one)."""
    if quantity not in ("flow", "density", "speed"):
        raise DatasetError(f"unknown quantity {quantity!r}; choose flow, density or speed")
    arr = np.asarray(getattr(gt, quantity), dtype=float)  # (E, T): GroundTruth checks the shapes
    return arr if instance is None else arr[edge_rows(gt, instance)]


def fingerprint(gt: GroundTruth) -> str:
    """Short content hash of a ground truth (edge ids, timing, flow) for checkpoints."""
    h = hashlib.sha256()
    h.update("\n".join(gt.edge_ids).encode())
    h.update(np.asarray([gt.interval, gt.start], dtype=float).tobytes())
    h.update(np.ascontiguousarray(np.asarray(gt.flow, dtype=float)).tobytes())
    return h.hexdigest()[:16]
