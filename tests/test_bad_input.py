"""Malformed instance files: every one gives an InstanceError naming file, field and value on one line.

Also the CLI contract (``taopdp solve BADFILE`` prints one line ``error: ...`` on stderr and exits
2, no traceback) and a fuzz test: random mutations of ``sioux.json`` give a valid Instance or an
InstanceError, never another exception.
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from taopdp.errors import InstanceError, TaopdpError
from taopdp.instance import Instance, instance_from_dict, instance_to_dict, load_instance

ROOT = Path(__file__).resolve().parent.parent
SCHEMA = json.loads((ROOT / "taopdp" / "schemas" / "instance-v1.schema.json").read_text())


def _set(path: list, value):
    """Mutation: set ``doc[path...] = value``."""

    def f(doc):
        d = doc
        for key in path[:-1]:
            d = d[key]
        d[path[-1]] = value
    return f


def _del(path: list):
    def f(doc):
        d = doc
        for key in path[:-1]:
            d = d[key]
        del d[path[-1]]
    return f


def _raw(text: str):
    """The file content is ``text`` instead of a mutated document."""
    return text


def _dup_edge_id(doc):
    doc["network"]["edges"][1]["id"] = doc["network"]["edges"][0]["id"]


def _dup_node_id(doc):
    doc["network"]["nodes"][1]["id"] = doc["network"]["nodes"][0]["id"]


def _dup_uav(doc):
    doc["uavs"][1]["id"] = doc["uavs"][0]["id"]


def _parallel_edge(doc):
    e = dict(doc["network"]["edges"][0], id="copy")
    doc["network"]["edges"].append(e)


def _self_loop(doc):
    e = doc["network"]["edges"][0]
    e["head"] = e["tail"]


def _gv_unknown_uav(doc):
    doc["gv_schedules"] = [{"uav": "ghost", "cycle": [4, 22], "period": 1800.0}]


def _gv_twice(doc):
    g = {"uav": "uav1", "cycle": [4, 22], "period": 1800.0}
    doc["gv_schedules"] = [g, dict(g)]


def _newline_key(doc):
    doc["weights"]["edges"]["bad\nkey"] = 1.0


#: (case id, mutation or raw text, field named in the message, value named in the message)
CASES = [
    ("empty-file", _raw(""), "", "not valid JSON"),
    ("whitespace-only", _raw("  \n\n "), "", "not valid JSON"),
    ("not-json", _raw("{network: nodes}"), "", "not valid JSON (line 1, column 2"),
    ("truncated-json", _raw('{"format": "taopdp-instance", "version": 1, "network": {'), "",
     "not valid JSON"),
    ("top-level-list", _raw("[1, 2, 3]"), "(top level)", "list [1, 2, 3]"),
    ("top-level-number", _raw("42"), "(top level)", "int 42"),
    ("wrong-format", _set(["format"], "sumo-net"), "format", '"sumo-net"'),
    ("missing-format", _del(["format"]), "format", "required field is missing"),
    ("wrong-version", _set(["version"], 2), "version", "int 2"),
    ("version-as-string", _set(["version"], "1"), "version", '"1"'),
    ("version-as-bool", _set(["version"], True), "version", "true"),
    ("missing-network", _del(["network"]), "network", "required field is missing"),
    ("network-not-object", _set(["network"], [1]), "network", "list [1]"),
    ("missing-uavs", _del(["uavs"]), "uavs", "required field is missing"),
    ("uavs-empty", _set(["uavs"], []), "uavs", "must not be empty"),
    ("nodes-empty", _set(["network", "nodes"], []), "network.nodes", "must not be empty"),
    ("edges-not-list", _set(["network", "edges"], {"a": 1}), "network.edges", 'object {"a": 1}'),
    ("missing-edge-length", _del(["network", "edges", 0, "length"]), "network.edges[0].length",
     "required field is missing"),
    ("negative-length", _set(["network", "edges", 0, "length"], -5.0), "network.edges[0].length", "-5.0"),
    ("nan-length", _set(["network", "edges", 0, "length"], float("nan")), "network.edges[0].length", "nan"),
    ("string-length", _set(["network", "edges", 2, "length"], "100 m"), "network.edges[2].length", '"100 m"'),
    ("huge-int-length", _raw('{"format": "taopdp-instance", "version": 1, "network": {"nodes": '
                             '[{"id": 1, "x": 0, "y": 0}, {"id": 2, "x": 0, "y": 0.01}], "edges": '
                             '[{"id": "a", "tail": 1, "head": 2, "length": 1' + "0" * 400 + "}]}}"),
     "network.edges[0].length", "number too large"),
    ("unknown-head-node", _set(["network", "edges", 3, "head"], 999), "network.edges[3].head", "999"),
    ("edge-id-number", _set(["network", "edges", 0, "id"], 7), "network.edges[0].id", "int 7"),
    ("duplicate-edge-id", _dup_edge_id, "network.edges[1].id", "'1-2'"),
    ("duplicate-node-id", _dup_node_id, "network.nodes[1].id", "duplicate node id 1"),
    ("self-loop", _self_loop, "network.edges[0]", "self-loop at node 1"),
    ("parallel-edge", _parallel_edge, "network.edges[76]", "1->2 already given as '1-2'"),
    ("node-id-string", _set(["network", "nodes", 0, "id"], "1"), "network.nodes[0].id", '"1"'),
    ("node-id-float", _set(["network", "nodes", 0, "id"], 1.5), "network.nodes[0].id", "1.5"),
    ("lonlat-out-of-range", _set(["network", "nodes", 0, "x"], 500.0), "network.nodes[0]", "500.0"),
    ("wrong-crs", _set(["network", "crs"], "utm"), "network.crs", '"utm"'),
    ("start-not-in-graph", _set(["uavs", 0, "start"], 99), "uavs[0].start", "vertex 99"),
    ("end-not-in-graph", _set(["uavs", 1, "end"], -3), "uavs[1].end", "vertex -3"),
    ("budget-zero", _set(["uavs", 0, "budget"], 0), "uavs[0].budget", "must be > 0, got 0"),
    ("budget-negative", _set(["uavs", 1, "budget"], -1800), "uavs[1].budget", "-1800"),
    ("budget-infinite", _set(["uavs", 0, "budget"], float("inf")), "uavs[0].budget", "inf"),
    ("speed-string", _set(["uavs", 0, "speed"], "fast"), "uavs[0].speed", '"fast"'),
    ("speed-bool", _set(["uavs", 0, "speed"], True), "uavs[0].speed", "bool true"),
    ("missing-budget", _del(["uavs", 0, "budget"]), "uavs[0].budget", "required field is missing"),
    ("duplicate-uav-id", _dup_uav, "uavs[1].id", "'uav1'"),
    ("weights-unknown-edge", _set(["weights", "edges", "9-99"], 1.0), "weights.edges.9-99", "'9-99'"),
    ("weights-negative", _set(["weights", "default"], -1.0), "weights.default", "-1.0"),
    ("weights-unknown-field", _set(["weights", "scale"], 2), "weights", "'scale'"),
    ("decay-zero", _set(["decay"], 0.0), "decay", "0.0"),
    ("prize-unknown-node", _set(["prizes"], {"77": 5}), "prizes.77", "unknown node 77"),
    ("prize-key-not-id", _set(["prizes"], {"four": 5}), "prizes.four", "node id"),
    ("gv-unknown-uav", _gv_unknown_uav, "gv_schedules[0].uav", "'ghost'"),
    ("gv-twice", _gv_twice, "gv_schedules[1].uav", "'uav1'"),
    ("unknown-top-field", _set(["decy"], 600), "(top level)", "'decy'"),
    ("unknown-edge-field", _set(["network", "edges", 0, "lenght"], 10), "network.edges[0]", "'lenght'"),
    ("units-not-si", _set(["units", "length"], "km"), "units.length", '"km"'),
    ("description-number", _set(["description"], 3), "description", "int 3"),
    ("lanes-zero", _set(["network", "edges", 0, "lanes"], 0), "network.edges[0].lanes", "0"),
    ("newline-in-key", _newline_key, "weights.edges.bad\\nkey", "'bad\\nkey'"),
]


def _write(tmp_path: Path, sioux_doc: dict, case) -> Path:
    path = tmp_path / "bad instance.json"
    if isinstance(case, str):
        path.write_text(case)
    else:
        case(sioux_doc)
        path.write_text(json.dumps(sioux_doc))
    return path


def test_enough_distinct_cases():
    assert len({c[0] for c in CASES}) == len(CASES) >= 20


@pytest.mark.parametrize(("mutate", "field", "value"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_file_gives_one_line_instance_error(tmp_path, sioux_doc, mutate, field, value):
    path = _write(tmp_path, sioux_doc, mutate)
    with pytest.raises(InstanceError) as info:
        load_instance(path)
    msg = str(info.value)
    assert "\n" not in msg and "\r" not in msg
    assert msg.startswith(f"{path}: ")
    assert info.value.source == str(path)
    assert info.value.field == field
    if field:
        assert f": {field}: " in msg
    assert value in msg, msg


def test_schema_rejects_every_structural_case(tmp_path, sioux_doc):
    """Cases the schema can see (not references, duplicates or JSON syntax) fail schema validation."""
    not_structural = {"empty-file", "whitespace-only", "not-json", "truncated-json", "huge-int-length",
                      "unknown-head-node", "duplicate-edge-id", "duplicate-node-id", "self-loop",
                      "parallel-edge", "start-not-in-graph", "end-not-in-graph", "duplicate-uav-id",
                      "weights-unknown-edge", "prize-unknown-node", "gv-unknown-uav", "gv-twice",
                      "newline-in-key", "nan-length", "budget-infinite"}
    validator = jsonschema.Draft202012Validator(SCHEMA)
    for name, mutate, _, _ in CASES:
        if name in not_structural:
            continue
        doc = copy.deepcopy(sioux_doc)
        if isinstance(mutate, str):
            doc = json.loads(mutate)
        else:
            mutate(doc)
        assert not validator.is_valid(doc), name


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(InstanceError, match="file not found"):
        load_instance(tmp_path / "nope.json")
    with pytest.raises(InstanceError, match="cannot read file"):
        load_instance(tmp_path)


def test_binary_and_deeply_nested(tmp_path):
    p = tmp_path / "bin.json"
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(InstanceError, match="cannot read file"):
        load_instance(p)
    p.write_text("[" * 100_000)
    with pytest.raises(InstanceError, match="nested too deeply"):
        load_instance(p)
    p.write_text("1" * 5000)
    with pytest.raises(InstanceError, match="not valid JSON"):
        load_instance(p)


# ---------------------------------------------------------------------------------------------
# CLI contract: one line "error: ..." on stderr, exit code 2, no traceback
# ---------------------------------------------------------------------------------------------

CLI_CASES = ["not-json", "missing-uavs", "nan-length", "start-not-in-graph"]


@pytest.mark.parametrize("case", CLI_CASES)
def test_cli_solve_bad_file_exits_2_with_one_line(tmp_path, sioux_doc, case):
    mutate = {c[0]: c[1] for c in CASES}[case]
    path = _write(tmp_path, sioux_doc, mutate)
    env = dict(os.environ, COLUMNS="60", PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-m", "taopdp.cli", "solve", str(path)], capture_output=True,
                          text=True, timeout=120, cwd=ROOT, env=env)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ")
    assert str(path) in lines[0]


def test_library_entry_point_raises_taopdp_error(tmp_path):
    """What the CLI catches: the solve entry point raises a TaopdpError for a bad file."""
    from taopdp.solving import solve_instance

    p = tmp_path / "x.json"
    p.write_text("{")
    with pytest.raises(TaopdpError):
        solve_instance(p)


# ---------------------------------------------------------------------------------------------
# Fuzzing the loader
# ---------------------------------------------------------------------------------------------


def _paths(doc, prefix=()):
    """Every path into the document (keys and list indices)."""
    out = [prefix] if prefix else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:6]):          # the first few items are enough
            out += _paths(v, (*prefix, i))
    return out


SIOUX = json.loads((ROOT / "instances" / "sioux.json").read_text())
SIOUX_GV = json.loads((ROOT / "instances" / "sioux-gv.json").read_text())
PATHS = _paths(SIOUX_GV)

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.integers()
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8)
    | st.sampled_from([0, 1, -1, 4, 22, 99, "1-2", "uav1", "lonlat", "xy", 1800.0, 0.0]),
    lambda children: (st.lists(children, max_size=3)
                      | st.dictionaries(st.text(max_size=5), children, max_size=3)),
    max_leaves=6)

mutation = st.tuples(st.sampled_from(["delete", "replace", "insert"]), st.sampled_from(PATHS), json_values,
                     st.sampled_from(["id", "x", "length", "extra", "default", "7"]))


def _apply(doc, op, path, value, key):
    d = doc
    for k in path[:-1]:
        if isinstance(d, dict) and k in d or isinstance(d, list) and isinstance(k, int) and k < len(d):
            d = d[k]
        else:
            return
    last = path[-1]
    present = (isinstance(d, dict) and last in d
               or isinstance(d, list) and isinstance(last, int) and last < len(d))
    if not present:
        return
    if op == "delete":
        del d[last]
    elif op == "replace":
        d[last] = value
    elif isinstance(d[last], dict):
        d[last][key] = value
    elif isinstance(d[last], list):
        d[last].append(value)


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(mutation, min_size=1, max_size=3))
def test_fuzz_loader_never_crashes(mutations):
    doc = copy.deepcopy(SIOUX_GV)
    for m in mutations:
        _apply(doc, *m)
    try:
        inst = instance_from_dict(doc, "fuzz.json")
    except InstanceError as exc:
        msg = str(exc)
        assert msg.startswith("fuzz.json") and "\n" not in msg
        return
    assert isinstance(inst, Instance)
    # what the loader accepts, the schema accepts, and it survives a round trip
    jsonschema.validate(doc, SCHEMA, cls=jsonschema.Draft202012Validator)
    assert instance_from_dict(instance_to_dict(inst)) == inst


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 11_000), st.integers(0, 40), st.text(max_size=5))
def test_fuzz_loader_on_text_edits(tmp_path_factory, start, length, insert):
    """Splice random text into the serialised file: load_instance raises only InstanceError."""
    text = json.dumps(SIOUX, indent=1)
    start = min(start, len(text))
    path = tmp_path_factory.mktemp("fuzz") / "f.json"
    path.write_text(text[:start] + insert + text[start + length:])
    try:
        load_instance(path)
    except InstanceError as exc:
        assert "\n" not in str(exc)
