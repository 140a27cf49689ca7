"""Seeded synthetic ground truth on an instance's edges (tests, benchmarks, demos without SUMO).

Each edge gets a base flow drawn so that all four eq. 13 demand levels occur; the flow of an
interval is Poisson around ``base · (1 + 0.35 sin(2π t / period + φ)) · exp(x_t)`` with a slow
AR(1) ``x_t`` per edge. Density and speed follow from a simple Greenshields-like relation; they
only exist so that the dataset is a full :class:`~taopdp.simulation.dataset.GroundTruth`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from taopdp.simulation.dataset import GroundTruth

if TYPE_CHECKING:
    from taopdp.instance import Instance


def synthetic_arrays(
    n_edges: int, n_intervals: int, seed: int = 0, interval: float = 600.0, period: float = 6 * 3600.0
) -> dict[str, np.ndarray]:
    """``flow`` (vehicles / interval), ``density`` (veh/km), ``speed`` (m/s), each ``(E, T)``."""
    rng = np.random.default_rng(seed)
    base = rng.choice([8.0, 22.0, 38.0, 60.0], size=n_edges, p=[0.35, 0.3, 0.2, 0.15])
    base = base * rng.uniform(0.8, 1.2, size=n_edges)
    phase = rng.uniform(0, 2 * np.pi, size=n_edges)
    t = np.arange(n_intervals) * interval
    x = np.zeros((n_edges, n_intervals))
    eps = rng.normal(0.0, 0.12, size=(n_edges, n_intervals))
    for j in range(1, n_intervals):
        x[:, j] = 0.9 * x[:, j - 1] + eps[:, j]
    mean = base[:, None] * (1 + 0.35 * np.sin(2 * np.pi * t[None, :] / period + phase[:, None])) * np.exp(x)
    flow = rng.poisson(np.maximum(mean, 0.0)).astype(float)
    free = 15.0
    speed = free * np.clip(1 - flow / 200.0, 0.2, 1.0)
    density = flow / interval / speed * 1000.0
    return {"flow": flow, "density": density, "speed": speed}


def synthetic_ground_truth(
    instance: Instance,
    n_intervals: int = 120,
    seed: int = 0,
    interval: float = 600.0,
    start: float = 0.0,
) -> GroundTruth:
    """A ground truth on ``instance``'s edges (row order = instance order)."""
    arr = synthetic_arrays(instance.network.n_edges, n_intervals, seed, interval)
    return GroundTruth(
        edge_ids=tuple(e.id for e in instance.network.edges),
        interval=float(interval),
        start=float(start),
        flow=arr["flow"],
        density=arr["density"],
        speed=arr["speed"],
        metadata={"source": "synthetic", "seed": seed, "instance": instance.name},
    )
