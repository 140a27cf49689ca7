"""Tiny hand-checkable instances shared by the backend tests (optima worked out in each test file)."""

from __future__ import annotations

import itertools
import math
import random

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


def random_instance(rng: random.Random, n: int, m: int, node_based: bool = False) -> Instance:
    """Random small instance: n points, ~60 % of pairs joined (15 % one-way), m UAVs (30 % closed tours)."""
    pts = {i: (rng.uniform(0, 100), rng.uniform(0, 100)) for i in range(1, n + 1)}
    nodes = tuple(Node(i, x, y) for i, (x, y) in pts.items())
    edges = []
    for a, b in itertools.combinations(pts, 2):
        if not node_based and rng.random() > 0.6:
            continue
        ln = round(math.dist(pts[a], pts[b]), 3)
        if node_based or rng.random() < 0.85:
            edges += [Edge(f"{a}-{b}", a, b, ln), Edge(f"{b}-{a}", b, a, ln)]
        else:                                          # one-way street
            edges.append(Edge(f"{a}-{b}", a, b, ln))
    net = RoadNetwork(nodes, tuple(edges), crs="xy")
    weights = tuple(0.0 if node_based else round(rng.uniform(0, 3), 2) for _ in edges)
    uavs = []
    for k in range(m):
        s = rng.randint(1, n)
        e = s if rng.random() < 0.3 else rng.randint(1, n)
        uavs.append(UAV(f"u{k}", s, e, rng.uniform(1, 3), rng.uniform(60, 200)))
    prizes = {i: float(rng.randint(0, 9)) for i in pts} if node_based else {}
    return Instance("random", net, tuple(uavs), weights, decay=rng.uniform(30, 200), prizes=prizes)
