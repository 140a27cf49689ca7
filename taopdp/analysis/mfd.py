"""Macroscopic fundamental diagram (MFD): ground truth vs. what a monitoring policy reconstructs.

Per 10-minute interval the MFD point is the *unweighted network average* over edges of flow
(vehicles / 10 min per edge), density (veh/km) and speed (m/s) (paper, section "MFD Analysis").

Reconstruction (the paper's rule, "latest observed data or zero"): an edge's value in an interval is
its value in the latest interval ≤ it in which a UAV observed it (``RunResult.observed``), else its
historical average where the run had historical coverage, else 0. The driver already does this for
flow (``RunResult.estimate``); :func:`reconstruct` applies the same rule to the ground truth's
density and speed arrays with the run's observed mask.

Speed is undefined (NaN) on an edge with no vehicle; network speed averages are over the edges with
a defined speed (``nanmean``), for the truth and for the reconstruction alike. Never-observed edges
count as 0 (the paper's rule), which is why reconstructed speeds start low.

Error measures (:func:`mfd_errors`), so that the comparison is not only visual:

* ``rmse_flow``, ``rmse_density``, ``rmse_speed`` — RMSE over intervals between the reconstructed
  and the true network averages (and ``nrmse_*`` = RMSE / mean of the truth);
* per MFD plot, a Greenshields fit of truth and reconstruction — flow–density ``q = a k + b k²``
  (through the origin; ``v_f = a``, ``k_j = −a/b``, ``q_max = −a²/(4b)``), speed–density
  ``v = c₀ + c₁ k``, flow–speed ``q = a v + b v²`` — and ``fit_rmse_*``: the RMSE between the two
  fitted curves evaluated at the true x values of the intervals, restricted to the x range both
  series cover (a fit is not extrapolated; ``fit_overlap_*`` is the share of true points used).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from taopdp.errors import TaopdpError

QUANTITIES = ("flow", "density", "speed")
#: The three MFD plots: (name, x quantity, y quantity, fit model).
PLOTS = (("flow_density", "density", "flow", "quad0"), ("speed_density", "density", "speed", "linear"),
         ("flow_speed", "speed", "flow", "quad0"))


class MFDError(TaopdpError):
    """Bad MFD input (mismatched arrays, unknown policy label, empty window…)."""


# ---------------------------------------------------------------------------------------------
# averages and reconstruction
# ---------------------------------------------------------------------------------------------


def latest_observation(values: np.ndarray, observed: np.ndarray,
                       fill: np.ndarray | float = 0.0) -> np.ndarray:
    """``(E, N)``: value at the latest observed interval ≤ n, else ``fill`` (scalar or ``(E,)``)."""
    from taopdp.monitoring.estimation import forward_fill

    values = np.asarray(values, dtype=float)
    observed = np.asarray(observed, dtype=bool)
    if values.shape != observed.shape:
        raise MFDError(f"values {values.shape} and observed mask {observed.shape} differ in shape")
    return forward_fill(values, observed, fill)


def network_averages(flow: np.ndarray, density: np.ndarray, speed: np.ndarray) -> dict[str, np.ndarray]:
    """Per interval ``(N,)``: mean over edges of flow and density, ``nanmean`` of speed."""
    out = {}
    for name, arr in (("flow", flow), ("density", density), ("speed", speed)):
        a = np.asarray(arr, dtype=float)
        if a.ndim != 2:
            raise MFDError(f"{name} must be (edges, intervals), got shape {a.shape}")
        if name == "speed":
            ok = np.isfinite(a)
            n = ok.sum(axis=0)
            s = np.where(ok, a, 0.0).sum(axis=0)
            out[name] = np.divide(s, n, out=np.full(a.shape[1], np.nan), where=n > 0)
        else:
            out[name] = a.mean(axis=0)
    return out


@dataclass
class MFDSeries:
    """Network averages per interval of one source (ground truth or a policy's reconstruction)."""

    label: str
    t: np.ndarray  # (N,) run time of each interval start, s
    clock_h: np.ndarray  # (N,) time of day (h) at the middle of each interval
    flow: np.ndarray
    density: np.ndarray
    speed: np.ndarray

    def __getitem__(self, q: str) -> np.ndarray:
        return getattr(self, q)

    def window(self, mask: np.ndarray) -> MFDSeries:
        return MFDSeries(self.label, self.t[mask], self.clock_h[mask], self.flow[mask], self.density[mask],
                         self.speed[mask])


def _window_and_rows(result, gt) -> tuple[int, np.ndarray]:
    dt = float(result.interval)
    start = float(result.config.get("start", 0.0))
    n0 = int(round((float(result.interval_start[0]) + start) / dt)) if len(result.interval_start) else 0
    rows = np.asarray([gt.edge_row(e) for e in result.edge_ids], dtype=int)
    return n0, rows


def reconstruct(result, gt) -> dict[str, dict[str, np.ndarray]]:
    """Truth and reconstruction ``(E, N)`` of flow, density and speed over the run's horizon.

    Flow: ``result.truth`` / ``result.estimate``. Density and speed: the ground truth's arrays on the
    same window, reconstructed with ``result.observed`` by :func:`latest_observation`, the historical
    average (``nanmean`` over the dataset) on the run's covered edges before their first observation,
    else 0.
    """
    n0, rows = _window_and_rows(result, gt)
    n = result.truth.shape[1]
    covered_ids = set(result.config.get("covered_edges", []))
    covered = np.array([e in covered_ids for e in result.edge_ids], dtype=bool)
    truth = {"flow": np.asarray(result.truth, dtype=float)}
    est = {"flow": np.asarray(result.estimate, dtype=float)}
    for q in ("density", "speed"):
        full = np.asarray(getattr(gt, q), dtype=float)[rows]
        if n0 + n > full.shape[1]:
            raise MFDError(f"dataset {q} has {full.shape[1]} intervals, the run needs {n0 + n}")
        win = full[:, n0:n0 + n]
        with np.errstate(all="ignore"):
            hist = np.nanmean(np.where(np.isfinite(full), full, np.nan), axis=1) if full.size else full
        prior = np.where(covered, np.nan_to_num(hist, nan=0.0), 0.0)
        truth[q] = win
        est[q] = latest_observation(win, result.observed, prior)
    return {"truth": truth, "estimate": est}


def series_from_arrays(label: str, arrays: dict[str, np.ndarray], t: np.ndarray, t0: float = 0.0,
                       interval: float = 600.0) -> MFDSeries:
    """:class:`MFDSeries` of ``(E, N)`` flow/density/speed arrays; ``t0`` = run start in the dataset."""
    av = network_averages(arrays["flow"], arrays["density"], arrays["speed"])
    t = np.asarray(t, dtype=float)
    clock = ((t0 + t + interval / 2.0) / 3600.0) % 24.0
    return MFDSeries(label, t, clock, av["flow"], av["density"], av["speed"])


def mfd_of_run(result, gt, label: str) -> tuple[MFDSeries, MFDSeries]:
    """(truth, reconstruction) network-average series of one driver run."""
    arr = reconstruct(result, gt)
    t0 = float(result.config.get("start", 0.0))
    dt = float(result.interval)
    return (series_from_arrays("truth", arr["truth"], result.interval_start, t0, dt),
            series_from_arrays(label, arr["estimate"], result.interval_start, t0, dt))


# ---------------------------------------------------------------------------------------------
# error measures
# ---------------------------------------------------------------------------------------------


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    """Root-mean-square difference over the entries where both are finite (NaN if none)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    return float(np.sqrt(np.mean((a[ok] - b[ok]) ** 2))) if ok.any() else float("nan")


def fit(x: np.ndarray, y: np.ndarray, model: str) -> np.ndarray:
    """Least-squares coefficients: ``quad0`` ``y = a x + b x²`` → ``[a, b]``; ``linear`` ``y = c₀ + c₁ x``
    → ``[c₀, c₁]``. NaN coefficients when fewer than two finite points."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        return np.array([np.nan, np.nan])
    xs = x[ok]
    if model == "quad0":
        A = np.column_stack([xs, xs ** 2])
    elif model == "linear":
        A = np.column_stack([np.ones_like(xs), xs])
    else:
        raise MFDError(f"unknown fit model {model!r}")
    coef, *_ = np.linalg.lstsq(A, y[ok], rcond=None)
    return coef


def evaluate_fit(coef: np.ndarray, x: np.ndarray, model: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if model == "quad0":
        return coef[0] * x + coef[1] * x ** 2
    return coef[0] + coef[1] * x


def greenshields(coef: np.ndarray) -> dict[str, float]:
    """Free-flow speed, jam density and capacity of a flow–density fit ``q = a k + b k²``."""
    a, b = (float(c) for c in coef)
    if not (math.isfinite(a) and math.isfinite(b)) or b >= 0:
        return {"v_f": a, "k_j": float("nan"), "q_max": float("nan"), "k_c": float("nan")}
    return {"v_f": a, "k_j": -a / b, "q_max": -a * a / (4 * b), "k_c": -a / (2 * b)}


def overlap_points(x_true: np.ndarray, x_est: np.ndarray) -> np.ndarray:
    """The true x values inside the x range that truth and reconstruction share (no extrapolation)."""
    xt, xe = np.asarray(x_true, dtype=float), np.asarray(x_est, dtype=float)
    xt, xe = xt[np.isfinite(xt)], xe[np.isfinite(xe)]
    if not (len(xt) and len(xe)):
        return np.zeros(0)
    lo, hi = max(xt.min(), xe.min()), min(xt.max(), xe.max())
    return xt[(xt >= lo) & (xt <= hi)]


def mfd_errors(truth: MFDSeries, est: MFDSeries) -> dict[str, Any]:
    """Error measures between a reconstructed and the true MFD (see the module docstring)."""
    if len(truth.t) != len(est.t):
        raise MFDError(f"series differ in length ({len(truth.t)} vs {len(est.t)} intervals)")
    out: dict[str, Any] = {"label": est.label, "intervals": len(truth.t)}
    for q in QUANTITIES:
        r = rmse(est[q], truth[q])
        m = float(np.nanmean(truth[q])) if np.isfinite(truth[q]).any() else float("nan")
        out[f"rmse_{q}"] = r
        out[f"nrmse_{q}"] = r / m if m else float("nan")
    for name, xq, yq, model in PLOTS:
        ct, ce = fit(truth[xq], truth[yq], model), fit(est[xq], est[yq], model)
        xs = overlap_points(truth[xq], est[xq])
        out[f"fit_rmse_{name}"] = (rmse(evaluate_fit(ce, xs, model), evaluate_fit(ct, xs, model))
                                   if len(xs) >= 2 else float("nan"))
        n_true = int(np.isfinite(truth[xq]).sum())
        out[f"fit_overlap_{name}"] = len(xs) / n_true if n_true else 0.0
        out[f"fit_{name}_truth"] = [float(c) for c in ct]
        out[f"fit_{name}_estimate"] = [float(c) for c in ce]
    g_t = greenshields(np.asarray(out["fit_flow_density_truth"]))
    g_e = greenshields(np.asarray(out["fit_flow_density_estimate"]))
    for k in ("q_max", "k_c"):
        out[f"{k}_truth"], out[f"{k}_estimate"] = g_t[k], g_e[k]
    return out


# ---------------------------------------------------------------------------------------------
# the study: one 24-h run per policy
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PolicyRun:
    """A policy at a historical coverage; ``label`` names it in tables and plots."""

    policy: str
    coverage: float = 0.0

    @property
    def label(self) -> str:
        return self.policy if self.coverage == 0 else f"{self.policy}-{100 * self.coverage:g}"


#: The paper's MFD study: the four models without history plus OTOP-RV with 100 % history.
PAPER_RUNS = (PolicyRun("ours"), PolicyRun("linear"), PolicyRun("noinfo"), PolicyRun("otop-rv"),
              PolicyRun("otop-rv", 1.0))


def parse_runs(text: str) -> tuple[PolicyRun, ...]:
    """``"ours,linear,otop-rv@100"`` → policy runs (``@PCT`` = historical coverage in percent)."""
    out = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        name, _, pct = part.partition("@")
        try:
            cov = float(pct.rstrip("%")) / 100.0 if pct else 0.0
        except ValueError:
            raise MFDError(f"--policies: bad coverage in {part!r} (use NAME or NAME@PCT)") from None
        if not 0 <= cov <= 1:
            raise MFDError(f"--policies: coverage of {part!r} must be 0..100 %")
        out.append(PolicyRun(name, cov))
    if not out:
        raise MFDError("--policies: expected a comma-separated list such as ours,linear,otop-rv@100")
    labels = [r.label for r in out]
    if len(set(labels)) != len(labels):
        raise MFDError(f"--policies: duplicates in {labels}")
    return tuple(out)


@dataclass
class MFDStudy:
    """Truth and reconstructed series (full horizon), the analysed window, and the error table."""

    truth: MFDSeries
    estimates: dict[str, MFDSeries]
    window: np.ndarray  # (N,) bool: intervals analysed (after the skipped first hours)
    errors: list[dict[str, Any]]
    config: dict[str, Any] = field(default_factory=dict)

    def truth_window(self) -> MFDSeries:
        return self.truth.window(self.window)

    def estimate_window(self, label: str) -> MFDSeries:
        return self.estimates[label].window(self.window)


def study_from_results(results: dict[str, Any], gt, skip_hours: float = 2.0) -> MFDStudy:
    """:class:`MFDStudy` of finished driver runs ``{label: RunResult}`` on the same horizon."""
    if not results:
        raise MFDError("no runs to analyse")
    truth: MFDSeries | None = None
    estimates: dict[str, MFDSeries] = {}
    for label, res in results.items():
        t, e = mfd_of_run(res, gt, label)
        if truth is None:
            truth = t
        elif len(t.t) != len(truth.t) or not np.allclose(t.flow, truth.flow, equal_nan=True):
            raise MFDError(f"run {label!r} covers another horizon than the first run")
        estimates[label] = e
    assert truth is not None                    # set by the first run: results is not empty
    window = truth.t >= skip_hours * 3600.0 - 1e-9
    if not window.any():
        raise MFDError(f"skipping {skip_hours:g} h leaves no interval of the {len(truth.t)}-interval run")
    tw = truth.window(window)
    errors = [mfd_errors(tw, e.window(window)) for e in estimates.values()]
    return MFDStudy(truth, estimates, window, errors, {"skip_hours": skip_hours})


def _truth_space_mean_speed(instance, gt, result, n: int) -> list[float]:
    """Ground truth's space-mean network speed over a run's ``n`` intervals
    (:func:`taopdp.analysis.hysteresis.space_mean_speed`)."""
    from taopdp.analysis.hysteresis import space_mean_speed

    n0, rows = _window_and_rows(result, gt)
    length = {e.id: e.length for e in instance.network.edges}
    lengths = np.array([length[e] for e in result.edge_ids], dtype=float)
    k = np.asarray(gt.density, dtype=float)[rows, n0:n0 + n]
    v = np.asarray(gt.speed, dtype=float)[rows, n0:n0 + n]
    return [float(x) for x in space_mean_speed(k, v, lengths)]


def run_mfd_study(instance, gt, runs: Sequence[PolicyRun] = PAPER_RUNS, *, flights: int = 48,
                  start: float = 0.0, seed: int = 0, backend: str = "enum", skip_hours: float = 2.0,
                  policy_params: dict[str, dict[str, Any]] | None = None,
                  on_run=None) -> tuple[MFDStudy, dict[str, Any]]:
    """Fly each policy for ``flights`` legs from ``start`` and compare the MFDs (paper: 48 flights
    = 24 h on the changing-demand dataset, latter 22 h shown). ``policy_params`` maps a policy name
    to its parameters (e.g. ``{"expected-error": {"model": FILE}}``). Returns the study and the runs."""
    from taopdp.monitoring.driver import run_policy

    params = policy_params or {}
    results = {}
    for k, r in enumerate(runs):
        results[r.label] = run_policy(instance, gt, r.policy, flights=flights, start=start,
                                      coverage=r.coverage, seed=seed, backend=backend,
                                      policy_params=params.get(r.policy))
        if on_run:
            on_run(r.label, k + 1, len(runs))
    study = study_from_results(results, gt, skip_hours)
    study.config["space_mean_speed"] = _truth_space_mean_speed(instance, gt, next(iter(results.values())),
                                                               len(study.truth.t))
    study.config.update({"flights": flights, "start": start, "seed": seed, "backend": backend,
                         "runs": [{"policy": r.policy, "coverage": r.coverage, "label": r.label}
                                  for r in runs]})
    if params:
        study.config["policy_params"] = {p: {k: str(v) for k, v in pp.items()} for p, pp in params.items()}
    return study, results
