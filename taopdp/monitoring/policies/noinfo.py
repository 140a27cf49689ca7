"""``noinfo``: the No Info baseline, weights = observed demand levels."""

from __future__ import annotations

import numpy as np

from taopdp.monitoring.policies.base import Policy, WeightInputs


class NoInfo(Policy):
    """TAOP-DP with ``w = D`` (demand levels updated from observations, revisit intervals ignored)."""

    name = "noinfo"
    summary = "TAOP-DP, w = D (no information-loss curve)"

    def next_weights(self, inputs: WeightInputs) -> np.ndarray:
        return np.asarray(inputs.demand, dtype=float)
