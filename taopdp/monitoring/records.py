"""What a run produced: one :class:`FlightRecord` per flight and the :class:`RunResult`."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

RUN_FORMAT = "taopdp-run"


@dataclass
class FlightRecord:
    """One executed flight: inputs, plan, solver figures, what was flown and observed.

    A record is what the checkpoint stores (one JSON line per flight) and what replay reads back.
    """

    index: int  # 0-based over all flights (segments included)
    leg: int  # GV leg (nominal flight) it belongs to
    segment: int  # 0 unless the leg was split by rerouting
    start_time: float  # s since run start
    end_time: float
    uavs: list[dict[str, Any]]  # id, start, end, budget, depart (absolute s)
    weights: list[float]
    plan: dict[str, list[int]]
    flown: dict[str, list[int]]
    objective: float | None
    solver: dict[str, Any]
    event: dict[str, Any] | None = None
    observed_edges: list[str] = field(default_factory=list)
    mae: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FlightRecord:
        return cls(**d)


@dataclass
class RunResult:
    """Everything one run produced (JSON via :meth:`to_dict`, CSVs via
    :func:`taopdp.monitoring.outputs.write_outputs`)."""

    config: dict[str, Any]
    flights: list[FlightRecord]
    edge_ids: tuple[str, ...]
    interval: float
    interval_start: np.ndarray  # (N,) run time (s) at which each horizon interval starts
    truth: np.ndarray  # (E, N)
    estimate: np.ndarray  # (E, N)
    observed: np.ndarray  # (E, N) bool
    mae_interval: np.ndarray  # (N,)
    mae_edge: np.ndarray  # (E,)
    mae: float
    wall_time: float
    solver_time: float
    replayed: int = 0  # flights taken from a checkpoint

    @property
    def driver_time(self) -> float:
        return max(0.0, self.wall_time - self.solver_time)

    @property
    def mae_flight(self) -> list[float | None]:
        return [f.mae for f in self.flights]

    def summary_line(self) -> str:
        c = self.config
        return (
            f"policy={c['policy']['name']} backend={c['backend']} flights={len(self.flights)} "
            f"coverage={100 * c['coverage']:g}% seed={c['seed']} MAE={self.mae:.4f} veh/10min "
            f"solver={self.solver_time:.2f}s driver={self.driver_time:.2f}s"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": RUN_FORMAT,
            "version": 1,
            "config": self.config,
            "summary": {
                "mae": self.mae,
                "flights": len(self.flights),
                "wall_time": self.wall_time,
                "solver_time": self.solver_time,
                "driver_time": self.driver_time,
                "replayed_flights": self.replayed,
                "observed_fraction": float(self.observed.mean()) if self.observed.size else 0.0,
            },
            "mae_flight": self.mae_flight,
            "mae_interval": self.mae_interval.tolist(),
            "interval_start": self.interval_start.tolist(),
            "edge_ids": list(self.edge_ids),
            "flights": [f.to_dict() for f in self.flights],
        }

    def comparable(self) -> dict[str, Any]:
        """The deterministic part of the output (no timings): equal for equal inputs."""
        d = self.to_dict()
        d.pop("summary")
        for f in d["flights"]:
            f["solver"] = {k: v for k, v in f["solver"].items() if k != "wall_time"}
        return d
