"""Figures: information-loss calibration, routes of each flight on the network map, MAE over flights.

Matplotlib with the non-interactive ``Agg`` backend; every function writes one PNG and returns
its path.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from itertools import pairwise
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from taopdp.instance import Instance
    from taopdp.monitoring.calibrate import Calibration
    from taopdp.monitoring.records import RunResult

UAV_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown")


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")  # written whole, then renamed into place
    try:
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
        _plt().close(fig)
    return path


def plot_calibration(cal: Calibration, path: str | Path) -> Path:
    """Algorithm 1 points (mean ± sd over repetitions) against the revisit interval, with both fits."""
    plt = _plt()
    p = cal.points
    fig, ax = plt.subplots(figsize=(7, 4.5))
    x = p.revisit  # seconds: the unit of the fit's parameters (b, tau) and of f(v) in eq. 14
    ax.errorbar(
        x,
        p.error,
        yerr=p.error_std,
        fmt="o",
        ms=3,
        color="black",
        ecolor="0.6",
        lw=0.8,
        label=f"Algorithm 1 ({cal.meta.get('reps', '?')} reps)",
    )
    t = np.linspace(p.revisit.min(), p.revisit.max(), 400)
    styles = {"log": ("tab:red", "-"), "exp": ("tab:blue", "--")}
    for kind, fit in cal.fits.items():
        c = fit.curve()
        if kind == "log":
            label = (
                f"log: {fit.params['a']:.4f} ln(t/s − {fit.params['b']:.2f}) {fit.params['k']:+.4f},"
                f" R² = {fit.r2:.3f}"
            )
        else:
            label = (
                f"exp: {fit.params['A']:.3f} − {fit.params['B']:.3f} e^(−t/{fit.params['tau']:.0f} s),"
                f" R² = {fit.r2:.3f}"
            )
        colour, ls = styles.get(kind, ("tab:green", ":"))
        ax.plot(t, c.raw(t), color=colour, ls=ls, label=label)
    ax.set_xlabel("revisit interval t = |E|/S · Δt (s)")
    sec = ax.secondary_xaxis("top", functions=(lambda v: v / 60.0, lambda v: v * 60.0))
    sec.set_xlabel("(min)", fontsize=8)
    ax.set_ylabel(f"network MAE of {cal.meta.get('quantity', 'flow')} (per interval)")
    ax.set_title(
        f"Information-loss curve ({cal.meta.get('edges', '?')} edges × "
        f"{cal.meta.get('intervals', '?')} intervals); f(v) = fit / {cal.divisor():.3g}",
        pad=16,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    return _save(fig, path)


def _draw_network(ax, instance: Instance) -> None:
    net = instance.network
    xy = {n.id: (n.x, n.y) for n in net.nodes}
    seen = set()
    for e in net.edges:
        key = frozenset((e.tail, e.head))
        if key in seen:
            continue
        seen.add(key)
        (x0, y0), (x1, y1) = xy[e.tail], xy[e.head]
        ax.plot([x0, x1], [y0, y1], color="0.82", lw=1.2, zorder=1)
    xs, ys = zip(*xy.values(), strict=True)
    ax.scatter(xs, ys, s=42, color="white", edgecolor="0.4", zorder=3)
    for nid, (x, y) in xy.items():
        ax.text(x, y, str(nid), fontsize=5.5, ha="center", va="center", zorder=4)
    if net.crs == "lonlat":
        ax.set_aspect(1.0 / max(math.cos(math.radians(float(np.mean(ys)))), 1e-6))
    else:
        ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


#: ``--plot-flights auto``: every flight up to this many, else the first and last half of it.
AUTO_FLIGHTS = 8


def parse_flight_selection(text: str, n_flights: int | None) -> list[int] | None:
    """``--plot-flights``: ``auto`` → ``None`` (see :func:`select_flights`), ``all``, or 1-based
    numbers and ranges (``1,2,20``, ``1-4,20``) → 0-based leg indices. ``n_flights`` (if known)
    bounds the numbers.

    Raises
    ------
    RunError
        One line naming the option and the value.
    """
    from taopdp.monitoring.errors import RunError

    t = text.strip().lower()
    if t == "auto":
        return None
    if t == "all":
        return list(range(n_flights)) if n_flights is not None else None
    out: list[int] = []
    try:
        for part in t.split(","):
            a, _, b = part.partition("-")
            lo, hi = int(a), int(b or a)
            if lo < 1 or hi < lo:
                raise ValueError
            out.extend(range(lo - 1, hi))
    except ValueError:
        raise RunError(
            f"--plot-flights: expected auto, all or flight numbers from 1 like '1,2,20' or '1-4,20', got {text!r}"
        ) from None
    if n_flights is not None and max(out) >= n_flights:
        raise RunError(f"--plot-flights: flight {max(out) + 1} > --flights {n_flights}")
    return sorted(set(out))


def select_flights(recs, select: list[int] | None):
    """Records to draw: those of the selected GV legs (0-based), or by default all of them up to
    :data:`AUTO_FLIGHTS`, else the first and last :data:`AUTO_FLIGHTS` / 2 legs."""
    if select is None:
        legs = sorted({r.leg for r in recs})
        if len(legs) > AUTO_FLIGHTS:
            half = AUTO_FLIGHTS // 2
            legs = legs[:half] + legs[-half:]
        select = legs
    keep = set(select)
    return [r for r in recs if r.leg in keep]


def _draw_edges(ax, instance: Instance, edges, colour, lw: float, zorder: int = 1, alpha: float = 1.0) -> None:
    xy = {n.id: (n.x, n.y) for n in instance.network.nodes}
    by_id = instance.network.edge_by_id
    for eid in edges:
        k = by_id.get(eid)
        if k is None:
            continue
        e = instance.network.edges[k]
        (x0, y0), (x1, y1) = xy[e.tail], xy[e.head]
        ax.plot([x0, x1], [y0, y1], color=colour, lw=lw, zorder=zorder, alpha=alpha, solid_capstyle="round")


def plot_routes(
    instance: Instance,
    result: RunResult,
    path: str | Path,
    *,
    select: list[int] | None = None,
    ncols: int = 4,
) -> Path:
    """The flown route of every UAV in the selected flights, one panel per flight, on the network
    map; the edges the flight observed are shaded.

    ``select``: 0-based GV legs to draw (``None``: :func:`select_flights`' default), so that the
    figure stays readable (and quick) for runs of many flights.
    """
    plt = _plt()
    recs = select_flights(result.flights, select)
    n = max(len(recs), 1)
    ncols = min(ncols, n)
    nrows = math.ceil(n / ncols)
    xy = {nd.id: (nd.x, nd.y) for nd in instance.network.nodes}
    xs, ys = np.array(list(xy.values())).T
    stretch = (
        1.0 / max(math.cos(math.radians(float(ys.mean()))), 1e-6) if instance.network.crs == "lonlat" else 1
    )
    aspect = min(max((np.ptp(ys) * stretch) / max(np.ptp(xs), 1e-12), 0.3), 3.0)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.0 * ncols, (3.0 * aspect + 0.7) * nrows), squeeze=False)
    uav_ids = [u.id for u in instance.uavs]
    for ax, rec in zip(axes.flat, recs, strict=False):
        _draw_network(ax, instance)
        _draw_edges(ax, instance, rec.observed_edges, "gold", 5.0, zorder=1, alpha=0.55)
        for u, vs in rec.flown.items():
            colour = UAV_COLOURS[uav_ids.index(u) % len(UAV_COLOURS)] if u in uav_ids else "black"
            for a, b in pairwise(vs):
                ax.annotate(
                    "",
                    xy=xy[b],
                    xytext=xy[a],
                    zorder=2,
                    arrowprops={
                        "arrowstyle": "-|>",
                        "color": colour,
                        "lw": 1.6,
                        "shrinkA": 4,
                        "shrinkB": 4,
                        "mutation_scale": 8,
                    },
                )
            ax.scatter(*xy[vs[0]], s=70, marker="o", facecolor="none", edgecolor=colour, lw=1.5, zorder=5)
            ax.scatter(*xy[vs[-1]], s=70, marker="s", facecolor="none", edgecolor=colour, lw=1.5, zorder=5)
        seg = f".{rec.segment}" if rec.segment or rec.event else ""
        span = f"{rec.start_time / 60:.0f}–{rec.end_time / 60:.0f} min"
        title = f"flight {rec.index + 1} (leg {rec.leg + 1}{seg}) {span}"
        if rec.event:
            ev = rec.event
            title += f"\nrendezvous of {ev['uav']} → {ev['vertex']} at {ev['time'] / 60:g} min"
        ax.set_title(title, fontsize=8)
    for ax in list(axes.flat)[len(recs) :]:
        ax.axis("off")
    handles = [
        plt.Line2D([], [], color=UAV_COLOURS[i % len(UAV_COLOURS)], lw=2, label=u)
        for i, u in enumerate(uav_ids)
    ]
    handles.append(plt.Line2D([], [], color="gold", alpha=0.55, lw=5, label="observed edges"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    legs = sorted({r.leg for r in result.flights})
    shown = sorted({r.leg for r in recs})
    which = "" if shown == legs else f"; flights {_ranges(shown)} of {len(legs)} (--plot-flights)"
    fig.suptitle(
        f"{result.config['instance']}: policy {result.config['policy']['name']} (○ start, □ end{which})",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.03, 1, 0.98))
    return _save(fig, path)


def plot_mae(results: RunResult | Mapping[str, RunResult], path: str | Path) -> Path:
    """Network MAE per interval (lines) and per flight (markers) over time for one or more runs."""
    plt = _plt()
    if not isinstance(results, Mapping):
        results = {results.config["policy"]["name"]: results}
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for i, (label, r) in enumerate(results.items()):
        colour = f"C{i}"
        t = (r.interval_start + r.interval / 2) / 3600.0
        ax.plot(t, r.mae_interval, color=colour, lw=1, alpha=0.6)
        mid = [(f.start_time + f.end_time) / 2 / 3600.0 for f in r.flights]
        ax.plot(mid, r.mae_flight, "o-", color=colour, ms=4, label=f"{label}: MAE {r.mae:.3f}")
    ax.set_xlabel("time since run start (h)")
    ax.set_ylabel("network MAE (vehicles / interval)")
    ax.set_title("Network MAE over flights (line: per interval; dots: per flight)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def _ranges(idx: list[int]) -> str:
    """0-based indices as 1-based ranges: ``[0, 1, 2, 9]`` → ``1-3,10``."""
    out, i = [], 0
    while i < len(idx):
        j = i
        while j + 1 < len(idx) and idx[j + 1] == idx[j] + 1:
            j += 1
        out.append(f"{idx[i] + 1}" if i == j else f"{idx[i] + 1}-{idx[j] + 1}")
        i = j + 1
    return ",".join(out)


def plot_edge_mae(instance: Instance, result: RunResult, path: str | Path) -> Path:
    """Map of the run's MAE per edge (mean over the horizon's intervals): each directed edge drawn
    beside its reverse, coloured by its MAE; the width says how often it was observed."""
    plt = _plt()
    from matplotlib.collections import LineCollection

    net = instance.network
    xy = {n.id: (n.x, n.y) for n in net.nodes}
    xs, ys = np.array(list(xy.values())).T
    stretch = 1.0 / max(math.cos(math.radians(float(ys.mean()))), 1e-6) if net.crs == "lonlat" else 1.0
    span = max(float(np.ptp(xs)), float(np.ptp(ys)) * stretch, 1e-12)
    off = 0.006 * span
    mae = dict(zip(result.edge_ids, np.asarray(result.mae_edge, dtype=float), strict=True))
    seen = dict(zip(result.edge_ids, result.observed.mean(axis=1) if result.observed.size else [], strict=False))
    segs, vals, widths = [], [], []
    for e in net.edges:
        if e.id not in mae:
            continue
        (x0, y0), (x1, y1) = xy[e.tail], xy[e.head]
        dx, dy = (x1 - x0), (y1 - y0) * stretch
        norm = math.hypot(dx, dy) or 1.0
        ox, oy = dy / norm * off, -dx / norm * off / stretch  # to the right of the direction of travel
        segs.append([(x0 + ox, y0 + oy), (x1 + ox, y1 + oy)])
        vals.append(mae[e.id])
        widths.append(1.5 + 3.5 * float(seen.get(e.id, 0.0)))
    fig, ax = plt.subplots(figsize=(7.5, 7.5 * min(max(np.ptp(ys) * stretch / max(np.ptp(xs), 1e-12), 0.4), 2.0)))
    v = np.asarray(vals, dtype=float)
    finite = v[np.isfinite(v)]
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")  # grey: no MAE (no ground truth)
    lc = LineCollection(segs, array=np.ma.masked_invalid(v), cmap=cmap, linewidths=widths, zorder=2,
                        norm=plt.Normalize(0.0, float(finite.max()) if finite.size else 1.0))
    ax.add_collection(lc)
    ax.scatter(xs, ys, s=10, color="0.3", zorder=3)
    ax.set_aspect(stretch if net.crs == "lonlat" else "equal")
    ax.autoscale_view()
    ax.set_xticks([])
    ax.set_yticks([])
    fig.colorbar(lc, ax=ax, shrink=0.75, label="MAE per edge (vehicles / 10 min)")
    ax.set_title(
        f"{result.config['instance']}: MAE per edge, policy {result.config['policy']['name']}, "
        f"{len(result.flights)} flights\n(each direction drawn on its right; wider = observed more often)",
        fontsize=9,
    )
    return _save(fig, path)
