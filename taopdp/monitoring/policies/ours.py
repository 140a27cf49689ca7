"""``ours``: the paper's framework, ``w = D · I(v)`` with a calibrated information-loss curve."""

from __future__ import annotations

from typing import Any

import numpy as np

from taopdp.monitoring.curves import Curve, get_curve
from taopdp.monitoring.policies.base import Policy, WeightInputs


class Ours(Policy):
    """TAOP-DP with ``w = D · f(v)``; ``curve`` is ``"paper"`` (eq. 14, default), a curve object
    or a calibration file written by ``taopdp calibrate``."""

    name = "ours"
    summary = "TAOP-DP, w = D * I(v) with the calibrated information-loss curve (default: eq. 14)"

    def __init__(self, curve: str | Curve | None = "paper") -> None:
        self.curve = get_curve(curve)

    def next_weights(self, inputs: WeightInputs) -> np.ndarray:
        return np.asarray(inputs.demand, dtype=float) * self.curve(inputs.revisit)

    def params(self) -> dict[str, Any]:
        return {"curve": self.curve.to_dict()}
