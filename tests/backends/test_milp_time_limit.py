"""The MILP backends count the model's build against the time limit: the solver gets what is left."""

from __future__ import annotations

import time

import pytest

from taopdp.backends import get_backend
from taopdp.backends.pyomo_milp import solvers
from taopdp.formulations import get_formulation
from taopdp.plan import SolveOptions
from taopdp.presets import sioux_falls


def _slow_build(monkeypatch, seconds):
    real = solvers.compile_model

    def slow(*args, **kw):
        time.sleep(seconds)
        return real(*args, **kw)

    monkeypatch.setattr(solvers, "compile_model", slow)


def test_highs_gets_the_time_left_after_the_build(monkeypatch):
    from pyomo.contrib.solver.solvers.highs import Highs

    seen = []
    real_solve = Highs.solve

    def spy(self, model, **kw):
        seen.append(kw["time_limit"])
        return real_solve(self, model, **kw)

    monkeypatch.setattr(Highs, "solve", spy)
    _slow_build(monkeypatch, 0.5)
    get_backend("highs").solve(sioux_falls(), get_formulation("taop-dp"), SolveOptions(time_limit=3.0))
    assert 0 < seen[0] <= 2.5
    _slow_build(monkeypatch, 0.3)
    res = get_backend("highs").solve(sioux_falls(), get_formulation("taop-dp"), SolveOptions(time_limit=0.2))
    assert seen[1] == solvers.MIN_SOLVER_TIME and res.termination.value in ("time_limit", "optimal")


def test_left_is_the_limit_minus_the_time_since():
    t = time.perf_counter()
    assert solvers._left(SolveOptions(), t) is None
    assert solvers._left(SolveOptions(time_limit=10.0), t - 4.0) == pytest.approx(6.0, abs=0.1)
    assert solvers._left(SolveOptions(time_limit=1.0), t - 4.0) == solvers.MIN_SOLVER_TIME
