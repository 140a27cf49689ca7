"""``taopdp solve --plot FILE.png``: one flight's plan drawn on the road map.

The road network in grey, the edges the plan flies over (the edges it observes, the pair profits
of eq. 1) shaded, each UAV's route as arrows in its colour, ○ at its start and □ at its end.
Matplotlib (Agg); the PNG is written whole and renamed into place.
"""

from __future__ import annotations

import math
from itertools import pairwise
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from taopdp.instance import Instance
    from taopdp.plan import Result

#: Above this many edges per node (a complete graph of a TOP/OP benchmark, not a road map) only the
#: plan's edges are drawn.
MAX_EDGES_PER_NODE = 8


def plot_plan(instance: Instance, result: Result, path: str | Path) -> Path:
    """Draw ``result``'s plan on ``instance``'s map and write it to ``path`` (PNG).

    Parameters
    ----------
    instance
        The instance that was solved (node coordinates, edges, UAV endpoints).
    result
        A solve result with a plan (``result.plan`` not ``None``).
    path
        The PNG to write.
    """
    from taopdp.monitoring.plots import UAV_COLOURS, _plt, _save

    plt = _plt()
    net = instance.network
    xy = {n.id: (n.x, n.y) for n in net.nodes}
    xs, ys = np.array(list(xy.values()), dtype=float).T
    stretch = 1.0 / max(math.cos(math.radians(float(ys.mean()))), 1e-6) if net.crs == "lonlat" else 1.0
    ratio = min(max(float(np.ptp(ys)) * stretch / max(float(np.ptp(xs)), 1e-12), 0.4), 2.0)
    fig, ax = plt.subplots(figsize=(7.0, 7.0 * ratio + 0.8))
    if net.n_edges <= MAX_EDGES_PER_NODE * len(net.nodes):
        seen: set[frozenset[int]] = set()
        for e in net.edges:
            key = frozenset((e.tail, e.head))
            if key not in seen:
                seen.add(key)
                (x0, y0), (x1, y1) = xy[e.tail], xy[e.head]
                ax.plot([x0, x1], [y0, y1], color="0.82", lw=1.0, zorder=1)
    flown = {(a, b) for r in (result.plan.routes if result.plan else ()) for a, b in pairwise(r.vertices)}
    for a, b in flown:
        (x0, y0), (x1, y1) = xy[a], xy[b]
        ax.plot([x0, x1], [y0, y1], color="gold", lw=6, alpha=0.5, zorder=2, solid_capstyle="round")
    ax.scatter(xs, ys, s=30 if len(xs) <= 100 else 8, color="white", edgecolor="0.4", zorder=3)
    if len(xs) <= 100:
        for nid, (x, y) in xy.items():
            ax.text(x, y, str(nid), fontsize=5.5, ha="center", va="center", zorder=4)
    uav_ids = [u.id for u in instance.uavs]
    handles: list = []
    profit = {r.uav: r.profit for r in result.routes}
    for route in result.plan.routes if result.plan else ():
        k = uav_ids.index(route.uav) if route.uav in uav_ids else len(handles)
        colour = UAV_COLOURS[k % len(UAV_COLOURS)]
        for a, b in pairwise(route.vertices):
            ax.annotate("", xy=xy[b], xytext=xy[a], zorder=5,
                        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.6, "shrinkA": 4,
                                    "shrinkB": 4, "mutation_scale": 9})
        vs = route.vertices
        ax.scatter(*xy[vs[0]], s=90, marker="o", facecolor="none", edgecolor=colour, lw=1.8, zorder=6)
        ax.scatter(*xy[vs[-1]], s=90, marker="s", facecolor="none", edgecolor=colour, lw=1.8, zorder=6)
        extra = f", profit {profit[route.uav]:.4g}" if route.uav in profit else ""
        handles.append(plt.Line2D([], [], color=colour, lw=2, label=f"{route.uav}: {len(vs) - 1} moves{extra}"))
    handles.append(plt.Line2D([], [], color="gold", alpha=0.5, lw=6, label="edges flown (observed)"))
    ax.legend(handles=handles, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.01),
              ncol=min(3, len(handles)), frameon=False)
    ax.set_aspect(stretch if net.crs == "lonlat" else "equal")
    ax.set_xticks([])
    ax.set_yticks([])
    obj = "—" if result.objective is None else f"{result.objective:.6g}"
    ax.set_title(f"{result.instance or instance.name}: {result.formulation} with {result.backend}\n"
                 f"objective {obj} ({result.status.value}); ○ start, □ end", fontsize=9)
    return _save(fig, path)
