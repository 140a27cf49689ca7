"""OR-Tools CP-SAT backend ``cpsat``: hand-checked optima (top-dp included), infeasibility, closed
tours and the stay route, options (time limit, gap, log, seed, Ctrl-C), the error bound, the
Sioux Falls optima, and random small instances — shipped and composed declarations — against
brute force."""

from __future__ import annotations

import dataclasses
import inspect
import os
import random
import re
import signal
import sys
import threading
import time
from pathlib import Path

import pytest
from brute_force import TooMany, brute_force_optimum
from tiny_instances import kite, random_instance, square, u

from taopdp.backends import cpsat
from taopdp.backends.cpsat import CpSatBackend
from taopdp.formulations import (
    FORMULATIONS,
    PAIR_ONCE,
    REPEATABLE,
    VERTEX_ONCE,
    PairProfit,
    RepeatedPairProfit,
    VertexPrize,
    compose,
    get_formulation,
)
from taopdp.instance import UAV, Instance, load_instance
from taopdp.plan import Plan, Route, SolutionStatus, SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

SIOUX = Path(__file__).resolve().parents[2] / "instances" / "sioux.json"
#: Sioux Falls optima (paper setting; enum and the strengthened MILP agree)
SIOUX_OPTIMA = {"taop-dp": 19.822474, "taop": 56.0, "otop-rv": 38.379174}
F1 = 0.5 ** 0.8
OPTS = SolveOptions(threads=1, time_limit=60, seed=0)


def square_dp(m: int, budget: float) -> Instance:
    """``square`` with c = 20 s: prize p at arrival a is worth p - p a / 20 (depot 1 in full)."""
    return dataclasses.replace(square(m, budget), decay=20.0)


#: (id, formulation, instance factory, optimum worked out by hand; same as test_enumeration.py)
CASES = [
    # only 1-2-3-4 fits 40 s; arrivals 10, 30, 40: (2 - 0.2) + (4 - 1.2) + (2 - 0.8)
    ("dp-40", "taop-dp", lambda: kite([u("a", 1, 4, 40)]), 5.8),
    # 1-3-2-4 (110 s) collects 12 without decay but (2 - 0.8) + (4 - 2.4) + (6 - 6.6) = 2.2 with it
    ("dp-120", "taop-dp", lambda: kite([u("a", 1, 4, 120)]), 5.8),
    ("taop-120", "taop", lambda: kite([u("a", 1, 4, 120)]), 12.0),
    # eq. 5: 1-2-4 + 1-3-4 = 8 + 4; with decay (2 - 0.2 + 6 - 3.6) + (2 - 0.8 + 2 - 1.0)
    ("taop-two", "taop", lambda: kite([u("a", 1, 4, 60), u("b", 1, 4, 60)]), 12.0),
    ("dp-two", "taop-dp", lambda: kite([u("a", 1, 4, 60), u("b", 1, 4, 60)]), 6.4),
    # 1-2-3-4 + 1-2-4: {1,2} at q = 1 -> 2, three pairs at q = 0.5 -> (4 + 2 + 6) 0.5^0.8
    ("otop-two", "otop-rv", lambda: kite([u("a", 1, 4, 60), u("b", 1, 4, 60)]), 2.0 + 12.0 * F1),
    ("otop-forced", "otop-rv", lambda: kite([u("a", 1, 4, 40), u("b", 1, 4, 40)]), 8.0),
    # closed tour 2-3-4-2, arrivals 20, 30, 80: (4 - 0.8) + (2 - 0.6) + (6 - 4.8)
    ("dp-tour", "taop-dp", lambda: kite([u("a", 2, 2, 80)]), 5.8),
    ("taop-tour", "taop", lambda: kite([u("a", 2, 2, 80)]), 12.0),
    ("otop-tour", "otop-rv", lambda: kite([u("a", 2, 2, 80)]), 12.0 * F1),
    ("dp-stay", "taop-dp", lambda: kite([u("a", 2, 2, 60)]), 0.0),         # only out-and-back tours fit
    ("otop-back", "otop-rv", lambda: kite([u("a", 2, 2, 60)]), 4.0),       # 2-3-2 at q = 1
    ("top-10", "top", lambda: square(1, 10.0), 8.0),                       # 1-3-1 + depot prize 1
    ("top-14", "top", lambda: square(1, 14.0), 17.0),
    ("top-two-12", "top", lambda: square(2, 12.0), 17.0),                  # 1-4-3-1 + 1-2-1
    # top-dp, c = 20 s. Budget 10: 1-2-1 (3.4), 1-4-1 (4) or 1-3-1 = 7 - 7·5/20 = 5.25; + depot 1
    ("topdp-10", "top-dp", lambda: square_dp(1, 10.0), 6.25),
    # budget 12 adds two-vertex tours; best 1-4-3-1, arrivals 4, 7: (5 - 1) + (7 - 2.45) = 8.55
    ("topdp-12", "top-dp", lambda: square_dp(1, 12.0), 9.55),
    # two UAVs, each vertex once: 1-4-3-1 (8.55) + 1-2-1 (3.4) = 1-2-3-1 (7.95) + 1-4-1 (4) = 11.95
    ("topdp-two-12", "top-dp", lambda: square_dp(2, 12.0), 12.95),
]

INFEASIBLE = [
    ("budget", "taop-dp", lambda: kite([u("a", 1, 4, 30)])),
    ("budget-otop", "otop-rv", lambda: kite([u("a", 1, 4, 30)])),
    ("pair-conflict", "taop", lambda: kite([u("a", 1, 4, 40), u("b", 1, 4, 40)])),
    ("pair-conflict-dp", "taop-dp", lambda: kite([u("a", 1, 4, 40), u("b", 1, 4, 40)])),
    ("top", "top", lambda: square(1, 5.0).with_uavs([UAV("u0", 1, 3, 1.0, 4.0)])),
]


@pytest.fixture(scope="module")
def backend() -> CpSatBackend:
    b = CpSatBackend()
    if not b.available():
        pytest.skip("ortools is not installed")
    return b


def error_bound(res) -> float:
    """The model error bound E that cpsat reports in its message."""
    return res.info["error_bound"]


@pytest.mark.parametrize(("formulation", "make", "optimum"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_hand_optimum(backend, formulation, make, optimum):
    inst, form = make(), get_formulation(formulation)
    res = backend.solve(inst, form, OPTS)
    assert res.termination is TerminationCondition.OPTIMAL, res.message
    assert res.status is SolutionStatus.OPTIMAL
    verdict = verify_plan(inst, form, res.plan, res.objective)
    assert verdict.ok, verdict.violations
    assert res.objective == pytest.approx(optimum, abs=1e-9)
    assert optimum - 1e-9 <= res.bound <= optimum + 2 * error_bound(res) + 1e-9
    assert res.solver_objective == pytest.approx(res.objective, abs=error_bound(res) + 1e-9)


def test_stay_route(backend):
    res = backend.solve(kite([u("a", 2, 2, 60)]), get_formulation("taop-dp"), OPTS)
    assert res.plan == Plan((Route("a", (2,)),))


@pytest.mark.parametrize(("formulation", "make"), [c[1:] for c in INFEASIBLE], ids=[c[0] for c in INFEASIBLE])
def test_infeasible(backend, formulation, make):
    res = backend.solve(make(), get_formulation(formulation), OPTS)
    assert res.termination is TerminationCondition.INFEASIBLE
    assert res.status is SolutionStatus.NO_SOLUTION
    assert res.plan is None and res.objective is None


def test_version_and_log(backend):
    import ortools

    assert backend.version() == ortools.__version__
    res = backend.solve(kite([u("a", 1, 4, 60)]), get_formulation("taop"),
                        SolveOptions(threads=1, verbose=True))
    assert "Starting CP-SAT" in res.log and "CpSolverResponse" in res.log
    assert res.solver_version == ortools.__version__


def test_same_seed_same_plan(backend):
    inst = load_instance(SIOUX)
    form = get_formulation("taop")
    a = backend.solve(inst, form, SolveOptions(threads=1, seed=3))
    b = backend.solve(inst, form, SolveOptions(threads=1, seed=3))
    assert a.plan == b.plan


def test_time_limit(backend):
    inst = load_instance(SIOUX)
    res = backend.solve(inst, get_formulation("taop-dp"), SolveOptions(threads=1, time_limit=0.05))
    assert res.termination in (TerminationCondition.TIME_LIMIT, TerminationCondition.OPTIMAL)
    if res.plan is None:
        assert res.bound is None and res.status is SolutionStatus.NO_SOLUTION
    else:
        assert verify_plan(inst, get_formulation("taop-dp"), res.plan, res.objective).ok
        assert res.bound >= SIOUX_OPTIMA["taop-dp"] - 1e-6


def test_gap_limit_is_not_time_limit(backend):
    """A relative gap stops CP-SAT with OPTIMAL (proved within the gap, issue 9), not TIME_LIMIT;
    the bound shows the gap that is left."""
    inst, gap = load_instance(SIOUX), 0.3
    res = backend.solve(inst, get_formulation("otop-rv"), SolveOptions(threads=1, gap=gap, time_limit=60))
    assert res.termination is TerminationCondition.OPTIMAL, res.message
    assert res.bound >= SIOUX_OPTIMA["otop-rv"] - 1e-6
    assert res.objective >= (res.bound - 2 * error_bound(res)) / (1 + gap) - 1e-6


def test_other_stop_is_completed():
    """A stop that is neither a proof nor the time limit (here: a CP-SAT parameter) is COMPLETED."""
    b = CpSatBackend()
    b.PARAMETERS = {"stop_after_first_solution": True}
    inst = load_instance(SIOUX)
    for limit in (None, 60):
        res = b.solve(inst, get_formulation("taop-dp"), SolveOptions(threads=1, time_limit=limit))
        assert res.termination is TerminationCondition.COMPLETED, res.message
        assert res.status is SolutionStatus.FEASIBLE
        assert res.bound >= SIOUX_OPTIMA["taop-dp"] - 1e-6


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_raises_keyboard_interrupt(monkeypatch):
    """CP-SAT installs no SIGINT handler: Ctrl-C during a long solve raises KeyboardInterrupt at
    once (issue 9: it used to stop the search and return the incumbent as TIME_LIMIT)."""
    from ortools.sat.python import cp_model

    seen = []
    solve = cp_model.CpSolver.solve

    def spy(self, model, callback=None):
        seen.append(self.parameters.catch_sigint_signal)
        return solve(self, model, callback)

    monkeypatch.setattr(cp_model.CpSolver, "solve", spy)
    b = CpSatBackend()
    b.PARAMETERS = {"linearization_level": 2}        # Sioux taop-dp then takes > 10 s
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        b.solve(load_instance(SIOUX), get_formulation("taop-dp"), SolveOptions(threads=1, time_limit=30))
    assert time.perf_counter() - t0 < 5
    assert not any(t.name == "cpsat-solve" for t in threading.enumerate())
    assert seen == [False]


def test_budget_rounding_never_exceeds_budget(backend):
    """A UAV whose only route is exactly at its budget still flies it (rounding up is within the
    verifier's tolerance), and a hair below the budget it is infeasible."""
    inst = kite([u("a", 1, 4, 40)])
    assert backend.solve(inst, get_formulation("taop"), OPTS).objective == pytest.approx(8.0)
    short = kite([u("a", 1, 4, 40 * (1 - 1e-5))])
    assert backend.solve(short, get_formulation("taop"), OPTS).termination is TerminationCondition.INFEASIBLE


@pytest.mark.parametrize("formulation", sorted(SIOUX_OPTIMA))
def test_sioux_optimum(backend, formulation):
    """Sioux Falls, paper setting: cpsat reaches the known optimum (within 2 E)."""
    inst, form = load_instance(SIOUX), get_formulation(formulation)
    res = backend.solve(inst, form, OPTS)
    assert res.termination is TerminationCondition.OPTIMAL, res.message
    assert verify_plan(inst, form, res.plan, res.objective).ok
    e = error_bound(res)
    assert e < 2e-3
    assert res.objective == pytest.approx(SIOUX_OPTIMA[formulation], abs=2 * e + 1e-6)
    assert res.bound >= SIOUX_OPTIMA[formulation] - 1e-6


def test_parameters_follow_model_content():
    """linearization_level 0 exactly when a term decays (arrival times in the model)."""
    params = {n: CpSatBackend.model_parameters(cls().declare()) for n, cls in FORMULATIONS.items()}
    assert params == {"taop-dp": {"linearization_level": 0}, "taop": {}, "otop-rv": {}, "top": {},
                      "top-dp": {"linearization_level": 0}}
    mixed = compose("mix", VertexPrize(decay=True), PairProfit(decay=True), sharing=PAIR_ONCE)
    assert CpSatBackend.model_parameters(mixed.declare()) == {"linearization_level": 0}


def test_no_formulation_names_in_the_backend():
    source = inspect.getsource(cpsat)
    for name in FORMULATIONS:
        assert not re.search(rf"[\"']{re.escape(name)}[\"']", source), name
    assert "formulation" not in inspect.signature(CpSatBackend._solve).parameters


# -- random small instances against brute force --------------------------------------------------
def with_prizes(rng: random.Random, inst: Instance) -> Instance:
    return dataclasses.replace(inst, prizes={v: float(rng.randint(0, 9)) for v in inst.network.node_ids})


#: (id, formulation, node-based network, add prizes): shipped and composed declarations
RANDOM = [
    ("taop-dp", get_formulation("taop-dp"), False, False),
    ("taop", get_formulation("taop"), False, False),
    ("otop-rv", get_formulation("otop-rv"), False, False),
    ("top", get_formulation("top"), True, False),
    ("top-dp", get_formulation("top-dp"), True, False),
    ("pair-dp+vertex-dp", compose("p+v", PairProfit(decay=True), VertexPrize(decay=True), sharing=PAIR_ONCE),
     False, True),
    ("vertex-dp-rv", compose("v-rv", VertexPrize(decay=True), sharing=REPEATABLE), True, False),
    ("vertex-rv", compose("v0-rv", VertexPrize(decay=False), sharing=REPEATABLE), True, False),
    ("pair-dp-rv", compose("p-rv", PairProfit(decay=True), sharing=REPEATABLE), False, False),
    ("pair+rv+vertex", compose("mix", PairProfit(decay=False), RepeatedPairProfit(0.5), VertexPrize(decay=True),
                               sharing=VERTEX_ONCE), False, True),
]


@pytest.mark.parametrize(("form", "node_based", "prizes"), [c[1:] for c in RANDOM], ids=[c[0] for c in RANDOM])
def test_random_against_brute_force(backend, form, node_based, prizes):
    """Optimum within 2 E of brute force; the reported bound is never below the optimum."""
    rng = random.Random(f"cpsat-{form.name}")
    checked = 0
    while checked < 12:
        inst = random_instance(rng, rng.randint(4, 6), rng.randint(1, 3), node_based)
        if prizes:
            inst = with_prizes(rng, inst)
        try:
            expected = brute_force_optimum(inst, form, max_combos=4000)
        except TooMany:
            continue
        checked += 1
        res = backend.solve(inst, form, OPTS)
        if expected is None:
            assert res.termination is TerminationCondition.INFEASIBLE and res.plan is None
            continue
        assert res.termination is TerminationCondition.OPTIMAL, res.message
        assert verify_plan(inst, form, res.plan, res.objective).ok
        e = error_bound(res)
        assert res.objective == pytest.approx(expected, abs=2 * e + 1e-9)
        assert res.bound >= expected - 1e-9
        assert res.solver_objective == pytest.approx(res.objective, abs=e + 1e-9)
