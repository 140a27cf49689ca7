"""``linear``: the Linear Info baseline, eq. 15."""

from __future__ import annotations

from typing import Any

import numpy as np

from taopdp.monitoring.curves import LinearCurve
from taopdp.monitoring.policies.base import Policy, WeightInputs


class LinearInfo(Policy):
    """TAOP-DP with ``w = D · max(0, (v − Δt) / (T_h − Δt))`` (eq. 15, ``D`` counted once)."""

    name = "linear"
    summary = "TAOP-DP, w = D * max(0, (v - 600) / (T_h - 600)) (eq. 15)"

    def next_weights(self, inputs: WeightInputs) -> np.ndarray:
        curve = LinearCurve(threshold=inputs.data_interval, horizon=inputs.flight_duration)
        return np.asarray(inputs.demand, dtype=float) * curve(inputs.revisit)

    def params(self) -> dict[str, Any]:
        return {"curve": "eq. 15: threshold = data interval, horizon = T_h"}
