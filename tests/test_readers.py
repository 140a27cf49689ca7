"""Readers and importers: Chao TOP / Tsiligirides OP benchmarks, TNTP folders -> instances."""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from taopdp.errors import InstanceError
from taopdp.formulations import get_formulation
from taopdp.graph import shortest_lengths
from taopdp.importers import (
    KNOWN_TNTP,
    far_apart_pair,
    find_tntp_files,
    instance_from_chao,
    instance_from_tntp,
    instance_from_tntp_dir,
    network_from_tntp,
    parse_uavs,
)
from taopdp.instance import instance_from_dict, instance_to_dict, load_instance
from taopdp.paper import PAPER_SPEED
from taopdp.plan import Plan, Route
from taopdp.presets import sioux_falls
from taopdp.readers import (
    detect_format,
    parse_links,
    parse_metadata,
    parse_node_geojson,
    parse_node_table,
    parse_od,
    parse_op,
    parse_orienteering,
    parse_top,
    parse_units_section,
    read_links,
    read_nodes,
    read_od,
    read_op,
    read_orienteering,
    read_top,
)
from taopdp.verify import verify_plan

ROOT = Path(__file__).resolve().parent.parent
TOP_DIR = ROOT / "data" / "benchmarks" / "top_chao1996"
OP_DIR = ROOT / "data" / "benchmarks" / "op_tsiligirides1984"
TNTP = ROOT / "data" / "tntp"
SCHEMA = json.loads((ROOT / "taopdp" / "schemas" / "instance-v1.schema.json").read_text())


def _known(folder: Path) -> list[dict]:
    with open(folder / "known_values.csv") as fh:
        return list(csv.DictReader(fh))


# ---------------------------------------------------------------------------------------------
# Chao TOP and Tsiligirides OP
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("folder", [TOP_DIR, OP_DIR], ids=["top", "op"])
def test_every_benchmark_file_reads_and_matches_known_values(folder):
    """Header figures agree with known_values.csv, and UB0 (points reachable on their own) equals
    best_known wherever the folder certifies optimality by UB0, and bounds it everywhere."""
    rows = _known(folder)
    assert len(rows) == len(list(folder.glob("*.txt"))) - 1          # minus the format README
    certified = 0
    for row in rows:
        data = read_orienteering(folder / f"{row['instance']}.txt")
        assert data.vehicles == int(row["vehicles"])
        assert data.tmax == float(row["tmax"])
        ub0 = data.reachable_bound()
        assert float(row["best_known"]) <= ub0 + 1e-9, row
        if row["is_optimal"] == "true":
            certified += 1
            assert ub0 == float(row["best_known"]), row
    assert certified == (69 if folder == TOP_DIR else 5)


def test_top_header_and_ends():
    d = read_top(TOP_DIR / "p1.2.a.txt")
    assert (d.fmt, len(d.points), d.vehicles, d.tmax, d.start, d.end) == ("top", 32, 2, 2.5, 0, 31)
    assert d.points[0] == (10.5, 14.4, 0.0) and d.points[-1] == (11.2, 14.1, 0.0)
    assert d.points[1] == (18.0, 15.9, 10.0)
    assert detect_format(TOP_DIR / "p1.2.a.txt") == "top"


def test_op_header_and_ends():
    d = read_op(OP_DIR / "tsiligirides_problem_2_budget_15.txt")
    assert (d.fmt, len(d.points), d.vehicles, d.tmax, d.start, d.end) == ("op", 21, 1, 15.0, 0, 1)
    assert d.points[:2] == ((4.6, 7.1, 0.0), (5.0, 5.6, 0.0))
    assert detect_format(OP_DIR / "tsiligirides_problem_2_budget_15.txt") == "op"


def test_chao_instance_shape():
    inst = instance_from_chao(TOP_DIR / "p1.2.a.txt")
    net = inst.network
    assert inst.name == "p1.2.a" and net.crs == "xy"
    assert len(net.nodes) == 32 and net.n_edges == 32 * 31
    assert [(u.id, u.start, u.end, u.speed, u.budget) for u in inst.uavs] == [
        ("uav1", 1, 32, 1.0, 2.5), ("uav2", 1, 32, 1.0, 2.5)]
    assert set(inst.weights) == {0.0}
    assert inst.prizes[2] == 10.0 and 1 not in inst.prizes and 32 not in inst.prizes
    assert sum(inst.prizes.values()) == sum(p[2] for p in read_top(TOP_DIR / "p1.2.a.txt").points)
    # unrounded Euclidean lengths, both directions equal
    k = net.edge_index(1, 2)
    assert net.edges[k].length == math.hypot(18.0 - 10.5, 15.9 - 14.4)
    assert net.edges[net.reverse[k]].length == net.edges[k].length
    # JSON round trip, schema-valid
    doc = instance_to_dict(inst)
    jsonschema.validate(doc, SCHEMA, cls=jsonschema.Draft202012Validator)
    assert instance_from_dict(json.loads(json.dumps(doc))) == inst


def test_op_instance_has_one_uav_ending_at_point_two():
    inst = instance_from_chao(OP_DIR / "tsiligirides_problem_1_budget_05.txt")
    assert [(u.start, u.end, u.budget) for u in inst.uavs] == [(1, 2, 5.0)]
    assert len(inst.network.nodes) == 32


def test_p7_start_equals_end_gives_zero_length_edge():
    inst = instance_from_chao(TOP_DIR / "p7.2.c.txt")
    n = len(inst.network.nodes)
    assert n == 102 and inst.uavs[0].start == 1 and inst.uavs[0].end == 102
    assert inst.network.edges[inst.network.edge_index(1, 102)].length == 0.0


def test_route_of_length_exactly_tmax_is_feasible():
    """p7.2.c: customer 21 at (50, 35) is 15 from the depot (35, 35); out and back = tmax = 30."""
    inst = instance_from_chao(TOP_DIR / "p7.2.c.txt")
    top = get_formulation("top")
    plan = Plan((Route("uav1", (1, 21, 102)), Route("uav2", (1, 102))))
    v = verify_plan(inst, top, plan, claimed_objective=19.0)
    assert v.ok, v.violations
    assert top.walks(inst, plan)["uav1"].flight_time == 30.0 == inst.uavs[0].budget


def test_p1_2_b_optimum_by_hand():
    """p1.2.b (tmax 5): only customers 18 (score 5) and 28 (score 10) are reachable; one each -> 15."""
    inst = instance_from_chao(TOP_DIR / "p1.2.b.txt")
    top = get_formulation("top")
    plan = Plan((Route("uav1", (1, 18, 32)), Route("uav2", (1, 28, 32))))
    v = verify_plan(inst, top, plan, claimed_objective=15.0)
    assert v.ok, v.violations
    both = Plan((Route("uav1", (1, 18, 28, 32)), Route("uav2", (1, 32))))
    assert any("exceeds budget" in s for s in verify_plan(inst, top, both).violations)


BAD_TOP = [
    ("empty", "", "", "empty file"),
    ("blank", "\n \n", "", "empty file"),
    ("no-header", "1 2 3\n4 5 6\n7 8 9\n", "line 1", "expected header line 'n <value>'"),
    ("short-header", "n 3\nm 1\n", "header", "expected 3 header lines"),
    ("n-not-int", "n three\nm 1\ntmax 5\n0 0 0\n", "line 1", "'three'"),
    ("n-too-small", "n 1\nm 1\ntmax 5\n0 0 0\n", "line 1", "must be >= 2, got 1"),
    ("m-zero", "n 2\nm 0\ntmax 5\n0 0 0\n1 1 0\n", "line 2", "must be >= 1, got 0"),
    ("tmax-zero", "n 2\nm 1\ntmax 0\n0 0 0\n1 1 0\n", "line 3", "must be > 0"),
    ("tmax-nan", "n 2\nm 1\ntmax nan\n0 0 0\n1 1 0\n", "line 3", "must be finite"),
    ("too-few-points", "n 3\nm 1\ntmax 5\n0 0 0\n1 1 0\n", "n", "header says 3 points, file has 2"),
    ("too-many-points", "n 2\nm 1\ntmax 5\n0 0 0\n1 1 0\n2 2 0\n", "n", "file has 3"),
    ("two-columns", "n 2\nm 1\ntmax 5\n0 0\n1 1 0\n", "line 4", "expected 3 columns"),
    ("bad-score", "n 2\nm 1\ntmax 5\n0 0 x\n1 1 0\n", "line 4", "score: expected a number, got 'x'"),
    ("negative-score", "n 2\nm 1\ntmax 5\n0 0 -3\n1 1 0\n", "line 4", "score: must be >= 0"),
]


@pytest.mark.parametrize(("text", "field", "problem"), [c[1:] for c in BAD_TOP], ids=[c[0] for c in BAD_TOP])
def test_malformed_top_file(tmp_path, text, field, problem):
    p = tmp_path / "bad.txt"
    p.write_text(text)
    with pytest.raises(InstanceError) as info:
        read_top(p)
    assert info.value.source == str(p) and info.value.field == field
    assert problem in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize(("text", "field", "problem"), [
    ("5\n0 0 0\n1 1 0\n", "line 1", "expected header line 'Tmax P'"),
    ("-5 1\n0 0 0\n1 1 0\n", "line 1", "Tmax: must be > 0"),
    ("5 1\n0 0 0\n", "points", "at least a start and an end point"),
    ("5 1\n0 0 0\n1 one 0\n", "line 3", "y: expected a number, got 'one'"),
])
def test_malformed_op_file(tmp_path, text, field, problem):
    p = tmp_path / "bad.txt"
    p.write_text(text)
    with pytest.raises(InstanceError) as info:
        read_op(p)
    assert info.value.field == field and problem in str(info.value)


def test_unrecognised_and_missing_files(tmp_path):
    p = tmp_path / "x.txt"
    p.write_text("hello world again\n")
    with pytest.raises(InstanceError, match="unrecognised header"):
        read_orienteering(p)
    with pytest.raises(InstanceError, match="file not found"):
        instance_from_chao(tmp_path / "missing.txt")
    with pytest.raises(InstanceError, match="expected 'top' or 'op'"):
        read_orienteering(TOP_DIR / "p1.2.a.txt", fmt="vrp")


def test_crlf_and_tabs_are_fine(tmp_path):
    p = tmp_path / "crlf.txt"
    p.write_bytes(b"n 2\r\nm 1\r\ntmax 5\r\n0\t0\t0\r\n3\t4\t0\r\n")
    d = read_top(p)
    assert d.distance(0, 1) == 5.0


# ---------------------------------------------------------------------------------------------
# TNTP folders
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("folder", "net", "node", "crs", "unit", "drop"), [
    ("SiouxFalls", "SiouxFalls_net.tntp", "SiouxFalls_node.tntp", "lonlat", "m", False),
    ("Berlin-Friedrichshain", "friedrichshain-center_net.tntp", "friedrichshain-center_node.tntp", "xy", "mi",
     True),
    ("Anaheim", "Anaheim_net.tntp", "anaheim_nodes.geojson", "lonlat", "m", True),
    ("Chicago-Sketch", "ChicagoSketch_net.tntp", "ChicagoSketch_node.tntp", "xy", "ft", True),
])
def test_find_tntp_files_knows_the_shipped_networks(folder, net, node, crs, unit, drop):
    f = find_tntp_files(TNTP / folder)
    assert (f.net_file.name, f.node_file.name, f.crs, f.coord_unit, f.drop_connectors, f.source) == (
        net, node, crs, unit, drop, "known")
    net_file, node_file, crs_guess, unit_guess = f[:4]
    assert (net_file, crs_guess, unit_guess) == (f.net_file, crs, unit)


def test_find_tntp_files_reads_the_readme_units(tmp_path):
    """An unknown network: units come from README '## Units' (Chicago's says feet / miles)."""
    src = TNTP / "Chicago-Sketch"
    shutil.copy(src / "ChicagoSketch_net.tntp", tmp_path / "Elsewhere_net.tntp")
    shutil.copy(src / "ChicagoSketch_node.tntp", tmp_path / "Elsewhere_node.tntp")
    shutil.copy(src / "README.md", tmp_path / "README.md")
    f = find_tntp_files(tmp_path)
    assert (f.crs, f.coord_unit, f.length_unit, f.source) == ("xy", "ft", "mi", "readme")
    (tmp_path / "README.md").unlink()
    f = find_tntp_files(tmp_path)
    assert (f.crs, f.source) == ("xy", "guess")        # state-plane feet are out of lon/lat range


@pytest.mark.parametrize(("net", "node", "trips"), [
    ("Birmingham_Net.tntp", "Birmingham_Nodes.tntp", "Birmingham_Trips.tntp"),       # capitals, plural
    ("Goldcoast_network_2016_01.tntp", "Goldcoast_nodes_2016_01.tntp", "Goldcoast_trips_2016_01.tntp"),
])
def test_find_tntp_files_takes_the_collections_other_file_names(tmp_path, net, node, trips):
    """File names of the TransportationNetworks collection beside ``NAME_net.tntp``/``NAME_node.tntp``."""
    src = TNTP / "Chicago-Sketch"
    shutil.copy(src / "ChicagoSketch_net.tntp", tmp_path / net)
    shutil.copy(src / "ChicagoSketch_node.tntp", tmp_path / node)
    (tmp_path / trips).write_text("")
    f = find_tntp_files(tmp_path)
    assert (f.net_file.name, f.node_file.name) == (net, node)


def test_find_tntp_files_errors(tmp_path):
    with pytest.raises(InstanceError, match="not a directory"):
        find_tntp_files(tmp_path / "nowhere")
    with pytest.raises(InstanceError, match=r"exactly one \*_net.tntp, found none"):
        find_tntp_files(tmp_path)
    (tmp_path / "A_net.tntp").write_text("")
    with pytest.raises(InstanceError, match="node file"):
        find_tntp_files(tmp_path)
    (tmp_path / "B_net.tntp").write_text("")
    with pytest.raises(InstanceError, match="A_net.tntp, B_net.tntp"):
        find_tntp_files(tmp_path)


def test_explicit_uavs_reproduce_the_paper_sioux_instance():
    d = TNTP / "SiouxFalls"
    inst = instance_from_tntp(d / "SiouxFalls_net.tntp", d / "SiouxFalls_node.tntp", uavs="4:22,22:4")
    ref = sioux_falls()
    assert inst.network == ref.network and inst.uavs == ref.uavs and inst.weights == ref.weights
    assert inst.decay == ref.decay and inst.name == "SiouxFalls"


@pytest.mark.parametrize(("folder", "name", "kw"), [
    ("Berlin-Friedrichshain", "berlin-friedrichshain", {}), ("Anaheim", "anaheim", {}),
    # reach 0.75 picks 535 <-> 700 in Chicago, where no two pair-disjoint paths fit (cpsat proves it)
    ("Chicago-Sketch", "chicago-sketch", {"reach": 0.5})])
def test_shipped_tntp_instances_are_reproducible(folder, name, kw):
    """instances/NAME.json == instance_from_tntp_dir(data/tntp/FOLDER, name=NAME, **kw), see docs."""
    shipped = load_instance(ROOT / "instances" / f"{name}.json")
    assert instance_from_tntp_dir(TNTP / folder, name=name, **kw) == shipped


#: plausible edge-length ranges (m) and sizes of the shipped networks
SHIPPED_TNTP = [
    ("berlin-friedrichshain", 200, 339, 5, 700, 0.75),
    ("anaheim", 378, 796, 50, 3200, 0.75),
    ("chicago-sketch", 546, 2176, 100, 65_000, 0.5),
]


@pytest.mark.parametrize(("name", "n_nodes", "n_edges", "lo", "hi", "frac"), SHIPPED_TNTP)
def test_shipped_tntp_instances_are_plausible(name, n_nodes, n_edges, lo, hi, frac):
    inst = load_instance(ROOT / "instances" / f"{name}.json")
    net = inst.network
    lengths = [e.length for e in net.edges]
    assert (len(net.nodes), net.n_edges) == (n_nodes, n_edges)
    assert lo <= min(lengths) and max(lengths) <= hi
    assert len(inst.uavs) == 2 and inst.uavs[0].speed == PAPER_SPEED and inst.decay == 900.0
    (s, e), (e2, s2) = [(u.start, u.end) for u in inst.uavs]
    assert (s, e) == (s2, e2) and s != e
    ids, dist = shortest_lengths(net)
    d_se, d_es = dist[ids.index(s), ids.index(e)], dist[ids.index(e), ids.index(s)]
    reach = inst.uavs[0].speed * inst.uavs[0].budget
    assert max(d_se, d_es) <= frac * reach + 1e-6          # feasible with slack
    diameter = dist[np.isfinite(dist)].max()
    assert min(d_se, d_es) >= 0.7 * min(frac * reach, diameter)      # ... and far apart


@pytest.mark.parametrize(("name", "zones"),
                         [("berlin-friedrichshain", 23), ("anaheim", 38), ("chicago-sketch", 387)])
def test_shipped_tntp_instances_have_no_zone_connectors(name, zones):
    net = load_instance(ROOT / "instances" / f"{name}.json").network
    assert min(n.id for n in net.nodes) > zones


def test_berlin_zero_length_connectors_are_dropped_even_with_coordinate_lengths():
    d = TNTP / "Berlin-Friedrichshain"
    net = network_from_tntp(d / "friedrichshain-center_net.tntp", d / "friedrichshain-center_node.tntp",
                            crs="xy", coord_unit="mi", lengths="coords")
    assert net.n_edges == 523 - 184
    kept = network_from_tntp(d / "friedrichshain-center_net.tntp", d / "friedrichshain-center_node.tntp",
                             crs="xy", coord_unit="mi", lengths="coords", drop_zero_length=False)
    assert kept.n_edges == 523


def test_berlin_coordinates_are_in_miles():
    """Length column (m) / coordinate distance (mi -> m) is ~1 on the road links."""
    d = TNTP / "Berlin-Friedrichshain"
    a = network_from_tntp(d / "friedrichshain-center_net.tntp", d / "friedrichshain-center_node.tntp",
                          crs="xy", coord_unit="mi", lengths="coords")
    b = network_from_tntp(d / "friedrichshain-center_net.tntp", d / "friedrichshain-center_node.tntp",
                          crs="xy", coord_unit="mi", lengths="tntp", length_unit="m")
    ratio = np.array([eb.length / ea.length for ea, eb in zip(a.edges, b.edges, strict=True)])
    assert 0.98 < np.median(ratio) < 1.01
    assert np.percentile(ratio, 25) > 0.97 and np.percentile(ratio, 75) < 1.01


def test_chicago_length_column_is_a_fixed_fraction_of_coordinate_distance():
    d = TNTP / "Chicago-Sketch"
    files = (d / "ChicagoSketch_net.tntp", d / "ChicagoSketch_node.tntp")
    a = network_from_tntp(*files, crs="xy", coord_unit="ft")
    b = network_from_tntp(*files, crs="xy", coord_unit="ft", lengths="tntp", length_unit="mi")
    ratio = np.array([eb.length / ea.length for ea, eb in zip(a.edges, b.edges, strict=True)])
    assert np.allclose(ratio, 0.967, atol=0.002)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"speed": 0}, "speed"),
    ({"budget": -1}, "budget"),
    ({"decay": float("nan")}, "decay"),
    ({"weight": -1.0}, "weight"),
    ({"reach": 0}, "reach"),
    ({"uavs": "4:99"}, "uav1.end"),
    ({"uavs": "4-22"}, "uavs"),
    ({"uavs": "auto", "n_uavs": 0}, "n_uavs"),
    ({"crs": "utm"}, "crs"),
    ({"coord_unit": "furlong", "crs": "xy"}, "coord_unit"),
    ({"lengths": "osm"}, "lengths"),
])
def test_instance_from_tntp_rejects_bad_parameters(kwargs, field):
    d = TNTP / "SiouxFalls"
    with pytest.raises(InstanceError) as info:
        instance_from_tntp(d / "SiouxFalls_net.tntp", d / "SiouxFalls_node.tntp", **kwargs)
    assert info.value.field == field


def test_parse_uavs_and_far_apart_pair(make_instance):
    assert parse_uavs("4:22, 22:4") == [(4, 22), (22, 4)]
    # a path 1-2-3-4 of 100 m links: the ends are farthest apart; with reach 250 m, 1 and 3
    net = make_instance([(1, 2, 100), (2, 3, 100), (3, 4, 100)]).network
    assert far_apart_pair(net, 1000.0) == (1, 4)
    assert far_apart_pair(net, 250.0) == (1, 3)
    with pytest.raises(InstanceError, match="no two vertices"):
        far_apart_pair(net, 50.0)


def test_far_apart_pair_on_large_networks_samples_starts():
    net = load_instance(ROOT / "instances" / "chicago-sketch.json").network
    s, e = far_apart_pair(net, 22_500.0, max_nodes=50)
    ids, dist = shortest_lengths(net)
    d_se, d_es = dist[ids.index(s), ids.index(e)], dist[ids.index(e), ids.index(s)]
    assert min(d_se, d_es) >= 20_000 and max(d_se, d_es) <= 22_500


def test_known_table_covers_the_data_folders():
    stems = {p.name[: -len("_net.tntp")] for p in TNTP.glob("*/*_net.tntp")}
    assert stems == set(KNOWN_TNTP)


# ---------------------------------------------------------------------------------------------
# Parsing text apart from reading files
# ---------------------------------------------------------------------------------------------


def test_parse_functions_give_what_the_readers_give():
    top = TOP_DIR / "p1.2.a.txt"
    assert parse_top(top.read_text(), "p1.2.a") == read_top(top)
    assert parse_orienteering(top.read_text(), name="p1.2.a") == read_orienteering(top)
    op = OP_DIR / "tsiligirides_problem_2_budget_15.txt"
    assert parse_op(op.read_text(), op.stem) == read_op(op)
    sioux = TNTP / "SiouxFalls"
    net = (sioux / "SiouxFalls_net.tntp").read_text()
    assert parse_links(net) == read_links(sioux / "SiouxFalls_net.tntp")
    assert parse_metadata(net)["NUMBER OF ZONES"] == "24"
    assert parse_node_table((sioux / "SiouxFalls_node.tntp").read_text()) == read_nodes(sioux / "SiouxFalls_node.tntp")
    geo = TNTP / "Anaheim" / "anaheim_nodes.geojson"
    assert parse_node_geojson(geo.read_text()) == read_nodes(geo)
    trips = sioux / "SiouxFalls_trips.tntp"
    assert parse_od(trips.read_text()) == read_od(trips)
    units = parse_units_section((TNTP / "Chicago-Sketch" / "README.md").read_text())
    assert "feet" in units["Coordinates"].lower() and units["Distance"].lower().startswith("mile")


def test_parse_errors_name_the_source_given():
    with pytest.raises(InstanceError) as info:
        parse_top("n 2\nm 1\ntmax 5\n0 0 x\n1 1 0\n", src="inline.txt")
    assert (info.value.source, info.value.field) == ("inline.txt", "line 4")
    with pytest.raises(InstanceError, match=r"^<text>: line 2: not a link row"):
        parse_links("1 2 3 4 5 ;\n1 x 3 4 5 ;\n")
    with pytest.raises(InstanceError, match="expected 'Origin <node>'"):
        parse_od("Origin x\n1 : 5.0;\n", "t.tntp")
    with pytest.raises(InstanceError, match=r"t.tntp: line 2: bad demand entry '2 : many'"):
        parse_od("Origin 1\n2 : many;\n", "t.tntp")
    with pytest.raises(InstanceError, match="file not found"):
        read_od(TNTP / "nowhere_trips.tntp")


# ---------------------------------------------------------------------------------------------
# Decay constant of the orienteering instances (top-dp)
# ---------------------------------------------------------------------------------------------


def test_chao_decay_defaults_to_the_budget_and_can_be_set():
    assert instance_from_chao(TOP_DIR / "p1.2.a.txt").decay == 2.5                  # tmax
    assert instance_from_chao(OP_DIR / "tsiligirides_problem_2_budget_15.txt").decay == 15.0
    assert instance_from_chao(TOP_DIR / "p1.2.a.txt", decay=10.0).decay == 10.0


@pytest.mark.parametrize("decay", [0.0, -1.0, float("nan"), float("inf")])
def test_chao_rejects_a_bad_decay(decay):
    with pytest.raises(InstanceError) as info:
        instance_from_chao(TOP_DIR / "p1.2.a.txt", decay=decay)
    assert info.value.field == "decay" and info.value.source.endswith("p1.2.a.txt")
