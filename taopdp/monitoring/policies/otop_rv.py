"""``otop-rv``: the OTOP-RV baseline (appendix, eqs. 16–24) with static weights."""

from __future__ import annotations

from typing import Any

import numpy as np

from taopdp.monitoring.policies.base import Policy, WeightInputs


class OtopRVBaseline(Policy):
    """OTOP-RV every flight with the static weights ``D_0`` (historical levels, lowest level
    without history); no updates between flights; ``beta = 0.8``."""

    name = "otop-rv"
    summary = "OTOP-RV (eqs. 16-24), static weights D_0, no updates, beta = 0.8"
    formulation = "otop-rv"

    def __init__(self, beta: float = 0.8) -> None:
        self.beta = float(beta)

    def formulation_params(self) -> dict[str, Any]:
        return {"beta": self.beta}

    def next_weights(self, inputs: WeightInputs) -> np.ndarray:
        return np.asarray(inputs.initial_demand, dtype=float)
