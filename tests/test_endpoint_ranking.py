"""The importer's pair ranking in blocks and its edge connectivity equal the whole-matrix and
networkx computations they replace."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from taopdp.importers import endpoints
from taopdp.importers.endpoints import _PairGraph, _ranked_pairs
from taopdp.network import Edge, Node, RoadNetwork


def _random_graph(seed: int, n: int = 40, m: int = 120):
    rng = np.random.default_rng(seed)
    arcs = {}
    for _ in range(m):
        a, b = rng.integers(0, n, 2)
        if a != b:
            arcs[int(a), int(b)] = float(rng.integers(1, 6))   # integer lengths: many ties
    t, h = zip(*arcs, strict=True)
    return csr_matrix((list(arcs.values()), (t, h)), shape=(n, n)), arcs


def _whole_matrix(g, rows, reach, max_tries):
    fwd = dijkstra(g, directed=True, indices=rows)
    back = dijkstra(g.T.tocsr(), directed=True, indices=rows)
    score = np.where(np.maximum(fwd, back) <= reach, np.minimum(fwd, back), -1.0)
    score[np.arange(len(rows)), rows] = -1.0
    flat = score.ravel()
    cand = np.flatnonzero(flat > 0)
    return score.max(), cand[np.lexsort((cand, -flat[cand]))][:max_tries]


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("block_floats", [1, 50, 10**6])
def test_ranking_in_blocks_is_the_whole_matrix_ranking(seed, block_floats, monkeypatch):
    g, _ = _random_graph(seed)
    rows = np.arange(0, 40, 1 + seed % 3)
    monkeypatch.setattr(endpoints, "RANK_FLOATS", block_floats)
    for reach, tries in ((8.0, 5), (12.0, 30), (1e9, 2000)):
        best, order = _ranked_pairs(g, rows, reach, tries)
        ref_best, ref_order = _whole_matrix(g, rows, reach, tries)
        assert best == ref_best
        np.testing.assert_array_equal(order, ref_order)


@pytest.mark.parametrize("seed", range(5))
def test_edge_connectivity_is_networkx_local_edge_connectivity(seed):
    _, arcs = _random_graph(seed, n=30, m=90)
    ids = tuple(sorted({v for ab in arcs for v in ab}))
    net = RoadNetwork(tuple(Node(v, float(v), 0.0) for v in ids),
                      tuple(Edge(f"{a}-{b}", a, b, ln) for (a, b), ln in arcs.items()), crs="xy")
    pg = _PairGraph(net, ids)
    und = nx.Graph((a, b) for a, b in arcs)
    for s in ids[:6]:
        assert pg.degree(s) == und.degree(s)
        for e in ids[-6:]:
            if s != e:
                assert pg.edge_connectivity(s, e) == nx.connectivity.local_edge_connectivity(und, s, e)
