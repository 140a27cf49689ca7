"""`taopdp import-tntp` on a city you bring (issue 9): header counts and truncated rows, units
cross-checked against the length column, automatic UAV ends that admit a feasible plan."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from taopdp.errors import InstanceError
from taopdp.importers import far_apart_pair, instance_from_tntp_dir
from taopdp.importers.endpoints import disjoint_routes
from taopdp.instance import load_instance
from taopdp.network import Edge, Node, RoadNetwork
from taopdp.readers.tntp import parse_links, parse_node_table

ROOT = Path(__file__).resolve().parent.parent
TNTP = ROOT / "data" / "tntp"
SIOUX_NET = (TNTP / "SiouxFalls" / "SiouxFalls_net.tntp").read_text()


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    code = "import sys; from taopdp.cli import main; sys.argv = ['taopdp', *sys.argv[1:]]; main()"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def renamed_copy(src: str, stem: str, dst: Path, new: str = "Mystery") -> Path:
    """A TNTP folder as a user brings it: the files of ``src`` under a name no table knows."""
    dst.mkdir()
    for f in (TNTP / src).iterdir():
        shutil.copy(f, dst / f.name.replace(stem, new))
    return dst


# ---- header counts and truncated rows ----------------------------------------------------------

@pytest.mark.parametrize("cut", [1500, 1700, 1900, 2000, 2100, 3000, len(SIOUX_NET.encode()) - 3])
def test_truncated_net_file_is_refused(cut):
    text = SIOUX_NET.encode()[:cut].decode()
    with pytest.raises(InstanceError, match=r"net.tntp: line \d+: .*(truncated|announces 76 links)"):
        parse_links(text, "net.tntp")


def test_cut_after_2000_bytes_cli(tmp_path):
    """The reported defect: imported as '22 nodes, 46 edges', exit 0."""
    folder = tmp_path / "cut"
    shutil.copytree(TNTP / "SiouxFalls", folder)
    (folder / "SiouxFalls_net.tntp").write_bytes(SIOUX_NET.encode()[:2000])
    res = _cli("import-tntp", str(folder), "-o", "x.json", cwd=tmp_path)
    assert res.returncode == 2
    line = res.stderr.strip()
    assert "\n" not in line and line.startswith("error: ") and "SiouxFalls_net.tntp: line 55" in line
    assert "truncated" in line and not (tmp_path / "x.json").exists()


def test_header_count_differs():
    extra = SIOUX_NET.rstrip("\n") + "\n\t24\t1\t100\t2\t2\t0.15\t4\t0\t0\t1\t;\n"
    with pytest.raises(InstanceError, match=r"announces 76 links .* but 77 link rows"):
        parse_links(extra, "net.tntp")
    fewer_nodes = SIOUX_NET.replace("<NUMBER OF NODES> 24", "<NUMBER OF NODES> 20")
    with pytest.raises(InstanceError, match=r"<NUMBER OF NODES>: the header announces 20 nodes .* 24 distinct"):
        parse_links(fewer_nodes, "net.tntp")
    with pytest.raises(InstanceError, match=r"<NUMBER OF LINKS>: not an integer"):
        parse_links(SIOUX_NET.replace("<NUMBER OF LINKS> 76", "<NUMBER OF LINKS> many"), "net.tntp")


@pytest.mark.parametrize("bad, what", [("nan", "capacity"), ("-5", "capacity"), ("inf", "capacity")])
def test_non_finite_or_negative_numbers(bad, what):
    text = SIOUX_NET.replace("25900.20064", bad, 1)
    with pytest.raises(InstanceError, match=rf"line \d+: {what} must be a finite number >= 0"):
        parse_links(text, "net.tntp")


def test_row_without_terminator():
    lines = SIOUX_NET.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.strip().startswith("5\t"))
    lines[k] = lines[k].replace(";", "")
    with pytest.raises(InstanceError, match=rf"line {k + 1}: row does not end in ';'"):
        parse_links("\n".join(lines), "net.tntp")


def test_truncated_node_file():
    text = (TNTP / "SiouxFalls" / "SiouxFalls_node.tntp").read_text()
    assert len(parse_node_table(text)) == 24
    cut = text[: text.index("-96.7509")]                     # "23\t" left on the last line
    with pytest.raises(InstanceError, match=r"line 24: not a node row .*truncated"):
        parse_node_table(cut, "node.tntp")
    with pytest.raises(InstanceError, match=r"line 3: row does not end in ';'"):
        parse_node_table(text.replace("43.60581298\t;", "43.60581298"), "node.tntp")
    with pytest.raises(InstanceError, match=r"node 2 listed twice"):
        parse_node_table(text.replace("3\t-96.77", "2\t-96.77"), "node.tntp")


# ---- units: planar coordinates that look like lon/lat ------------------------------------------

def test_planar_coordinates_in_lonlat_range_are_inferred(tmp_path):
    """Berlin-Friedrichshain under a name no table knows: coordinates 0-2.4 (1 unit ~ 1 mile),
    length column in metres. Before: read as lon/lat, edges of 0.15-42 km."""
    folder = renamed_copy("Berlin-Friedrichshain", "friedrichshain-center", tmp_path / "b")
    notes: list[str] = []
    inst = instance_from_tntp_dir(folder, notes=notes)
    shipped = load_instance(ROOT / "instances" / "berlin-friedrichshain.json")
    assert [e.id for e in inst.network.edges] == [e.id for e in shipped.network.edges]
    assert [round(e.length, 6) for e in inst.network.edges] == [round(e.length, 6) for e in shipped.network.edges]
    assert len(notes) == 1 and "planar mi, length column in m" in notes[0] and "--coord-unit" in notes[0]
    res = _cli("import-tntp", str(folder), "-o", "b.json", cwd=tmp_path)
    assert res.returncode == 0 and "note: units inferred" in res.stderr, res.stderr


def test_an_unknown_folder_imports_like_the_known_one(tmp_path):
    """Anaheim under a new name (no table entry): README units (feet), GeoJSON lon/lat nodes, zone
    connectors dropped because <FIRST THRU NODE> is 39: the shipped network and UAV ends."""
    folder = renamed_copy("Anaheim", "Anaheim", tmp_path / "a")
    inst = instance_from_tntp_dir(folder)
    shipped = load_instance(ROOT / "instances" / "anaheim.json")
    assert [(e.id, round(e.length, 6)) for e in inst.network.edges] == \
        [(e.id, round(e.length, 6)) for e in shipped.network.edges]
    assert [(u.start, u.end) for u in inst.uavs] == [(u.start, u.end) for u in shipped.uavs]


def test_disagreeing_units_are_refused_with_the_override(tmp_path):
    """Sioux Falls' length column is the free-flow time: no reading agrees, so the importer asks."""
    folder = renamed_copy("SiouxFalls", "SiouxFalls", tmp_path / "s")
    res = _cli("import-tntp", str(folder), "-o", "s.json", cwd=tmp_path)
    assert res.returncode == 2 and not (tmp_path / "s.json").exists()
    line = res.stderr.strip()
    assert "\n" not in line and "units: coordinate distances and the length column disagree" in line
    assert "--crs lonlat" in line and "ratio 0.27" in line
    inst = instance_from_tntp_dir(folder, crs="lonlat")           # the override is trusted
    assert inst.network.n_edges == 76


def test_known_and_readme_units_still_agree():
    for d in ("Anaheim", "Chicago-Sketch", "Berlin-Friedrichshain"):
        from taopdp.importers.tntp_folder import check_units, find_tntp_files

        found = find_tntp_files(TNTP / d)
        assert check_units(found._replace(source="readme")) == (found._replace(source="readme"), "")


# ---- automatic UAV ends --------------------------------------------------------------------------

def spur_network() -> RoadNetwork:
    """A 6-ring 1..6 (edges of 1 km) with a 3 km two-way spur 6 -> 7: the farthest pair is (7, x),
    but both UAVs would have to share the road 6-7 (eq. 5)."""
    links = [(1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 1)]
    edges = [Edge(f"{a}-{b}", a, b, 1000.0) for a, b in links] + [Edge(f"{b}-{a}", b, a, 1000.0) for a, b in links]
    edges += [Edge("6-7", 6, 7, 3000.0), Edge("7-6", 7, 6, 3000.0)]
    nodes = tuple(Node(i, float(i), 0.0) for i in range(1, 8))
    return RoadNetwork(nodes, tuple(edges), crs="xy")


def test_endpoints_joined_through_a_single_road_are_avoided():
    net = spur_network()
    old = far_apart_pair(net, 10_000.0)
    assert 7 in old and disjoint_routes(net, *old, 2, 10_000.0) is None
    s, e = far_apart_pair(net, 10_000.0, n_uavs=2, flight_range=10_000.0)
    assert 7 not in (s, e)
    routes = disjoint_routes(net, s, e, 2, 10_000.0)
    assert routes is not None and routes[0][0] == s and routes[1][0] == e
    pairs = [frozenset(p) for r in routes for p in zip(r, r[1:], strict=False)]
    assert len(pairs) == len(set(pairs))                       # eq. 5
    assert far_apart_pair(net, 10_000.0, n_uavs=1, flight_range=10_000.0) == old   # one UAV: the spur is fine


def test_endpoints_within_budget_or_a_clear_error():
    net = spur_network()
    # 2 UAVs on the ring need 6 km together: a 2.5 km range admits none
    with pytest.raises(InstanceError, match=r"uavs: none of the \d+ vertex pairs .* share no road .* fit in 2500 m"):
        far_apart_pair(net, 2500.0, n_uavs=2, flight_range=2500.0)
    with pytest.raises(InstanceError, match="none of"):
        far_apart_pair(net, 10_000.0, n_uavs=3, flight_range=10_000.0)   # degree 2 everywhere on the ring


def test_shipped_anaheim_reproduces(tmp_path):
    res = _cli("import-tntp", str(TNTP / "Anaheim"), "--name", "anaheim", "-o", "a.json", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "a.json").read_text() == (ROOT / "instances" / "anaheim.json").read_text()


def test_chicago_default_reach_picks_a_feasible_pair():
    """At the default reach 0.75 the old pick (535, 700) admits no two road-disjoint routes (the
    shipped instance had to use --reach 0.5); the importer now takes the next feasible pair."""
    net = load_instance(ROOT / "instances" / "chicago-sketch.json").network
    rng = 1000.0 / 60.0 * 1800.0
    old = far_apart_pair(net, 0.75 * rng)
    assert old == (535, 700) and disjoint_routes(net, *old, 2, rng) is None
    new = far_apart_pair(net, 0.75 * rng, n_uavs=2, flight_range=rng)
    assert new != old and disjoint_routes(net, *new, 2, rng) is not None


def trap_network() -> RoadNetwork:
    """The shortest route 1-2-3-4 blocks every second route; 1-2-4 and 4-3-1 share no road."""
    links = [(1, 2, 1.0), (2, 3, 1.0), (3, 4, 1.0), (1, 3, 2.5), (2, 4, 2.5)]
    edges = [Edge(f"{a}-{b}", a, b, ln) for a, b, ln in links] + [Edge(f"{b}-{a}", b, a, ln) for a, b, ln in links]
    return RoadNetwork(tuple(Node(i, float(i), 0.0) for i in range(1, 5)), tuple(edges), crs="xy")


def test_exact_check_finds_routes_the_greedy_one_misses():
    net = trap_network()
    assert disjoint_routes(net, 1, 4, 2, 100.0, exact=False) is None
    routes = disjoint_routes(net, 1, 4, 2, 100.0)
    assert routes is not None and routes[0][0] == 1 and routes[0][-1] == 4 and routes[1][0] == 4
    pairs = [frozenset(p) for r in routes for p in zip(r, r[1:], strict=False)]
    assert len(pairs) == len(set(pairs)) == 4
    assert disjoint_routes(net, 1, 4, 2, 3.0) is None              # each route needs 3.5 m


def test_three_uavs_on_sioux_falls():
    net = load_instance(ROOT / "instances" / "sioux.json").network
    routes = disjoint_routes(net, 4, 22, 3, 30_000.0)
    assert routes is not None and [r[0] for r in routes] == [4, 4, 22]
    pairs = [frozenset(p) for r in routes for p in zip(r, r[1:], strict=False)]
    assert len(pairs) == len(set(pairs))
    lengths = {(e.tail, e.head): e.length for e in net.edges}
    assert all(sum(lengths[p] for p in zip(r, r[1:], strict=False)) <= 30_000.0 for r in routes)
