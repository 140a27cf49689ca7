"""Orienteering benchmarks (Chao et al. 1996 TOP, Tsiligirides 1984 OP) -> node-based instances."""

from __future__ import annotations

import math
import os

from taopdp.errors import InstanceError
from taopdp.instance import UAV, Instance
from taopdp.network import Edge, Node, RoadNetwork
from taopdp.readers.chao import read_orienteering


def instance_from_chao(path: str | os.PathLike[str], *, fmt: str | None = None, name: str | None = None,
                       decay: float | None = None) -> Instance:
    """Instance for the node-based ``top`` and ``top-dp`` formulations from a TOP or OP benchmark
    file.

    Complete directed graph on the points (crs ``"xy"``; node ids 1..N in file order, so the
    start is node 1 and the end is node N for TOP files, node 2 for OP files); edge lengths are
    unrounded Euclidean distances (coincident points give zero-length edges, e.g. start = end in
    set p7); ``m`` UAVs ``uav1..uavm`` at speed 1.0 with budget ``tmax``, so flight time equals
    route length; prizes = scores; all edge weights 0.

    Parameters
    ----------
    path
        A ``pS.M.L.txt`` file of ``data/benchmarks/top_chao1996`` or a
        ``tsiligirides_problem_S_budget_B.txt`` file of ``data/benchmarks/op_tsiligirides1984``.
    fmt
        ``"top"``, ``"op"`` or ``None`` to detect it from the header.
    name
        Instance name (default: the file name without ``.txt``).
    decay
        Decay constant c (s) of the instance: under ``top-dp`` a prize p_i collected at arrival
        time a_i is worth p_i − (p_i / c)·a_i. Default: the time budget ``tmax``, so a prize
        collected at the end of the budget is worth 0 (``top`` ignores c).

    Raises
    ------
    InstanceError
        A malformed file (naming file, line and value) or a ``decay`` that is not a finite
        number > 0.
    """
    data = read_orienteering(path, fmt)
    c = data.tmax if decay is None else decay
    if not (isinstance(c, (int, float)) and math.isfinite(c) and c > 0):
        raise InstanceError(str(path), "decay", f"must be a finite number > 0, got {decay!r}")
    ids = list(range(1, len(data.points) + 1))
    nodes = tuple(Node(i, p[0], p[1]) for i, p in zip(ids, data.points, strict=True))
    edges = tuple(Edge(f"{a}-{b}", a, b, data.distance(a - 1, b - 1)) for a in ids for b in ids if a != b)
    net = RoadNetwork(nodes, edges, crs="xy")
    s, e = ids[data.start], ids[data.end]
    uavs = tuple(UAV(f"uav{k}", s, e, 1.0, data.tmax) for k in range(1, data.vehicles + 1))
    prizes = {i: p[2] for i, p in zip(ids, data.points, strict=True) if p[2] != 0}
    what = ("Chao, Golden & Wasil (1996) TOP" if data.fmt == "top" else "Tsiligirides (1984) OP")
    desc = (f"{what} benchmark {data.name}: {len(ids)} points, {data.vehicles} path(s), tmax {data.tmax:g}; "
            f"start {s}, end {e}; unrounded Euclidean distances, speed 1 (flight time = length)")
    return Instance(name or data.name, net, uavs, (0.0,) * len(edges), float(c), prizes=prizes, description=desc)
