"""Shared fixtures: repository paths, a tiny-instance factory, the shipped Sioux Falls instance."""

from __future__ import annotations

import copy
import json
import math
import signal
from collections.abc import Callable, Iterable
from pathlib import Path

import pytest

from taopdp.instance import UAV, Instance, load_instance
from taopdp.network import Edge, Node, RoadNetwork

# The interrupt tests send SIGINT to this process and to `taopdp` child processes. A process
# started as a background job (`cmd &` in a script, as some CI runners do) inherits SIGINT as
# *ignored*, and so do its children across exec: every Ctrl-C test would then pass or fail for the
# wrong reason. Python's own handler (not SIG_IGN) here makes the run independent of how it was
# started: a handler is reset to the default on exec, so the children get Python's usual handler.
signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parent.parent
INSTANCES = ROOT / "instances"
DATA = ROOT / "data"
SHIPPED = sorted(INSTANCES.glob("*.json"))


def tiny_instance(links: Iterable[tuple[int, int, float]],
                  uavs: Iterable[tuple[int, int, float]] = ((1, 2, 1e9),), *, both_ways: bool = True,
                  speed: float = 1.0, weights: dict[tuple[int, int], float] | None = None,
                  default_weight: float = 1.0, decay: float = 900.0, prizes: dict[int, float] | None = None,
                  coords: dict[int, tuple[float, float]] | None = None, name: str = "tiny") -> Instance:
    """A small planar instance for hand-checked tests.

    ``links`` are ``(a, b, length_m)``; with ``both_ways`` each also gets its reverse ``b -> a``.
    ``uavs`` are ``(start, end, budget_s)``, named ``u1``, ``u2``, ... flying at ``speed`` m/s.
    ``weights`` overrides ``default_weight`` per directed pair. Node coordinates default to
    ``(id, 0)`` (they do not enter any length).
    """
    edges: list[Edge] = []
    for a, b, ln in links:
        edges.append(Edge(f"{a}-{b}", a, b, float(ln)))
        if both_ways:
            edges.append(Edge(f"{b}-{a}", b, a, float(ln)))
    ids = sorted({v for e in edges for v in (e.tail, e.head)} | {v for u in uavs for v in u[:2]})
    coords = coords or {}
    nodes = tuple(Node(i, *coords.get(i, (float(i), 0.0))) for i in ids)
    net = RoadNetwork(nodes, tuple(edges), crs="xy")
    weights = weights or {}
    w = tuple(weights.get((e.tail, e.head), default_weight) for e in edges)
    fleet = tuple(UAV(f"u{k}", s, e, speed, budget) for k, (s, e, budget) in enumerate(uavs, 1))
    return Instance(name, net, fleet, w, decay, prizes=dict(prizes or {}))


def complete_xy(points: dict[int, tuple[float, float]], uavs: Iterable[tuple[int, int, float]],
                prizes: dict[int, float] | None = None) -> Instance:
    """Complete directed graph on planar points with Euclidean lengths (TOP-style)."""
    links = [(a, b, math.dist(points[a], points[b])) for a in points for b in points if a < b]
    return tiny_instance(links, uavs, prizes=prizes, coords=points, default_weight=0.0, name="complete")


@pytest.fixture
def make_instance() -> Callable[..., Instance]:
    """The :func:`tiny_instance` factory."""
    return tiny_instance


@pytest.fixture(scope="session")
def sioux() -> Instance:
    """``instances/sioux.json`` (paper setting: 24 nodes, 76 edges, 2 UAVs 4 <-> 22)."""
    return load_instance(INSTANCES / "sioux.json")


@pytest.fixture(scope="session")
def _sioux_doc() -> dict:
    return json.loads((INSTANCES / "sioux.json").read_text())


@pytest.fixture
def sioux_doc(_sioux_doc) -> dict:
    """A fresh, mutable copy of the ``sioux.json`` document."""
    return copy.deepcopy(_sioux_doc)


@pytest.fixture
def write_json(tmp_path) -> Callable[[object, str], Path]:
    """Write a JSON document (or a raw string) to a temporary file and return its path."""

    def write(doc: object, name: str = "instance.json") -> Path:
        p = tmp_path / name
        p.write_text(doc if isinstance(doc, str) else json.dumps(doc))
        return p

    return write
