"""Shortest-length rows on demand for large networks: the same numbers and plans as the matrix."""

from __future__ import annotations

import math

import pytest

import taopdp.backends.heuristic.state as state
from taopdp.backends import get_backend
from taopdp.backends.alns.problem import FastProblem
from taopdp.backends.heuristic.state import LazyRows, Problem
from taopdp.backends.problem import ProblemData
from taopdp.formulations import get_formulation
from taopdp.instance import load_instance
from taopdp.library import resolve
from taopdp.plan import SolveOptions


@pytest.fixture(scope="module")
def anaheim_data():
    return ProblemData.build(load_instance(resolve("anaheim")), get_formulation("taop-dp"))


@pytest.mark.parametrize("kind", [Problem, FastProblem])
def test_rows_on_demand_are_the_matrix_rows(kind, anaheim_data, monkeypatch):
    eager = kind(anaheim_data)
    assert isinstance(eager.dist, list)
    monkeypatch.setattr(state, "EAGER_VERTICES", 10)
    lazy = kind(anaheim_data)
    assert isinstance(lazy.dist, LazyRows) and len(lazy.dist) == eager.n
    for x in (0, 7, eager.n // 2, eager.n - 1):
        assert lazy.dist[x] == eager.dist[x]
        # lengths *to* x: the column of the matrix (sums may differ in the last bits on ties)
        assert lazy.dist_to[x] == pytest.approx(eager.dist_to[x], rel=1e-12)
        assert all(math.isinf(a) == math.isinf(b) for a, b in zip(lazy.dist_to[x], eager.dist_to[x], strict=True))


def test_a_row_is_computed_once_and_only_inside_the_matrix():
    calls: list[int] = []
    rows = LazyRows(5, lambda x: calls.append(x) or [float(x)] * 5)
    assert rows[1] == [1.0] * 5 and rows[1] == [1.0] * 5 and calls == [1]
    with pytest.raises(IndexError):
        rows[5]


def test_eviction_drops_the_least_recently_read_row():
    calls: list[int] = []
    rows = LazyRows(10**7, lambda x: calls.append(x) or [0.0])   # keeps 64 rows of 10⁷ floats
    for x in range(64):
        rows[x]
    rows[0]                     # read again: now the most recent
    rows[64]                    # evicts row 1, not row 0
    rows[0]
    rows[1]
    assert calls == [*range(65), 1]


@pytest.mark.parametrize("name", ["anaheim", "berlin-friedrichshain"])
@pytest.mark.parametrize("backend", ["greedy"])
def test_same_plan_with_rows_on_demand(name, backend, monkeypatch):
    inst = load_instance(resolve(name))
    form = get_formulation("taop-dp")
    eager = get_backend(backend).solve(inst, form, SolveOptions(seed=0))
    monkeypatch.setattr(state, "EAGER_VERTICES", 10)
    lazy = get_backend(backend).solve(inst, form, SolveOptions(seed=0))
    assert [r.vertices for r in lazy.plan.routes] == [r.vertices for r in eager.plan.routes]
    assert lazy.objective == eager.objective
