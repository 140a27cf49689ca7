"""Information-loss curves: the factor ``f(v)`` of the weight update ``w = D · f(v)`` (Algorithm 2).

A curve maps a revisit interval ``v`` (seconds since the edge was last observed) to a
non-negative factor. The catalogue (DESIGN §4):

``paper``
    eq. 14, ``f(v) = (1.1531 ln(v − 573.8506) − 4.6229) / 2``, clamped to 0 where the logarithm is
    undefined (``v ≤ 573.8506``) or the value is negative (``v`` below ≈ 629 s).
``linear``
    eq. 15 without its ``D`` (the driver multiplies by ``D`` once):
    ``f(v) = max(0, (v − 600) / (T_h − 600))``.
``none``
    "No Info": ``f(v) = 1``.
``info``
    :class:`InfoCurve`, ``f(v) = ½ log₂(1 + σ²(v)/σ₀²)``: the mutual information of an observation
    now given the last one ``v`` seconds ago (Gaussian model, variogram calibrated from data).
calibrated
    a :class:`LogCurve` (``a ln(v − b) + k``, the paper's form) or :class:`ExpCurve`
    (``A − B exp(−v / τ)``) fitted by Algorithm 1 (:mod:`taopdp.monitoring.calibrate`) and read
    from its JSON file with :func:`load_curve`.

Every curve is a small frozen object with ``__call__`` (vectorised over numpy arrays) and
``to_dict``; :func:`curve_from_dict` is the inverse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from taopdp.monitoring.errors import CurveError
from taopdp.strict_json import read_json

CURVE_FORMAT = "taopdp-curve"
CURVE_VERSION = 1


@runtime_checkable
class Curve(Protocol):
    """``f(v)``: non-negative factor of the weight update for revisit intervals ``v`` (s)."""

    @property
    def kind(self) -> str:
        """The curve's type, as written in curve files (read-only: the curves are frozen)."""
        ...

    def __call__(self, v: Any) -> np.ndarray: ...

    def to_dict(self) -> dict[str, Any]: ...


def _nonneg(x: np.ndarray) -> np.ndarray:
    x = np.where(np.isfinite(x), x, 0.0)
    return np.maximum(x, 0.0)


@dataclass(frozen=True)
class LogCurve:
    """``f(v) = max(0, (a · ln(v − b) + k) / divisor)``; 0 where ``v ≤ b`` (ln undefined).

    ``a, b, k`` are the raw fit of the error (e.g. MAE in vehicles / 10 min) against the revisit
    interval in seconds; ``divisor`` is the normalisation (2 in the paper's eq. 14).
    """

    a: float
    b: float
    k: float
    divisor: float = 1.0
    name: str = "log"
    kind: str = "log"

    def __post_init__(self) -> None:
        for f in ("a", "b", "k", "divisor"):
            if not math.isfinite(getattr(self, f)):
                raise CurveError(f"log curve: {f} must be finite, got {getattr(self, f)!r}")
        if self.divisor <= 0:
            raise CurveError(f"log curve: divisor must be > 0, got {self.divisor!r}")

    def raw(self, v: Any) -> np.ndarray:
        """The unclamped, unnormalised fit ``a ln(v − b) + k`` (``nan`` where ``v ≤ b``)."""
        v = np.asarray(v, dtype=float)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(
                v > self.b, self.a * np.log(np.where(v > self.b, v - self.b, 1.0)) + self.k, np.nan
            )

    def __call__(self, v: Any) -> np.ndarray:
        return _nonneg(self.raw(v) / self.divisor)

    @property
    def zero_until(self) -> float:
        """Largest revisit interval with ``f = 0`` (for ``a > 0``): ``b + exp(−k / a)``."""
        return self.b + math.exp(-self.k / self.a) if self.a > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": "log",
            "name": self.name,
            "a": self.a,
            "b": self.b,
            "k": self.k,
            "divisor": self.divisor,
        }


@dataclass(frozen=True)
class ExpCurve:
    """``f(v) = max(0, (A − B · exp(−v / tau)) / divisor)`` — the exponential alternative fit."""

    A: float
    B: float
    tau: float
    divisor: float = 1.0
    name: str = "exp"
    kind: str = "exp"

    def __post_init__(self) -> None:
        for f in ("A", "B", "tau", "divisor"):
            if not math.isfinite(getattr(self, f)):
                raise CurveError(f"exp curve: {f} must be finite, got {getattr(self, f)!r}")
        if self.tau <= 0 or self.divisor <= 0:
            raise CurveError(f"exp curve: tau and divisor must be > 0, got {self.tau!r}, {self.divisor!r}")

    def raw(self, v: Any) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        return self.A - self.B * np.exp(-v / self.tau)

    def __call__(self, v: Any) -> np.ndarray:
        return _nonneg(self.raw(v) / self.divisor)

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": "exp",
            "name": self.name,
            "A": self.A,
            "B": self.B,
            "tau": self.tau,
            "divisor": self.divisor,
        }


@dataclass(frozen=True)
class LinearCurve:
    """eq. 15 without ``D``: ``f(v) = max(0, (v − threshold) / (horizon − threshold))``.

    ``threshold`` is the data interval Δt (600 s: no information is lost within one interval) and
    ``horizon`` the flight duration ``T_h`` (1800 s). Not capped above: it keeps growing linearly.
    """

    threshold: float = 600.0
    horizon: float = 1800.0
    name: str = "linear"
    kind: str = "linear"

    def __post_init__(self) -> None:
        if not (
            math.isfinite(self.threshold) and math.isfinite(self.horizon) and self.horizon > self.threshold
        ):
            raise CurveError(
                f"linear curve: need horizon > threshold, got {self.horizon!r} <= {self.threshold!r}"
            )

    def __call__(self, v: Any) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        return _nonneg((v - self.threshold) / (self.horizon - self.threshold))

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "linear", "name": self.name, "threshold": self.threshold, "horizon": self.horizon}


@dataclass(frozen=True)
class ConstantCurve:
    """``f(v) = value`` ("No Info": 1)."""

    value: float = 1.0
    name: str = "none"
    kind: str = "constant"

    def __call__(self, v: Any) -> np.ndarray:
        return np.full(np.shape(v), float(self.value))

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "constant", "name": self.name, "value": self.value}


@dataclass(frozen=True)
class InfoCurve:
    """Information-theoretic curve: the information (bits) an observation now adds to a stale one.

    Model: given the latest observation ``x(t − v)``, the flow now is ``x(t) ~ N(x(t − v), σ²(v))``
    with ``σ²(v) = E[(x(t) − x(t − v))²]`` (the empirical variogram of the flow, calibrated by
    :func:`calibrate_info_curve` over every edge and start interval, as Algorithm 1 does), and an
    observation is the flow at the data's resolution, ``y = x(t) + ε``, ``ε ~ N(0, σ₀²)`` with
    ``σ₀² = σ²(Δt)`` (what one interval already changes). The mutual information of ``y`` and
    ``x(t)`` given the stale value is

        f(v) = ½ log₂(1 + σ²(v) / σ₀²),

    0 at ``v = 0``, ½ bit at ``v = Δt``, growing with the conditional variance (= entropy of the
    flow given its last observation and the elapsed time, up to a constant). ``σ²`` is linear
    between the calibrated lags and constant beyond the last one.
    """

    lags: tuple[float, ...]
    variance: tuple[float, ...]
    noise: float
    #: ``E[x²]``: the variance of the error of the estimate 0 (an edge never observed)
    prior_variance: float = 0.0
    name: str = "info"
    kind: str = "info"

    def __post_init__(self) -> None:
        if len(self.lags) != len(self.variance) or len(self.lags) < 2:
            raise CurveError("info curve: lags and variance need the same length >= 2")
        lg, var = np.asarray(self.lags, float), np.asarray(self.variance, float)
        if not (np.all(np.isfinite(lg)) and np.all(np.isfinite(var)) and np.all(np.diff(lg) > 0)
                and np.all(var >= 0) and math.isfinite(self.noise) and self.noise > 0):
            raise CurveError("info curve: lags increasing, variances >= 0, noise > 0 and finite")

    def conditional_variance(self, v: Any) -> np.ndarray:
        """``σ²(v)``: variance of the flow ``v`` seconds after an observation of it."""
        return np.interp(np.asarray(v, dtype=float), self.lags, self.variance)

    def __call__(self, v: Any) -> np.ndarray:
        return _nonneg(0.5 * np.log2(1.0 + self.conditional_variance(v) / self.noise))

    @property
    def prior_bits(self) -> float:
        """``½ log₂(1 + E[x²]/σ₀²)``: what observing an edge with no estimate (0) adds."""
        return float(0.5 * np.log2(1.0 + self.prior_variance / self.noise))

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "info", "name": self.name, "lags": list(self.lags),
                "variance": list(self.variance), "noise": self.noise,
                "prior_variance": self.prior_variance}


def calibrate_info_curve(values: Any, interval: float, max_lag: int = 60) -> InfoCurve:
    """:class:`InfoCurve` from an ``(E, T)`` ground truth: ``σ²(kΔt)`` = mean over edges and
    starts of ``(x[e, t + k] − x[e, t])²`` for ``k = 0 … max_lag``; ``σ₀² = σ²(Δt)``; the prior
    variance ``E[x²]`` (error of the estimate 0)."""
    x = np.asarray(values, dtype=float)
    if x.ndim != 2 or x.shape[1] < 2:
        raise CurveError(f"info curve: need an (edges, intervals) array, got shape {x.shape}")
    max_lag = int(min(max_lag, x.shape[1] - 1))
    var = [0.0] + [float(((x[:, k:] - x[:, :-k]) ** 2).mean()) for k in range(1, max_lag + 1)]
    lags = tuple(float(k * interval) for k in range(max_lag + 1))
    return InfoCurve(lags=lags, variance=tuple(var), noise=max(var[1], 1e-9),
                     prior_variance=float((x ** 2).mean()), name="info-calibrated")


#: The paper's calibrated curve, eq. 14 (v in seconds).
PAPER_EQ14 = LogCurve(a=1.1531, b=573.8506, k=-4.6229, divisor=2.0, name="paper-eq14")


def curve_from_dict(d: Any, src: str = "<dict>") -> Curve:
    """Inverse of ``to_dict`` for every curve kind."""
    if not isinstance(d, dict) or "kind" not in d:
        raise CurveError(f"{src}: a curve is an object with a 'kind' field, got {d!r:.60}")
    kind = d["kind"]
    if kind == "info":
        try:
            return InfoCurve(lags=tuple(float(x) for x in d["lags"]),
                             variance=tuple(float(x) for x in d["variance"]),
                             noise=float(d["noise"]), prior_variance=float(d.get("prior_variance", 0.0)),
                             name=str(d.get("name", "info")))
        except KeyError as exc:
            raise CurveError(f"{src}: info curve lacks field {exc.args[0]!r}") from None
        except (TypeError, ValueError) as exc:
            raise CurveError(f"{src}: info curve has a non-numeric value ({exc})") from None
    fields: dict[str, tuple[type[LogCurve] | type[ExpCurve] | type[LinearCurve] | type[ConstantCurve],
                            tuple[str, ...]]] = {
        "log": (LogCurve, ("a", "b", "k")),
        "exp": (ExpCurve, ("A", "B", "tau")),
        "linear": (LinearCurve, ()),
        "constant": (ConstantCurve, ()),
    }
    if kind not in fields:
        raise CurveError(f"{src}: unknown curve kind {kind!r}; choose one of {', '.join(fields)}")
    cls, required = fields[kind]
    missing = [f for f in required if f not in d]
    if missing:
        raise CurveError(f"{src}: {kind} curve lacks field {missing[0]!r}")
    known = {f for f in cls.__dataclass_fields__ if f != "kind"}
    kwargs = {k: v for k, v in d.items() if k in known}
    for k, v in kwargs.items():
        if k != "name" and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise CurveError(f"{src}: {kind} curve field {k!r} must be a number, got {v!r}")
    return cls(**kwargs)


def load_curve(path: str | Path, fit: str | None = None) -> Curve:
    """Curve from a calibration file (``taopdp calibrate`` output) or a bare curve object.

    ``fit`` picks ``"log"`` or ``"exp"`` from a calibration file (default: the file's ``use``).
    """
    src = str(path)
    data = read_json(path, "curve file", CurveError)
    if isinstance(data, dict) and data.get("format") == CURVE_FORMAT:
        fits = data.get("fits", {})
        choice = fit or data.get("use", "log")
        if choice not in fits:
            raise CurveError(f"{src}: no {choice!r} fit in this file (has: {', '.join(fits) or 'none'})")
        entry = fits[choice]
        if not isinstance(entry, dict) or "curve" not in entry:
            raise CurveError(f"{src}: fits.{choice} lacks its 'curve'")
        c = curve_from_dict(entry["curve"], src)
        return c
    return curve_from_dict(data, src)


def get_curve(spec: str | Curve | None, *, horizon: float = 1800.0, threshold: float = 600.0) -> Curve:
    """``"paper"`` (eq. 14), ``"linear"`` (eq. 15), ``"none"``, a curve object, or a file path."""
    if spec is None or spec == "paper":
        return PAPER_EQ14
    if not isinstance(spec, str):
        return spec
    if spec == "linear":
        return LinearCurve(threshold=threshold, horizon=horizon)
    if spec in ("none", "noinfo"):
        return ConstantCurve(1.0)
    if spec.endswith(":exp") or spec.endswith(":log"):
        path, fit = spec.rsplit(":", 1)
        return load_curve(path, fit)
    return load_curve(spec)
