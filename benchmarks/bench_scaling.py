"""How single-flight solve cost grows: UAVs 2 → 3 → 4, budget 30 → 45 → 60 min, and
Sioux Falls → Berlin-Friedrichshain → Anaheim (pytest-benchmark, one round each).

Every solve has a time limit (``TIME_LIMIT`` below); a backend that hits it is recorded with
``termination = time_limit`` in ``extra_info`` rather than excluded, so the table shows where each
backend stops finishing. Run: ``make bench`` or
``pytest benchmarks/bench_scaling.py -o python_files='bench_*.py' --benchmark-json=runs/scaling.json``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from taopdp.backends import get_backend
from taopdp.formulations import get_formulation
from taopdp.instance import UAV, load_instance
from taopdp.plan import SolveOptions

INSTANCES = Path(__file__).resolve().parent.parent / "instances"
TIME_LIMIT = 60.0
BACKENDS = [("enum", "as-written"), ("cpsat", "as-written"), ("greedy", "as-written"), ("highs", "strengthened")]
#: extra UAVs for Sioux Falls, following the paper's rendezvous vertices
EXTRA_UAVS = [UAV("uav3", 6, 24, 1000 / 60, 1800.0), UAV("uav4", 24, 6, 1000 / 60, 1800.0)]


def sioux(n_uavs: int = 2, budget: float = 1800.0):
    inst = load_instance(INSTANCES / "sioux.json")
    uavs = (list(inst.uavs) + EXTRA_UAVS)[:n_uavs]
    return inst.with_uavs(replace(u, budget=budget) for u in uavs)


CASES = {
    **{f"sioux-{k}uav-30min": (lambda k=k: sioux(k)) for k in (2, 3, 4)},
    **{f"sioux-2uav-{m}min": (lambda m=m: sioux(2, 60.0 * m)) for m in (45, 60)},
    "berlin-2uav-30min": lambda: load_instance(INSTANCES / "berlin-friedrichshain.json"),
    "anaheim-2uav-30min": lambda: load_instance(INSTANCES / "anaheim.json"),
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize(("backend", "variant"), BACKENDS, ids=[b for b, _ in BACKENDS])
def test_scaling_taop_dp(benchmark, case, backend, variant):
    inst = CASES[case]()
    opts = SolveOptions(seed=0, time_limit=TIME_LIMIT, threads=1, model_variant=variant)
    res = benchmark.pedantic(get_backend(backend).solve, args=(inst, get_formulation("taop-dp"), opts),
                             rounds=1, iterations=1)
    benchmark.extra_info.update(objective=res.objective, bound=res.bound, termination=res.termination.value,
                                message=res.message[:200])
