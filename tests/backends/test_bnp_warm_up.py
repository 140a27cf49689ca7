"""``bnp.compiled.warm_up`` compiles the labelling with the argument types the solves pass, so a
solve after it neither compiles nor loads anything inside its time limit."""

from __future__ import annotations

from pathlib import Path

import pytest

from taopdp.backends import get_backend
from taopdp.backends.bnp.compiled import forward, warm_up
from taopdp.formulations import get_formulation
from taopdp.importers import instance_from_chao
from taopdp.instance import load_instance
from taopdp.plan import SolveOptions

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(("instance", "formulation", "backend"), [
    ("sioux", "taop-dp", "bnp"), ("sioux", "taop", "bnp"), ("p1.2.h", "top", "bnp"), ("sioux", "taop-dp", "alns"),
])
def test_solves_use_the_warm_up_signature(instance, formulation, backend):
    warm_up()
    assert len(forward.signatures) == 1
    inst = (instance_from_chao(ROOT / "data" / "benchmarks" / "top_chao1996" / f"{instance}.txt")
            if instance.startswith("p") else load_instance(ROOT / "instances" / f"{instance}.json"))
    res = get_backend(backend).solve(inst, get_formulation(formulation), SolveOptions(time_limit=30, seed=0))
    assert res.plan is not None
    assert len(forward.signatures) == 1      # no second specialisation compiled during the solve
