"""bnp's pricing against brute force: the compiled exact labelling, heuristic widths, bounds.

On seeded random networks every elementary s -> e path within the budget is enumerated and its
reduced profit computed from the arc values (eq. 1 with the decay of the arrival times); the
exact labelling with full ng-sets (elementary) must find the same maximum, with and without
decay; the compiled loop must create the same labels as the Python forward loop; every bound a
pricing call reports (``Priced.best``) must be at least that maximum; heuristic columns must be
elementary and priced right.
"""

from __future__ import annotations

import itertools
import math
import random
from dataclasses import replace

import numpy as np
import pytest
from tiny_instances import random_instance

from taopdp.backends.bnp.completion import CompletionBound
from taopdp.backends.bnp.network import PricingNetwork
from taopdp.backends.bnp.pricing import RC_EPS, CutDuals, Pricer, _compiled, _Forward
from taopdp.backends.problem import ProblemData
from taopdp.formulations import get_formulation
from taopdp.instance import UAV


def _pricer(seed: int, formulation: str, n: int = 7, budgets: tuple[float, float] = (80, 160)
            ) -> tuple[Pricer, list[float], float]:
    """A random open-route instance's pricer (``n`` vertices) with random duals on the arcs (α) and its σ."""
    rng = random.Random(seed)
    inst = random_instance(rng, n, 1)
    budget = rng.uniform(*budgets)
    for s, e in itertools.permutations(range(1, 8), 2):     # the first open route that fits
        inst = replace(inst, uavs=(UAV("u0", s, e, 2.0, budget),))
        data = ProblemData.build(inst, get_formulation(formulation).declare())
        if data.uavs[0].feasible:
            break
    net = PricingNetwork.build(data, data.uavs[0])
    pricer = Pricer(net, pair_once=True, group_by_pair=True)
    alpha = [v - rng.uniform(0, 2) for v in net.value]
    return pricer, alpha, rng.uniform(0, 1)


def _brute(pricer: Pricer, alpha: list[float], sigma: float) -> float:
    """Best reduced profit over the elementary s -> e paths within the budget (-inf: none)."""
    net = pricer.net
    best = -math.inf

    def walk(v: int, t: float, rc: float, seen: set[int]) -> None:
        nonlocal best
        for a in net.out[v]:
            j, t2 = net.head[a], t + net.dt[a]
            if t2 > net.bounds.limit or j in seen:
                continue
            rc2 = rc + alpha[a] - net.slope[a] * t2
            if j == net.end:
                best = max(best, rc2 - sigma)
            else:
                walk(j, t2, rc2, seen | {j})

    walk(net.start, 0.0, 0.0, {net.start})
    return best


def _cost(pricer: Pricer, alpha: list[float], arcs: tuple[int, ...]) -> float:
    net, t, total = pricer.net, 0.0, 0.0
    for a in arcs:
        t += net.dt[a]
        total += alpha[a] - net.slope[a] * t
    return total


@pytest.mark.parametrize("formulation", ["taop", "taop-dp"])
@pytest.mark.parametrize("seed", range(15))
def test_elementary_labelling_finds_the_brute_force_best(seed, formulation):
    pricer, alpha, sigma = _pricer(seed, formulation)
    full = sum(pricer.bit.values())
    pricer.ng = dict.fromkeys(pricer.ng, full)             # every vertex remembered: elementary paths
    bound = pricer.completion(alpha, frozenset())
    paths, _ = pricer._label(alpha, sigma, frozenset(), bound, math.inf, 0)
    best = _brute(pricer, alpha, sigma)
    if best <= RC_EPS:
        assert not paths
        return
    assert paths and paths[0][1] == pytest.approx(best, abs=1e-9)
    for arcs, rc in paths:
        assert pricer._repeated(arcs) is None
        assert _cost(pricer, alpha, arcs) - sigma == pytest.approx(rc, abs=1e-9)


@pytest.mark.parametrize("with_cuts", [False, True])
@pytest.mark.parametrize("formulation", ["taop", "taop-dp"])
@pytest.mark.parametrize("seed", range(15))
def test_compiled_labelling_equals_the_python_one(seed, formulation, with_cuts):
    """Same labels and the same paths to e, at the same reduced profits, for random ng-sets,
    closed arcs and subset-row cuts: the compiled loop (:mod:`taopdp.backends.bnp.compiled`)
    against ``_Forward``."""
    pricer, alpha, sigma = _pricer(seed, formulation, *((8, (150, 250)) if with_cuts else ()))
    rng = random.Random(seed)
    cuts = _random_cuts(pricer, rng, 12) if with_cuts else None
    for v in pricer.ng:
        pricer.ng[v] = sum(b for b in pricer.bit.values() if rng.random() < 0.4) | pricer.bit[v]
    banned = frozenset(a for a in range(pricer.net.n_arcs) if rng.random() < 0.1)
    bound = pricer.completion(alpha, banned)
    ref = _Forward(pricer, alpha, sigma, banned, bound, math.inf, 0, math.inf, cuts)
    got = _compiled(pricer, alpha, sigma, banned, bound, math.inf, cuts)
    assert len(got.PAR) == len(ref.T)
    assert (sorted(((*got.path(i), a), round(rc, 9)) for i, a, rc in got.ends)
            == sorted(((*ref.path(i), a), round(rc, 9)) for i, a, rc in ref.ends))


@pytest.mark.parametrize("formulation", ["taop", "taop-dp"])
@pytest.mark.parametrize("width", [None, 1, 3])
@pytest.mark.parametrize("seed", range(15))
def test_price_bounds_every_elementary_route_and_returns_elementary_columns(seed, formulation, width):
    pricer, alpha, sigma = _pricer(seed, formulation)
    found = pricer.price(alpha, sigma, frozenset(), math.inf, width)
    best = _brute(pricer, alpha, sigma)
    assert max(found.best, RC_EPS) >= best - 1e-9                # -inf: none above RC_EPS
    for arcs, rc in found.columns:
        assert pricer._repeated(arcs) is None
        assert _cost(pricer, alpha, arcs) - sigma == pytest.approx(rc, abs=1e-9)
        assert rc <= best + 1e-9
    if width is None and best > RC_EPS:                          # DSSR stops at the first elementary columns
        assert found.columns


@pytest.mark.parametrize("seed", range(5))
def test_joined_bounds_the_prefix_table_minus_a_decay(seed):
    rng = np.random.default_rng(seed)
    n = 30
    cb = CompletionBound(np.arange(n), rng.uniform(-1, 5, n), rng.uniform(0, 0.01, n), rng.uniform(1, 20, n),
                         rng.uniform(1, 20, n), 300.0)
    for _ in range(200):
        slope, lo = rng.uniform(0, 0.5), rng.uniform(0, 300)
        hi = rng.uniform(lo, 300)
        sampled = max(cb.within(t) - slope * t for t in np.linspace(lo, hi, 200))
        assert cb.joined(slope, lo, hi) >= sampled - 1e-9


def _random_cuts(pricer: Pricer, rng: random.Random, n: int) -> CutDuals:
    """``n`` subset-row cuts over random triples of the network's pairs, with random duals."""
    net = pricer.net
    pairs = sorted(set(net.pair))
    cuts = [set(rng.sample(pairs, 3)) for _ in range(n)]
    per_arc = [[k for k, s in enumerate(cuts) if net.pair[a] in s] for a in range(net.n_arcs)]
    ptr = np.zeros(net.n_arcs + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(ks) for ks in per_arc])
    return CutDuals(ptr, np.array([k for ks in per_arc for k in ks], dtype=np.int64),
                    np.array([rng.uniform(0, 6) for _ in cuts]))


def _charged(cuts: CutDuals, arcs: tuple[int, ...]) -> float:
    """What a route over ``arcs`` pays the cuts: Σ_c μ_c·⌊(items of c collected) / 2⌋."""
    seen: dict[int, int] = {}
    for a in arcs:
        for c in cuts.idx[cuts.ptr[a]:cuts.ptr[a + 1]].tolist():
            seen[c] = seen.get(c, 0) + 1
    return sum(float(cuts.dual[c]) * (k // 2) for c, k in seen.items())


def _brute_with_cuts(pricer: Pricer, alpha: list[float], sigma: float, cuts: CutDuals) -> float:
    """Best reduced profit, cut charges included, over the elementary s -> e paths (-inf: none)."""
    net = pricer.net
    best = -math.inf

    def walk(v: int, arcs: list[int], seen: set[int]) -> None:
        nonlocal best
        for a in net.out[v]:
            j = net.head[a]
            if j in seen:
                continue
            path = (*arcs, a)
            if sum(net.dt[b] for b in path) > net.bounds.limit:
                continue
            if j == net.end:
                best = max(best, _cost(pricer, alpha, path) - _charged(cuts, path) - sigma)
            else:
                walk(j, list(path), seen | {j})

    walk(net.start, [], {net.start})
    return best


@pytest.mark.parametrize("formulation", ["taop", "taop-dp"])
@pytest.mark.parametrize("seed", range(15))
def test_labelling_with_subset_row_cuts_finds_the_brute_force_best(seed, formulation):
    """The compiled exact labelling charges each cut's dual for every second item of its subset
    and keeps a label only when no other one dominates it with the cut-aware rule: with full
    ng-sets it finds the best charged reduced profit, and every path's value is its charged one."""
    pricer, alpha, sigma = _pricer(seed, formulation, 8, (150, 250))
    rng = random.Random(100 + seed)
    cuts = _random_cuts(pricer, rng, 12)
    full = sum(pricer.bit.values())
    pricer.ng = dict.fromkeys(pricer.ng, full)
    bound = pricer.completion(alpha, frozenset())
    paths, _ = pricer._label(alpha, sigma, frozenset(), bound, math.inf, 0, cuts)
    best = _brute_with_cuts(pricer, alpha, sigma, cuts)
    if best <= RC_EPS:
        assert not paths
        return
    assert paths and paths[0][1] == pytest.approx(best, abs=1e-9)
    for arcs, rc in paths:
        assert _cost(pricer, alpha, arcs) - _charged(cuts, arcs) - sigma == pytest.approx(rc, abs=1e-9)


@pytest.mark.parametrize("formulation", ["taop", "taop-dp"])
@pytest.mark.parametrize("width", [None, 3])
@pytest.mark.parametrize("seed", range(10))
def test_price_with_cuts_bounds_every_route_and_prices_columns_right(seed, width, formulation):
    """Also the heuristic's columns, joined from both ends without decay (``taop``), pay the cuts."""
    pricer, alpha, sigma = _pricer(seed, formulation, 8, (150, 250))
    cuts = _random_cuts(pricer, random.Random(200 + seed), 12)
    found = pricer.price(alpha, sigma, frozenset(), math.inf, width, cuts=cuts)
    best = _brute_with_cuts(pricer, alpha, sigma, cuts)
    assert max(found.best, RC_EPS) >= best - 1e-9
    for arcs, rc in found.columns:
        assert pricer._repeated(arcs) is None
        assert _cost(pricer, alpha, arcs) - _charged(cuts, arcs) - sigma == pytest.approx(rc, abs=1e-9)
        assert rc > RC_EPS
    if width is None and best > RC_EPS:
        assert found.columns
