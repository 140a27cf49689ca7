"""Scenario files: a run's instance plus events and integration inputs (``instances/scenarios/``).

Format (``format: "taopdp-scenario"``, ``version: 1``; times in seconds since the run start)::

    {
      "format": "taopdp-scenario", "version": 1,
      "name": "paper-rerouting",
      "description": "...",
      "instance": "../sioux-gv.json",          # relative to the scenario file
      "flights": 1, "start": 0.0,                 # optional run defaults
      "events": [{"time": 1200, "uav": "uav1", "vertex": 21}],
      "fixed_sensors": ["10-15", "15-10"],        # edges with fixed sensors: weight 0, always observed
      "observations": [{"edge": "3-4", "time": 900}]   # other mobile sensors: observed + visited
    }
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from taopdp.instance import Instance, load_instance
from taopdp.monitoring.errors import ScenarioError
from taopdp.monitoring.rerouting import RendezvousChange
from taopdp.strict_json import read_json

SCENARIO_FORMAT = "taopdp-scenario"
SCENARIO_VERSION = 1


@dataclass(frozen=True)
class ExternalObservation:
    """Another mobile sensor observed ``edge`` (id) at ``time`` (s since run start)."""

    edge: str
    time: float

    def to_dict(self) -> dict:
        return {"edge": self.edge, "time": self.time}


@dataclass(frozen=True)
class Scenario:
    """A run's instance and its inputs besides the dataset and the policy."""

    name: str
    instance: Instance
    instance_path: str = ""
    description: str = ""
    flights: int | None = None
    start: float | None = None
    events: tuple[RendezvousChange, ...] = ()
    fixed_sensors: tuple[str, ...] = ()
    observations: tuple[ExternalObservation, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)


def is_scenario_file(path: str | Path) -> bool:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return False
    return isinstance(data, dict) and data.get("format") == SCENARIO_FORMAT


def _num(v: Any, where: str, src: str, *, nonneg: bool = True) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (nonneg and v < 0):
        raise ScenarioError(
            f"{src}: {where}: expected a {'non-negative ' if nonneg else ''}number, got {v!r}"
        )
    return float(v)


def parse_events(items: Any, src: str = "<events>") -> tuple[RendezvousChange, ...]:
    if not isinstance(items, list):
        raise ScenarioError(f"{src}: events: expected a list, got {items!r:.60}")
    out = []
    for i, ev in enumerate(items):
        w = f"events[{i}]"
        if not isinstance(ev, dict):
            raise ScenarioError(f"{src}: {w}: expected an object")
        for key in ("time", "uav", "vertex"):
            if key not in ev:
                raise ScenarioError(f"{src}: {w}.{key}: required field is missing")
        if (
            not isinstance(ev["uav"], str)
            or isinstance(ev["vertex"], bool)
            or not isinstance(ev["vertex"], int)
        ):
            raise ScenarioError(f"{src}: {w}: uav must be a string and vertex an integer node id")
        out.append(RendezvousChange(_num(ev["time"], f"{w}.time", src), ev["uav"], ev["vertex"]))
    return tuple(sorted(out, key=lambda e: e.time))


def parse_observations(items: Any, src: str = "<observations>") -> tuple[ExternalObservation, ...]:
    if not isinstance(items, list):
        raise ScenarioError(f"{src}: observations: expected a list")
    out = []
    for i, ob in enumerate(items):
        w = f"observations[{i}]"
        if not isinstance(ob, dict) or not isinstance(ob.get("edge"), str) or "time" not in ob:
            raise ScenarioError(f'{src}: {w}: expected {{"edge": ID, "time": SECONDS}}')
        out.append(ExternalObservation(ob["edge"], _num(ob["time"], f"{w}.time", src)))
    return tuple(sorted(out, key=lambda o: (o.time, o.edge)))


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file and the instance it names; raise :class:`ScenarioError` on problems."""
    src = str(path)
    data = read_json(path, "scenario", ScenarioError)
    if not isinstance(data, dict) or data.get("format") != SCENARIO_FORMAT:
        raise ScenarioError(f"{src}: format: expected {SCENARIO_FORMAT!r}")
    if data.get("version") != SCENARIO_VERSION:
        raise ScenarioError(f"{src}: version: unsupported {data.get('version')!r} (this taopdp reads 1)")
    if not isinstance(data.get("instance"), str):
        raise ScenarioError(f"{src}: instance: required path to an instance file")
    inst_path = (Path(path).parent / data["instance"]).resolve()
    if not inst_path.exists():  # not a file beside the scenario: a shipped instance name
        from taopdp.library import names, resolve

        if data["instance"] in names():
            inst_path = resolve(data["instance"])
    instance = load_instance(inst_path)
    fixed = data.get("fixed_sensors", [])
    if not isinstance(fixed, list) or not all(isinstance(x, str) for x in fixed):
        raise ScenarioError(f"{src}: fixed_sensors: expected a list of edge ids")
    known = instance.network.edge_by_id
    for eid in fixed:
        if eid not in known:
            raise ScenarioError(f"{src}: fixed_sensors: unknown edge id {eid!r}")
    observations = parse_observations(data.get("observations", []), src)
    for ob in observations:
        if ob.edge not in known:
            raise ScenarioError(f"{src}: observations: unknown edge id {ob.edge!r}")
    events = parse_events(data.get("events", []), src)
    uavs = {u.id for u in instance.uavs}
    for ev in events:
        if ev.uav not in uavs:
            raise ScenarioError(
                f"{src}: events: unknown UAV {ev.uav!r} (instance has {', '.join(sorted(uavs))})"
            )
        if ev.vertex not in instance.network.node_by_id:
            raise ScenarioError(f"{src}: events: vertex {ev.vertex} is not in the network")
    flights = data.get("flights")
    if flights is not None and (isinstance(flights, bool) or not isinstance(flights, int) or flights < 1):
        raise ScenarioError(f"{src}: flights: expected a positive integer, got {flights!r}")
    start = data.get("start")
    start = None if start is None else _num(start, "start", src)
    extra = {
        k: v
        for k, v in data.items()
        if k
        not in {
            "format",
            "version",
            "name",
            "description",
            "instance",
            "flights",
            "start",
            "events",
            "fixed_sensors",
            "observations",
        }
    }
    return Scenario(
        name=str(data.get("name", Path(path).stem)),
        instance=instance,
        instance_path=str(inst_path),
        description=str(data.get("description", "")),
        flights=flights,
        start=start,
        events=events,
        fixed_sensors=tuple(fixed),
        observations=observations,
        extra=extra,
    )
