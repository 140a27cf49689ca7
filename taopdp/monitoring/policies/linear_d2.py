"""``linear-d2``: Linear Info as composed literally — eq. 15 contains ``D`` and Algorithm 2 multiplies
by ``D`` again, so ``w = D² · max(0, (v − Δt) / (T_h − Δt))`` (DESIGN §4; the D-once reading is
``linear``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from taopdp.monitoring.curves import LinearCurve
from taopdp.monitoring.policies.base import Policy, WeightInputs


class LinearInfoD2(Policy):
    """TAOP-DP with ``w = D · (D · max(0, (v − Δt) / (T_h − Δt)))``: eq. 15 (which already holds
    ``D``) inserted in Algorithm 2's Step 2 ``w = D · I(v)`` as printed."""

    name = "linear-d2"
    summary = "TAOP-DP, w = D^2 * max(0, (v - 600) / (T_h - 600)) (eq. 15 composed literally with Algorithm 2)"

    def next_weights(self, inputs: WeightInputs) -> np.ndarray:
        curve = LinearCurve(threshold=inputs.data_interval, horizon=inputs.flight_duration)
        d = np.asarray(inputs.demand, dtype=float)
        return d * d * curve(inputs.revisit)

    def params(self) -> dict[str, Any]:
        return {"curve": "eq. 15 x D (D squared): threshold = data interval, horizon = T_h"}
