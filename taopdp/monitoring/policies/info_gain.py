"""``info-gain``: ``w = D · f(v)`` with the information-theoretic curve of
:class:`taopdp.monitoring.curves.InfoCurve` (the paper's discussion asks for curves built on
"insights from information theory"): ``f(v) = ½ log₂(1 + σ²(v)/σ₀²)``, the bits an observation
adds given the last one ``v`` seconds ago."""

from __future__ import annotations

import numpy as np

from taopdp.monitoring.curves import Curve, InfoCurve
from taopdp.monitoring.errors import CurveError
from taopdp.monitoring.policies.base import WeightInputs
from taopdp.monitoring.policies.ours import Ours


class InfoGain(Ours):
    """TAOP-DP with ``w = D · f(v)``, ``f`` an :class:`~taopdp.monitoring.curves.InfoCurve` read
    from ``curve`` (a file written by ``calibrate_info_curve``, or a curve object)."""

    name = "info-gain"
    summary = "TAOP-DP, w = D * 1/2 log2(1 + sigma^2(v) / sigma0^2) (mutual information, calibrated variogram)"

    def __init__(self, curve: str | Curve) -> None:
        super().__init__(curve)
        if not isinstance(self.curve, InfoCurve):
            raise CurveError(f"info-gain needs an info curve, got a {self.curve.kind!r} curve")

    def next_weights(self, inputs: WeightInputs) -> np.ndarray:
        """``D · f(v)``; an edge with neither observation nor history (estimate 0) gets
        ``D · ½ log₂(1 + E[x²]/σ₀²)``, the information of a first observation."""
        w = super().next_weights(inputs)
        if inputs.observed is not None:
            covered = np.zeros(w.size, bool) if inputs.covered is None else np.asarray(inputs.covered, bool)
            none = ~np.asarray(inputs.observed, bool) & ~covered
            curve = self.curve
            assert isinstance(curve, InfoCurve)  # checked in __init__
            w = np.where(none, np.asarray(inputs.demand, float) * curve.prior_bits, w)
        return w
