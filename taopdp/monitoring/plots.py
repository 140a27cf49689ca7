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
    fig.savefig(path, dpi=130, bbox_inches="tight")
    _plt().close(fig)
    return path


def plot_calibration(cal: Calibration, path: str | Path) -> Path:
    """Algorithm 1 points (mean ± sd over repetitions) against the revisit interval, with both fits."""
    plt = _plt()
    p = cal.points
    fig, ax = plt.subplots(figsize=(7, 4.5))
    x = p.revisit / 60.0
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
                f"log: {fit.params['a']:.4f} ln(t − {fit.params['b']:.2f}) {fit.params['k']:+.4f},"
                f" R² = {fit.r2:.3f}"
            )
        else:
            label = (
                f"exp: {fit.params['A']:.3f} − {fit.params['B']:.3f} e^(−t/{fit.params['tau']:.0f}),"
                f" R² = {fit.r2:.3f}"
            )
        colour, ls = styles.get(kind, ("tab:green", ":"))
        ax.plot(t / 60.0, c.raw(t), color=colour, ls=ls, label=label)
    ax.set_xlabel("revisit interval |E|/S · Δt (min)")
    ax.set_ylabel(f"network MAE of {cal.meta.get('quantity', 'flow')} (per interval)")
    ax.set_title(
        f"Information-loss curve ({cal.meta.get('edges', '?')} edges × "
        f"{cal.meta.get('intervals', '?')} intervals); f(v) = fit / {cal.divisor():.3g}"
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


def plot_routes(
    instance: Instance, result: RunResult, path: str | Path, *, flights: int | None = None, ncols: int = 4
) -> Path:
    """The flown route of every UAV in each flight, one panel per flight, on the network map."""
    plt = _plt()
    recs = result.flights[: flights or len(result.flights)]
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
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle(
        f"{result.config['instance']}: policy {result.config['policy']['name']} (○ start, □ end)",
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
