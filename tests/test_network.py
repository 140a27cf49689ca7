"""RoadNetwork: validation, lookups (reverse edges, undirected pairs), distances; TNTP network build."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from taopdp.errors import InstanceError
from taopdp.importers import lanes_from_capacity, network_from_tntp
from taopdp.network import EARTH_RADIUS_M, Edge, Node, RoadNetwork, great_circle_m

SIOUX = Path(__file__).resolve().parent.parent / "data" / "tntp" / "SiouxFalls"
NODES = (Node(1, 0.0, 0.0), Node(2, 3.0, 4.0), Node(3, 6.0, 0.0))


def _net(*edges, crs="xy"):
    return RoadNetwork(NODES, tuple(edges), crs=crs)


@pytest.mark.parametrize(("edges", "message"), [
    ((Edge("a", 1, 2, 5.0), Edge("a", 2, 1, 5.0)), "duplicate edge id 'a'"),
    ((Edge("a", 1, 9, 5.0),), "unknown node 9"),
    ((Edge("a", 1, 1, 5.0),), "self-loop at node 1"),
    ((Edge("a", 1, 2, -1.0),), "invalid length -1.0"),
    ((Edge("a", 1, 2, math.nan),), "invalid length nan"),
    ((Edge("a", 1, 2, math.inf),), "invalid length inf"),
    ((Edge("a", 1, 2, 5.0), Edge("b", 1, 2, 6.0)), "edge 'b' duplicates edge 'a'"),
])
def test_invalid_networks(edges, message):
    with pytest.raises(ValueError, match=message):
        _net(*edges)


def test_bad_crs_and_duplicate_nodes():
    with pytest.raises(ValueError, match="crs must be"):
        RoadNetwork(NODES, (), crs="utm")
    with pytest.raises(ValueError, match="duplicate node ids"):
        RoadNetwork((Node(1, 0, 0), Node(1, 1, 1)), ())


def test_zero_length_edge_is_allowed():
    assert _net(Edge("a", 1, 2, 0.0)).edges[0].length == 0.0


def test_lookups_reverse_and_pairs():
    net = _net(Edge("12", 1, 2, 5.0), Edge("23", 2, 3, 5.0), Edge("21", 2, 1, 5.0), Edge("31", 3, 1, 6.0))
    assert net.n_edges == 4 and net.node_ids == (1, 2, 3)
    assert net.edge_index(1, 2) == 0 and net.edge_index(2, 1) == 2 and net.edge_index(1, 3) is None
    assert net.reverse == (2, None, 0, None)
    assert net.pair_id == (0, 1, 0, 3)          # {1,2} shares one pair id; one-way edges keep their own
    assert net.out_edges == {1: (0,), 2: (1, 2), 3: (3,)}
    assert net.in_edges == {1: (2, 3), 2: (0,), 3: (1,)}
    assert net.edge_by_id == {"12": 0, "23": 1, "21": 2, "31": 3}
    assert net.node_by_id[2] == Node(2, 3.0, 4.0)


def test_distances():
    assert _net().distance(1, 2) == 5.0
    # one degree of latitude on a sphere of radius 6,371 km
    assert great_circle_m(0.0, 0.0, 0.0, 1.0) == pytest.approx(EARTH_RADIUS_M * math.pi / 180, rel=1e-12)
    assert great_circle_m(10.0, 50.0, 10.0, 50.0) == 0.0
    ll = RoadNetwork((Node(1, -96.77, 43.61), Node(2, -96.71, 43.61)), (), crs="lonlat")
    # along a parallel: ~ R cos(lat) dlon
    along = EARTH_RADIUS_M * math.cos(math.radians(43.61)) * math.radians(0.06)
    assert ll.distance(1, 2) == pytest.approx(along, rel=1e-4)


def test_sioux_falls_network(sioux):
    """DESIGN §4: 24 nodes, 76 directed edges, great-circle lengths 0.23-3.74 miles, all two-way."""
    net = sioux.network
    assert (len(net.nodes), net.n_edges, net.crs) == (24, 76, "lonlat")
    lengths = [e.length for e in net.edges]
    assert min(lengths) / 1609.344 == pytest.approx(0.23, abs=0.005)
    assert max(lengths) / 1609.344 == pytest.approx(3.74, abs=0.005)
    assert all(r is not None for r in net.reverse)
    assert len(set(net.pair_id)) == 38
    for k, e in enumerate(net.edges):
        assert e.length == pytest.approx(net.distance(e.tail, e.head), rel=1e-12)
        assert net.edges[net.reverse[k]].length == pytest.approx(e.length, rel=1e-12)


def test_network_from_tntp_options():
    net = network_from_tntp(SIOUX / "SiouxFalls_net.tntp", SIOUX / "SiouxFalls_node.tntp", lengths="tntp",
                            length_unit="mi")
    # the length column of Sioux Falls is the free-flow time (README), 2..10, read as miles here
    assert {round(e.length / 1609.344) for e in net.edges} <= set(range(2, 11))
    for kwargs, field in (({"crs": "utm"}, "crs"), ({"coord_unit": "yd"}, "coord_unit"),
                          ({"length_unit": "yd"}, "length_unit"), ({"lengths": "osm"}, "lengths")):
        with pytest.raises(InstanceError) as info:
            network_from_tntp(SIOUX / "SiouxFalls_net.tntp", SIOUX / "SiouxFalls_node.tntp", **kwargs)
        assert info.value.field == field
    with pytest.raises(InstanceError, match="file not found"):
        network_from_tntp(SIOUX / "nope_net.tntp", SIOUX / "SiouxFalls_node.tntp")


def test_lanes_from_capacity():
    assert [lanes_from_capacity(c) for c in (0, 7499, 7500, 14999, 15000, 1e6)] == [1, 1, 2, 2, 3, 3]
