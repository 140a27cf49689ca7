"""OR-Tools CP-SAT backend ``cpsat``: hand-checked optima, infeasibility, closed tours and the stay
route, options (time limit, log, seed), the error bound, and agreement with ``enum`` on Sioux Falls
and on random small instances."""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from tiny_instances import kite, random_instance, square, u

from taopdp.backends.cpsat import CpSatBackend
from taopdp.backends.enumeration import EnumBackend
from taopdp.formulations import get_formulation
from taopdp.instance import UAV, load_instance
from taopdp.plan import Plan, Route, SolutionStatus, SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

SIOUX = Path(__file__).resolve().parents[2] / "instances" / "sioux.json"
F1 = 0.5 ** 0.8
OPTS = SolveOptions(threads=1, time_limit=60, seed=0)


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
        assert res.bound >= 19.8224744 - 1e-9


def test_budget_rounding_never_exceeds_budget(backend):
    """A UAV whose only route is exactly at its budget still flies it (rounding up is within the
    verifier's tolerance), and a hair below the budget it is infeasible."""
    inst = kite([u("a", 1, 4, 40)])
    assert backend.solve(inst, get_formulation("taop"), OPTS).objective == pytest.approx(8.0)
    short = kite([u("a", 1, 4, 40 * (1 - 1e-5))])
    assert backend.solve(short, get_formulation("taop"), OPTS).termination is TerminationCondition.INFEASIBLE


@pytest.mark.parametrize("formulation", ["taop-dp", "taop", "otop-rv"])
def test_sioux_agrees_with_enum(backend, formulation):
    """Sioux Falls, paper setting: cpsat and enum reach the same optimum (cpsat within 2 E)."""
    inst, form = load_instance(SIOUX), get_formulation(formulation)
    ref = EnumBackend().solve(inst, form)
    res = backend.solve(inst, form, OPTS)
    assert res.termination is TerminationCondition.OPTIMAL, res.message
    assert verify_plan(inst, form, res.plan, res.objective).ok
    e = error_bound(res)
    assert e < 2e-3
    assert res.objective == pytest.approx(ref.objective, abs=2 * e + 1e-9)
    assert res.bound >= ref.objective - 1e-9


@pytest.mark.parametrize("formulation", ["taop-dp", "taop", "otop-rv", "top"])
def test_random_agrees_with_enum(backend, formulation):
    rng = random.Random(f"cpsat-{formulation}")
    form = get_formulation(formulation)
    enum = EnumBackend()
    for _ in range(10):
        inst = random_instance(rng, rng.randint(4, 7), rng.randint(1, 3), formulation == "top")
        ref = enum.solve(inst, form)
        res = backend.solve(inst, form, OPTS)
        assert res.termination is ref.termination, (ref.message, res.message)
        if ref.plan is None:
            assert res.plan is None
            continue
        assert verify_plan(inst, form, res.plan, res.objective).ok
        e = error_bound(res)
        assert res.objective == pytest.approx(ref.objective, abs=2 * e + 1e-9)
        assert res.bound >= ref.objective - 1e-9
