"""Single-flight solve of instances/sioux.json per backend (pytest-benchmark).

Run: ``make bench`` (or ``pytest benchmarks/bench_solvers.py -o python_files='bench_*.py'``).
Protocol and latest figures: docs/benchmarks.md. The reference MILP (``highs``, as written) takes
minutes, so it runs one round; the fast backends run several rounds.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from taopdp.backends import get_backend
from taopdp.formulations import get_formulation
from taopdp.instance import load_instance
from taopdp.plan import SolveOptions

SIOUX = Path(__file__).resolve().parent.parent / "instances" / "sioux.json"

CONFIGS = [
    ("highs", "as-written", 1),
    ("highs", "strengthened", 1),
    ("cpsat", "as-written", 3),
    ("enum", "as-written", 5),
    ("greedy", "as-written", 5),
]


@pytest.mark.parametrize(("backend", "variant", "rounds"), CONFIGS,
                         ids=[f"{b}-{v}" for b, v, _ in CONFIGS])
def test_sioux_taop_dp(benchmark, backend, variant, rounds):
    inst = load_instance(SIOUX)
    form = get_formulation("taop-dp")
    b = get_backend(backend)
    opts = SolveOptions(seed=0, model_variant=variant, threads=1)
    res = benchmark.pedantic(b.solve, args=(inst, form, opts), rounds=rounds, iterations=1)
    benchmark.extra_info.update(objective=res.objective, bound=res.bound, termination=res.termination.value)
    assert res.plan is not None
