"""The compiled moves of the dense (TOP) engine of ``alns`` (taopdp.backends.alns.dense_jit)
against plain scans in Python.

Each move runs on random plans (random insertions after random removals on Chao instances) and
is checked against a scan of every alternative: the exchange ``replace`` makes gains what the
best (removed vertex, position, candidate) triple gains (and one of equal prize shortens the
route); after ``fill`` no free candidate fits anywhere; after ``two_opt`` no reversal and no
single-vertex move shortens the route; after ``relocate`` / ``cross`` none of their moves
shortens the plan; ``improve`` reaches a plan none of these moves changes. Every plan keeps the
budgets and the vertex-once rule, and the packed lengths equal a recount.
"""

from __future__ import annotations

import random
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from taopdp.backends.alns import dense_jit
from taopdp.backends.alns.dense import DenseEngine
from taopdp.backends.alns.problem import FastProblem
from taopdp.backends.heuristic import evaluators
from taopdp.backends.heuristic.start import start_routes
from taopdp.backends.problem import ProblemData
from taopdp.formulations import get_formulation
from taopdp.importers import instance_from_chao

CHAO = Path(__file__).resolve().parents[2] / "data" / "benchmarks" / "top_chao1996"
EPS = 1e-9


def _engine(name: str) -> DenseEngine:
    inst = instance_from_chao(CHAO / f"{name}.txt")
    data = ProblemData.build(inst, get_formulation("top").declare())
    problem = FastProblem(data)
    prizes = evaluators.compile_objective(data.declaration, problem).prizes
    assert prizes is not None
    engine = DenseEngine(problem, prizes)
    engine.set_routes(start_routes(problem))
    return engine


def _plans(name: str, n: int, seed: int = 5):
    """``n`` random plans of instance ``name``: after random removals each, free candidates in
    random order at random positions while they fit, with the packed arrays
    ``(engine, R, cnt, length, budget)``."""
    engine = _engine(name)
    rng = random.Random(seed)
    for _ in range(n):
        for _ in range(3):
            engine.random_removal(rng)
        for c in rng.sample(range(len(engine.cand)), len(engine.cand)):
            k = rng.randrange(len(engine.routes))
            r, v = engine.routes[k], int(engine.cand[c])
            p = rng.randrange(len(r) - 1)
            if engine.free[c] and engine.length[k] + _ins(engine.Dl, r, p, v) <= engine.budget[k]:
                r.insert(p + 1, v)
                engine.free[c] = False
                engine.length[k] = engine.route_length(r)
        _check(engine)
        yield (engine, *engine.pack())


def _check(engine: DenseEngine) -> None:
    """Budgets, vertex-once, lengths and the free set against a recount."""
    seen = [v for r in engine.routes for v in r[1:-1]]
    assert len(seen) == len(set(seen))
    free = np.ones(len(engine.cand), dtype=bool)
    free[[engine.pos[v] for v in seen]] = False
    assert (free == engine.free).all()
    for k, r in enumerate(engine.routes):
        assert (r[0], r[-1]) == engine.ends[k] or (len(r) == 2 and r[0] == r[1] == engine.ends[k][0])
        assert engine.length[k] == pytest.approx(engine.route_length(r), abs=1e-9)
        assert engine.length[k] <= engine.budget[k] + 1e-9


def _ins(D, r: list[int], p: int, v: int) -> float:
    return D[r[p]][v] + D[v][r[p + 1]] - D[r[p]][r[p + 1]]


def _best_exchange(engine: DenseEngine, k: int) -> float:
    """The gain of the best exchange of a visited vertex of route ``k`` for a free candidate
    (in its place or anywhere but next to it) that fits the budget, from every triple; 0 if none."""
    r, D = engine.routes[k], engine.Dl
    best = 0.0
    for i in range(1, len(r) - 1):
        save = D[r[i - 1]][r[i]] + D[r[i]][r[i + 1]] - D[r[i - 1]][r[i + 1]]
        room = engine.budget[k] - engine.length[k] + save
        for c in np.flatnonzero(engine.free):
            gain = engine.cprize[c] - engine.prize[r[i]]
            v = int(engine.cand[c])
            here = D[r[i - 1]][v] + D[v][r[i + 1]] - D[r[i - 1]][r[i + 1]]
            costs = [here] + [_ins(D, r, p, v) for p in range(len(r) - 1) if p not in (i - 1, i)]
            if gain > best and min(costs) <= room:
                best = gain
    return best


@pytest.mark.parametrize("name", ["p4.3.e", "p7.2.n", "p5.3.w"])
def test_replace_makes_the_best_exchange(name):
    """The prize gained is the best triple's; with no gain, an exchange shortens the route."""
    gained = 0
    for engine, R, cnt, length, budget in _plans(name, 10):
        for k in range(len(cnt)):
            expect = _best_exchange(engine, k)
            value, before = engine.value(), engine.length[k]
            made = dense_jit.replace(engine.D, engine.cand, engine.cpos, engine.cprize, R, cnt, length, budget,
                                     engine.free, k)
            engine.unpack(R, cnt, length)
            _check(engine)
            assert engine.value() == pytest.approx(value + expect)
            if expect > 0:
                assert made
                gained += 1
            elif made:                                  # an exchange of equal prize shortens
                assert engine.length[k] < before
            R, cnt, length, budget = engine.pack()
    assert gained > 0


@pytest.mark.parametrize("name", ["p5.3.w"])
def test_replace_takes_back_a_longer_swap_of_equal_prize(name):
    """In a plan where no move applies, a visited vertex is swapped in place for a free one of
    equal prize that lengthens the route: ``replace`` then makes an exchange of equal prize
    that shortens it again."""
    engine = _engine(name)
    engine.improve(list(range(len(engine.routes))), None, 0.0)
    D, swapped = engine.Dl, 0
    for k, r in enumerate(engine.routes):
        for i in range(1, len(r) - 1):
            for c in np.flatnonzero(engine.free):
                x = int(engine.cand[c])
                longer = D[r[i - 1]][x] + D[x][r[i + 1]] - D[r[i - 1]][r[i]] - D[r[i]][r[i + 1]]
                if engine.cprize[c] == engine.prize[r[i]] and 1e-6 < longer <= engine.budget[k] - engine.length[k]:
                    break
            else:
                continue
            engine.free[engine.pos[r[i]]], engine.free[c] = True, False
            r[i] = x
            engine.length[k] = engine.route_length(r)
            value, before = engine.value(), engine.length[k]
            R, cnt, length, budget = engine.pack()
            assert dense_jit.replace(engine.D, engine.cand, engine.cpos, engine.cprize, R, cnt, length, budget,
                                     engine.free, k)
            engine.unpack(R, cnt, length)
            _check(engine)
            assert engine.value() == value and engine.length[k] < before - 1e-6
            swapped += 1
            break
    assert swapped > 0


@pytest.mark.parametrize("name", ["p4.2.o", "p6.3.n"])
def test_fill_leaves_no_candidate_that_fits(name):
    for engine, R, cnt, length, budget in _plans(name, 6):
        dense_jit.fill(engine.D, engine.cand, engine.cprize, R, cnt, length, budget, engine.free,
                       np.ones(len(engine.cand), dtype=bool), 0.0, 1.0, engine.tiny, np.zeros(len(cnt), dtype=bool))
        engine.unpack(R, cnt, length)
        _check(engine)
        for k, r in enumerate(engine.routes):
            room = engine.budget[k] - engine.length[k]
            for c in np.flatnonzero(engine.free):
                assert min(_ins(engine.Dl, r, p, int(engine.cand[c])) for p in range(len(r) - 1)) > room


def _shortenings(D, r: list[int], bar: float) -> list[str]:
    """Reversals of two or more vertices and single-vertex moves that shorten ``r`` by > bar."""
    out = []
    n = len(r)
    old = sum(D[a][b] for a, b in pairwise(r))
    for p in range(n - 3):
        for q in range(p + 3, n):
            new = r[:p + 1] + r[q - 1:p:-1] + r[q:]
            if sum(D[a][b] for a, b in pairwise(new)) < old - bar:
                out.append(f"reverse {p} {q}")
    for i in range(1, n - 1):
        rest = r[:i] + r[i + 1:]
        for p in range(len(rest) - 1):
            new = rest[:p + 1] + [r[i]] + rest[p + 1:]
            if sum(D[a][b] for a, b in pairwise(new)) < old - bar:
                out.append(f"move {i} {p}")
    return out


@pytest.mark.parametrize("name", ["p4.3.e", "p7.2.n"])
def test_two_opt_leaves_no_shortening(name):
    shortened = 0
    for engine, R, cnt, length, _budget in _plans(name, 4):
        before = list(engine.length)
        for k in range(len(cnt)):
            shortened += dense_jit.two_opt(engine.D, R, cnt, length, k)
        engine.unpack(R, cnt, length)
        _check(engine)
        for k, r in enumerate(engine.routes):
            assert engine.length[k] <= before[k] + EPS
            assert _shortenings(engine.Dl, r, 1e-6) == []
    assert shortened > 0


@pytest.mark.parametrize("name", ["p4.3.e", "p7.4.n"])
def test_relocate_and_cross_shorten_the_plan(name):
    made = 0
    for engine, R, cnt, length, budget in _plans(name, 4):
        while True:
            total, value = sum(engine.length), engine.value()
            a, _ = dense_jit.relocate(engine.D, R, cnt, length, budget)
            if a < 0:
                a, _ = dense_jit.cross(engine.D, R, cnt, length, budget)
            engine.unpack(R, cnt, length)
            _check(engine)
            assert engine.value() == value
            if a < 0:
                break
            made += 1
            assert sum(engine.length) < total - 1e-9
        # none left: every move of a vertex to another route that fits lengthens the two
        D = engine.Dl
        for a, ra in enumerate(engine.routes):
            for i in range(1, len(ra) - 1):
                save = D[ra[i - 1]][ra[i]] + D[ra[i]][ra[i + 1]] - D[ra[i - 1]][ra[i + 1]]
                for b, rb in enumerate(engine.routes):
                    if b != a:
                        for p in range(len(rb) - 1):
                            d = _ins(D, rb, p, ra[i])
                            assert d > engine.budget[b] - engine.length[b] or save - d <= 1e-6
    assert made > 0


@pytest.mark.parametrize("name", ["p4.4.k", "p7.3.n"])
def test_improve_ends_where_no_move_applies(name):
    for engine, *_ in _plans(name, 3):
        engine.improve(list(range(len(engine.routes))), np.random.default_rng(1), 0.2)
        _check(engine)
        R, cnt, length, budget = engine.pack()
        D, free = engine.D, engine.free
        assert not dense_jit.fill(D, engine.cand, engine.cprize, R, cnt, length, budget, free,
                                  np.ones(len(engine.cand), dtype=bool), 0.0, 1.0, engine.tiny,
                                  np.zeros(len(cnt), dtype=bool))
        for k in range(len(cnt)):
            assert not dense_jit.two_opt(D, R, cnt, length, k)
            assert not dense_jit.replace(D, engine.cand, engine.cpos, engine.cprize, R, cnt, length, budget, free, k)
        assert dense_jit.relocate(D, R, cnt, length, budget) == (-1, -1)
        assert dense_jit.cross(D, R, cnt, length, budget) == (-1, -1)


def test_improve_same_seed_same_routes():
    a, b = _engine("p4.3.k"), _engine("p4.3.k")
    for engine in (a, b):
        rng, gen = random.Random(2), np.random.default_rng(2)
        for _ in range(10):
            engine.improve(engine.related_removal(rng), gen, 0.5)
    assert a.routes == b.routes
