"""``expected-error``: weights = expected reduction of the MAE that the study measures.

The paper's weight ``w = D · I(v)`` (Algorithm 2, Step 2) is a proxy for the estimation error of a
stale edge. This policy prices an edge by what observing it now is expected to remove from the
network MAE (docs/expected-error.md has the derivation):

* the estimate of an edge is its latest observation ``x̂`` (else its historical average, else 0;
  DESIGN §4), and its absolute error ``k`` intervals after the observation has the expected value
  ``g_L(k) = E|x(t + k Δt) − x(t)|`` given the demand level ``L`` (eq. 13) of ``x(t)``;
  :func:`calibrate_error_model` estimates ``g_L(k)`` from a ground-truth dataset, as Algorithm 1
  estimates its curve (every edge, every start interval, every lag up to ``max_lag``);
* an edge last seen ``v`` seconds ago and not seen for the next ``H`` seconds accumulates
  ``Σ_{j<H/Δt} g_L(v/Δt + j)``; observing it now replaces this by ``Σ_{j<H/Δt} g_L(j)``; the
  weight is the difference, clamped at 0 (vehicles / 10 min × intervals);
* ``H``, the time until the edge would next be seen, is taken as ``max(T_h, v)``: an edge that has
  gone ``v`` unseen is expected to go about as long again (at least one flight);
* an edge covered by history but never observed has the constant expected error ``m_L`` of its
  historical average (calibrated per level of that average); an edge with no estimate at all
  (estimate 0) has the error of its whole flow, the prior ``p = E|x|`` of the dataset, and after
  an observation the level-averaged ``ḡ(k)``.

Fixed-sensor edges have ``v = 0`` and so weight 0. The same error model, once calibrated, is the
policy's only parameter (recorded in its ``to_dict``, hence in the grid's run keys).

Calibrate: ``python -m taopdp.monitoring.policies.expected_error DATASET -o MODEL.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from taopdp.monitoring.errors import CurveError
from taopdp.monitoring.estimation import LEVELS, demand_levels
from taopdp.monitoring.policies.base import Policy, WeightInputs
from taopdp.strict_json import read_json

MODEL_FORMAT = "taopdp-error-model"


@dataclass(frozen=True)
class ErrorModel:
    """Expected absolute error of a stale estimate, per demand level and staleness.

    Attributes
    ----------
    interval
        Δt of the calibration data (s).
    table
        ``(len(LEVELS), max_lag + 1)``: ``g_L(k) = E|x(t + k) − x(t)|`` for an observation of level
        ``L`` (rows in the order of :data:`LEVELS`), ``k`` intervals later; column 0 is 0.
    overall
        ``(max_lag + 1,)``: ``ḡ(k)``, the same over all levels (observations weighted equally).
    history_error
        ``(len(LEVELS),)``: ``m_L = E|x − h|`` of the historical average ``h`` of an edge, per
        level of ``h``.
    prior
        ``p = E|x|``: the expected error of the estimate 0.
    """

    interval: float
    table: tuple[tuple[float, ...], ...]
    overall: tuple[float, ...]
    history_error: tuple[float, ...]
    prior: float

    def __post_init__(self) -> None:
        rows = np.asarray(self.table, dtype=float)
        if rows.ndim != 2 or rows.shape[0] != len(LEVELS) or rows.shape[1] < 2:
            raise CurveError(f"error model: table must be {len(LEVELS)} rows x >= 2 lags, got {rows.shape}")
        if len(self.overall) != rows.shape[1] or len(self.history_error) != len(LEVELS):
            raise CurveError("error model: overall needs one value per lag, history_error one per level")
        vals = np.concatenate([rows.ravel(), np.asarray(self.overall, float),
                               np.asarray(self.history_error, float), [self.prior, self.interval]])
        if not np.all(np.isfinite(vals)) or np.any(vals < 0) or self.interval <= 0:
            raise CurveError("error model: values must be finite and >= 0, interval > 0")

    @property
    def max_lag(self) -> int:
        return len(self.overall) - 1

    def g(self, level_rows: np.ndarray, lag: np.ndarray) -> np.ndarray:
        """``g_L(k)`` for level rows ``level_rows`` at (fractional) lags ``lag`` (in intervals),
        linear between integer lags and constant beyond ``max_lag``."""
        t = np.asarray(self.table, dtype=float)
        k = np.clip(np.asarray(lag, dtype=float), 0.0, float(self.max_lag))
        lo = np.floor(k).astype(int)
        hi = np.minimum(lo + 1, self.max_lag)
        frac = k - lo
        r = np.asarray(level_rows, dtype=int)
        return t[r, lo] * (1.0 - frac) + t[r, hi] * frac

    def gbar(self, lag: np.ndarray) -> np.ndarray:
        """``ḡ(k)``, interpolated like :meth:`g`."""
        o = np.asarray(self.overall, dtype=float)
        k = np.clip(np.asarray(lag, dtype=float), 0.0, float(self.max_lag))
        lo = np.floor(k).astype(int)
        hi = np.minimum(lo + 1, self.max_lag)
        return o[lo] * (1.0 - (k - lo)) + o[hi] * (k - lo)

    def to_dict(self) -> dict[str, Any]:
        return {"format": MODEL_FORMAT, "version": 1, "interval": self.interval, "levels": list(LEVELS),
                "table": [list(r) for r in self.table], "overall": list(self.overall),
                "history_error": list(self.history_error), "prior": self.prior}

    @classmethod
    def from_dict(cls, d: Any, src: str = "<dict>") -> ErrorModel:
        if not isinstance(d, dict) or d.get("format") != MODEL_FORMAT:
            raise CurveError(f"{src}: not an error model (format {MODEL_FORMAT!r})")
        if d.get("levels", list(LEVELS)) != list(LEVELS):
            raise CurveError(f"{src}: levels {d.get('levels')!r} differ from eq. 13's {list(LEVELS)}")
        try:
            return cls(interval=float(d["interval"]), table=tuple(tuple(float(x) for x in r) for r in d["table"]),
                       overall=tuple(float(x) for x in d["overall"]),
                       history_error=tuple(float(x) for x in d["history_error"]), prior=float(d["prior"]))
        except KeyError as exc:
            raise CurveError(f"{src}: error model lacks field {exc.args[0]!r}") from None
        except (TypeError, ValueError) as exc:
            raise CurveError(f"{src}: error model has a non-numeric value ({exc})") from None


def _level_rows(values: np.ndarray) -> np.ndarray:
    return np.searchsorted(np.asarray(LEVELS, float), demand_levels(values))


def calibrate_error_model(values: Any, interval: float, max_lag: int = 60) -> ErrorModel:
    """Estimate :class:`ErrorModel` from an ``(E, T)`` ground-truth array (like Algorithm 1).

    ``g_L(k)`` averages ``|x[e, t + k] − x[e, t]|`` over every edge ``e`` and start ``t`` whose
    observation ``x[e, t]`` has level ``L`` (eq. 13) and ``t + k < T``; a level with no
    observation gets ``ḡ``. ``m_L`` averages ``|x[e, t] − h_e|`` over edges whose mean ``h_e``
    has level ``L`` (``p`` where no edge has); ``p`` averages ``|x|``.
    """
    x = np.asarray(values, dtype=float)
    if x.ndim != 2 or x.shape[1] < 2:
        raise CurveError(f"error model: need an (edges, intervals) array with >= 2 intervals, got {x.shape}")
    max_lag = int(min(max_lag, x.shape[1] - 1))
    if max_lag < 1:
        raise CurveError("error model: max_lag must be >= 1")
    rows = _level_rows(x)
    n_lv = len(LEVELS)
    table = np.zeros((n_lv, max_lag + 1))
    overall = np.zeros(max_lag + 1)
    for k in range(1, max_lag + 1):
        d = np.abs(x[:, k:] - x[:, :-k])
        r = rows[:, :-k]
        overall[k] = d.mean()
        for j in range(n_lv):
            m = r == j
            table[j, k] = d[m].mean() if m.any() else np.nan
    for j in range(n_lv):
        if np.isnan(table[j]).any():
            table[j] = overall
    prior = float(np.abs(x).mean())
    h = x.mean(axis=1)
    hrows = _level_rows(h)
    herr = np.abs(x - h[:, None]).mean(axis=1)
    history = np.array([herr[hrows == j].mean() if (hrows == j).any() else prior for j in range(n_lv)])
    return ErrorModel(interval=float(interval), table=tuple(tuple(float(v) for v in r) for r in table),
                      overall=tuple(float(v) for v in overall),
                      history_error=tuple(float(v) for v in history), prior=prior)


def load_error_model(path: str | Path) -> ErrorModel:
    """Read an error model written by :func:`calibrate_error_model` (``to_dict`` as JSON)."""
    return ErrorModel.from_dict(read_json(path, "error model", CurveError), str(path))


def expected_error_weights(model: ErrorModel, inputs: WeightInputs, horizon: str | float = "staleness"
                           ) -> np.ndarray:
    """The weight of each edge: expected reduction of its summed absolute error over the next
    ``H`` seconds if it is observed now (module docstring): ``horizon = "staleness"`` (default)
    ``H = max(T_h, v)``, ``"flight"`` ``H = T_h``, a number: that many seconds.

    Without ``inputs.estimate`` the level comes from ``D``; without ``inputs.observed`` every edge
    counts as observed; without ``inputs.covered`` none as covered.
    """
    v = np.asarray(inputs.revisit, dtype=float)
    n = v.size
    if inputs.estimate is not None:
        rows = _level_rows(np.asarray(inputs.estimate, dtype=float))
    else:
        rows = np.searchsorted(np.asarray(LEVELS, float), np.asarray(inputs.demand, float))
    seen = np.ones(n, bool) if inputs.observed is None else np.asarray(inputs.observed, bool)
    covered = np.zeros(n, bool) if inputs.covered is None else np.asarray(inputs.covered, bool)
    dt = float(inputs.data_interval)
    if horizon == "staleness":
        h = np.maximum(float(inputs.flight_duration), v)
    elif horizon == "flight":
        h = np.full(n, float(inputs.flight_duration))
    else:
        h = np.full(n, float(horizon))
    steps = np.maximum(1, np.ceil(h / dt - 1e-9)).astype(int)
    kmax = int(steps.max())
    j = np.broadcast_to(np.arange(kmax, dtype=float)[None, :], (n, kmax))
    within = j < steps[:, None]
    rr = np.broadcast_to(rows[:, None], (n, kmax))
    hist = np.asarray(model.history_error, float)[rows]
    # error of the current estimate j intervals from now if the edge is not observed
    cur = np.where(seen[:, None], model.g(rr, v[:, None] / dt + j),
                   np.where(covered[:, None], hist[:, None], model.prior))
    # ... and if it is observed now (level of the new observation: that of the estimate, or the
    # level mix for an edge with no estimate at all)
    fresh = np.where((seen | covered)[:, None], model.g(rr, j), model.gbar(j))
    gain = np.maximum(np.where(within, cur - fresh, 0.0).sum(axis=1), 0.0)
    gain[v <= 0] = 0.0
    return gain


class ExpectedError(Policy):
    """TAOP-DP with ``w = expected reduction of the MAE`` (module docstring); ``model`` is an
    :class:`ErrorModel`, its dict, or a file written by :func:`calibrate_error_model`."""

    name = "expected-error"
    summary = "TAOP-DP, w = expected reduction of the summed |x - x_hat| over the next max(T_h, v)"

    def __init__(self, model: str | Path | dict | ErrorModel, horizon: str | float = "staleness") -> None:
        if not (horizon in ("staleness", "flight") or (isinstance(horizon, (int, float))
                                                      and not isinstance(horizon, bool) and horizon > 0)):
            raise CurveError(f"expected-error: horizon must be 'staleness', 'flight' or seconds > 0, "
                             f"got {horizon!r}")
        self.horizon = horizon
        if isinstance(model, ErrorModel):
            self.model = model
        elif isinstance(model, dict):
            self.model = ErrorModel.from_dict(model)
        else:
            self.model = load_error_model(model)

    def next_weights(self, inputs: WeightInputs) -> np.ndarray:
        return expected_error_weights(self.model, inputs, self.horizon)

    def params(self) -> dict[str, Any]:
        # "solve" names the formulation (always P1 here; kept so that the run keys of the shipped
        # results stay those of the grid that produced them)
        return {"model": self.model.to_dict(), "horizon": self.horizon, "solve": self.formulation}


def main(argv: list[str] | None = None) -> int:
    """``python -m taopdp.monitoring.policies.expected_error DATASET [--instance I] -o OUT``."""
    from taopdp.instance import atomic_write_text, load_instance
    from taopdp.monitoring.estimation import dataset_from_spec, instance_flow

    ap = argparse.ArgumentParser(prog="python -m taopdp.monitoring.policies.expected_error",
                                 description="calibrate the expected-error model on a dataset")
    ap.add_argument("dataset")
    ap.add_argument("--instance", default=None)
    ap.add_argument("--max-lag", type=int, default=60)
    ap.add_argument("--kind", choices=("error", "info"), default="error",
                    help="error: the expected-error model; info: the InfoCurve of info-gain")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args(argv)
    inst = load_instance(a.instance) if a.instance else None
    gt = dataset_from_spec(a.dataset, inst)
    if a.kind == "info":
        from taopdp.monitoring.curves import calibrate_info_curve

        curve = calibrate_info_curve(instance_flow(gt, inst), gt.interval, a.max_lag)
        atomic_write_text(Path(a.output), json.dumps(curve.to_dict(), indent=1) + "\n")
        print(f"wrote {a.output}: prior {curve.prior_bits:.3f} bits", file=sys.stderr)
        return 0
    model = calibrate_error_model(instance_flow(gt, inst), gt.interval, a.max_lag)
    d = model.to_dict() | {"dataset": Path(a.dataset).name}
    atomic_write_text(Path(a.output), json.dumps(d, indent=1) + "\n")
    print(f"wrote {a.output}: prior {model.prior:.3f}, g(1) {model.overall[1]:.3f}, "
          f"g({model.max_lag}) {model.overall[-1]:.3f}", file=sys.stderr)
    return 0 if math.isfinite(model.prior) else 1


if __name__ == "__main__":
    raise SystemExit(main())
