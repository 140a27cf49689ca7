"""Every budget-feasible simple path of one UAV, with its value and bit masks; a quick size estimate.

The depth-first search runs on the UAV's usable edges (:class:`~taopdp.backends.problem.UavBounds`)
and cuts a branch as soon as the time flown plus the shortest time to the end exceeds the
budget; the test at the end vertex is the verifier's (route-order sum ``<= T (1 + BUDGET_TOL)``,
eq. 8). Masks are Python ints used as bit sets: bit ``p`` for undirected pair ``p``
(``ProblemData.pair_index``), bit ``n_pairs + i`` for the i-th non-depot vertex. Among paths
with the same *key* (the bits the plan's value and rules can see) only the best is kept.
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from taopdp.backends.enumeration.values import PathValues
    from taopdp.backends.problem import ProblemData, UavBounds


class TooManyPaths(Exception):
    """More budget-feasible paths than allowed (counted, or estimated when ``estimate`` is set)."""

    def __init__(self, estimate: float | None = None) -> None:
        super().__init__()
        self.estimate = estimate


class OutOfTime(Exception):
    """The deadline passed."""


class StepCap(Exception):
    """The search took more steps than it was given (the caller estimates the size first)."""


@dataclass
class PathSet:
    """The candidate paths of one UAV, sorted by value (decreasing)."""

    vertices: list[tuple[int, ...]] = field(default_factory=list)
    values: list[float] = field(default_factory=list)
    masks: list[int] = field(default_factory=list)      # conflict bits (sharing rule)
    bits: list[int] = field(default_factory=list)       # pair and vertex bits (for the counts)
    doubles: list[int] = field(default_factory=list)    # pairs traversed twice (out-and-back tour)
    enumerated: int = 0                                 # paths found before dominance filtering

    def __len__(self) -> int:
        return len(self.values)


@dataclass(frozen=True)
class Masks:
    """Which bits the sharing rule and the objective see (see the module docstring)."""

    conflict: int      # bits two paths of a plan must not share
    key: int           # bits that decide a path's effect on the rest of the plan
    counts: bool       # pair / vertex counts matter (concave search): key holds every bit

    @classmethod
    def build(cls, data: ProblemData, values: PathValues) -> Masks:
        sharing = data.declaration.sharing
        pairs = (1 << data.n_pairs) - 1
        n_free = sum(1 for v in data.instance.network.node_ids if v not in data.depots)
        vertices = ((1 << n_free) - 1) << data.n_pairs
        conflict = (pairs if sharing.pair_once else 0) | (vertices if sharing.vertex_once else 0)
        counts = values.counts
        return cls(conflict, (pairs | vertices) if counts else conflict, counts)


def adjacency(data: ProblemData, b: UavBounds, values: PathValues) -> dict[int, list[tuple]]:
    """Usable out-edges per vertex: (head, time, first, slope, again, pair bit, pair | head bit)."""
    net = data.instance.network
    free = [v for v in net.node_ids if v not in data.depots]
    vbit = {v: 1 << (data.n_pairs + i) for i, v in enumerate(free)}
    speed = b.uav.speed
    adj: dict[int, list[tuple]] = {v: [] for v in b.live}
    for k in b.usable:
        ed = net.edges[k]
        pbit = 1 << data.pair_index[k]
        adj[ed.tail].append((ed.head, ed.length / speed, values.first[k], values.slope[k], values.again[k],
                             pbit, pbit | vbit.get(ed.head, 0)))
    return adj


def enumerate_paths(b: UavBounds, adj: dict[int, list[tuple]], masks: Masks, pair_once: bool,
                    max_paths: int, deadline: float, clock_every: int,
                    max_steps: float = math.inf) -> PathSet:
    """All budget-feasible simple paths of ``b.uav``, best per key, sorted by decreasing value.

    Raises :class:`TooManyPaths` past ``max_paths`` paths, :class:`OutOfTime` at the deadline and
    :class:`StepCap` past ``max_steps`` DFS steps (tested every ``clock_every`` steps).
    """
    s, e = b.uav.start, b.uav.end
    limit, prune, to_end = b.limit, b.prune, b.to_end
    key_mask, dbl_mask = masks.key, -1 if masks.counts else 0
    best: dict[tuple[int, int], tuple[float, tuple[int, ...], int, int]] = {}
    count = 0
    steps = 0
    on_path = dict.fromkeys(adj, False)
    path = [s]
    on_path[s] = True

    def record(val: float, mask: int, dbl: int) -> None:
        nonlocal count
        count += 1
        if count > max_paths:
            raise TooManyPaths
        key = (mask & key_mask, dbl & dbl_mask)
        old = best.get(key)
        if old is None or val > old[0]:
            best[key] = (val, tuple(path), mask, dbl)

    def dfs(v: int, t: float, val: float, mask: int, dbl: int) -> None:
        nonlocal steps
        steps += 1
        if steps % clock_every == 0:
            if time.perf_counter() > deadline:
                raise OutOfTime
            if steps >= max_steps:
                raise StepCap
        for j, dt, first, slope, again, pbit, bits in adj[v]:
            t2 = t + dt
            if j == e:
                if t2 > limit:
                    continue
                path.append(j)
                if mask & pbit:                  # only the out-and-back tour s -> j -> s
                    if not pair_once:
                        record(val + again + slope * t2, mask, dbl | pbit)
                else:
                    record(val + first + slope * t2, mask | bits, dbl)
                path.pop()
                continue
            if on_path[j] or t2 + to_end[j] > prune:
                continue
            on_path[j] = True
            path.append(j)
            dfs(j, t2, val + first + slope * t2, mask | bits, dbl)
            path.pop()
            on_path[j] = False

    if b.closed:
        record(0.0, 0, 0)                        # stay at s
    if s in adj:
        dfs(s, 0.0, 0.0, 0, 0)
    ps = PathSet(enumerated=count)
    # stable sort: equal values keep DFS order (deterministic)
    for val, vs, mask, dbl in sorted(best.values(), key=lambda x: -x[0]):
        ps.vertices.append(vs)
        ps.values.append(val)
        ps.masks.append(mask & masks.conflict)
        ps.bits.append(mask)
        ps.doubles.append(dbl)
    return ps


def estimate_paths(b: UavBounds, adj: dict[int, list[tuple]], probes: int, seed: int = 0) -> float:
    """Knuth's (1975) random-probe estimate of the number of paths :func:`enumerate_paths` finds.

    Each probe walks from the start down the search tree, choosing uniformly among the children
    (feasible next vertices other than the end); a node reached with probability 1 / W (W the
    product of the branching degrees so far) stands for W such nodes, so W times the number of
    paths it completes at the end is an unbiased estimate. ``probes`` probes, seeded: deterministic.
    """
    s, e = b.uav.start, b.uav.end
    limit, prune, to_end = b.limit, b.prune, b.to_end
    rng = random.Random(seed)
    total = 0.0
    for _ in range(probes):
        found = 1.0 if b.closed else 0.0         # the stay route
        if s not in adj:
            total += found
            continue
        weight, v, t = 1.0, s, 0.0
        seen = {s}
        while True:
            children = []
            for j, dt, *_ in adj[v]:
                t2 = t + dt
                if j == e:
                    if t2 <= limit:
                        found += weight
                elif j not in seen and t2 + to_end[j] <= prune:
                    children.append((j, t2))
            if not children:
                break
            weight *= len(children)
            v, t = children[rng.randrange(len(children))]
            seen.add(v)
        total += found
    return total / probes
