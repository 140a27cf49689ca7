"""Problem instance: road network + UAVs + edge weights + parameters, and its JSON format.

The JSON format (``format: "taopdp-instance"``, ``version: 1``) is in SI units: metres, seconds,
metres per second. Its JSON Schema ships as ``taopdp/schemas/instance-v1.schema.json``
(``taopdp schema``). :func:`load_instance` checks every field and raises :class:`InstanceError`
naming file, field and value; it never lets a ``KeyError``/``TypeError`` escape.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

from taopdp.errors import InstanceError
from taopdp.network import Edge, Node, RoadNetwork

FORMAT = "taopdp-instance"
VERSION = 1


@dataclass(frozen=True)
class UAV:
    """One UAV for one flight: start vertex, end vertex (rendezvous), speed (m/s), budget T (s)."""

    id: str
    start: int
    end: int
    speed: float
    budget: float

    def __post_init__(self) -> None:
        if not (self.speed > 0 and math.isfinite(self.speed)):
            raise ValueError(f"UAV {self.id!r}: speed must be > 0, got {self.speed!r}")
        if not (self.budget > 0 and math.isfinite(self.budget)):
            raise ValueError(f"UAV {self.id!r}: budget must be > 0, got {self.budget!r}")


@dataclass(frozen=True)
class GVSchedule:
    """Ground vehicle serving one UAV: it is at ``cycle[h % len(cycle)]`` at ``offset + h·period``.

    Flight ``h`` (0-based) of the UAV starts at ``cycle[h]`` and ends at ``cycle[h + 1]``
    (indices modulo the cycle length), see :meth:`Instance.flight_endpoints`.
    """

    uav: str
    cycle: tuple[int, ...]
    period: float
    offset: float = 0.0

    def vertex_at(self, h: int) -> int:
        return self.cycle[h % len(self.cycle)]


@dataclass(frozen=True)
class Instance:
    """Frozen problem data for one flight (variants via :func:`dataclasses.replace`).

    Parameters
    ----------
    network
        The road network.
    uavs
        UAVs with their start/end/speed/budget for this flight.
    weights
        ``w_ij`` per edge, aligned with ``network.edges`` (eq. 1).
    decay
        Decay constant ``c`` in seconds; ``d_ij = w_ij / c`` (eq. 1).
    prizes
        Vertex prizes for the node-based ``top`` formulation (empty = all zero).
    gv_schedules
        Optional ground-vehicle rendezvous schedules, one per UAV.
    """

    name: str
    network: RoadNetwork
    uavs: tuple[UAV, ...]
    weights: tuple[float, ...]
    decay: float = 900.0
    prizes: dict[int, float] = field(default_factory=dict)
    gv_schedules: tuple[GVSchedule, ...] = ()
    description: str = ""

    def __post_init__(self) -> None:
        if len(self.weights) != self.network.n_edges:
            raise ValueError("weights must have one value per edge")
        if not (self.decay > 0 and math.isfinite(self.decay)):
            raise ValueError(f"decay c must be > 0, got {self.decay!r}")
        ids = set()
        for u in self.uavs:
            if u.id in ids:
                raise ValueError(f"duplicate UAV id {u.id!r}")
            ids.add(u.id)
            for v in (u.start, u.end):
                if v not in self.network.node_by_id:
                    raise ValueError(f"UAV {u.id!r}: vertex {v} is not in the network")

    def travel_time(self, uav: UAV, edge: int) -> float:
        """``t_ij`` for this UAV in seconds: length / speed."""
        return self.network.edges[edge].length / uav.speed

    @cached_property
    def decay_ratios(self) -> tuple[float, ...]:
        """``d_ij = w_ij / c`` (eq. 1)."""
        return tuple(w / self.decay for w in self.weights)

    @cached_property
    def pair_weights(self) -> tuple[float, ...]:
        """``w_ij + w_ji`` per edge (i, j), with ``w_ji = 0`` when (j, i) is not an edge (eq. 1)."""
        rev = self.network.reverse
        return tuple(w + (self.weights[r] if r is not None else 0.0) for w, r in zip(self.weights, rev, strict=True))

    @cached_property
    def pair_decays(self) -> tuple[float, ...]:
        """``d_ij + d_ji`` per edge (i, j), as :attr:`pair_weights` (eq. 1)."""
        d, rev = self.decay_ratios, self.network.reverse
        return tuple(x + (d[r] if r is not None else 0.0) for x, r in zip(d, rev, strict=True))

    @cached_property
    def content_hash(self) -> str:
        """SHA-256 of everything that defines the problem (not the name or description): what a
        result was solved on. Floats enter by ``repr``, which round-trips exactly."""
        import hashlib

        net = self.network
        content = (
            net.crs, tuple((n.id, n.x, n.y) for n in net.nodes),
            tuple((e.id, e.tail, e.head, e.length) for e in net.edges),
            tuple((u.id, u.start, u.end, u.speed, u.budget) for u in self.uavs),
            self.weights, self.decay, tuple(sorted(self.prizes.items())),
            tuple((g.uav, g.cycle, g.period, g.offset) for g in self.gv_schedules),
        )
        return "sha256:" + hashlib.sha256(repr(content).encode()).hexdigest()

    @cached_property
    def depots(self) -> frozenset[int]:
        """Vertices that are some UAV's start or end (every plan visits them)."""
        return frozenset(v for u in self.uavs for v in (u.start, u.end))

    def with_weights(self, weights) -> Instance:
        return replace(self, weights=tuple(float(w) for w in weights))

    def with_uavs(self, uavs) -> Instance:
        return replace(self, uavs=tuple(uavs))

    def flight_endpoints(self, h: int) -> dict[str, tuple[int, int]]:
        """Start and end vertex of each UAV for flight ``h`` (0-based) from the GV schedules."""
        if not self.gv_schedules:
            raise ValueError(f"instance {self.name!r} has no GV schedules")
        return {g.uav: (g.vertex_at(h), g.vertex_at(h + 1)) for g in self.gv_schedules}

    def for_flight(self, h: int) -> Instance:
        """This instance with every UAV's start/end set by the GV schedules for flight ``h``."""
        ends = self.flight_endpoints(h)
        return self.with_uavs(replace(u, start=ends[u.id][0], end=ends[u.id][1]) if u.id in ends else u
                              for u in self.uavs)


# ---------------------------------------------------------------------------------------------
# JSON I/O
# ---------------------------------------------------------------------------------------------


def instance_to_dict(inst: Instance) -> dict[str, Any]:
    """Serialise to the versioned JSON structure (per-edge weights only where ≠ the default)."""
    net = inst.network
    default = max(set(inst.weights), key=inst.weights.count) if inst.weights else 1.0
    d: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "name": inst.name,
        "description": inst.description,
        "units": {"length": "m", "time": "s", "speed": "m/s"},
        "network": {
            "crs": net.crs,
            "nodes": [{"id": n.id, "x": n.x, "y": n.y} for n in net.nodes],
            "edges": [_edge_dict(e) for e in net.edges],
        },
        "uavs": [{"id": u.id, "start": u.start, "end": u.end, "speed": u.speed, "budget": u.budget}
                 for u in inst.uavs],
        "weights": {"default": default,
                    "edges": {e.id: w for e, w in zip(net.edges, inst.weights, strict=True) if w != default}},
        "decay": inst.decay,
    }
    if inst.prizes:
        d["prizes"] = {str(k): v for k, v in inst.prizes.items()}
    if inst.gv_schedules:
        d["gv_schedules"] = [{"uav": g.uav, "cycle": list(g.cycle), "period": g.period,
                              "offset": g.offset} for g in inst.gv_schedules]
    return d


def _edge_dict(e: Edge) -> dict[str, Any]:
    d: dict[str, Any] = {"id": e.id, "tail": e.tail, "head": e.head, "length": e.length}
    if e.lanes != 1:
        d["lanes"] = e.lanes
    if e.capacity is not None:
        d["capacity"] = e.capacity
    return d


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and rename: no half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_instance(inst: Instance, path: str | os.PathLike) -> None:
    atomic_write_text(path, json.dumps(instance_to_dict(inst), indent=1) + "\n")


def load_instance(path: str | os.PathLike) -> Instance:
    """Read and validate an instance file; raise :class:`InstanceError` on any problem."""
    src = str(path)
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        raise InstanceError(src, "", "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InstanceError(src, "", f"cannot read file ({exc.__class__.__name__})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InstanceError(src, "",
                            f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    except ValueError as exc:          # e.g. an integer literal of more than 4300 digits
        raise InstanceError(src, "", f"not valid JSON ({_one_line(str(exc))[:80]})") from None
    except RecursionError:
        raise InstanceError(src, "", "not a valid instance (JSON nested too deeply)") from None
    return instance_from_dict(data, src)


class _Reader:
    """Typed field access that reports ``file: path.to.field: problem``."""

    def __init__(self, src: str) -> None:
        self.src = src

    def fail(self, where: str, problem: str):
        # field paths contain user-supplied keys: keep the message on one line
        raise InstanceError(self.src, _one_line(where), _one_line(problem))

    def known(self, d: dict, where: str, allowed: tuple[str, ...]) -> None:
        """Reject unknown fields, so that a misspelt optional field is not silently ignored."""
        for key in d:
            if key not in allowed:
                self.fail(where or "(top level)",
                          f"unknown field {key!r} (expected one of {', '.join(allowed)})")

    def obj(self, d: Any, where: str) -> dict:
        if not isinstance(d, dict):
            self.fail(where, f"expected an object, got {_show(d)}")
        return d

    def get(self, d: dict, key: str, where: str, default: Any = ...) -> Any:
        if key not in d:
            if default is ...:
                self.fail(f"{where}.{key}" if where else key, "required field is missing")
            return default
        return d[key]

    def num(self, v: Any, where: str, *, positive: bool = False, nonneg: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(where, f"expected a number, got {_show(v)}")
        try:
            v = float(v)
        except OverflowError:
            self.fail(where, f"number too large, got {_show(v)}")
        if not math.isfinite(v):
            self.fail(where, f"must be finite, got {v!r}")
        if positive and v <= 0:
            self.fail(where, f"must be > 0, got {v!r}")
        if nonneg and v < 0:
            self.fail(where, f"must be >= 0, got {v!r}")
        return float(v)

    def int_(self, v: Any, where: str) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(where, f"expected an integer, got {_show(v)}")
        return v

    def str_(self, v: Any, where: str) -> str:
        if not isinstance(v, str) or not v:
            self.fail(where, f"expected a non-empty string, got {_show(v)}")
        return v

    def list_(self, v: Any, where: str, *, nonempty: bool = True) -> list:
        if not isinstance(v, list):
            self.fail(where, f"expected a list, got {_show(v)}")
        if nonempty and not v:
            self.fail(where, "must not be empty")
        return v


def _one_line(s: str) -> str:
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in s)


_TOP_FIELDS = ("format", "version", "name", "description", "units", "network", "uavs", "weights", "decay",
               "prizes", "gv_schedules")
_UNITS = {"length": "m", "time": "s", "speed": "m/s"}


def _show(v: Any) -> str:
    try:
        s = json.dumps(v) if not isinstance(v, float) or math.isfinite(v) else repr(v)
    except (TypeError, ValueError, RecursionError):
        s = "<unprintable>"
    s = s if len(s) <= 40 else s[:37] + "..."
    kind = "object" if isinstance(v, dict) else "list" if isinstance(v, list) else type(v).__name__
    return f"{kind} {s}"


#: Largest objective magnitude accepted: far below the float overflow, so that every backend's sums
#: and scalings (CP-SAT multiplies by 1e4–1e6) stay finite and exact to ~1e-9 relative.
MAX_OBJECTIVE = 1e15


def _check_objective_range(r: _Reader, weights: list[float], prizes: dict[int, float], decay: float,
                           uavs: list[UAV]) -> None:
    """Refuse weights / prizes whose objective could overflow or lose all precision.

    Bound on |objective|: every UAV collects at most Σ (w_ij + w_ji) (1 + T/c) over the edges
    plus Σ p_i (1 + T/c) over the vertices (eq. 1 and the node prizes with decay).
    """
    t_max = max((u.budget for u in uavs), default=0.0)
    factor = max(len(uavs), 1) * 2.0 * (1.0 + t_max / decay)
    for field_name, values in (("weights", weights), ("prizes", list(prizes.values()))):
        total = sum(values)                     # inf, not OverflowError (as math.fsum raises)
        total = total * factor if total else 0.0
        if not total <= MAX_OBJECTIVE:          # also catches inf and nan
            big = max(values)
            r.fail(field_name, f"values too large: the objective could reach {total:.3g} "
                               f"(largest value {big:.6g}; limit {MAX_OBJECTIVE:.0e}); rescale them")


def instance_from_dict(data: Any, src: str = "<dict>") -> Instance:
    """Build an :class:`Instance` from the JSON structure, validating every field."""
    r = _Reader(src)
    r.obj(data, "(top level)")
    fmt = r.get(data, "format", "")
    if fmt != FORMAT:
        r.fail("format", f"expected {FORMAT!r}, got {_show(fmt)}")
    version = r.get(data, "version", "")
    if isinstance(version, bool) or version != VERSION:
        r.fail("version", f"unsupported version {_show(version)} (this taopdp reads version {VERSION})")
    name = r.get(data, "name", "", default="unnamed")
    if not isinstance(name, str):
        r.fail("name", f"expected a string, got {_show(name)}")
    r.known(data, "", _TOP_FIELDS)
    description = r.get(data, "description", "", default="")
    if not isinstance(description, str):
        r.fail("description", f"expected a string, got {_show(description)}")
    units = r.obj(r.get(data, "units", "", default=dict(_UNITS)), "units")
    r.known(units, "units", tuple(_UNITS))
    for key, unit in _UNITS.items():
        if units.get(key, unit) != unit:
            r.fail(f"units.{key}", f"must be {unit!r} (the format is in SI units; convert the values), "
                                   f"got {_show(units[key])}")

    net = r.obj(r.get(data, "network", ""), "network")
    r.known(net, "network", ("crs", "nodes", "edges"))
    crs = r.get(net, "crs", "network", default="lonlat")
    if crs not in ("lonlat", "xy"):
        r.fail("network.crs", f"expected 'lonlat' or 'xy', got {_show(crs)}")
    nodes: list[Node] = []
    seen_nodes: set[int] = set()
    for i, nd in enumerate(r.list_(r.get(net, "nodes", "network"), "network.nodes")):
        w = f"network.nodes[{i}]"
        r.obj(nd, w)
        r.known(nd, w, ("id", "x", "y"))
        nid = r.int_(r.get(nd, "id", w), f"{w}.id")
        if nid in seen_nodes:
            r.fail(f"{w}.id", f"duplicate node id {nid}")
        seen_nodes.add(nid)
        x = r.num(r.get(nd, "x", w), f"{w}.x")
        y = r.num(r.get(nd, "y", w), f"{w}.y")
        if crs == "lonlat" and not (-180 <= x <= 180 and -90 <= y <= 90):
            r.fail(w, f"longitude/latitude ({x}, {y}) out of range for crs 'lonlat'")
        nodes.append(Node(nid, x, y))
    edges: list[Edge] = []
    seen_edges: dict[str, int] = {}
    seen_pairs: dict[tuple[int, int], str] = {}
    for i, ed in enumerate(r.list_(r.get(net, "edges", "network"), "network.edges")):
        w = f"network.edges[{i}]"
        r.obj(ed, w)
        r.known(ed, w, ("id", "tail", "head", "length", "lanes", "capacity"))
        eid = r.str_(r.get(ed, "id", w), f"{w}.id")
        if eid in seen_edges:
            r.fail(f"{w}.id", f"duplicate edge id {eid!r} (also network.edges[{seen_edges[eid]}])")
        seen_edges[eid] = i
        tail = r.int_(r.get(ed, "tail", w), f"{w}.tail")
        head = r.int_(r.get(ed, "head", w), f"{w}.head")
        for key, v in (("tail", tail), ("head", head)):
            if v not in seen_nodes:
                r.fail(f"{w}.{key}", f"unknown node {v}")
        if tail == head:
            r.fail(w, f"self-loop at node {tail}")
        if (tail, head) in seen_pairs:
            r.fail(w, f"edge {tail}->{head} already given as {seen_pairs[tail, head]!r}")
        seen_pairs[tail, head] = eid
        length = r.num(r.get(ed, "length", w), f"{w}.length", nonneg=True)
        lanes = r.int_(r.get(ed, "lanes", w, default=1), f"{w}.lanes")
        if lanes < 1:
            r.fail(f"{w}.lanes", f"must be >= 1, got {lanes}")
        cap = ed.get("capacity")
        cap = None if cap is None else r.num(cap, f"{w}.capacity", nonneg=True)
        edges.append(Edge(eid, tail, head, length, lanes, cap))
    network = RoadNetwork(tuple(nodes), tuple(edges), crs)

    uavs: list[UAV] = []
    uav_ids: set[str] = set()
    for i, ud in enumerate(r.list_(r.get(data, "uavs", ""), "uavs")):
        w = f"uavs[{i}]"
        r.obj(ud, w)
        r.known(ud, w, ("id", "start", "end", "speed", "budget"))
        uid = r.str_(r.get(ud, "id", w), f"{w}.id")
        if uid in uav_ids:
            r.fail(f"{w}.id", f"duplicate UAV id {uid!r}")
        uav_ids.add(uid)
        ends = {}
        for key in ("start", "end"):
            v = r.int_(r.get(ud, key, w), f"{w}.{key}")
            if v not in seen_nodes:
                r.fail(f"{w}.{key}", f"vertex {v} is not in the network")
            ends[key] = v
        speed = r.num(r.get(ud, "speed", w), f"{w}.speed", positive=True)
        budget = r.num(r.get(ud, "budget", w), f"{w}.budget", positive=True)
        uavs.append(UAV(uid, ends["start"], ends["end"], speed, budget))

    wd = r.obj(r.get(data, "weights", "", default={"default": 1.0}), "weights")
    unknown = set(wd) - {"default", "edges"}
    if unknown:
        r.fail("weights", f"unknown field {sorted(unknown)[0]!r} (expected 'default', 'edges')")
    default = r.num(wd.get("default", 1.0), "weights.default", nonneg=True)
    per_edge = r.obj(wd.get("edges", {}), "weights.edges")
    weights = [default] * len(edges)
    for eid, v in per_edge.items():
        if eid not in seen_edges:
            r.fail(f"weights.edges.{eid}", f"unknown edge id {eid!r}")
        weights[seen_edges[eid]] = r.num(v, f"weights.edges.{eid}", nonneg=True)

    decay = r.num(r.get(data, "decay", "", default=900.0), "decay", positive=True)

    prizes: dict[int, float] = {}
    pd = r.obj(data.get("prizes", {}), "prizes")
    for key, v in pd.items():
        if not (isinstance(key, str) and re.fullmatch(r"-?[0-9]+", key)):
            r.fail(f"prizes.{key}", f"key must be a node id written as a decimal integer, got {key!r}")
        nid = int(key)
        if nid not in seen_nodes:
            r.fail(f"prizes.{key}", f"unknown node {nid}")
        if nid in prizes:
            r.fail(f"prizes.{key}", f"node {nid} has two prizes")
        prizes[nid] = r.num(v, f"prizes.{key}", nonneg=True)

    schedules: list[GVSchedule] = []
    for i, gd in enumerate(r.list_(data.get("gv_schedules", []), "gv_schedules", nonempty=False)):
        w = f"gv_schedules[{i}]"
        r.obj(gd, w)
        r.known(gd, w, ("uav", "cycle", "period", "offset"))
        uid = r.str_(r.get(gd, "uav", w), f"{w}.uav")
        if uid not in uav_ids:
            r.fail(f"{w}.uav", f"unknown UAV {uid!r}")
        if any(g.uav == uid for g in schedules):
            r.fail(f"{w}.uav", f"UAV {uid!r} already has a schedule")
        cycle = r.list_(r.get(gd, "cycle", w), f"{w}.cycle")
        for j, v in enumerate(cycle):
            r.int_(v, f"{w}.cycle[{j}]")
            if v not in seen_nodes:
                r.fail(f"{w}.cycle[{j}]", f"vertex {v} is not in the network")
        period = r.num(r.get(gd, "period", w), f"{w}.period", positive=True)
        offset = r.num(gd.get("offset", 0.0), f"{w}.offset", nonneg=True)
        schedules.append(GVSchedule(uid, tuple(cycle), period, offset))

    _check_objective_range(r, weights, prizes, decay, uavs)
    return Instance(name=name, network=network, uavs=tuple(uavs), weights=tuple(weights),
                    decay=decay, prizes=prizes, gv_schedules=tuple(schedules),
                    description=description)
