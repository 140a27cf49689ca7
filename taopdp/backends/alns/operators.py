"""Destroy and repair operators of the ALNS, on the heuristic package's route state.

Destroy operators change the routes of a :class:`~taopdp.backends.heuristic.search.Search` in
place and return the routes they touched, ``{route: vertices of the new part}`` (``None`` for a
whole new route; ``None`` instead of the dict: nothing done). Every route they
leave is a budget-feasible simple path that respects the sharing rules (eq. 5 for pairs, the
vertex-once rule for prizes, eq. 8 for the budget), so the repair only has to add value.

Road graphs (arc routing):

- :func:`segment_removal`: a run of edges of one route replaced by the shortest bypass that
  avoids those edges;
- :func:`path_reinsertion`: a segment between two route vertices replaced by the shortest path
  through a random vertex off the routes (moves the route into another area);
- :func:`run_relocate`: a run of edges taken from one route (bypassed) and spliced into another
  route between two of its consecutive vertices by shortest paths;
- :func:`route_exchange`: a random swap of the parts of two routes between two common vertices
  (:class:`~taopdp.backends.heuristic.moves.Exchanges`);
- :func:`route_reset`: one or two routes reset to shortest start–end paths;
- :func:`ruin_mix`: the ILS perturbation of ``greedy``
  (:class:`~taopdp.backends.heuristic.perturbation.Ruin`), which can also eject conflicting
  routes.

Prize-only objectives on dense graphs (TOP) have their own engine, :mod:`~.dense`.

Repair (:class:`Repair`): best gain-per-metre insertion of replacement paths with a random
factor on each ratio (the construction of ``greedy``), then best-gain local search, only on the
segments of the touched routes near their new parts.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING

from taopdp.backends.heuristic.perturbation import Ruin

if TYPE_CHECKING:
    import random

    from taopdp.backends.heuristic.search import Search
    from taopdp.backends.heuristic.state import RouteState

#: longest run of edges a destroy operator takes out (road graphs)
MAX_RUN = 10
#: route vertices on each side of a new part whose segments the repair tries
MARGIN = 2

#: what a destroy operator touched: route -> vertices of its new part (``None``: the whole route)
Touched = dict[int, set[int] | None]
#: a destroy operator: changes the routes of the search, returns what it touched (``None``: nothing)
Destroy = Callable[["Search", "random.Random"], Touched | None]


def _banned(state: RouteState, k: int, p: int, q: int) -> tuple[set[int], set[int]]:
    """Pairs and vertices a new path ``r[p] -> r[q]`` of route ``k`` may not use: the rest of
    the route (simple path; eq. 5) and what the other routes hold under the sharing rules."""
    pb = state.problem
    r = state.routes[k]
    su, sv = r[p], r[q]
    verts = (set(r[:p]) | set(r[q + 1:])) - {su, sv}
    pairs = set(state.rp[k][:p] + state.rp[k][q:]) if pb.sharing.pair_once else set()
    state.index_route(k, -1)
    op, ov = state.taken()
    state.index_route(k, +1)
    return pairs | op, verts | (ov - {su, sv})


def _fits(state: RouteState, k: int, p: int, q: int, seg: list[int]) -> bool:
    pb = state.problem
    new_len = state.cum[k][-1] - (state.cum[k][q] - state.cum[k][p]) + pb.length(seg)
    return new_len <= pb.uavs[k].length_budget


def _run(state: RouteState, k: int, rng: random.Random, lo: int = 2) -> tuple[int, int] | None:
    """A random segment ``(p, q)`` of route ``k`` with ``lo <= q − p <= MAX_RUN`` edges."""
    n = len(state.routes[k])
    if n - 1 < lo:
        return None
    size = rng.randint(lo, min(MAX_RUN, n - 1))
    p = rng.randrange(n - size)
    return p, p + size


def _routes(state: RouteState, least: int) -> list[int]:
    return [k for k, r in enumerate(state.routes) if len(r) > least]


def segment_removal(search: Search, rng: random.Random) -> Touched | None:
    """Replace a run of 2..:data:`MAX_RUN` edges by the shortest path between its ends avoiding
    every pair of the run (a closed tour may instead collapse to the stay route)."""
    state, pb = search.state, search.problem
    ks = _routes(state, 2)
    if not ks:
        return None
    k = rng.choice(ks)
    span = _run(state, k, rng)
    assert span is not None  # ks holds routes of at least 3 vertices, i.e. 2 edges
    p, q = span
    r = state.routes[k]
    if r[p] == r[q]:
        state.replace(k, p, q, [r[p]])
        return {k: {r[p]}}
    pairs, verts = _banned(state, k, p, q)
    seg = pb.shortest(r[p], r[q], pairs | set(state.rp[k][p:q]), verts)
    if seg is None or not _fits(state, k, p, q, seg):
        return None
    state.replace(k, p, q, seg)
    return {k: set(seg)}


def path_reinsertion(search: Search, rng: random.Random, tries: int = 20) -> Touched | None:
    """Replace ``r[p..q]`` by shortest paths ``r[p] -> w -> r[q]`` through a random vertex ``w``
    that no route visits and that the budget can afford."""
    state, pb = search.state, search.problem
    ks = _routes(state, 1)
    if not ks:
        return None
    k = rng.choice(ks)
    r, cum = state.routes[k], state.cum[k]
    n = len(r)
    p = rng.randrange(n - 1)
    q = rng.randint(p + 1, min(n - 1, p + MAX_RUN))
    su, sv = r[p], r[q]
    slack = pb.uavs[k].length_budget - cum[-1] + (cum[q] - cum[p])
    dist = pb.dist
    for _ in range(tries):
        w = rng.randrange(pb.n)
        if state.vc[w] or dist[su][w] + dist[w][sv] > slack:
            continue
        pairs, verts = _banned(state, k, p, q)
        first = pb.shortest(su, w, pairs, verts | {sv})
        if first is None:
            continue
        used = {pb.arc[a][b][1] for a, b in pairwise(first)} if pb.sharing.pair_once else set()
        second = pb.shortest(w, sv, pairs | used, verts | set(first[:-1]))
        if second is None:
            continue
        seg = first + second[1:]
        if len(set(seg)) < len(seg) - (1 if su == sv else 0) or not _fits(state, k, p, q, seg):
            continue
        state.replace(k, p, q, seg)
        return {k: set(seg)}
    return None


def run_relocate(search: Search, rng: random.Random) -> Touched | None:
    """Move a run of edges from route ``a`` to route ``b``: ``a`` bypasses it by a shortest path,
    ``b`` replaces one of its edges ``(x, y)`` by ``x -> run -> y`` (the run possibly reversed),
    the cheapest such splice by shortest lengths. Undone if a rule would be broken."""
    state, pb = search.state, search.problem
    if len(state.routes) < 2:
        return None
    ks = _routes(state, 2)
    if not ks:
        return None
    a = rng.choice(ks)
    b = rng.choice([j for j in range(len(state.routes)) if j != a])
    span = _run(state, a, rng)
    assert span is not None  # ks holds routes of at least 3 vertices, i.e. 2 edges
    p, q = span
    ra, rb = state.routes[a], state.routes[b]
    run = ra[p:q + 1]
    if ra[p] == ra[q]:
        return None
    saved = state.copy_routes()
    pairs, verts = _banned(state, a, p, q)
    bypass = pb.shortest(ra[p], ra[q], pairs | set(state.rp[a][p:q]), verts)
    if bypass is None or not _fits(state, a, p, q, bypass):
        return None
    state.replace(a, p, q, bypass)
    runs = [run]
    if all(x in pb.arc[y] for x, y in pairwise(run)):
        runs.append(run[::-1])
    dist, cum, budget = pb.dist, state.cum[b], pb.uavs[b].length_budget
    run_len = pb.length(run)
    best = None
    for cand in runs:
        for i in range(max(1, len(rb) - 1)):
            x, y = rb[i], rb[min(i + 1, len(rb) - 1)]
            extra = dist[x][cand[0]] + run_len + dist[cand[-1]][y] - (cum[min(i + 1, len(rb) - 1)] - cum[i])
            if cum[-1] + extra <= budget and (best is None or extra < best[0]):
                best = (extra, i, cand)
    if best is None:
        state.set_routes(saved)
        return None
    _, i, cand = best
    j = min(i + 1, len(rb) - 1)
    x, y = rb[i], rb[j]
    rb_now = state.routes[b]
    pairs, verts = _banned(state, b, i, j)
    run_pairs = {pb.arc[u][v][1] for u, v in pairwise(cand)}
    head = pb.shortest(x, cand[0], pairs | run_pairs, verts | set(cand[1:]) | {y} - {x})
    tail = None
    if head is not None:
        hp = {pb.arc[u][v][1] for u, v in pairwise(head)}
        tail = pb.shortest(cand[-1], y, pairs | run_pairs | hp, verts | set(head) | set(cand[:-1]) - {y})
    if head is None or tail is None:  # tail is None whenever head is
        state.set_routes(saved)
        return None
    seg = head + cand[1:] + tail[1:]
    new = rb_now[:i] + seg + rb_now[j + 1:] if len(rb_now) > 1 else seg
    if not state.simple(b, new) or pb.length(new) > budget:
        state.set_routes(saved)
        return None
    state.set_route(b, new)
    if any(state.conflicts(j) for j in range(len(state.routes))):
        state.set_routes(saved)
        return None
    return {a: set(bypass), b: set(seg)}


def route_exchange(search: Search, rng: random.Random) -> Touched | None:
    """A random feasible swap of two routes' parts between common vertices."""
    if search.exchanges is None or len(search.state.routes) < 2:
        return None
    swap = search.exchanges.random(search.state, rng)
    if swap is None:
        return None
    swap.apply(search.state)
    return {swap.a: None, swap.b: None}


def route_reset(search: Search, rng: random.Random) -> Touched | None:
    """Reset one route (or two) to the shortest start–end path that respects the others (the stay
    route for a closed tour)."""
    state = search.state
    m = len(state.routes)
    ks = rng.sample(range(m), 2 if m > 1 and rng.random() < 0.5 else 1)
    saved = state.copy_routes()
    for k in ks:
        if not state.reset_to_shortest(k):
            state.set_routes(saved)
            return None
    return dict.fromkeys(ks)


def ruin_mix(search: Search, rng: random.Random) -> Touched | None:
    """``greedy``'s ILS perturbation (reroutes, exchanges, ejection of conflicting routes)."""
    before = search.state.copy_routes()
    Ruin()(search, rng)
    return {k: None for k, r in enumerate(search.state.routes) if r != before[k]} or None


#: the destroy operators (road graphs; dense graphs have :mod:`~taopdp.backends.alns.dense`)
ROAD_DESTROY = (segment_removal, path_reinsertion, run_relocate, route_exchange, route_reset, ruin_mix)


@dataclass(frozen=True)
class Repair:
    """Noisy best-ratio insertion then best-gain local search on the touched routes.

    Parameters
    ----------
    noise
        Each gain/length ratio is scaled by a random factor in ``[1, 1 + noise)``.
    sequential
        Build the touched routes one after the other in random order (the first one takes what
        it wants), instead of all at once.
    """

    noise: float
    sequential: bool = False

    def __call__(self, search: Search, touched: Touched, rng: random.Random, deadline: float) -> bool:
        """Repair; ``False`` if the deadline passed."""
        regions = {k: None if v is None else set(v) for k, v in touched.items()}
        if self.sequential:
            order = list(regions)
            rng.shuffle(order)
            groups = [{k: regions[k]} for k in order]
        else:
            groups = [regions]
        for g in groups:
            if not _descend(search, g, True, deadline, rng, self.noise):
                return False
        return _descend(search, regions, False, deadline, None, 0.0)


def _near(search: Search, k: int, region: set[int] | None):
    """Segments ``(p, q)`` of route ``k`` that start within :data:`MARGIN` + span vertices of
    ``region`` (all segments if ``None``)."""
    seg, state = search.segments, search.state
    if region is None:
        yield from seg.segments(state, k)
        return
    r = state.routes[k]
    starts: set[int] = set()
    for i, v in enumerate(r):
        if v in region:
            starts.update(range(i - seg.span - MARGIN, i + MARGIN + 1))
    for p, q in seg.segments(state, k):
        if p in starts:
            yield p, q


def _descend(search: Search, regions: dict[int, set[int] | None], ratio: bool, deadline: float,
             rng: random.Random | None, noise: float) -> bool:
    """Apply the best segment replacement near the new parts of the touched routes until none
    gains, growing each region by the paths inserted (construction with ``ratio``, then local
    search, both in the first neighbourhood of :class:`~taopdp.backends.heuristic.search.Search`;
    the full descent runs on each new best plan)."""
    seg, state, pb = search.segments, search.state, search.problem
    bar = 0.0 if ratio else pb.eps
    while True:
        if time.perf_counter() > deadline:
            return False
        best = None
        for k, region in regions.items():
            for p, q in _near(search, k, region):
                f = 1.0 + noise * rng.random() if rng is not None else 1.0
                c = seg.best(state, k, p, q, ratio, bar if best is None else best.key, f)
                if c is not None:
                    best = c
        if best is None:
            return True
        best.apply(state)
        region = regions[best.k]
        if region is not None:
            region.update(best.seg)
