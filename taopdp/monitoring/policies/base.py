"""The policy contract."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np


@dataclass(frozen=True)
class WeightInputs:
    """What the driver knows when it sets the weights of the next flight (arrays over edges).

    Attributes
    ----------
    demand
        Current demand levels ``D`` (eq. 13 levels of the latest observation / estimate).
    initial_demand
        ``D_0`` of Step 0 (historical levels, lowest level without history).
    revisit
        Revisit intervals ``v`` in seconds (Algorithm 2, Step 2).
    flight_duration
        ``T_h`` in seconds (the GV period).
    data_interval
        Δt of the ground truth in seconds (600).
    flight
        0-based index of the flight (segment) about to be planned.
    estimate
        Current estimate of each edge's flow (latest observation, else historical average, else
        0), or ``None`` when the caller does not provide it.
    observed
        Bool: the edge has been observed at least once (fixed sensors included); ``None`` when
        not provided.
    covered
        Bool: the edge has a historical average (coverage); ``None`` when not provided.
    """

    demand: np.ndarray
    initial_demand: np.ndarray
    revisit: np.ndarray
    flight_duration: float
    data_interval: float
    flight: int
    estimate: np.ndarray | None = None
    observed: np.ndarray | None = None
    covered: np.ndarray | None = None


class Policy(ABC):
    """How the driver sets weights and which formulation it solves."""

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    #: Formulation solved each flight (a name from :data:`taopdp.formulations.FORMULATIONS`).
    formulation: ClassVar[str] = "taop-dp"

    def formulation_params(self) -> dict[str, Any]:
        """Keyword arguments of :func:`taopdp.formulations.get_formulation`."""
        return {}

    def initial_weights(self, inputs: WeightInputs) -> np.ndarray:
        """Step 0: ``w = D_0``."""
        return np.asarray(inputs.initial_demand, dtype=float)

    @abstractmethod
    def next_weights(self, inputs: WeightInputs) -> np.ndarray:
        """Step 2: weights of the next flight."""

    def params(self) -> dict[str, Any]:
        """Parameters that identify this policy (recorded in outputs and checkpoints)."""
        return {}

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "formulation": self.formulation,
            "formulation_params": self.formulation_params(),
            "params": self.params(),
        }
