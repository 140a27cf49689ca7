"""Algorithm 1: information-loss curve calibration from ground truth.

For each number ``S`` of observed edges (all of ``1 … |E|`` or a given grid) and each of
``reps`` repetitions, ``S`` edges chosen uniformly at random are observed in every interval;
every other edge is estimated by its latest observation, or 0 before its first one. The network
MAE (over all edges, observed ones included with error 0, and all intervals) is averaged over the
repetitions and plotted against the revisit interval ``|E| / S · Δt``. The points are fitted with
the paper's form ``a ln(t − b) + k`` and with the exponential alternative ``A − B exp(−t / τ)``.

Vectorisation: per repetition one ``(E, T)`` array of uniform keys is drawn; its per-interval
ranks give, for every ``S`` at once, a uniformly random ``S``-subset per interval (``rank < S``).
The subsets for different ``S`` are therefore nested within a repetition (common random
numbers), which smooths the curve without changing each point's distribution.

Normalisation (the paper prints eq. 14 as the fit divided by 2 and does not say why):
``"paper"`` divides the fit by 2, ``"horizon"`` by the fitted value at ``T_h`` (so that
``f(T_h) = 1`` as for the linear curve), ``"none"`` keeps the raw error scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import minimize_scalar

from taopdp.instance import atomic_write_text
from taopdp.monitoring.curves import CURVE_FORMAT, CURVE_VERSION, ExpCurve, LogCurve
from taopdp.monitoring.errors import CurveError, DatasetError
from taopdp.monitoring.estimation import forward_fill, instance_flow
from taopdp.simulation.dataset import GroundTruth
from taopdp.strict_json import dumps

if TYPE_CHECKING:
    from taopdp.instance import Instance

NORMALISATIONS = ("paper", "horizon", "none")


@dataclass(frozen=True)
class LossPoints:
    """Algorithm 1 output: for each observed-edge count ``S``, revisit interval and mean error."""

    sizes: np.ndarray  # S
    revisit: np.ndarray  # |E| / S · Δt (s)
    error: np.ndarray  # mean over repetitions of the network MAE
    error_std: np.ndarray  # standard deviation over repetitions


def information_loss_points(
    values: np.ndarray, interval: float, *, reps: int = 10, seed: int = 0, sizes: Any = None
) -> LossPoints:
    """Run Algorithm 1 on an ``(E, T)`` array (flow per interval by default in :func:`calibrate`).

    Parameters
    ----------
    values
        Ground truth, one row per edge, one column per interval.
    interval
        Δt in seconds.
    reps
        Repetitions per ``S`` (10 in the paper).
    seed
        Seed of the edge selection.
    sizes
        Observed-edge counts to evaluate; ``None`` = every ``S = 1 … |E|``.
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or values.shape[0] < 1 or values.shape[1] < 1:
        raise DatasetError(f"Algorithm 1 needs an (edges, intervals) array, got shape {values.shape}")
    if reps < 1:
        raise DatasetError(f"repetitions must be >= 1, got {reps}")
    n_edges, n_int = values.shape
    s = np.arange(1, n_edges + 1) if sizes is None else np.unique(np.asarray(list(sizes), dtype=int))
    if s.size == 0 or s.min() < 1 or s.max() > n_edges:
        raise DatasetError(f"observed-edge counts must lie in 1..{n_edges}, got {s.tolist()}")
    rng = np.random.default_rng(seed)
    err = np.empty((reps, s.size))
    for r in range(reps):
        keys = rng.random((n_edges, n_int))
        ranks = keys.argsort(axis=0).argsort(axis=0)  # rank of each edge within its interval
        for j, size in enumerate(s):
            est = forward_fill(values, ranks < size, 0.0)
            err[r, j] = np.abs(est - values).mean()
    return LossPoints(
        sizes=s, revisit=n_edges / s * float(interval), error=err.mean(axis=0), error_std=err.std(axis=0)
    )


# ---------------------------------------------------------------------------------------------
# fits
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Fit:
    """A fitted curve on the raw error scale and its goodness of fit."""

    kind: str
    params: dict[str, float]
    r2: float
    rmse: float

    def curve(self, divisor: float = 1.0, name: str | None = None) -> LogCurve | ExpCurve:
        p = self.params                                  # a, b, k (log) or A, B, tau (exp)
        if self.kind == "log":
            return LogCurve(p["a"], p["b"], p["k"], divisor=divisor, name=name or "calibrated-log")
        return ExpCurve(p["A"], p["B"], p["tau"], divisor=divisor, name=name or "calibrated-exp")


def _r2(y: np.ndarray, yhat: np.ndarray) -> tuple[float, float]:
    sse = float(((y - yhat) ** 2).sum())
    sst = float(((y - y.mean()) ** 2).sum())
    return (1.0 - sse / sst if sst > 0 else (1.0 if sse == 0 else 0.0)), math.sqrt(sse / y.size)


def _profile_fit(t: np.ndarray, y: np.ndarray, basis, lo: float, hi: float):
    """Minimise the least-squares error over one nonlinear parameter ``p ∈ [lo, hi]`` (log-scaled);
    for fixed ``p`` the model is linear in two coefficients solved exactly."""

    def sse_at(u: float):
        X = basis(t, math.exp(u))
        coef, *_ = np.linalg.lstsq(X, y, rcond=None)
        return float(((X @ coef - y) ** 2).sum()), coef

    grid = np.linspace(math.log(lo), math.log(hi), 241)
    vals = [sse_at(u)[0] for u in grid]
    i = int(np.argmin(vals))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    if a < b:
        res = minimize_scalar(
            lambda u: sse_at(u)[0], bounds=(a, b), method="bounded", options={"xatol": 1e-10}
        )
        u = float(res.x) if res.fun <= vals[i] else float(grid[i])
    else:
        u = float(grid[i])
    return math.exp(u), sse_at(u)[1]


def fit_log(t: Any, y: Any) -> Fit:
    """Least-squares fit of ``y = a ln(t − b) + k`` with ``b < min t`` (the paper's eq. 14 form)."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.size < 3:
        raise CurveError("a log fit needs at least 3 points")
    tmin, span = float(t.min()), float(t.max() - t.min()) or 1.0
    # gap g = tmin - b ranges from a millionth of the span to 100 spans
    gap, (a, k) = _profile_fit(
        t,
        y,
        lambda tt, g: np.column_stack([np.log(tt - tmin + g), np.ones_like(tt)]),
        1e-6 * span,
        100.0 * span,
    )
    b = tmin - gap
    r2, rmse = _r2(y, a * np.log(t - b) + k)
    return Fit("log", {"a": float(a), "b": float(b), "k": float(k)}, r2, rmse)


def fit_exp(t: Any, y: Any) -> Fit:
    """Least-squares fit of ``y = A − B exp(−t / τ)``."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.size < 3:
        raise CurveError("an exponential fit needs at least 3 points")
    span = float(t.max() - t.min()) or float(t.max()) or 1.0
    tau, (A, B) = _profile_fit(
        t,
        y,
        lambda tt, tau: np.column_stack([np.ones_like(tt), -np.exp(-tt / tau)]),
        1e-3 * span,
        100.0 * span,
    )
    r2, rmse = _r2(y, A - B * np.exp(-t / tau))
    return Fit("exp", {"A": float(A), "B": float(B), "tau": float(tau)}, r2, rmse)


# ---------------------------------------------------------------------------------------------
# the calibration product
# ---------------------------------------------------------------------------------------------


@dataclass
class Calibration:
    """Algorithm 1 points, both fits, and the normalisation that turns a fit into ``f(v)``."""

    points: LossPoints
    fits: dict[str, Fit]
    normalise: str = "paper"
    horizon: float = 1800.0
    use: str = "log"
    meta: dict[str, Any] = field(default_factory=dict)

    def divisor(self, kind: str | None = None) -> float:
        kind = kind or self.use
        if self.normalise == "paper":
            return 2.0
        if self.normalise == "none":
            return 1.0
        val = float(np.nan_to_num(self.fits[kind].curve().raw(self.horizon), nan=0.0))
        if not val > 0:
            raise CurveError(
                f"cannot normalise the {kind} fit at T_h = {self.horizon:g} s: its value there "
                f"is {val:.4g} <= 0; use --normalise paper or none"
            )
        return val

    def curve(self, kind: str | None = None):
        """The normalised curve ``f(v)`` of the chosen (default: ``use``) fit."""
        kind = kind or self.use
        return self.fits[kind].curve(self.divisor(kind), name=f"calibrated-{kind}")

    def to_dict(self) -> dict[str, Any]:
        p = self.points
        fits = {}
        for kind, f in self.fits.items():
            entry: dict[str, Any] = {"params": f.params, "r2": f.r2, "rmse": f.rmse}
            try:
                entry["curve"] = self.curve(kind).to_dict()
            except CurveError as exc:  # a fit that cannot be normalised: null, with the reason
                entry["curve"], entry["curve_reason"] = None, str(exc)
            fits[kind] = entry
        return {
            "format": CURVE_FORMAT,
            "version": CURVE_VERSION,
            "use": self.use,
            "normalise": self.normalise,
            "horizon": self.horizon,
            "error_metric": "network MAE (mean over edges and intervals) of the estimate",
            "fits": fits,
            "points": {
                "sizes": p.sizes.tolist(),
                "revisit_s": p.revisit.tolist(),
                "error": p.error.tolist(),
                "error_std": p.error_std.tolist(),
            },
            "meta": self.meta,
        }

    def to_json(self) -> str:
        """The curve file's text: strict JSON (no ``NaN``/``Infinity``; see :mod:`taopdp.strict_json`)."""
        return dumps(self.to_dict(), indent=1) + "\n"

    def save(self, path: str | Path) -> None:
        """Write the curve file atomically, after checking that the fit in use can be normalised
        (:class:`CurveError` otherwise, and nothing is written)."""
        self.curve()
        atomic_write_text(path, self.to_json())


def calibrate(
    gt: GroundTruth,
    *,
    instance: Instance | None = None,
    reps: int = 10,
    seed: int = 0,
    sizes: Any = None,
    quantity: str = "flow",
    normalise: str = "paper",
    horizon: float = 1800.0,
    use: str = "log",
    source: str = "",
) -> Calibration:
    """Algorithm 1 on a :class:`~taopdp.simulation.dataset.GroundTruth`, both fits, normalised.

    ``instance`` (optional) restricts and orders the rows to the instance's edges.
    """
    if normalise not in NORMALISATIONS:
        raise CurveError(f"unknown normalisation {normalise!r}; choose one of {', '.join(NORMALISATIONS)}")
    if use not in ("log", "exp"):
        raise CurveError(f"unknown fit {use!r}; choose log or exp")
    values = instance_flow(gt, instance, quantity)
    pts = information_loss_points(values, float(gt.interval), reps=reps, seed=seed, sizes=sizes)
    if pts.sizes.size < 3:
        raise CurveError(f"need at least 3 observed-edge counts to fit a curve, got {pts.sizes.tolist()}")
    fits = {"log": fit_log(pts.revisit, pts.error), "exp": fit_exp(pts.revisit, pts.error)}
    meta = {
        "dataset": source,
        "quantity": quantity,
        "reps": reps,
        "seed": seed,
        "edges": int(values.shape[0]),
        "intervals": int(values.shape[1]),
        "interval_s": float(gt.interval),
    }
    return Calibration(pts, fits, normalise=normalise, horizon=horizon, use=use, meta=meta)
