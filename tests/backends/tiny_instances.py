"""Tiny hand-checkable instances shared by the backend tests (optima worked out in each test file)."""

from __future__ import annotations

import math

from taopdp.instance import UAV, Instance
from taopdp.network import Edge, Node, RoadNetwork


def kite(uavs) -> Instance:
    """Pairs (both directions), speed 10 m/s, c = 100 s (so d = W / 100 per pair):

    {1,2} 100 m = 10 s, W = 2 | {2,3} 200 m = 20 s, W = 3 + 1 = 4 | {1,3} 400 m = 40 s, W = 2
    {3,4} 100 m = 10 s, W = 2 | {2,4} 500 m = 50 s, W = 3 + 3 = 6
    """
    nodes = tuple(Node(i, float(i), 0.0) for i in (1, 2, 3, 4))
    spec = [(1, 2, 100.0, 1.0, 1.0), (2, 3, 200.0, 3.0, 1.0), (1, 3, 400.0, 1.0, 1.0),
            (3, 4, 100.0, 1.0, 1.0), (2, 4, 500.0, 3.0, 3.0)]
    edges, w = [], []
    for a, b, ln, wab, wba in spec:
        edges += [Edge(f"{a}-{b}", a, b, ln), Edge(f"{b}-{a}", b, a, ln)]
        w += [wab, wba]
    return Instance("kite", RoadNetwork(nodes, tuple(edges), crs="xy"), tuple(uavs), tuple(w), decay=100.0)


def square(m: int, budget: float) -> Instance:
    """TOP: depot 1 (0,0) prize 1; 2 (3,0) prize 4; 3 (3,4) prize 7; 4 (0,4) prize 5; complete graph."""
    pts = {1: (0, 0), 2: (3, 0), 3: (3, 4), 4: (0, 4)}
    nodes = tuple(Node(i, float(x), float(y)) for i, (x, y) in pts.items())
    edges = tuple(Edge(f"{a}-{b}", a, b, math.dist(pts[a], pts[b])) for a in pts for b in pts if a != b)
    uavs = tuple(UAV(f"u{k}", 1, 1, 1.0, budget) for k in range(m))
    return Instance("square", RoadNetwork(nodes, edges, crs="xy"), uavs, (0.0,) * len(edges),
                    prizes={1: 1.0, 2: 4.0, 3: 7.0, 4: 5.0})


def u(uid: str, s: int, e: int, budget: float) -> UAV:
    return UAV(uid, s, e, 10.0, budget)
