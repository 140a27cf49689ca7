"""Instance: validation, helpers, JSON round trip, the JSON Schema, ``taopdp schema``."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import jsonschema
import pytest

from taopdp.errors import InstanceError
from taopdp.importers import instance_from_chao
from taopdp.instance import (
    UAV,
    GVSchedule,
    instance_from_dict,
    instance_to_dict,
    load_instance,
    save_instance,
)
from taopdp.presets import sioux_falls, sioux_falls_gv

ROOT = Path(__file__).resolve().parent.parent
SCHEMA_FILE = ROOT / "taopdp" / "schemas" / "instance-v1.schema.json"
SCHEMA = json.loads(SCHEMA_FILE.read_text())
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)
SHIPPED = sorted((ROOT / "instances").glob("*.json"))


# -- the dataclasses ---------------------------------------------------------------------------


def test_uav_validation():
    for speed, budget, what in ((0, 10, "speed"), (-1, 10, "speed"), (float("inf"), 10, "speed"),
                                (1, 0, "budget"), (1, float("nan"), "budget")):
        with pytest.raises(ValueError, match=what):
            UAV("u", 1, 2, speed, budget)


def test_instance_validation(make_instance):
    inst = make_instance([(1, 2, 10.0)])
    with pytest.raises(ValueError, match="one value per edge"):
        replace(inst, weights=(1.0,))
    with pytest.raises(ValueError, match="decay"):
        replace(inst, decay=0.0)
    with pytest.raises(ValueError, match="duplicate UAV id"):
        inst.with_uavs([UAV("a", 1, 2, 1, 1), UAV("a", 2, 1, 1, 1)])
    with pytest.raises(ValueError, match="vertex 7 is not in the network"):
        inst.with_uavs([UAV("a", 1, 7, 1, 1)])


def test_travel_time_decay_ratios_and_weights(make_instance):
    inst = make_instance([(1, 2, 150.0)], [(1, 2, 100.0)], speed=10.0, weights={(1, 2): 3.0}, decay=60.0)
    assert inst.travel_time(inst.uavs[0], 0) == 15.0
    assert inst.decay_ratios == (3.0 / 60.0, 1.0 / 60.0)
    assert inst.with_weights([4, 5]).weights == (4.0, 5.0)


def test_gv_schedules_give_flight_endpoints():
    inst = load_instance(ROOT / "instances" / "sioux-gv.json")
    assert inst.flight_endpoints(0) == {"uav1": (4, 22), "uav2": (22, 4)}
    assert inst.flight_endpoints(1) == {"uav1": (22, 6), "uav2": (4, 24)}
    assert inst.flight_endpoints(3) == {"uav1": (24, 4), "uav2": (6, 22)}
    f5 = inst.for_flight(5)         # cycle of 4: flight 5 = flight 1
    assert [(u.start, u.end) for u in f5.uavs] == [(22, 6), (4, 24)]
    assert GVSchedule("u", (1, 2, 3), 10.0).vertex_at(4) == 2
    with pytest.raises(ValueError, match="no GV schedules"):
        load_instance(ROOT / "instances" / "sioux.json").flight_endpoints(0)


# -- JSON round trip ---------------------------------------------------------------------------


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_instances_load_and_round_trip(path, tmp_path):
    inst = load_instance(path)
    assert instance_to_dict(inst) == json.loads(path.read_text())       # files are canonical
    save_instance(inst, tmp_path / "x.json")
    assert load_instance(tmp_path / "x.json") == inst
    assert (tmp_path / "x.json").read_text() == path.read_text()


def test_shipped_sioux_files_match_their_builders():
    assert load_instance(ROOT / "instances" / "sioux.json") == sioux_falls()
    assert load_instance(ROOT / "instances" / "sioux-gv.json") == sioux_falls_gv()


def test_per_edge_weights_prizes_lanes_capacity_round_trip(make_instance):
    inst = make_instance([(1, 2, 10.0), (2, 3, 20.0)], weights={(2, 3): 4.5, (3, 2): 0.0},
                         prizes={2: 7.0, 3: 0.5})
    doc = instance_to_dict(inst)
    assert doc["weights"] == {"default": 1.0, "edges": {"2-3": 4.5, "3-2": 0.0}}
    assert doc["prizes"] == {"2": 7.0, "3": 0.5}
    assert instance_from_dict(json.loads(json.dumps(doc))) == inst
    net = sioux_falls().network
    assert {e.lanes for e in net.edges} == {1, 2, 3} and all(e.capacity for e in net.edges)
    assert instance_from_dict(instance_to_dict(sioux_falls())).network == net


def test_defaults_when_optional_fields_are_absent():
    doc = {"format": "taopdp-instance", "version": 1,
           "network": {"nodes": [{"id": 1, "x": 0, "y": 0}, {"id": 2, "x": 0.01, "y": 0}],
                       "edges": [{"id": "a", "tail": 1, "head": 2, "length": 1000}]},
           "uavs": [{"id": "u", "start": 1, "end": 2, "speed": 10, "budget": 200}]}
    inst = instance_from_dict(doc)
    assert (inst.name, inst.network.crs, inst.weights, inst.decay, inst.prizes, inst.gv_schedules) == (
        "unnamed", "lonlat", (1.0,), 900.0, {}, ())
    assert VALIDATOR.is_valid(doc)


def test_save_is_atomic_and_leaves_no_temporary_files(tmp_path, sioux):
    target = tmp_path / "sub" / "out.json"
    save_instance(sioux, target)
    save_instance(sioux, target)              # overwrite
    assert [p.name for p in target.parent.iterdir()] == ["out.json"]


def test_instance_error_carries_file_field_problem(tmp_path, sioux_doc):
    sioux_doc["uavs"][0]["budget"] = -5
    p = tmp_path / "x.json"
    p.write_text(json.dumps(sioux_doc))
    with pytest.raises(InstanceError) as info:
        load_instance(p)
    e = info.value
    assert (e.source, e.field) == (str(p), "uavs[0].budget")
    assert str(e) == f"{p}: uavs[0].budget: must be > 0, got -5.0"


# -- JSON Schema -------------------------------------------------------------------------------


def test_schema_is_valid_draft_2020_12():
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_instances_validate_against_schema(path):
    errors = [e.message for e in VALIDATOR.iter_errors(json.loads(path.read_text()))]
    assert errors == []


def test_generated_instances_validate_against_schema(make_instance):
    chao = instance_from_chao(ROOT / "data" / "benchmarks" / "top_chao1996" / "p2.3.a.txt")
    tiny = make_instance([(1, 2, 10.0)], weights={(1, 2): 2.0}, prizes={2: 1.0})
    for inst in (chao, tiny, sioux_falls_gv()):
        assert VALIDATOR.is_valid(json.loads(json.dumps(instance_to_dict(inst))))


def _mutated(doc, path, value=None, delete=False):
    d = doc
    for k in path[:-1]:
        d = d[k]
    if delete:
        del d[path[-1]]
    else:
        d[path[-1]] = value
    return doc


@pytest.mark.parametrize(("path", "value", "delete"), [
    (["format"], "other", False),
    (["version"], 2, False),
    (["version"], True, False),
    (["network"], None, True),
    (["uavs"], [], False),
    (["uavs", 0, "budget"], 0, False),
    (["uavs", 0, "speed"], "fast", False),
    (["uavs", 0, "start"], 1.5, False),
    (["network", "crs"], "utm", False),
    (["network", "nodes", 0, "x"], 200.0, False),          # out of lon/lat range
    (["network", "edges", 0, "length"], -1.0, False),
    (["network", "edges", 0, "id"], "", False),
    (["network", "edges", 0, "lanes"], 0, False),
    (["network", "edges", 0, "tail"], None, True),
    (["weights", "default"], -1, False),
    (["weights", "edges", "1-2"], "high", False),
    (["decay"], 0, False),
    (["prizes"], {"x": 1}, False),
    (["units", "length"], "km", False),
    (["surprise"], 1, False),
    (["gv_schedules", 0, "cycle"], [], False),
])
def test_schema_rejects_malformed_documents(sioux_doc, path, value, delete):
    gv = json.loads((ROOT / "instances" / "sioux-gv.json").read_text())
    doc = _mutated(gv if path[0] == "gv_schedules" else sioux_doc, path, value, delete)
    assert not VALIDATOR.is_valid(doc)
    with pytest.raises(InstanceError):          # and the loader agrees
        instance_from_dict(doc)


def test_xy_networks_may_have_any_coordinates(sioux_doc):
    sioux_doc["network"]["crs"] = "xy"
    sioux_doc["network"]["nodes"][0]["x"] = 690309.0
    assert VALIDATOR.is_valid(sioux_doc)
    assert instance_from_dict(sioux_doc).network.crs == "xy"


def test_docs_example_is_a_valid_instance(tmp_path):
    text = (ROOT / "docs" / "instance-format.md").read_text()
    block = text.split("## Example", 1)[1].split("```json", 1)[1].split("```", 1)[0]
    doc = json.loads(block)
    assert VALIDATOR.is_valid(doc)
    (tmp_path / "triangle.json").write_text(block)
    inst = load_instance(tmp_path / "triangle.json")
    assert inst.network.n_edges == 5 and inst.network.reverse[4] is None
    assert inst.weights == (1.0, 1.0, 2.5, 1.0, 0.0) and inst.prizes == {2: 10.0}
    assert inst.network.edges[2].lanes == 2 and inst.uavs[1].start == inst.uavs[1].end == 3


def test_schema_command_prints_the_schema():
    from typer.testing import CliRunner

    from taopdp.cli import app

    out = CliRunner().invoke(app, ["schema"])
    assert out.exit_code == 0
    assert json.loads(out.stdout) == SCHEMA
