"""Published benchmark values: Chao, Golden & Wasil (1996) TOP and Tsiligirides (1984) OP.

Best-known values come from ``data/benchmarks/*/known_values.csv`` (Kim, Li & Johnson 2013 for
TOP; the best of three published heuristics for OP) — numbers nobody here produced. An exact
backend that proves optimality must reach the published value (TOP: equal, as the exact-method
literature confirms these small instances; OP: at least, since those values are heuristic) and a
heuristic must never exceed it.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from taopdp.backends import get_backend
from taopdp.formulations import get_formulation
from taopdp.importers import instance_from_chao
from taopdp.plan import SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

DATA = Path(__file__).resolve().parents[2] / "data" / "benchmarks"
TOP_SAMPLE = ["p1.2.c", "p1.2.d", "p1.2.f", "p1.3.f", "p1.4.d", "p2.2.c", "p2.2.e", "p2.3.d", "p2.4.e",
              "p4.2.a", "p5.2.e", "p6.2.d", "p7.2.b"]
MILP_SAMPLE = ["p1.2.c", "p1.2.d", "p1.4.d", "p2.4.e", "p7.2.b"]
OP_SAMPLE = ["tsiligirides_problem_1_budget_05", "tsiligirides_problem_1_budget_35",
             "tsiligirides_problem_2_budget_15", "tsiligirides_problem_3_budget_020",
             "tsiligirides_problem_3_budget_110"]


def known(folder: str) -> dict[str, float]:
    with open(DATA / folder / "known_values.csv") as fh:
        return {r["instance"]: float(r["best_known"]) for r in csv.DictReader(fh)}


TOP_KNOWN, OP_KNOWN = known("top_chao1996"), known("op_tsiligirides1984")


def solve(backend: str, path: Path, **opts):
    inst, form = instance_from_chao(path), get_formulation("top")
    res = get_backend(backend).solve(inst, form, SolveOptions(threads=1, **opts))
    assert res.plan is not None, res.message
    assert verify_plan(inst, form, res.plan, res.objective).ok
    return res


@pytest.mark.parametrize("backend", ["enum", "cpsat"])
@pytest.mark.parametrize("name", TOP_SAMPLE)
def test_exact_backends_reach_published_top_values(backend, name):
    res = solve(backend, DATA / "top_chao1996" / f"{name}.txt", time_limit=60)
    assert res.termination is TerminationCondition.OPTIMAL
    assert res.objective == pytest.approx(TOP_KNOWN[name], abs=1e-6)


@pytest.mark.parametrize("name", MILP_SAMPLE)
def test_reference_milp_reaches_published_top_values(name):
    res = solve("highs", DATA / "top_chao1996" / f"{name}.txt", time_limit=60, model_variant="strengthened")
    assert res.termination is TerminationCondition.OPTIMAL
    assert res.objective == pytest.approx(TOP_KNOWN[name], abs=1e-6)


@pytest.mark.parametrize("name", TOP_SAMPLE)
def test_heuristic_never_exceeds_published_top_values(name):
    res = solve("greedy", DATA / "top_chao1996" / f"{name}.txt", seed=0)
    assert res.objective <= TOP_KNOWN[name] + 1e-9


@pytest.mark.parametrize("name", OP_SAMPLE)
def test_exact_backend_reaches_published_op_values(name):
    res = solve("cpsat", DATA / "op_tsiligirides1984" / f"{name}.txt", time_limit=60)
    assert res.termination is TerminationCondition.OPTIMAL
    assert res.objective >= OP_KNOWN[name] - 1e-6
