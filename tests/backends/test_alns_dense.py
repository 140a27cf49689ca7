"""The dense (TOP) engine of ``alns`` (taopdp.backends.alns.dense) against plain recounts.

``DenseEngine.replace`` picks the best exchange of a visited vertex for a free one from the three
cheapest insertion positions per candidate; here it is checked against a scan of every
(removed vertex, position, candidate) triple. ``DenseEngine.insert`` updates the cached insertion
costs of the route in place; here they are checked against a recount after every insertion.
"""

from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest

from taopdp.backends.alns.dense import DenseEngine
from taopdp.backends.alns.problem import FastProblem
from taopdp.backends.heuristic import evaluators
from taopdp.backends.heuristic.start import start_routes
from taopdp.backends.problem import ProblemData
from taopdp.formulations import get_formulation
from taopdp.importers import instance_from_chao

CHAO = Path(__file__).resolve().parents[2] / "data" / "benchmarks" / "top_chao1996"


def _engine(name: str) -> DenseEngine:
    inst = instance_from_chao(CHAO / f"{name}.txt")
    data = ProblemData.build(inst, get_formulation("top").declare())
    problem = FastProblem(data)
    prizes = evaluators.compile_objective(data.declaration, problem).prizes
    assert prizes is not None
    engine = DenseEngine(problem, prizes)
    engine.set_routes(start_routes(problem))
    return engine


def _replace_by_scan(engine: DenseEngine, k: int) -> list[int] | None:
    """The route ``k`` that ``replace`` should make (``None``: no exchange), from every triple."""
    r, D = engine.routes[k], engine.Dl
    best, where = 0.0, None
    for i in range(1, len(r) - 1):                  # remove r[i]
        save = D[r[i - 1]][r[i]] + D[r[i]][r[i + 1]] - D[r[i - 1]][r[i + 1]]
        room = engine.budget[k] - engine.length[k] + save
        for c in np.flatnonzero(engine.free):
            gain = engine.cprize[c] - engine.prize[r[i]]
            if not gain > best:
                continue
            v = int(engine.cand[c])
            costs = [D[r[p]][v] + D[v][r[p + 1]] - D[r[p]][r[p + 1]] if p not in (i - 1, i) else math.inf
                     for p in range(len(r) - 1)]
            pos = int(np.argmin(costs))
            if costs[pos] <= room:
                best, where = gain, (i, pos, v)
    if where is None:
        return None
    i, pos, v = where
    new = r[:pos + 1] + [v] + r[pos + 1:]
    out = r[i]
    new.remove(out)
    return new if engine.route_length(new) <= engine.budget[k] else None


@pytest.mark.parametrize("name", ["p4.3.e", "p7.2.n", "p5.3.w"])
def test_replace_is_the_best_exchange(name):
    """On random plans (noisy fills after random removals), every route's exchange equals the
    scan's, in value and in the route made."""
    engine = _engine(name)
    gen, rng = np.random.default_rng(5), random.Random(5)
    checked = 0
    for _ in range(12):
        engine.fill(gen, 0.5)
        for k in range(len(engine.routes)):
            expect = _replace_by_scan(engine, k)
            engine.settled[k][1] = False
            value = engine.value()
            made = engine.replace(k)
            assert made is (expect is not None)
            if made:
                assert engine.routes[k] == expect
                assert engine.value() > value
                checked += 1
        engine.random_removal(rng)
    assert checked > 0


@pytest.mark.parametrize("name", ["p4.2.o", "p6.3.n"])
def test_insertion_keeps_cached_costs(name):
    """After each insertion of a fill the route's cached insertion costs equal a recount."""
    engine = _engine(name)
    for k in range(len(engine.routes)):
        engine._delta(k)
    inserted = 0
    while True:
        before = [list(r) for r in engine.routes]
        d = engine._delta(0)
        ok = (d <= engine.budget[0] - engine.length[0]) & engine.free
        if not ok.any():
            break
        i, c = divmod(int(np.argmax(np.where(ok, engine.cprize / np.maximum(d, 1e-9), -1.0))), d.shape[1])
        engine.insert(0, i, int(engine.cand[c]))
        inserted += 1
        assert engine.routes[0] == before[0][:i + 1] + [int(engine.cand[c])] + before[0][i + 1:]
        cached = engine.delta[0]
        assert cached is not None
        engine.delta[0] = None
        assert np.array_equal(cached, engine._delta(0))
        assert engine.length[0] == pytest.approx(engine.route_length(engine.routes[0]))
    assert inserted > 5
