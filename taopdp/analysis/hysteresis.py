"""MFD hysteresis: loop areas of the network trajectory over each demand peak, and the peak speed drop.

Under a daily demand profile the network-average MFD point (flow ``q``, density ``k``, speed ``v``
of :func:`taopdp.analysis.mfd.network_averages`) moves out along a *loading* branch as a peak
builds up and returns along an *unloading* branch as it dissolves; when the two branches differ
(Geroliminis & Daganzo 2008; the paper's "MFD Analysis") the trajectory encloses a loop.

**Loop area.** For a time-of-day window ``[h0, h1)`` holding one peak (:data:`PEAKS`), take the
analysed intervals whose middle lies in the window, in time order, drop those where ``x`` or ``y`` is
not finite, and close the trajectory ``P_0, ..., P_{N-1}`` (``P_n = (x_n, y_n)``) with the chord
``P_{N-1} → P_0``. Its loop area is the shoelace formula with the sign turned so that a *clockwise*
loop is positive:

    A = −½ Σ_{n=0}^{N−1} (x_n y_{n+1} − x_{n+1} y_n),   indices mod N.

Clockwise is the usual MFD hysteresis in both planes used here — flow–density ``(x, y) = (k, q)``
and speed–density ``(k, v)``: at the same density the unloading branch has a lower flow (speed) than
the loading branch. A counter-clockwise loop (unloading above loading) is negative; a trajectory
that crosses itself (a figure eight) gives the difference of its lobes, so the measure is the *net*
area. Units: (veh / 10 min) · (veh / km) for flow–density, (m / s) · (veh / km) for speed–density.
Fewer than three finite points enclose nothing (area 0).

**Speed drop.** ``1 − v_peak / v_free``: ``v_free`` is the mean network speed over the night hours
``[0, 5)`` (demand factor ≤ 0.2 in the shipped profiles; free flow), ``v_peak`` the lowest interval
speed inside a peak window. It is reported for two network speeds: the edge mean of
:func:`taopdp.analysis.mfd.network_averages` (the MFD's speed axis, every edge counts alike) and
the space-mean speed of :func:`space_mean_speed` (vehicle-km over vehicle-hours, Geroliminis &
Daganzo 2008), which weights each edge by the vehicles on it and is the usual "network speed".
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from taopdp.analysis.mfd import MFDSeries, MFDStudy

#: Time-of-day windows of one peak each (paper: loading 6–10 h / 15–19 h, recovery to 13 h / 22 h).
PEAKS = (("morning", 4.0, 13.0), ("afternoon", 13.0, 23.5))
#: The two MFD planes whose loops are measured: (name, x quantity, y quantity).
PLANES = (("flow_density", "density", "flow"), ("speed_density", "density", "speed"))
#: Clock hours of the free-flow reference speed.
NIGHT = (0.0, 5.0)


def shoelace_area(x: np.ndarray, y: np.ndarray) -> float:
    """Clockwise-positive area of the polygon ``(x_n, y_n)`` closed back to its first point.

    Non-finite points are dropped; fewer than three points give 0.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < 3:
        return 0.0
    return float(-0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def space_mean_speed(density: np.ndarray, speed: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Space-mean network speed per interval, ``Σ_i k_i l_i v_i / Σ_i k_i l_i``.

    ``density`` (veh/km) and ``speed`` (m/s) are ``(E, N)``, ``lengths`` (m) is ``(E,)``: ``k_i l_i``
    is the mean number of vehicles on edge ``i``, so this is vehicle-km travelled over vehicle-hours
    spent. Edges with no speed (no vehicle) weigh nothing; an interval with no vehicle at all is NaN.
    """
    k = np.asarray(density, dtype=float)
    v = np.asarray(speed, dtype=float)
    w = np.where(np.isfinite(k) & np.isfinite(v), k, 0.0) * np.asarray(lengths, dtype=float)[:, None]
    num = (w * np.nan_to_num(v)).sum(axis=0)
    den = w.sum(axis=0)
    return np.divide(num, den, out=np.full(k.shape[1], np.nan), where=den > 0)


def _in_window(s: MFDSeries, h0: float, h1: float, analysed: np.ndarray) -> MFDSeries:
    return s.window(analysed & (s.clock_h >= h0) & (s.clock_h < h1))


def loop_areas(s: MFDSeries, analysed: np.ndarray | None = None) -> dict[str, float]:
    """``{"<peak>_<plane>": area}`` of one series over :data:`PEAKS` × :data:`PLANES`.

    ``analysed`` (bool per interval, default all) restricts the intervals, e.g. to the study window
    after its skipped first hours.
    """
    mask = np.ones(len(s.t), dtype=bool) if analysed is None else np.asarray(analysed, dtype=bool)
    out = {}
    for peak, h0, h1 in PEAKS:
        w = _in_window(s, h0, h1, mask)
        for plane, xq, yq in PLANES:
            out[f"{peak}_{plane}"] = shoelace_area(w[xq], w[yq])
    return out


def speed_drop(s: MFDSeries) -> dict[str, float]:
    """Free-flow (night) speed, lowest speed of each peak window and the relative drop (module doc)."""
    night = _in_window(s, NIGHT[0], NIGHT[1], np.ones(len(s.t), dtype=bool)).speed
    free = float(np.nanmean(night)) if np.isfinite(night).any() else float("nan")
    out: dict[str, float] = {"free_flow_speed": free}
    for peak, h0, h1 in PEAKS:
        v = _in_window(s, h0, h1, np.ones(len(s.t), dtype=bool)).speed
        low = float(np.nanmin(v)) if np.isfinite(v).any() else float("nan")
        out[f"{peak}_min_speed"] = low
        out[f"{peak}_drop"] = 1.0 - low / free if free else float("nan")
    return out


def study_loops(study: MFDStudy) -> dict[str, Any]:
    """Loop areas of the truth and of every reconstruction over the analysed window, each
    reconstruction's relative error ``(A_est − A_true) / |A_true|``, and the truth's speed drop."""
    truth = loop_areas(study.truth, study.window)
    drops = {"speed_drop": speed_drop(study.truth)}
    if "space_mean_speed" in study.config:
        sms = np.asarray(study.config["space_mean_speed"], dtype=float)
        drops["speed_drop_space_mean"] = speed_drop(replace(study.truth, speed=sms))
    rows: list[dict[str, Any]] = [{"label": "truth", **truth}]
    for label, s in study.estimates.items():
        est = loop_areas(s, study.window)
        rel = {f"{k}_rel_error": (v - truth[k]) / abs(truth[k]) if truth[k] else float("nan")
               for k, v in est.items()}
        rows.append({"label": label, **est, **rel})
    return {"definition": "clockwise-positive shoelace area of the closed network trajectory per peak "
                          "window (taopdp.analysis.hysteresis)",
            "peaks": [list(p) for p in PEAKS], "areas": rows, **drops}
