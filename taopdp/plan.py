"""Plans, routes and solver results (two status enums, as Pyomo's contrib solver layer)."""

from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass, field
from typing import Any

from taopdp.strict_json import dumps, strict


@dataclass(frozen=True)
class Route:
    """The vertex sequence one UAV flies, from its start to its end vertex.

    A route of a single vertex ``(s,)`` means the UAV stays at ``s`` (only valid when its start
    equals its end).
    """

    uav: str
    vertices: tuple[int, ...]

    @property
    def arcs(self) -> list[tuple[int, int]]:
        return list(zip(self.vertices[:-1], self.vertices[1:], strict=True))


@dataclass(frozen=True)
class Plan:
    """One route per UAV."""

    routes: tuple[Route, ...]

    def route(self, uav: str) -> Route:
        for r in self.routes:
            if r.uav == uav:
                return r
        raise KeyError(uav)

    def to_dict(self) -> dict[str, list[int]]:
        return {r.uav: list(r.vertices) for r in self.routes}

    @classmethod
    def from_dict(cls, d: dict[str, list[int]]) -> Plan:
        """Plan from ``{uav: [vertex, ...]}``; ``ValueError`` names the first bad entry.

        Vertex ids must be integers as written (``22``, not ``22.9``, ``22.0`` or ``"22"``):
        nothing is rounded or converted, so a plan is checked as it was written.
        """
        if not isinstance(d, dict):
            raise ValueError(f"plan must map UAV ids to vertex lists, got {type(d).__name__}")
        routes = []
        for uav, vs in d.items():
            if not isinstance(vs, list | tuple):
                raise ValueError(f"UAV {uav!r}: route must be a list of vertex ids, got {vs!r}")
            for pos, v in enumerate(vs):
                if isinstance(v, bool) or not isinstance(v, int):
                    raise ValueError(f"UAV {uav!r}: vertex {pos} is {v!r}, not an integer vertex id")
            routes.append(Route(str(uav), tuple(vs)))
        return cls(tuple(routes))


class TerminationCondition(enum.Enum):
    """Why the solver stopped."""

    OPTIMAL = "optimal"                  # proved optimal (within the requested gap)
    TIME_LIMIT = "time_limit"
    INFEASIBLE = "infeasible"            # proved that no plan exists
    COMPLETED = "completed"              # a heuristic finished its search
    ERROR = "error"


class SolutionStatus(enum.Enum):
    """What came back."""

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    NO_SOLUTION = "no_solution"


@dataclass(frozen=True)
class SolveOptions:
    """Options every backend understands (``None`` = the backend's default)."""

    time_limit: float | None = None
    gap: float | None = None
    threads: int | None = None
    seed: int = 0
    model_variant: str = "as-written"     # MILP backends: "as-written" or "strengthened"
    export_model: str | None = None       # MILP backends: write LP/MPS here before solving
    verbose: bool = False

    def __post_init__(self) -> None:
        if self.time_limit is not None and not self.time_limit > 0:
            raise ValueError(f"time limit must be > 0 seconds, got {self.time_limit!r}")
        if self.gap is not None and not (0 <= self.gap < 1):
            raise ValueError(f"relative gap must be in [0, 1), got {self.gap!r}")
        if self.threads is not None and self.threads < 1:
            raise ValueError(f"threads must be >= 1, got {self.threads!r}")
        if self.model_variant not in ("as-written", "strengthened"):
            raise ValueError(f"model variant must be 'as-written' or 'strengthened', got {self.model_variant!r}")


@dataclass(frozen=True)
class RouteReport:
    """Per-UAV figures recomputed by walking the route (never taken from a solver)."""

    uav: str
    vertices: list[int]
    arrival_times: list[float]
    length: float
    flight_time: float
    profit: float


@dataclass
class Result:
    """Outcome of one solve. ``objective`` is always re-evaluated by the formulation."""

    formulation: str
    backend: str
    termination: TerminationCondition
    status: SolutionStatus
    plan: Plan | None
    objective: float | None
    bound: float | None
    wall_time: float
    solver_name: str
    solver_version: str
    seed: int
    routes: list[RouteReport] = field(default_factory=list)
    solver_objective: float | None = None
    log: str = ""
    message: str = ""
    instance: str = ""
    info: dict[str, Any] = field(default_factory=dict)
    #: what reproduces this result: instance content hash, formulation and its parameters, the
    #: solve options, package and solver versions (filled by :meth:`Backend.solve`)
    provenance: dict[str, Any] = field(default_factory=dict)

    @property
    def gap(self) -> float | None:
        """Relative gap |bound − objective| / max(|objective|, 1e-9) (None if either unknown)."""
        if self.objective is None or self.bound is None or not math.isfinite(self.bound):
            return None
        return abs(self.bound - self.objective) / max(abs(self.objective), 1e-9)

    def to_dict(self) -> dict[str, Any]:
        d = {
            "format": "taopdp-result", "version": 1, "instance": self.instance,
            "formulation": self.formulation, "backend": self.backend,
            "termination": self.termination.value, "status": self.status.value,
            "objective": self.objective, "bound": self.bound, "gap": self.gap,
            "solver_objective": self.solver_objective, "wall_time": self.wall_time,
            "solver_name": self.solver_name, "solver_version": self.solver_version,
            "seed": self.seed, "message": self.message, "info": self.info,
            "plan": self.plan.to_dict() if self.plan else None,
            "routes": [asdict(r) for r in self.routes],
            "provenance": self.provenance,
            "log": self.log,
        }
        return strict(d)

    def to_json(self) -> str:
        return dumps(self.to_dict(), indent=1)
