"""Scenario files: the shipped ones load and run; malformed ones are ScenarioErrors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.errors import ScenarioError
from taopdp.monitoring.scenario import is_scenario_file, load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "instances" / "scenarios"


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.json")), ids=lambda p: p.stem)
def test_shipped_scenarios_run(path, sioux_gt):
    assert is_scenario_file(path)
    sc = load_scenario(path)
    res = run_policy(
        sc.instance,
        sioux_gt,
        "ours",
        flights=sc.flights or 2,
        start=sc.start or 0.0,
        backend="enum",
        events=sc.events,
        fixed_sensors=sc.fixed_sensors,
        observations=sc.observations,
    )
    assert len(res.flights) == (sc.flights or 2) + len(sc.events)


def _write(tmp_path, **changes):
    doc = {
        "format": "taopdp-scenario",
        "version": 1,
        "instance": str(SCENARIOS.parent / "sioux-gv.json"),
        "events": [{"time": 1200, "uav": "uav1", "vertex": 21}],
    }
    doc.update(changes)
    p = tmp_path / "s.json"
    p.write_text(json.dumps(doc))
    return p


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"format": "other"}, "format"),
        ({"version": 2}, "version"),
        ({"events": [{"time": 1200, "uav": "uav9", "vertex": 21}]}, "unknown UAV"),
        ({"events": [{"time": 1200, "uav": "uav1", "vertex": 99}]}, "not in the network"),
        ({"events": [{"time": -5, "uav": "uav1", "vertex": 21}]}, "non-negative"),
        ({"fixed_sensors": ["1-99"]}, "unknown edge"),
        ({"observations": [{"edge": "3-4"}]}, "observations[0]"),
        ({"flights": 0}, "flights"),
    ],
)
def test_bad_scenarios(tmp_path, changes, message):
    with pytest.raises(ScenarioError, match=message.replace("[", r"\[")):
        load_scenario(_write(tmp_path, **changes))


def test_instance_path_is_relative_to_the_scenario():
    sc = load_scenario(SCENARIOS / "paper-rerouting.json")
    assert Path(sc.instance_path) == (SCENARIOS.parent / "sioux-gv-c1800.json").resolve()   # c = T_h (issue 11)
    assert sc.flights == 1 and sc.instance.name
